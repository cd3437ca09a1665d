"""Occlusion-aware leg centres and their closed-form registration (MatchConfig.centres)."""

import math
from dataclasses import replace

import numpy as np
import pytest
from conftest import apply_inverse

from hll.config import DEFAULT
from hll.legs import find_leg_patterns
from hll.match import match_points, register_centres
from hll.pipeline import leg_centres
from hll.sim import leg_pair_scan

RHO = 0.25 * (DEFAULT.legs.wid[0] + DEFAULT.legs.wid[1])  # the radius leg_centres assumes
H_DEG = math.degrees(DEFAULT.legs.beam_half_angle)


def _polar(r, deg):
    return (r * math.cos(math.radians(deg)), r * math.sin(math.radians(deg)))


@pytest.mark.parametrize("z", [(0.0, 0.0, 0.0), (0.08, -0.05, 0.3), (-0.2, 0.15, -0.7)])
@pytest.mark.parametrize("swap", [False, True])
def test_two_point_registration_recovers_a_known_z_exactly(z, swap):
    z = np.array(z)
    ref = np.array([[0.45, 0.12], [0.38, -0.15]])
    cur = apply_inverse(ref, z)  # z maps cur onto ref: ref = R(phi) cur + t
    if swap:  # which current leg is which reference leg is not known
        cur = cur[::-1]
    assert np.allclose(register_centres(ref, cur), z, atol=1e-12)


def test_two_point_registration_of_coincident_centres_is_nan():
    assert np.all(np.isnan(register_centres([[0.4, 0.0], [0.4, 0.0]], [[0.4, 0.1], [0.5, 0.1]])))


def _half_hidden_scan():
    near, far = _polar(0.36, 0.0), _polar(0.60, 15.0)
    scan = leg_pair_scan([near, far], leg_radius=RHO, half_angle_deg=H_DEG)
    r = np.where(scan.valid, scan.ranges, np.inf)
    lab = np.where(r < 0.45, "near", np.where(r < 0.85, "far", ""))  # which leg each return is
    segs = [tuple(np.flatnonzero(lab == k)[[0, -1]]) for k in ("near", "far")]
    return scan, segs, np.array([near, far])


def test_far_leg_half_hidden_centre_comes_from_its_free_end():
    scan, segs, truth = _half_hidden_scan()
    a, z = segs[1]
    assert scan.ranges[a - 1] < scan.ranges[a] - 0.1  # the near leg masks its low end
    occ = leg_centres(scan, segs, DEFAULT)
    mid = []
    for a, z in segs:  # the arc-middle estimate: nearest range + radius, middle bearing
        d, b = scan.ranges[a : z + 1].min() + RHO, 0.5 * (scan.bearings[a] + scan.bearings[z])
        mid.append((d * math.cos(b), d * math.sin(b)))
    e_occ, e_mid = np.hypot(*(occ - truth).T), np.hypot(*(np.array(mid) - truth).T)
    assert e_mid[1] > 0.08  # the middle of the visible half is far off
    assert e_occ[1] < 0.02 and e_occ[1] < 0.25 * e_mid[1]
    assert e_occ[0] == pytest.approx(e_mid[0], abs=1e-12)  # both ends free: the middle


