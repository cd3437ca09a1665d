"""MatchConfig.centres = "symfit": the centres' z when the method's fit of both scans is poor."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import apply_inverse

from hll.config import DEFAULT
from hll.match import match_points, symmetric_fit
from hll.ndt import NDTGrid
from hll.sim import leg_pair_scan

REF_CENTRES = np.array([[0.45, 0.12], [0.38, -0.15]])


@pytest.fixture(scope="module")
def pts():
    scan = leg_pair_scan([(0.45, 0.12), (0.38, -0.15)])
    return scan.points()


def test_symmetric_fit_is_one_for_a_self_match_and_drops_for_half_an_arc(pts):
    grid = NDTGrid(pts, DEFAULT.ndt)
    assert symmetric_fit(grid, pts, pts, np.zeros(3), DEFAULT) == pytest.approx(1.0, abs=0.03)
    half = pts[pts[:, 1] > 0]  # the current scan sees one leg only
    one_way = grid.objective(half).fun(np.zeros(3)) / len(half)
    own = grid.objective(pts[grid.inliers]).fun(np.zeros(3)) / grid.inliers.sum()
    assert one_way / own > 0.9  # each current point sits on the reference field...
    assert symmetric_fit(grid, pts, half, np.zeros(3), DEFAULT) < 0.8  # ...not the converse
    moved = symmetric_fit(grid, pts, pts, np.array([0.05, 0.0, 0.2]), DEFAULT)
    assert moved < 0.5  # a wrong z fits neither way


def _run(pts, cur_pts, fit, cur_centres):
    cfg = replace(DEFAULT, match=replace(DEFAULT.match, centres="symfit", centres_symfit=fit))
    return match_points(pts, cur_pts, config=cfg, ref_centres=REF_CENTRES,
                        cur_centres=cur_centres)  # fmt: skip


def test_symfit_keeps_a_good_fit_and_takes_the_centres_on_a_poor_one(pts):
    z = np.array([0.03, -0.02, 0.25])  # what the (here deliberately wrong) centres say
    wrong = apply_inverse(REF_CENTRES, z)
    good = _run(pts, pts, DEFAULT.match.centres_symfit, wrong)  # a self-match: sNDT stands
    assert np.all(np.abs(good.z) < 0.02) and good.registration == "sndt"
    assert good.status == "uncertain"  # sNDT and the centres turn the legs 0.25 rad apart
    poor = _run(pts, pts, 1.5, wrong)  # no fit reaches 1.5: the centres' z
    assert np.allclose(poor.z, z) and poor.ok and "centres" in poor.message
    assert poor.registration == "centres"
    off = match_points(pts, pts)  # the default (centres off) is the paper's sNDT
    assert np.allclose(off.z, good.z)
