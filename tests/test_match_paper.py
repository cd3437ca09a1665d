"""The paper's method under ``hll.config.PAPER`` (issue 18, item 6)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hll.config import DEFAULT, PAPER, LegConfig, paper_config
from hll.legs import find_leg_patterns
from hll.scan import Scan

STEP = 2.0
RAW = LegConfig(beam_aware=False)


def crafted(*objects, n=91):
    """A -90..90° sweep at 2° steps; objects are (first_deg, last_deg, range_m)."""
    deg = np.arange(n) * STEP - 90.0
    r = np.full(n, np.nan)
    for a, z, rng in objects:
        r[(deg >= a - 1e-9) & (deg <= z + 1e-9)] = rng
    return Scan(np.radians(deg), r)


def kinds(scan, cfg, moving=False):
    return [p.kind for p in find_leg_patterns(scan, cfg, moving=moving)]


def test_fws_quadruplet_is_ours_and_the_paper_config_refuses_it():
    # two legs apart, both with their edges (F R F R), 26 cm apart in range: stp_f
    s = crafted((-20, -4, 0.36), (8, 24, 0.62))
    assert kinds(s, RAW) == ["FWS"]
    paper = replace(RAW, fws_separate=False)
    assert kinds(s, paper) != ["FWS"]  # the paper's FWS is a triplet only
    ffr = crafted((-30, -14, 0.62), (-12, 4, 0.36))  # the triplet stays FWS
    assert kinds(ffr, paper) == ["FWS"]


def test_paper_config_sets_only_the_paper_deviations():
    assert PAPER == paper_config(DEFAULT)
    assert not PAPER.legs.fws_separate and not PAPER.legs.still_slack
    assert PAPER.match.centres == "off"
    assert not PAPER.cluster.sce_common_span and DEFAULT.cluster.sce_common_span
    assert DEFAULT.legs.fws_separate and DEFAULT.legs.still_slack
    same = replace(PAPER, cluster=DEFAULT.cluster, legs=DEFAULT.legs, match=DEFAULT.match)
    assert replace(same, match=replace(same.match, centres=DEFAULT.match.centres)) == replace(
        DEFAULT, match=replace(DEFAULT.match, centres=DEFAULT.match.centres)
    )


def test_moving_leg_slacks_stay_off_the_static_protocols_still_sweeps(monkeypatch):
    import hll.legs
    import hll.pipeline as pipeline
    from hll.sim import leg_pair_scan

    seen = []
    real = hll.legs.find_leg_patterns

    def spy(scan, config=LegConfig(), *, moving=False):
        seen.append(moving)
        return real(scan, config, moving=moving)

    monkeypatch.setattr(pipeline, "find_leg_patterns", spy)
    rng = np.random.default_rng(0)
    a = leg_pair_scan([(0.45, 0.12), (0.38, -0.15)], rng=rng)
    b = leg_pair_scan([(0.45, 0.12), (0.38, -0.15)], rng=rng)
    m = leg_pair_scan([(0.60, 0.30), (0.55, 0.05)], rng=rng)
    for cfg, motion, want in ((DEFAULT, m, True), (PAPER, m, False), (PAPER, None, True)):
        seen.clear()
        er, ec = pipeline.extract_legs(a, b, motion=motion, config=cfg)
        assert seen and set(seen) == {want}, (cfg is PAPER, motion is None)
