"""How extracted scans become dated fixes of the person (hll.tracking), and the loop's helpers."""

import threading
from dataclasses import replace

import numpy as np
import pytest

from hll.config import DEFAULT
from hll.follow import search_aim
from hll.loop import chaos_numbers, prefilled, random_source
from hll.pipeline import extract_legs
from hll.sim import Simulator
from hll.tracking import (
    PersonTracker,
    cluster_fix,
    fix_sigma,
    pattern_position,
    to_robot,
    to_world,
    track_scans,
)


def _truth_at(sim, t):
    return sim.legs_world(t).mean(axis=0)


def test_fixes_are_dated_by_their_readings_and_near_the_person(walking_pairs):
    n_fix = n_near = 0
    for pose, ref, cur, sim in walking_pairs:
        er, ec = extract_legs(ref, cur)
        tr = PersonTracker(DEFAULT.follow)
        fixes = track_scans(tr, pose, (er, ec), DEFAULT)
        for t, p, source in fixes:
            n_fix += 1
            assert source in ("legs", "cluster")
            scan = ref if ref.times[0] <= t <= ref.times[-1] else cur
            assert scan.times[0] <= t <= scan.times[-1]  # inside its own sweep
            n_near += np.linalg.norm(p - _truth_at(sim, t)) < 0.2
        assert [f[0] for f in fixes] == sorted(f[0] for f in fixes)
    # most scans of a person at 0.3-0.7 m give a fix, most fixes are them
    # (without a track, a look-alike pattern can win: the room has chairs)
    assert n_fix >= 8 and n_near >= 0.75 * n_fix


def test_the_fix_is_the_chosen_candidate_in_the_gate(walking_pairs):
    """``track_scans`` fuses what ``choose`` picks of :func:`fix_candidates`; by default the
    candidate nearest the prediction, and nothing when the chooser declines."""
    import copy

    from hll.tracking import fix_candidates, nearest

    seen = 0
    for pose, ref, cur, sim in walking_pairs:
        er, ec = extract_legs(ref, cur)
        t = ref.time_of(np.flatnonzero(ref.valid))
        tr = PersonTracker(DEFAULT.follow)
        tr.update(t - 1.0, _truth_at(sim, t))  # a track on the person
        cands = fix_candidates(tr, pose, er, DEFAULT)
        assert all(c[0] <= tr.gate(t) for c in cands)
        if not cands:
            continue
        seen += 1
        assert nearest(er, cands) is min(cands, key=lambda c: c[0])
        offered: list = []

        def decline(ex, candidates, offered=offered):
            offered.append(len(candidates))
            return None

        assert track_scans(copy.deepcopy(tr), pose, (er,), DEFAULT, choose=decline) == []
        assert offered == [len(cands)]
        fixes = track_scans(copy.deepcopy(tr), pose, (er,), DEFAULT)
        best = nearest(er, cands)
        np.testing.assert_allclose(fixes[0][1], to_world(pose, best[1]), atol=1e-12)
        assert fixes[0][2] == best[3]
    assert seen >= 4


def test_cluster_fix_finds_the_person_near_the_track_only(walking_pairs):
    found = 0
    for pose, ref, cur, sim in walking_pairs:
        for scan, ex in zip((ref, cur), extract_legs(ref, cur)):
            t = scan.time_of(np.flatnonzero(scan.valid))
            truth = to_robot(pose, _truth_at(sim, t))
            got = cluster_fix(ex, truth, 0.4, DEFAULT)
            if got is not None:
                found += 1
                p, idx = got
                assert np.linalg.norm(p - truth) < 0.25
            assert cluster_fix(ex, truth + [2.0, 2.0], 0.4, DEFAULT) is None
            assert cluster_fix(ex, None, 0.4, DEFAULT) is None
    assert found >= 8


def test_cluster_fix_does_not_take_a_long_wall():
    # a rough plaster wall 45 cm ahead echoes over a wide arc: too wide for legs
    # (a smooth wall at normal incidence echoes only inside the cone, an arc as
    # narrow as a leg's; there only the track's gate helps)
    sim = Simulator("room", seed=0, person=False, cat=False)
    sim.set_robot_pose(2.5, 0.45, -np.pi / 2)
    ref, cur = sim.pair()
    for ex in extract_legs(ref, cur):
        assert ex.clusters.n_clusters > 0
        assert cluster_fix(ex, np.array([0.45, 0.0]), 0.6, DEFAULT) is None