def test_efblr_segments_give_centres_and_closed_z():
    near, far = np.array(_polar(0.36, -8.0)), np.array(_polar(0.52, 14.0))
    z = np.array([0.04, -0.03, math.radians(12.0)])
    cur_legs = apply_inverse(np.array([near, far]), z)
    ref_scan = leg_pair_scan([near, far], leg_radius=RHO, half_angle_deg=H_DEG)
    cur_scan = leg_pair_scan(list(map(tuple, cur_legs)), leg_radius=RHO, half_angle_deg=H_DEG)
    pr = find_leg_patterns(ref_scan, DEFAULT.legs)
    pc = find_leg_patterns(cur_scan, DEFAULT.legs)
    assert pr and pc and len(pr[0].segments) == 2 and len(pc[0].segments) == 2
    cr = leg_centres(ref_scan, pr[0].segments, DEFAULT)
    cc = leg_centres(cur_scan, pc[0].segments, DEFAULT)
    assert np.all(np.hypot(*(cr - [near, far]).T) < 0.02)
    cfg = replace(DEFAULT, match=replace(DEFAULT.match, centres="closed"))
    loc = match_points(ref_scan.points(), cur_scan.points(), config=cfg,
                       ref_centres=cr, cur_centres=cc)  # fmt: skip
    assert loc.ok and loc.nfev == 1
    assert np.all(np.abs(loc.z - z) < [0.02, 0.02, 0.05]), loc.z
    off = match_points(ref_scan.points(), cur_scan.points(), ref_centres=cr, cur_centres=cc)
    assert off.nfev > 1  # the default ignores the centres (the paper's sNDT)


def test_centres_fall_back_to_the_method_without_two_centres_each():
    scan, segs, _ = _half_hidden_scan()
    pts = scan.points()
    cfg = replace(DEFAULT, match=replace(DEFAULT.match, centres="closed"))
    one = leg_centres(scan, segs[:1], cfg)
    loc = match_points(pts, pts, config=cfg, ref_centres=one, cur_centres=one)
    assert loc.nfev > 1 and np.all(np.abs(loc.z) < 0.02)
    bad = replace(DEFAULT, match=replace(DEFAULT.match, centres="nope"))
    with pytest.raises(ValueError, match="centres"):
        match_points(pts, pts, config=bad)


