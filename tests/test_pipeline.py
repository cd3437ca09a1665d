"""DBSCAN + SCE and the whole raw-scan pipeline."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from hll.clustering import (
    Clusters,
    cluster_scan,
    common_span,
    dbscan_eps,
    moving_readings,
    stance_candidates,
    static_cluster_elimination,
    still_readings,
)
from hll.config import DEFAULT, PAPER, ClusterConfig
from hll.match import STATUSES
from hll.pipeline import extract_legs, localize, localize_scans
from hll.scan import Scan
from hll.sim import cone_ranges, leg_pair_scan

BEARINGS = np.radians(np.arange(-90.0, 90.1, 2.0))


def sweep(circles, seed, bearings=BEARINGS):
    rng = np.random.default_rng(seed)
    r = cone_ranges(bearings, circles)
    return Scan(bearings, np.round((r + rng.normal(0, 0.003, r.shape)) / 0.003) * 0.003)


def test_dbscan_labels_clusters_and_drops_noise():
    s = sweep([(0.3, 0.45, 0.05), (0.35, -0.4, 0.05)], 0)
    c = cluster_scan(s)
    assert c.n_clusters == 2
    assert np.all(c.labels[~s.valid] == -1)
    assert cluster_scan(Scan([0.0, 0.1], [0.5, 0.5])).n_clusters == 0


def test_a_lost_reading_does_not_split_a_leg_at_3_degrees():
    # with bridge_range set (off by default): a 3° sweep, a leg at 53 cm with
    # one reading lost (no echo) inside its arc
    bridged = ClusterConfig(bridge_range=0.55)
    b = np.radians(np.arange(-90.0, 90.1, 3.0))
    r = np.full(b.size, np.nan)
    arc = np.flatnonzero(np.abs(np.degrees(b)) <= 18)
    r[arc] = 0.53
    r[arc[len(arc) // 2]] = np.nan
    c = cluster_scan(Scan(b, r), bridged)
    assert c.n_clusters == 1 and np.all(c.labels[np.isfinite(r)] == 0)
    assert cluster_scan(Scan(b, r)).n_clusters == 2  # the default splits it
    # two legs a hand (8 cm) apart stay two clusters
    r2 = np.full(b.size, np.nan)
    r2[(np.degrees(b) >= -15) & (np.degrees(b) <= -3)] = 0.40
    r2[(np.degrees(b) >= 9) & (np.degrees(b) <= 21)] = 0.40
    assert cluster_scan(Scan(b, r2), bridged).n_clusters == 2
    # at 2° the readings are close enough: the radius stays eps
    assert dbscan_eps(BEARINGS, bridged) == bridged.eps
    assert dbscan_eps(b, bridged) > bridged.eps
    assert dbscan_eps(b) == ClusterConfig().eps  # off by default


def test_sce_removes_static_and_keeps_moving():
    post, box = (0.3, 0.45, 0.05), (0.35, -0.45, 0.08)
    a = sweep([post, box, (0.45, 0.0, 0.06)], 1)
    b = sweep([post, box, (0.38, 0.05, 0.06)], 2)  # only the leg moved (8.6 cm)
    ca, cb = cluster_scan(a), cluster_scan(b)
    ma, mb, doublets = static_cluster_elimination(ca, cb, ClusterConfig().rd_th)
    assert len(doublets) == 2 and ma.sum() == 1 and mb.sum() == 1
    moved = ca.centroids[ma][0]
    assert abs(np.arctan2(moved[1], moved[0])) < 0.2  # the leg, straight ahead
    refined = moving_readings(a, ca, ma)
    assert refined.valid.sum() < a.valid.sum()
    assert np.all(
        np.isin(np.flatnonzero(refined.valid), np.flatnonzero(ca.labels == np.flatnonzero(ma)[0]))
    )


def _sector_sweep(lo_deg, hi_deg, circles, seed):
    return sweep(circles, seed, np.radians(np.arange(lo_deg, hi_deg + 0.1, 3.0)))


# a chair leg at 45 cm, 30° left: on the edge of a sweep over -60..30°, inside one over -30..60°
POST = (0.45 * np.cos(np.radians(30)), 0.45 * np.sin(np.radians(30)), 0.03)


def test_sce_over_the_common_span_keeps_a_post_cut_by_a_sector_edge_static():
    a = _sector_sweep(-60, 30, [POST], 1)
    b = _sector_sweep(-30, 60, [POST], 2)
    ca, cb = cluster_scan(a), cluster_scan(b)
    assert ca.n_clusters == cb.n_clusters == 1
    rd = ClusterConfig().rd_th
    ma, mb, _ = static_cluster_elimination(ca, cb, rd)
    assert ma[0] and mb[0]  # whole clusters: the cut shifts the centroid (6.5 cm)
    sa, sb = common_span(a, ca, b), common_span(b, cb, a)
    np.testing.assert_array_equal(sa.labels, ca.labels)
    ma, mb, doublets = static_cluster_elimination(sa, sb, rd)
    assert doublets == [(0, 0)] and not ma[0] and not mb[0]
    # in the pipeline: the default compares over the common span, the paper's Eq. 1 does not
    assert not extract_legs(a, b)[0].moving[0]
    assert extract_legs(a, b, config=PAPER)[0].moving[0]


def test_common_span_changes_nothing_when_the_sweeps_cover_the_same_bearings():
    a = _sector_sweep(-60, 60, [POST, (0.5, -0.1, 0.06)], 1)
    b = _sector_sweep(-60, 60, [POST, (0.45, -0.1, 0.06)], 2)
    ca = cluster_scan(a)
    assert common_span(a, ca, b) is ca
    empty = Clusters(np.full(len(a), -1), np.empty((0, 2)))
    assert common_span(a, empty, b) is empty
    # a cluster wholly outside the other sweep keeps its centroid
    c = _sector_sweep(-60, 0, [(0.5, -0.1, 0.06)], 3)
    far = _sector_sweep(-60, 60, [POST], 4)
    cf = cluster_scan(far)
    got = common_span(far, cf, c)
    np.testing.assert_array_equal(got.centroids, cf.centroids)
    assert not PAPER.cluster.sce_common_span and DEFAULT.cluster.sce_common_span


def test_sce_without_clusters():
    empty = Clusters(np.full(3, -1), np.empty((0, 2)))
    ma, mb, d = static_cluster_elimination(empty, empty, 0.03)
    assert ma.size == mb.size == 0 and d == []


def test_stance_candidates_are_static_clusters_near_a_moving_one():
    c = Clusters(np.full(4, -1), np.array([[0.4, 0.1], [0.6, -0.1], [0.4, 0.9], [0.0, 0.0]]))
    moving = np.array([True, False, False, False])
    np.testing.assert_array_equal(stance_candidates(c, moving, 0.5), [False, True, False, True])
    assert not stance_candidates(c, moving, 0.0).any()  # disabled
    assert not stance_candidates(c, np.zeros(4, bool), 0.5).any()  # nothing moved


def test_the_standing_leg_is_kept_with_the_swinging_one():
    """The stance leg forms a static doublet with itself (Eq. 1); EFBLR gets it back."""
    stance = (0.40, 0.12, 0.06)
    a = sweep([stance, (0.62, -0.08, 0.06)], 1)
    b = sweep([stance, (0.55, -0.10, 0.06)], 2)
    for e in extract_legs(a, b):
        assert e.pattern in ("SJM", "FWS")  # before: no pattern at all (one leg left)
        bearing = np.degrees(np.arctan2(e.points[:, 1], e.points[:, 0]))
        assert bearing.min() < -10 and bearing.max() > 10  # points of both legs
        assert e.stance.sum() == 1 and not e.moving[e.stance].any()


def test_a_static_box_beside_a_moving_leg_is_not_given_back():
    box = (0.40, 0.30, 0.15)  # 30 cm wide: not a leg
    a = sweep([box, (0.62, -0.08, 0.06)], 1)
    b = sweep([box, (0.55, -0.10, 0.06)], 2)
    for e in extract_legs(a, b):
        if e.target is not None:
            bearing = np.degrees(np.arctan2(e.points[:, 1], e.points[:, 0]))
            assert bearing.max() < 15  # the box (bearing 37°) is not part of the legs


def _wall_scene(legs, wall, seed, leg_range=0.52):
    """A 2° sweep: an arc of readings at ``leg_range`` over bearings ``legs``
    (degrees, inclusive; None: no legs) beside a wall at 0.52 m over ``wall``."""
    rng = np.random.default_rng(seed)
    deg = np.degrees(BEARINGS)
    r = np.full(BEARINGS.size, np.nan)
    if legs is not None:
        r[(deg >= legs[0]) & (deg <= legs[1])] = leg_range
    r[(deg >= wall[0]) & (deg <= wall[1])] = 0.52
    return Scan(BEARINGS, np.round((r + rng.normal(0, 0.002, r.shape)) / 0.003) * 0.003)


def test_still_readings_are_those_seen_again_at_the_same_place():
    a = _wall_scene((-40, 0), (2, 50), 1, leg_range=0.555)
    b = _wall_scene((-40, 0), (2, 50), 2, leg_range=0.485)  # the legs came 7 cm closer
    st = still_readings(b, a, 0.03)
    deg = np.degrees(BEARINGS)
    assert not st[deg <= 0].any()  # the legs moved
    assert st[(deg >= 2) & (deg <= 50)].all()  # the wall did not
    assert not st[~b.valid].any()
    assert not still_readings(b, Scan(BEARINGS, np.full(BEARINGS.size, np.nan)), 0.03).any()


def test_legs_merged_with_a_wall_are_split_out_and_found():
    """A walker beside a wall, 3.5 cm from it in range: legs and wall are one
    cluster, which moved; per-reading SCE gives EFBLR the legs alone."""
    a = _wall_scene((-40, 0), (2, 50), 1, leg_range=0.555)
    b = _wall_scene((-40, 0), (2, 50), 2, leg_range=0.485)
    off = replace(DEFAULT, cluster=ClusterConfig(split_radius=0.0))
    for e in extract_legs(a, b, config=off):
        assert e.clusters.n_clusters == 1 and e.moving.all()
        assert e.target is None  # one segment 100° wide: no leg pattern
    deg = np.degrees(BEARINGS)
    for e in extract_legs(a, b):
        assert e.pattern == "TLT"
        got = deg[e.target.indices]
        assert got.min() == -40 and got.max() == 0  # every leg reading, no wall reading
        assert e.split[(deg >= 2) & (deg <= 50)].all() and not e.split[deg <= 0].any()


def test_a_wall_whose_centroid_moved_is_not_split_into_legs():
    """Look-alike: a static wall that lost its first readings in one sweep
    (its centroid moves 4 cm, so SCE keeps it); the readings the other sweep
    lacks are a 10° sliver, no leg."""
    a = _wall_scene(None, (-40, 50), 1)
    b = _wall_scene(None, (-30, 50), 2)
    ea, eb = extract_legs(a, b)
    assert ea.moving.all() and eb.moving.all()
    assert ea.split.any()  # the per-reading SCE did split it
    assert not eb.split.any()  # every reading of the shorter sweep is still: nothing to split
    assert ea.target is None and eb.target is None


def test_pipeline_finds_the_walking_legs_among_furniture():
    furniture = [(0.25, 0.55, 0.04), (0.2, -0.6, 0.06)]
    a = sweep(furniture + [(0.5, 0.09, 0.06), (0.55, -0.07, 0.06)], 3)
    b = sweep(furniture + [(0.42, 0.11, 0.06), (0.48, -0.04, 0.06)], 4)
    res = localize_scans(a, b)
    loc = res.localization
    assert loc.ok, loc.message
    assert res.pattern_reference and res.pattern_current
    # leg points only: no furniture point among them
    for pts in (res.reference_points, res.current_points):
        assert np.all(np.abs(np.arctan2(pts[:, 1], pts[:, 0])) < np.radians(50))
    assert abs(loc.z[0] - 0.075) < 0.04  # the legs came ~7.5 cm closer


def test_static_protocol_uses_a_third_scan():
    legs = [(0.45, 0.09), (0.5, -0.08)]
    s1 = leg_pair_scan(legs, rng=np.random.default_rng(1))
    s2 = leg_pair_scan(legs, rng=np.random.default_rng(2))
    s3 = leg_pair_scan([(0.35, 0.1), (0.42, -0.12)], rng=np.random.default_rng(3))
    assert localize(s1, s2).status == "no_legs_reference"  # nothing moved
    loc = localize(s1, s2, motion=s3)
    assert loc.ok and np.all(np.abs(loc.z) < [0.02, 0.02, 0.05])


def test_empty_and_all_nan_scans_give_statuses():
    nan = Scan(BEARINGS, np.full(BEARINGS.shape, np.nan))
    legs = leg_pair_scan([(0.45, 0.09), (0.5, -0.08)])
    assert localize(nan, nan).status == "no_legs_reference"
    assert localize(Scan([], []), legs).status == "no_legs_reference"
    er, ec = extract_legs(legs, nan, motion=nan)
    assert er.pattern == "TLT" and ec.target is None and len(ec.points) == 0


@settings(max_examples=60, deadline=None)
@given(
    arrays(np.float64, 91, elements=st.one_of(st.floats(0.0, 0.8), st.just(np.nan))),
    arrays(np.float64, 91, elements=st.one_of(st.floats(0.0, 0.8), st.just(np.nan))),
)
def test_fuzzed_scans_never_raise(r1, r2):
    loc = localize(Scan(BEARINGS, r1), Scan(BEARINGS, r2))
    assert loc.status in STATUSES


def test_extraction_experiment_runs_at_another_servo_step(capsys):
    from hll.experiments import extraction

    assert extraction.main(["--pairs", "1", "--envs", "corridor", "--methods", "newton",
                            "--step-deg", "3"]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert out.startswith("`python -m hll.experiments.extraction --pairs 1")
    assert "--step-deg 3" in out
    assert "| corridor | 2/2 |" in out  # both sweeps of the pair saw the legs


def test_match_legs_passes_the_leg_centres_when_asked():
    from dataclasses import replace

    from hll.config import DEFAULT
    from hll.pipeline import extract_legs, match_legs
    from hll.sim import Simulator

    cfg = replace(DEFAULT, match=replace(DEFAULT.match, centres="closed"))
    sim = Simulator("corridor", seed=2)
    err_sndt, err_centres = [], []
    for _ in range(6):
        sim.follow_person()
        a = sim.sweep(hold=True)
        z = sim.displace_person(0.05, -0.03, 0.2)  # a known rigid leg motion
        b = sim.sweep(hold=True)
        sim.reset_person_displacement()
        er, ec = extract_legs(a, b, motion=sim.sweep(), config=cfg)
        if er.target is None or ec.target is None:
            continue
        sndt = replace(DEFAULT, match=replace(DEFAULT.match, centres="off"))
        err_sndt.append(abs(match_legs(er, ec, config=sndt).z[2] - z[2]))
        err_centres.append(abs(match_legs(er, ec, config=cfg).z[2] - z[2]))
    assert len(err_centres) >= 4
    assert np.median(err_centres) < 0.075 < np.median(err_sndt)


def test_localize_is_localize_scans_localization_and_frozen():
    a = sweep([(0.5, 0.09, 0.06), (0.55, -0.07, 0.06)], 3)
    b = sweep([(0.42, 0.11, 0.06), (0.48, -0.04, 0.06)], 4)
    res = localize_scans(a, b, method="gwo", rng=2)
    loc = localize(a, b, method="gwo", seed=2)
    assert np.array_equal(loc.z, res.localization.z) and np.isfinite(loc.z).all()
    assert loc.to_dict() == res.localization.to_dict()
    assert res.to_dict()["pattern_reference"] == res.reference.pattern
    with pytest.raises(AttributeError):
        loc.status = "ok"  # frozen
    with pytest.raises(TypeError, match="not both"):
        localize(a, b, method="gwo", rng=2, seed=2)