def _two_arcs():
    """A leg-sized arc ahead (cluster 0) and one ~0.3 m to its left (cluster 1): real DBSCAN."""
    from hll.clustering import cluster_scan
    from hll.pipeline import LegExtraction
    from hll.scan import Scan

    deg = np.arange(-90.0, 91.0, 3.0)
    r = np.full(deg.size, np.nan)
    r[(deg >= -12) & (deg <= 12)] = 0.45
    r[(deg >= 30) & (deg <= 42)] = 0.5
    scan = Scan(np.radians(deg), r, 0.0)
    cl = cluster_scan(scan, DEFAULT.cluster)
    assert cl.n_clusters == 2 and cl.centroids[1, 1] > 0.2

    def ex(moving, stance):
        return LegExtraction(scan, cl, np.array(moving), scan, stance=np.array(stance))

    return ex, cl


def test_a_stance_cluster_is_a_fix_only_beside_a_moving_one():
    ex, cl = _two_arcs()
    near = cl.centroids[1] + [0.05, 0.05]  # the track is at the static cluster
    # a moving leg with the stance leg beside it: one fix of both, anchored on the moving one
    pos, idx = cluster_fix(ex([True, False], [False, True]), near, 0.6, DEFAULT)
    assert set(idx) == set(np.flatnonzero(cl.labels >= 0))
    assert cl.centroids[0, 1] < pos[1] < cl.centroids[1, 1]
    # the moving cluster out of the gate: the stance cluster alone is no fix (a chair
    # leg beside the person's swinging leg is "next to a moving one" too)
    alone = ex([True, False], [False, True])
    assert cluster_fix(alone, near, 0.2, DEFAULT) is None
    assert cluster_fix(ex([False, False], [False, True]), near, 0.6, DEFAULT) is None
    # as before the rule (the paper's loop): it was a fix by itself
    old = replace(DEFAULT, follow=replace(DEFAULT.follow, stance_alone=True))
    pos, idx = cluster_fix(alone, near, 0.2, old)
    assert set(idx) == set(np.flatnonzero(cl.labels == 1))


def test_far_fixes_are_trusted_less():
    f = DEFAULT.follow
    sim = Simulator("corridor", seed=0)
    scan = sim.sweep()
    idx = np.flatnonzero(scan.valid)
    near_idx = idx[scan.ranges[idx] < f.far_range][:5]
    far_idx = idx[scan.ranges[idx] > f.far_range][:5]
    assert fix_sigma(scan, near_idx, DEFAULT) == f.sigma_position
    assert fix_sigma(scan, far_idx, DEFAULT) == f.sigma_far


def test_search_aim_looks_beyond_the_sonar_range():
    np.testing.assert_allclose(search_aim([0.3, 0.4], 1.2), [0.72, 0.96])
    np.testing.assert_allclose(search_aim([2.0, 0.0], 1.2), [2.0, 0.0])  # already beyond
    np.testing.assert_allclose(search_aim([0.0, 0.0], 1.2), [1.2, 0.0])
    # counted from a sonar 0.1 m ahead of the wheels: 1.2 m from there
    np.testing.assert_allclose(search_aim([0.4, 0.4], 1.2, (0.1, 0.0)), [0.82, 0.96])
    np.testing.assert_allclose(search_aim([1.4, 0.0], 1.2, (0.1, 0.0)), [1.4, 0.0])


def test_pattern_position_averages_the_legs_and_drops_a_stray_far_leg():
    from hll.legs import LegPattern
    from hll.scan import Scan

    rho = 0.25 * sum(DEFAULT.legs.wid)
    deg = np.arange(-90.0, 91.0, 3.0)
    at = {d: int(i) for i, d in enumerate(deg)}
    ranges = np.full(deg.size, np.nan)
    ranges[at[-6] : at[0] + 1] = 0.40  # one leg at -6..0 deg (centre -3)
    ranges[at[6] : at[12] + 1] = 0.60  # the other 20 cm further, at +6..+12 deg (9)
    scan = Scan(np.radians(deg), ranges)
    segs = [(at[-6], at[0]), (at[6], at[12])]
    two = LegPattern("FWS", (), segs, np.flatnonzero(scan.valid))

    def centre(r, b_deg):
        return (r + rho) * np.array([np.cos(np.radians(b_deg)), np.sin(np.radians(b_deg))])

    legs = [centre(0.40, -3.0), centre(0.60, 9.0)]
    np.testing.assert_allclose(pattern_position(scan, two, DEFAULT), np.mean(legs, 0), atol=1e-9)
    ranges[at[6] : at[12] + 1] = np.nan
    ranges[at[-84] : at[-78] + 1] = 0.45  # a "far leg" 80 deg away: no person's
    scan = Scan(np.radians(deg), ranges)
    stray = LegPattern("FWS", (), [segs[0], (at[-84], at[-78])], np.flatnonzero(scan.valid))
    np.testing.assert_allclose(pattern_position(scan, stray, DEFAULT), legs[0], atol=1e-9)
    # the stray is nearer the sonar (a chair leg offered as a stance leg):
    # SCE moved only the person's leg, and that one is kept
    ranges[at[-84] : at[-78] + 1] = 0.30
    scan = Scan(np.radians(deg), ranges)
    stray_at = centre(0.30, -81.0)
    np.testing.assert_allclose(pattern_position(scan, stray, DEFAULT), stray_at, atol=1e-9)
    moving = np.zeros(deg.size, dtype=bool)
    moving[at[-6] : at[0] + 1] = True
    np.testing.assert_allclose(pattern_position(scan, stray, DEFAULT, moving), legs[0], atol=1e-9)
    # neither (or both) moving: the one nearer the track's prediction
    both = np.zeros(deg.size, dtype=bool)
    np.testing.assert_allclose(
        pattern_position(scan, stray, DEFAULT, both, near=legs[0] + 0.05), legs[0], atol=1e-9
    )
    np.testing.assert_allclose(
        pattern_position(scan, stray, DEFAULT, ~both, near=stray_at), stray_at, atol=1e-9
    )