def test_one_stray_echo_inside_an_arc_does_not_move_the_centre():
    scan, segs, truth = _half_hidden_scan()
    a, z = segs[0]
    ranges = scan.ranges.copy()
    ranges[(a + z) // 2] = 0.07  # a lone artifact in the near leg's arc
    spiked = type(scan)(scan.bearings, ranges)
    clean, dirty = leg_centres(scan, segs, DEFAULT), leg_centres(spiked, segs, DEFAULT)
    assert np.allclose(clean, dirty, atol=1e-9)
    assert np.hypot(*(dirty[0] - truth[0])) < 0.01


def test_centres_are_used_only_when_the_leg_separations_agree():
    ref = np.array([[0.45, 0.12], [0.38, -0.15]])
    z = np.array([0.05, 0.02, 0.2])
    scan, _, _ = _half_hidden_scan()
    pts = scan.points()
    cfg = replace(DEFAULT, match=replace(DEFAULT.match, centres="closed"))
    cur = apply_inverse(ref, z)
    loc = match_points(pts, apply_inverse(pts, z), config=cfg, ref_centres=ref, cur_centres=cur)
    assert loc.nfev == 1 and np.allclose(loc.z, z)
    cur[1] += [0.0, 0.05]  # one centre misplaced by 5 cm: separations differ
    loc = match_points(pts, apply_inverse(pts, z), config=cfg, ref_centres=ref, cur_centres=cur)
    assert loc.nfev > 1  # the method alone


def test_fit_mode_keeps_a_good_sndt_fit_and_takes_the_centres_on_a_poor_one():
    scan, _, _ = _half_hidden_scan()
    pts = scan.points()
    ref = np.array([[0.45, 0.12], [0.38, -0.15]])
    z = np.array([0.03, -0.02, 0.25])  # what the (here deliberately wrong) centres say
    cur = apply_inverse(ref, z)

    def run(fit):
        cfg = replace(DEFAULT, match=replace(DEFAULT.match, centres="fit", centres_fit=fit))
        return match_points(pts, pts, config=cfg, ref_centres=ref, cur_centres=cur)

    good = run(DEFAULT.match.centres_fit)  # a self-match fits perfectly: sNDT stands
    assert np.all(np.abs(good.z) < 0.02) and good.registration == "sndt"
    poor = run(1.5)  # no fit reaches 1.5 times a perfect one: the centres' z
    assert np.allclose(poor.z, z) and poor.ok and poor.registration == "centres"


def _side_by_side(legs, step_deg=3.0):
    """A leg_pair_scan of ``legs`` and its one TLT segment (EFBLR's), asserted."""
    scan = leg_pair_scan(legs, leg_radius=RHO, half_angle_deg=H_DEG, step_deg=step_deg)
    found = find_leg_patterns(scan, DEFAULT.legs)
    assert len(found) == 1 and found[0].kind == "TLT" and len(found[0].segments) == 1
    return scan, found[0].segments


SPLIT = replace(DEFAULT, match=replace(DEFAULT.match, tlt_split=3.0))
NOSPLIT = replace(DEFAULT, match=replace(DEFAULT.match, tlt_split=None))


@pytest.mark.parametrize("step_deg", [2.0, 3.0])
def test_a_tlt_arc_holding_both_legs_gives_two_centres_near_the_truth(step_deg):
    truth = np.array([_polar(0.42, -13.0), _polar(0.45, 13.0)])  # side by side, arcs merged
    scan, segs = _side_by_side(list(map(tuple, truth)), step_deg)
    c = leg_centres(scan, segs, SPLIT)
    assert c.shape == (2, 2)
    assert np.all(np.hypot(*(c - truth).T) < 0.015), c  # low-bearing leg first
    sep = lambda p: float(np.hypot(*(p[1] - p[0])))  # noqa: E731
    assert sep(c) == pytest.approx(sep(truth), abs=0.01)
    assert leg_centres(scan, segs, NOSPLIT).shape == (1, 2)  # tlt_split None: never split


@pytest.mark.parametrize("leg", [(0.40, 5.0), (0.30, -20.0), (0.60, 30.0)])
@pytest.mark.parametrize("step_deg", [2.0, 3.0])
def test_a_one_leg_tlt_is_not_split(leg, step_deg):
    scan, segs = _side_by_side([_polar(*leg)], step_deg)
    c = leg_centres(scan, segs, SPLIT)
    assert c.shape == (1, 2)
    assert np.allclose(c, leg_centres(scan, segs, NOSPLIT))
    assert np.hypot(*(c[0] - _polar(*leg))) < 0.02


def test_a_tlt_arc_with_a_hidden_end_is_not_split():
    truth = [_polar(0.42, -13.0), _polar(0.45, 13.0)]
    scan, segs = _side_by_side(truth)
    a, z = segs[0]
    ranges = scan.ranges.copy()
    ranges[z + 1] = 0.2  # something nearer just beyond the high end: the arc may go on
    cut = type(scan)(scan.bearings, ranges)
    assert leg_centres(cut, segs, SPLIT).shape == (1, 2)


def test_split_tlt_centres_register_a_known_z():
    cur = np.array([_polar(0.42, -13.0), _polar(0.45, 13.0)])
    z = np.array([0.03, -0.02, 0.6])
    c, s = math.cos(z[2]), math.sin(z[2])
    ref = cur @ np.array([[c, -s], [s, c]]).T + z[:2]  # z maps cur onto ref
    rs, rseg = _side_by_side(list(map(tuple, ref)))
    cs, cseg = _side_by_side(list(map(tuple, cur)))
    for ts, one_fe in ((3.0, True), (None, False)):
        cfg = replace(DEFAULT, match=replace(DEFAULT.match, centres="closed", tlt_split=ts))
        loc = match_points(rs.points(), cs.points(), config=cfg,
                           ref_centres=leg_centres(rs, rseg, cfg),
                           cur_centres=leg_centres(cs, cseg, cfg))  # fmt: skip
        assert (loc.nfev == 1) is one_fe
        if one_fe:
            assert np.all(np.abs(loc.z - z) < [0.02, 0.02, 0.05]), loc.z
