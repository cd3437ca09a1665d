"""Localization.status says whether z can be used; Localization.converged is the optimizer's."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hll.config import DEFAULT, PAPER
from hll.match import STATUSES, match_points, trusted
from hll.sim import leg_pair_scan

LEGS = [(0.45, 0.12), (0.38, -0.15)]


def _rotated_tlt(angle):
    """Two legs together, then the pair turned by ``angle`` about its own centre."""
    rng = np.random.default_rng(1)
    ref = leg_pair_scan([(0.45, 0.065), (0.45, -0.065)], rng=rng)
    c, s = np.cos(angle), np.sin(angle)
    cur = leg_pair_scan([(0.45 - 0.065 * s, 0.065 * c), (0.45 + 0.065 * s, -0.065 * c)], rng=rng)
    return ref.points(), cur.points()


def test_a_correct_estimate_with_both_leg_centres_is_ok():
    rng = np.random.default_rng(0)
    a, b = leg_pair_scan(LEGS, rng=rng), leg_pair_scan(LEGS, rng=rng)
    loc = match_points(a.points(), b.points(), ref_centres=LEGS, cur_centres=LEGS)
    assert np.all(np.abs(loc.z) < 0.02)
    assert loc.status == "ok" and loc.converged and loc.evidence["centres"] == 1.0
    assert loc.fit > 0.9 and loc.registration == "sndt"


def test_a_wrong_estimate_on_a_symmetric_tlt_pair_is_not_ok():
    # the blob barely changes when the pair turns about its centre: sNDT misses the turn
    ref, cur = _rotated_tlt(0.3)
    loc = match_points(ref, cur)
    assert abs(loc.z[2] - (-0.3)) > 0.075  # wrong: the true phi is -0.3
    assert loc.converged  # the optimizer is sure of its minimum...
    assert loc.status == "uncertain" and "no leg centres" in loc.message  # ...the evidence is not
    paper = match_points(ref, cur, config=PAPER)
    assert paper.status == "ok" and np.array_equal(paper.z, loc.z)  # the paper's reading


def test_a_correct_estimate_the_optimizer_did_not_declare_is_ok_by_default():
    # one leg turned about the sensor: sNDT finds it; CEDNLGSA sometimes spends its budget
    rng = np.random.default_rng(0)
    ref = leg_pair_scan([(0.45, 0.0)], rng=rng).points()
    cur = leg_pair_scan([(0.45 * np.cos(0.3), -0.45 * np.sin(0.3))], rng=rng).points()
    runs = [match_points(ref, cur, method="cednlgsa", rng=k) for k in range(1, 16)]
    assert all(abs(loc.z[2] - 0.3) < 0.075 and loc.ok for loc in runs)  # right, and ok
    k = next(k for k, loc in enumerate(runs, start=1) if not loc.converged)  # the backends differ
    paper = match_points(ref, cur, method="cednlgsa", rng=k, config=PAPER)
    assert np.array_equal(paper.z, runs[k - 1].z)
    assert paper.status == "not_converged" and not paper.converged  # the paper throws it away


def test_trusted_rules_and_statuses():
    ev = dict(fit=0.95, fit_forward=0.95, fit_backward=0.95, centres=1.0, agree_xy=0.0,
              agree_phi=0.0, sd_phi=0.02, gap_diff=0.01, centres_taken=0.0)  # fmt: skip
    assert trusted(ev, DEFAULT) == (True, "")
    assert not trusted({**ev, "sd_phi": 0.25}, DEFAULT)[0]  # rotation unconstrained
    assert not trusted({**ev, "gap_diff": 0.028}, DEFAULT)[0]  # a centre misplaced
    assert not trusted({**ev, "gap_diff": np.nan}, DEFAULT)[0]
    assert not trusted({**ev, "agree_phi": 0.15}, DEFAULT)[0]  # sNDT kept, turned otherwise
    assert trusted({**ev, "agree_phi": 0.15, "centres_taken": 1.0}, DEFAULT)[0]  # z is theirs
    alone = {**ev, "centres": 0.0, "agree_phi": np.nan, "gap_diff": np.nan}
    assert trusted(alone, DEFAULT)[0]
    assert not trusted({**alone, "fit_backward": 0.5}, DEFAULT)[0]  # one scan fits poorly
    assert not trusted({**alone, "sd_phi": 0.06}, DEFAULT)[0]
    assert not trusted({**alone, "fit_forward": np.nan}, DEFAULT)[0]  # NaN is never ok
    assert {"ok", "uncertain", "not_converged"} <= set(STATUSES)


def test_missing_data_keeps_its_status_and_a_bogus_rule_raises():
    rng = np.random.default_rng(0)
    pts = leg_pair_scan(LEGS, rng=rng).points()
    assert match_points(pts[:2], pts).status == "too_few_points"
    far = pts + 5.0
    assert match_points(pts, far, x0=[0, 0, 0]).status == "no_overlap"
    bad = replace(DEFAULT, match=replace(DEFAULT.match, status="nope"))
    with pytest.raises(ValueError, match="status rule"):
        match_points(pts, pts, config=bad)
