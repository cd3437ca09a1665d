"""EFBLR on crafted range arrays and simulated sweeps."""

from dataclasses import replace

import numpy as np
import pytest

from hll.config import LegConfig
from hll.legs import (
    find_leg_patterns,
    find_stance_patterns,
    range_array,
    select_target,
    vertical_edges,
)
from hll.scan import Scan
from hll.sim import leg_pair_scan

STEP = 2.0
RAW = LegConfig(beam_aware=False)


def crafted(*objects, n=91):
    """A -90..90° sweep at 2° steps; objects are (first_deg, last_deg, range_m)."""
    deg = np.arange(n) * STEP - 90.0
    r = np.full(n, np.nan)
    for a, z, rng in objects:
        r[(deg >= a - 1e-9) & (deg <= z + 1e-9)] = rng
    return Scan(np.radians(deg), r)


def kinds(scan, cfg=RAW, moving=False):
    return [p.kind for p in find_leg_patterns(scan, cfg, moving=moving)]


def test_edges_are_classified_and_merged():
    rg = np.array([0.7, 0.7, 0.4, 0.3, 0.3, 0.7, 0.7])
    e = vertical_edges(rg, 0.05)
    assert [(x.kind, x.first, x.last) for x in e] == [("F", 2, 3), ("R", 5, 5)]
    s = Scan([0.0, 0.1, 0.2], [np.nan, 0.9, 0.3])
    np.testing.assert_allclose(range_array(s, 0.7), [0.7, 0.7, 0.3])


# raw geometry (the paper's measurement): a 12 cm leg at 40 cm spans ~17°
def test_tla_two_legs_apart():
    s = crafted((-20, -4, 0.40), (8, 24, 0.41))  # gap 12° at 40 cm ≈ 8.4 cm
    assert kinds(s) == ["TLA"]


def test_sjm_short_jump():
    s = crafted((-20, -4, 0.40), (8, 22, 0.55))  # same widths, 15 cm further
    assert kinds(s) == ["SJM"]


def test_fws_forward_straddle_both_orders():
    ffr = crafted((-30, -14, 0.62), (-12, 4, 0.36))  # far leg, then the near leg
    frr = crafted((-12, 4, 0.36), (6, 22, 0.62))
    assert kinds(ffr) == ["FWS"] and kinds(frr) == ["FWS"]
    p = find_leg_patterns(ffr, RAW)[0]
    assert len(p.segments) == 2 and len(p.indices) == 18


def test_tlt_legs_together_and_single_leg():
    assert kinds(crafted((-16, 16, 0.45))) == ["TLT"]  # ~25 cm together
    assert kinds(crafted((-8, 8, 0.45))) == ["TLT"]  # one 12.5 cm leg


def test_tlt_legs_together_stretched_by_the_sweep():
    # a walker's legs-together blob is widened by the legs' motion during the sweep
    blurred = crafted((-30, 30, 0.45))  # 45 cm: over tog (40 cm), within the blur
    assert kinds(blurred, moving=True) == ["TLT"]
    assert kinds(blurred, replace(RAW, sweep_blur=0.0), moving=True) == []  # the paper's tog
    assert kinds(blurred) == []  # a still object gets no slack
    assert kinds(crafted((-42, 42, 0.45)), moving=True) == []  # 60 cm: no pair of legs


def test_a_swinging_near_leg_narrowed_by_the_sweep():
    # the near leg crossed the beam against the sweep: its arc shows 7.5 cm, under wid
    frr = crafted((-6, 6, 0.36), (8, 22, 0.62))
    assert kinds(frr, moving=True) == ["FWS"]
    assert kinds(frr, replace(RAW, swing_narrow=0.0), moving=True) == []  # the paper's wid
    assert kinds(frr) == []  # a still scan gets no slack
    # a lone segment that narrow (the cat) is no leg, moving or not
    assert kinds(crafted((-6, 6, 0.36)), moving=True) == []
    assert kinds(crafted((-4, 4, 0.36), (8, 22, 0.62)), moving=True) == []  # 5 cm: too narrow


def test_a_short_swinging_leg_beside_the_standing_one():
    # the moving near leg shows 8° (5 cm), under wid even with swing_narrow; the
    # standing leg behind it is a restored stance candidate (static, leg-sized)
    s = crafted((-4, 4, 0.36), (6, 22, 0.62))
    deg = np.degrees(s.bearings)
    standing = (deg >= 6) & (deg <= 22)
    found = find_stance_patterns(s, standing, RAW)
    assert [p.kind for p in found] == ["FWS"] and found[0].slack  # ranks last
    assert find_stance_patterns(s, standing, replace(RAW, stance_narrow=0.0)) == []
    assert kinds(s, moving=True) == []  # without a standing leg: no pattern
    # look-alike: the narrow near object is the static one (a thin pole), the far moved
    assert find_stance_patterns(s, (deg >= -4) & (deg <= 4), RAW) == []