class _Recorder:
    def __init__(self, fail=False):
        self.calls, self.fail = [], fail

    def prefill(self, n, stream=None):
        self.calls.append((n, stream, threading.current_thread().name))
        if self.fail:
            raise RuntimeError("FOVIS diverged")


def test_prefilled_makes_the_chaos_numbers_in_a_thread_and_joins_it():
    rng = _Recorder()
    with prefilled(rng, DEFAULT, "cednlgsa"):
        pass
    assert rng.calls == [(chaos_numbers(DEFAULT), 0, "hll-chaos-prefill")]
    assert chaos_numbers(DEFAULT) == 50 * 10 * 3 * 20  # P x S x D per generation, 20 of them
    assert not [t for t in threading.enumerate() if t.name == "hll-chaos-prefill"]
    with prefilled(rng, DEFAULT, "newton"):  # other methods: nothing to make
        pass
    assert len(rng.calls) == 1
    with pytest.raises(KeyboardInterrupt):  # the body's exception wins, the thread is joined
        with prefilled(_Recorder(), DEFAULT, "cednlgsa"):
            raise KeyboardInterrupt
    assert not [t for t in threading.enumerate() if t.name == "hll-chaos-prefill"]
    with pytest.raises(RuntimeError, match="FOVIS diverged"):  # the thread's error surfaces
        with prefilled(_Recorder(fail=True), DEFAULT, "cednlgsa"):
            pass


def test_prefilled_numbers_are_the_ones_drawing_would_make():
    from hll.chaos import FOChSRandom

    a, b = FOChSRandom(seed=4), FOChSRandom(seed=4)
    with prefilled(a, DEFAULT, "cednlgsa"):
        pass
    np.testing.assert_array_equal(a.random(40000, stream=0), b.random(40000, stream=0))


def test_random_source_uses_the_configs_chaos():
    """A run's chaotic source is built from ``config.chaos``, not the defaults."""
    cfg = replace(DEFAULT, chaos=replace(DEFAULT.chaos, eta=2, transient=500))
    g = random_source("cednlgsa", 4, cfg)
    assert (g.eta, g.transient, g.config) == (2, 500, cfg.chaos)
    assert random_source("cednlgsa", 4).eta == DEFAULT.chaos.eta
    assert isinstance(random_source("newton", 4, cfg), np.random.Generator)


def test_the_moved_names_are_still_served_where_they_were():
    import hll.follow
    import hll.loop
    import hll.recording
    import hll.summary
    import hll.tracking

    for name in ("PersonTracker", "leg_velocity", "to_robot", "to_world"):
        assert getattr(hll.follow, name) is getattr(hll.tracking, name)
    for name in ("track_scans", "cluster_fix", "fix_sigma", "leg_position", "pattern_position"):
        assert getattr(hll.loop, name) is getattr(hll.tracking, name)
    assert hll.loop.z_velocity is hll.tracking.z_velocity
    assert hll.loop.search_aim is hll.follow.search_aim
    assert hll.loop.scan_sector is hll.follow.scan_sector
    assert hll.loop.Recorder is hll.recording.Recorder
    for name in ("summarize", "print_summary", "TRACK_OK_M"):
        assert getattr(hll.loop, name) is getattr(hll.summary, name)
