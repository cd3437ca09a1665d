"""A sonar that does not turn on the robot's rotation centre (``FollowConfig.sonar_mount``)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from hll.config import DEFAULT, FollowConfig, MaterialConfig
from hll.scan import Scan
from hll.sim import Simulator, World
from hll.tracking import sensor_pose, to_world

IDEAL = MaterialConfig("ideal", False, 90.0, 1.0, 0.0)
EXACT = replace(
    DEFAULT.sim,
    sonar=replace(
        DEFAULT.sim.sonar,
        noise_std=0.0,
        noise_rel=0.0,
        p_spurious=0.0,
        resolution=0.0,
        incidence_soft_deg=0.0,
    ),
)


def mounted(config, mount):
    """``config`` (a Config) with the simulated and the believed mount both at ``mount``."""
    return replace(
        config,
        sim=replace(config.sim, robot=replace(config.sim.robot, sonar_mount=mount)),
        follow=replace(config.follow, sonar_mount=mount),
    )


def test_sensor_pose_known_answer():
    got = sensor_pose((1.0, 2.0, math.pi / 2), (0.1, 0.02))
    assert np.allclose(got, (0.98, 2.1, math.pi / 2))
    pose = (1.0, 2.0, 0.3)
    assert sensor_pose(pose, (0.0, 0.0)) is pose  # exactly the robot's: old figures stand


def test_the_simulator_ranges_from_the_mount():
    """A wall 0.6 m ahead of the rotation centre is 0.5 m from a sonar 0.1 m ahead of it."""
    w = World(name="wall", materials={"ideal": IDEAL}).add_wall((0.6, -3.0), (0.6, 3.0), "ideal")
    ranges = {}
    for mx in (0.0, 0.1, -0.1):
        cfg = replace(EXACT, robot=replace(EXACT.robot, sonar_mount=(mx, 0.0)))
        sim = Simulator(w, seed=0, config=cfg, person=False)
        scan = sim.sweep()
        ranges[mx] = float(scan.ranges[np.argmin(np.abs(scan.bearings))])
        assert np.allclose(sim.sensor_pose, (mx, 0.0, 0.0))
        assert scan.truth["robot_pose"] == [0.0, 0.0, 0.0]
        assert np.allclose(scan.truth["sensor_pose"], (mx, 0.0, 0.0))
    assert ranges[0.0] == pytest.approx(0.6, abs=1e-6)
    assert ranges[0.1] == pytest.approx(0.5, abs=1e-6)
    assert ranges[-0.1] == pytest.approx(0.7, abs=1e-6)


def test_the_truths_robot_frame_is_the_sonars():
    cfg = replace(DEFAULT.sim, robot=replace(DEFAULT.sim.robot, sonar_mount=(0.1, 0.05)))
    sim = Simulator("corridor", seed=0, config=cfg)
    tr = sim.sweep().truth
    back = to_world(tr["sensor_pose"], np.asarray(tr["legs_robot"]))
    assert np.allclose(back, tr["legs_world"], atol=1e-9)


@pytest.mark.parametrize("bad", [(1.5, 0.0), (0.0, float("nan")), (0.1,), ("a", 0.0)])
def test_a_mount_that_is_not_two_small_offsets_is_refused(bad):
    with pytest.raises(ValueError, match="sonar_mount"):
        FollowConfig(sonar_mount=bad)
    cfg = replace(DEFAULT.sim, robot=replace(DEFAULT.sim.robot, sonar_mount=bad))
    with pytest.raises(ValueError, match="sonar_mount"):
        Simulator("corridor", seed=0, config=cfg)


def test_obstacles_are_placed_from_the_mount_and_a_move_into_them_refused():
    """A sonar 0.1 m behind the rotation centre sees a post at 0.5 m: it is 0.4 m ahead.

    A 0.1 m/s move of 3 s brings the footprint's front (0.12 + 0.05 m) to
    0.47 m: clear of a post at 0.5 m, not of one at 0.4 m.
    """
    from hll.avoid import obstacle_points, safe_command

    b = np.radians(np.arange(-30.0, 31.0, 3.0))
    r = np.where(np.abs(b) < np.radians(16), 0.5, np.nan)
    scans = (Scan(b, r, timestamp=0.0), Scan(b, r, timestamp=4.0))
    for mount, blocked in (((0.0, 0.0), False), ((-0.1, 0.0), True)):
        cfg = replace(DEFAULT, follow=replace(DEFAULT.follow, sonar_mount=mount))
        pts = obstacle_points(scans, None, (0.0, 0.0, 0.0), cfg)
        seen = np.column_stack((r * np.cos(b), r * np.sin(b)))[np.isfinite(r)] + mount
        assert np.allclose(pts, np.vstack((seen, seen)))
        v, w = safe_command(0.1, 0.0, pts, cfg.follow)
        assert ((v, w) != (0.1, 0.0)) == blocked


def _track_error(config, seed=1, cycles=8):
    from hll.loop import run_loop
    from hll.platform import SimPlatform

    sim = Simulator("corridor", seed=seed, config=config.sim)
    res = run_loop(SimPlatform(sim), cycles=cycles, config=config, log=lambda s: None)
    err = [
        math.dist(c.track, c.person_truth)
        for c in res.cycles
        if c.track is not None and c.person_truth is not None
    ]
    return float(np.median(err))


def test_the_loop_told_the_mount_tracks_from_where_the_sonar_is():
    """A sonar 0.2 m ahead of the wheels: the loop told so tracks the person as without one.

    Not told, every fix lands 0.2 m short along the robot's heading (the
    scans' origin taken for the rotation centre), and the track with it.
    """
    base = _track_error(DEFAULT)
    told = _track_error(mounted(DEFAULT, (0.2, 0.0)))
    untold_cfg = replace(
        DEFAULT,
        sim=replace(DEFAULT.sim, robot=replace(DEFAULT.sim.robot, sonar_mount=(0.2, 0.0))),
    )
    untold = _track_error(untold_cfg)
    assert told < base + 0.05
    assert untold > told + 0.1


def test_the_follower_keeps_its_distance_from_the_sonar():
    """``distance`` from where the legs are seen; the bearing and ``min_gap`` from the wheels."""
    from hll.follow import follow_command

    fc = replace(FollowConfig(), sonar_mount=(0.08, 0.0))
    d = fc.distance
    assert follow_command((d + 0.08, 0.0), fc) == (0.0, 0.0)  # at its distance from the sonar
    v, _ = follow_command((d + 0.08, 0.0), FollowConfig())  # from the wheels: 8 cm to go
    assert v == pytest.approx(FollowConfig().k_v * 0.08)
    _, w = follow_command((0.5, 0.5), fc)
    assert w == pytest.approx(min(fc.k_omega * math.pi / 4, fc.max_omega))  # the robot's bearing
    v, _ = follow_command((1.0, 0.0), fc, person_now=(fc.min_gap, 0.0))
    assert v == 0.0  # min_gap from the wheels: the robot's body


def test_the_search_looks_beyond_the_sonars_range_not_the_wheels():
    """After a pair without the person the aim is ``search_range`` from the sonar."""
    from hll.follow import follow_track
    from hll.tracking import PersonTracker

    fc = replace(FollowConfig(), sonar_mount=(0.1, 0.0))
    tr = PersonTracker(fc)
    tr.update(0.0, [0.9, 0.0])  # 0.8 m ahead of the sonar, beyond far_range: walked on
    v, w = follow_track(tr, (0.0, 0.0, 0.0), lambda: 0.0, 0.0, False, fc)
    # aimed at 1.2 m from the sonar (1.3 m from the wheels), distance 0.3 m from the sonar
    assert (v, w) == pytest.approx((fc.k_v * (fc.search_range - fc.distance), 0.0))


def test_the_robot_config_sets_the_mount(tmp_path):
    from hll.hardware import load_robot_config
    from hll.run import robot_follow

    f = tmp_path / "robot.toml"
    f.write_text("[drive]\nsonar_x_m = 0.08\nsonar_y_m = -0.01\n")
    cfg = robot_follow(DEFAULT, load_robot_config(str(f)))
    assert cfg.follow.sonar_mount == (0.08, -0.01)
    assert robot_follow(DEFAULT, None).follow.sonar_mount == (0.0, 0.0)
    f.write_text("[drive]\nsonar_x_m = 0.6\n")
    with pytest.raises(ValueError, match="sonar_x_m"):
        load_robot_config(str(f))


def test_a_recording_says_where_the_sonar_was(tmp_path):
    import json

    from hll.loop import run_loop
    from hll.platform import SimPlatform

    cfg = mounted(DEFAULT, (0.08, 0.0))
    sim = Simulator("corridor", seed=0, config=cfg.sim)
    run_loop(SimPlatform(sim), cycles=1, config=cfg, record=str(tmp_path / "r"), log=lambda s: 0)
    meta = json.loads((tmp_path / "r" / "meta.json").read_text())
    assert meta["sonar_mount"] == [0.08, 0.0]