def test_a_pattern_held_by_the_slack_ranks_last():
    # a narrow static object with something behind it (FWS only through swing_narrow)
    # must not win over a leg pair within the paper's limits
    s = crafted((-66, -54, 0.36), (-52, -38, 0.62), (20, 36, 0.45))
    found = find_leg_patterns(s, RAW, moving=True)
    assert sorted(p.kind for p in found) == ["FWS", "TLT"]
    assert [p.slack for p in found if p.kind == "FWS"] == [True]
    assert select_target(found).kind == "TLT"


@pytest.mark.parametrize(
    "name, objects",
    [
        ("wall corner", [(-90, 10, 0.50)]),
        ("door frame", [(-40, -34, 0.45), (30, 36, 0.45)]),
        ("chair legs", [(-20, -18, 0.40), (10, 12, 0.40), (30, 32, 0.60)]),
        ("cat", [(-4, 4, 0.35)]),
    ],
)
def test_look_alikes_are_rejected(name, objects):
    assert kinds(crafted(*objects)) == [], name


def test_objects_cut_by_the_sweep_border_are_not_legs():
    assert kinds(crafted((-70, -54, 0.45))) == ["TLT"]  # a leg-sized object...
    assert kinds(crafted((-90, -74, 0.45))) == []  # ...whose extent the sweep cut
    assert kinds(crafted((74, 90, 0.45))) == []


def test_priority_and_edge_consumption():
    s = crafted((-80, -64, 0.40), (-52, -36, 0.41), (30, 50, 0.45))
    found = find_leg_patterns(s, RAW)
    assert [p.kind for p in found] == ["TLA", "TLT"]
    assert select_target(found).kind == "TLA"
    assert select_target(found[1:]).kind == "TLT"
    assert select_target([]) is None
    # with a track: the pattern nearest where the legs are expected, whatever its kind
    tla, tlt = found
    assert select_target(found, near=tlt.centre + [0.05, 0.0]) is tlt
    assert select_target(found, near=[5.0, 5.0]) is None  # nothing within the gate
    two = find_leg_patterns(crafted((-60, -44, 0.4), (40, 56, 0.4)), RAW)
    assert [p.kind for p in two] == ["TLT", "TLT"]
    assert select_target(two, near=[0.3, 0.3]).centre[1] > 0


def test_leg_points_come_from_the_edge_indices():
    s = crafted((-20, -4, 0.40), (8, 24, 0.41))
    p = find_leg_patterns(s, RAW)[0]
    assert np.all(s.valid[p.indices])
    assert set(np.flatnonzero(s.valid)) == set(p.indices.tolist())


# beam-aware measurement on simulated 30° cone sweeps
def test_simulated_single_leg_and_pair_together():
    one = leg_pair_scan([(0.5, 0.0)], leg_radius=0.06, rng=np.random.default_rng(0))
    pair = leg_pair_scan([(0.45, 0.06), (0.45, -0.06)], rng=np.random.default_rng(0))
    assert kinds(one, LegConfig()) == ["TLT"]
    assert kinds(pair, LegConfig()) == ["TLT"]


def test_simulated_jump_and_straddle():
    sjm = leg_pair_scan([(0.35, 0.1), (0.5, -0.1)], rng=np.random.default_rng(0))
    fws = leg_pair_scan([(0.3, 0.04), (0.6, -0.04)], rng=np.random.default_rng(0))
    assert kinds(sjm, LegConfig()) == ["SJM"]
    assert kinds(fws, LegConfig()) == ["FWS"]


def test_simulated_thin_post_and_big_drum_are_not_legs():
    post = leg_pair_scan([(0.4, 0.0)], leg_radius=0.012, rng=np.random.default_rng(0))
    drum = leg_pair_scan([(0.75, 0.0)], leg_radius=0.4, rng=np.random.default_rng(0))
    assert kinds(post, LegConfig()) == []
    assert kinds(drum, LegConfig()) == []


def test_limits_come_from_config():
    s = crafted((-8, 8, 0.45))
    assert kinds(s, replace(RAW, wid=(0.2, 0.3), tog=(0.3, 0.4))) == []
