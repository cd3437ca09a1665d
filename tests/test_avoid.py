"""The avoidance (hll.avoid): moves checked against what the sonar saw."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hll.avoid import arc, desmeared, obstacle_points, person_shadow, safe_command
from hll.config import DEFAULT, FollowConfig
from hll.platform import SimPlatform
from hll.scan import Scan
from hll.sim import Simulator, World
from hll.tracking import PersonTracker

CFG = DEFAULT.follow
RADIUS = CFG.robot_radius + CFG.clearance


def _clearance(v, w, obstacles, cfg=CFG):
    p = arc(v, w, cfg.move_s)
    return float(np.min(np.linalg.norm(p[:, None, :] - np.asarray(obstacles)[None], axis=-1)))


def test_arc_known_answers():
    p = arc(0.1, 0.0, 3.0)
    np.testing.assert_allclose(p[0], [0, 0])
    np.testing.assert_allclose(p[-1], [0.3, 0.0], atol=1e-12)
    # a quarter circle of radius v/w = 0.5 m
    q = arc(0.5 * np.pi / 2 / 3.0, np.pi / 2 / 3.0, 3.0)
    np.testing.assert_allclose(q[-1], [0.5, 0.5], atol=1e-12)
    assert arc([0.1, 0.2], [0.0, 0.3], 3.0).shape == (2, 13, 2)


def test_a_clear_command_is_kept():
    obstacles = np.array([[0.3, 0.5], [0.4, -0.5], [-0.5, 0.0]])
    assert safe_command(0.2, 0.05, obstacles, CFG) == (0.2, 0.05)
    assert safe_command(0.2, 0.05, np.zeros((0, 2)), CFG) == (0.2, 0.05)


def test_a_blocked_command_steers_around_the_obstacle():
    leg = np.array([[0.35, 0.0]])  # a chair leg dead ahead, on the command's path
    v, w = safe_command(0.2, 0.0, leg, CFG)
    assert v > 0 and w != 0
    assert _clearance(v, w, leg) >= RADIUS - 1e-9
    assert _clearance(0.2, 0.0, leg) < RADIUS  # the command itself would have hit it


def test_boxed_in_the_robot_turns_in_place():
    bearings = np.linspace(-1.5, 1.5, 30)
    ring = 0.2 * np.column_stack((np.cos(bearings), np.sin(bearings)))
    assert safe_command(0.2, 0.3, ring, CFG) == (0.0, 0.3)
    assert safe_command(-0.1, 0.2, ring, CFG) == (-0.1, 0.2)  # backing off is not checked


def test_a_second_person_beside_the_robot_is_waited_for_not_turned_from():
    """A walker 0.2 m to the right front blocks the move (concrete_wood, rep 13, exact fixes).

    Without ``avoid_turn`` the nearest clear end was a 107-129° turn left, the
    followed person then behind the sonar's 180°, and the run ended "lost".
    """
    walker = np.array([[0.15, -0.15], [0.15, -0.13], [0.15, -0.12], [0.13, -0.17], [0.12, -0.2]])
    assert _clearance(0.13, 0.02, walker) < RADIUS  # the command is blocked
    v, w = safe_command(0.13, 0.02, walker, CFG)
    assert abs(w - 0.02) * CFG.move_s <= np.radians(CFG.avoid_turn) + 1e-9
    assert _clearance(v, w, walker) >= RADIUS - 1e-9
    v0, w0 = safe_command(0.13, 0.02, walker, replace(CFG, avoid_turn=None))
    assert abs(w0 - 0.02) * CFG.move_s > np.radians(90)  # the old choice: its back to the person


@pytest.mark.parametrize("limit", [30.0, 75.0, 120.0])
def test_the_move_ends_within_avoid_turn_of_the_command(limit):
    cfg = replace(CFG, avoid_turn=limit)
    rng = np.random.default_rng(3)
    for _ in range(40):
        obstacles = rng.uniform([-0.2, -0.6], [0.9, 0.6], size=(int(rng.integers(1, 8)), 2))
        v0, w0 = rng.uniform(0.05, cfg.max_v), rng.uniform(-cfg.max_omega, cfg.max_omega)
        v, w = safe_command(v0, w0, obstacles, cfg)
        assert abs(w - w0) * cfg.move_s <= np.radians(limit) + 1e-9
        start = np.hypot(obstacles[:, 0], obstacles[:, 1])
        path = arc(v, w, cfg.move_s)
        d = np.linalg.norm(path[1:, None, :] - obstacles[None], axis=-1)
        assert np.all(d >= np.minimum(RADIUS, start) - 1e-3)  # clear, or no nearer than it was


@pytest.mark.parametrize("bad", [0, -5.0, 181.0, float("nan"), True, "75"])
def test_avoid_turn_is_checked(bad):
    with pytest.raises(ValueError, match="avoid_turn"):
        FollowConfig(avoid_turn=bad)


def test_standing_against_an_obstacle_it_may_leave_but_not_push_in():
    touching = np.array([[0.1, 0.0]])  # already nearer than the footprint
    v, w = safe_command(0.2, 0.0, touching, CFG)
    p = arc(v, w, CFG.move_s)
    assert np.all(np.linalg.norm(p - touching[0], axis=1)[1:] >= 0.1 - 1e-2)


def _scan(ranges_by_bearing):
    b = np.radians(np.arange(-60.0, 61.0, 3.0))
    r = np.full(b.shape, np.nan)
    for deg, rng in ranges_by_bearing.items():
        r[np.argmin(np.abs(np.degrees(b) - deg))] = rng
    return Scan(b, r, 0.0, times=np.linspace(0.0, 2.5, b.size))


def test_a_single_false_echo_is_no_obstacle_but_a_repeated_one_is():
    ref = _scan({0: 0.3, 30: 0.5})
    cur = _scan({30: 0.5})
    pts = obstacle_points((ref, cur), None, (0.0, 0.0, 0.0), DEFAULT)
    assert len(pts) == 2  # the echo at 30° in both sweeps, once per sweep
    np.testing.assert_allclose(pts[:, 1], 0.5 * np.sin(np.radians(30)), atol=1e-9)


def test_the_person_shadow_is_not_an_obstacle():
    # the legs at 0.6 m ahead smear over the cone's width at that range
    person = np.array([0.6, 0.0])
    b = np.radians([-20.0, 0.0, 20.0, 60.0])
    r = np.array([0.55, 0.55, 0.56, 0.55])
    np.testing.assert_array_equal(person_shadow(r, b, person, DEFAULT), [True, True, True, False])
    # nearer than person_clear before them is in the way, whatever the bearing
    assert not person_shadow(np.array([0.2]), np.array([0.0]), person, DEFAULT)[0]
    tr = PersonTracker(CFG)
    tr.update(1.0, [0.6, 0.0])
    ref = _scan({-18: 0.55, 0: 0.55, 18: 0.56, 60: 0.4})
    pts = obstacle_points((ref, ref), tr, (0.0, 0.0, 0.0), DEFAULT)
    np.testing.assert_allclose(np.hypot(pts[:, 0], pts[:, 1]), [0.4, 0.4])


def test_what_the_robot_nearly_touches_is_an_obstacle_even_in_the_shadow():
    """A track 0.3 m ahead shades the whole sector (corridor, seed 0: a track held on a
    wall end; the robot scraped the wall beside it in 10 moves)."""
    tr = PersonTracker(CFG)
    tr.update(1.0, [0.3, 0.0])
    ref = _scan({-18: 0.14, 0: 0.25, 30: 0.3})
    assert person_shadow(ref.ranges[ref.valid], ref.bearings[ref.valid], [0.3, 0.0], DEFAULT).all()
    pts = obstacle_points((ref, ref), tr, (0.0, 0.0, 0.0), DEFAULT)
    np.testing.assert_allclose(np.hypot(pts[:, 0], pts[:, 1]), [0.14, 0.14])  # within 0.17 m
    v, w = safe_command(0.05, 0.1, pts, CFG)  # the creep into it is refused
    path = arc(v, w, CFG.move_s)
    assert np.all(np.linalg.norm(path[1:] - pts[0], axis=1) >= 0.14 - 1e-3)
    assert np.min(np.linalg.norm(arc(0.05, 0.1, CFG.move_s)[1:] - pts[0], axis=1)) < 0.13
    # with the sonar 0.1 m ahead the same reading is 0.24 m from the wheels: the person's
    mounted = replace(DEFAULT, follow=replace(CFG, sonar_mount=(0.1, 0.0)))
    assert len(obstacle_points((ref, ref), tr, (0.0, 0.0, 0.0), mounted)) == 0


HALF = DEFAULT.legs.beam_half_angle
LIKE = DEFAULT.cluster.rd_th


def _kept_bearings(ranges_by_bearing):
    s = _scan(ranges_by_bearing)
    keep = desmeared(s, HALF, LIKE)
    return np.round(np.degrees(s.bearings[s.valid][keep])).tolist()


def test_desmeared_keeps_a_thin_objects_middle():
    # a post at 0 deg, 0.5 m: seen from every bearing within the 15 deg cone
    post = {deg: 0.5 for deg in range(-15, 16, 3)}
    assert _kept_bearings(post) == [-3.0, 0.0, 3.0]  # 12 deg cut off at each end
    # a run narrower than twice the half-angle keeps its middle
    assert _kept_bearings({deg: 0.5 for deg in range(-6, 7, 3)}) == [0.0]
    assert _kept_bearings({-3: 0.5, 0: 0.5}) == [-3.0, 0.0]
    # a lone reading is its own middle
    assert _kept_bearings({30: 0.4}) == [30.0]


def test_desmeared_splits_runs_at_range_steps_and_gaps_and_spares_the_sweeps_edges():
    two = {deg: 0.5 for deg in range(-30, 1, 3)}
    two.update({deg: 0.7 for deg in range(3, 34, 3)})  # a farther object right beside it
    assert _kept_bearings(two) == [-18.0, -15.0, -12.0, 15.0, 18.0, 21.0]
    gap = {deg: 0.5 for deg in range(-30, 31, 3) if deg != 0}  # one bearing without echo
    assert _kept_bearings(gap) == [-18.0, -15.0, 15.0, 18.0]
    # a wall from the sweep's first bearing on: its end there is not cut
    assert _kept_bearings({deg: 0.4 for deg in range(-60, -44, 3)}) == [-60.0, -57.0]
    none = _scan({})
    assert desmeared(none, HALF, LIKE).shape == (0,)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.one_of(st.just(float("nan")), st.floats(0.02, 0.8)), min_size=1, max_size=61))
def test_desmeared_never_loses_an_object(ranges):
    """Every run of like ranges keeps at least one reading: nothing seen is dropped whole."""
    r = np.array(ranges)
    s = Scan(np.radians(np.arange(r.size) * 3.0 - 90.0), r, 0.0)
    keep = desmeared(s, HALF, LIKE)
    assert keep.shape == (int(s.valid.sum()),) and keep.dtype == bool
    v = np.flatnonzero(s.valid)
    for k, i in enumerate(v):  # the run's ends: a gap or a range step on both sides
        left = i == 0 or not s.valid[i - 1] or abs(r[i] - r[i - 1]) > LIKE
        right = i == r.size - 1 or not s.valid[i + 1] or abs(r[i + 1] - r[i]) > LIKE
        if left and right:
            assert keep[k]  # a lone reading is its own middle
    assert keep.any() == bool(v.size)


def _two_chair_legs():
    w = World(name="a gap between two chair legs")
    w.add_wall([-1.0, -1.5], [4.0, -1.5], "plaster")
    for y in (0.25, -0.25):
        w.add_circle([0.45, y], 0.015, "wood")
    w.robot_pose = (0.0, 0.0, 0.0)
    return w


def test_the_robot_drives_through_a_gap_the_cone_would_close():
    """Two chair legs 0.5 m apart, 0.45 m ahead: the robot (0.17 m) fits between them.

    Every reading on its beam's axis smears each leg over the 30 deg cone,
    into the path; without the smear the command is kept, and the legs are
    where the kept readings are.
    """
    ref, cur = Simulator(_two_chair_legs(), seed=0).pair()
    legs = np.array([[0.45, 0.25], [0.45, -0.25]])
    got = {}
    for desmear in (True, False):
        cfg = replace(DEFAULT, follow=replace(CFG, avoid_desmear=desmear))
        pts = obstacle_points((ref, cur), None, (0.0, 0.0, 0.0), cfg)
        got[desmear] = (pts, safe_command(0.15, 0.0, pts, cfg.follow))
    pts, cmd = got[True]
    assert cmd == (0.15, 0.0)
    assert np.all(np.min(np.linalg.norm(pts[:, None] - legs[None], axis=-1), axis=1) < 0.05)
    smeared, cut = got[False]
    assert len(smeared) > 2 * len(pts) and cut[0] < 0.15  # the smear blocks the path
    assert _clearance(*cmd, legs) > RADIUS  # and the path it drives misses the legs


def test_the_static_memory_is_an_obstacle_too():
    tr = PersonTracker(CFG)
    tr.update(0.0, [2.0, 2.0])  # far off: its shadow is elsewhere
    tr.static_map.add([np.array([[0.5, 0.0]])])
    tr.static_map.add([np.array([[0.5, 0.0]])])
    pts = obstacle_points((), tr, (0.0, 0.0, 0.0), DEFAULT)
    assert len(pts) == 1 and np.hypot(*(pts[0] - [0.5, 0.0])) < tr.static_map.cell
    tr.static_map.add([np.array([[3.0, 0.0]])])
    tr.static_map.add([np.array([[3.0, 0.0]])])  # beyond reach
    assert len(obstacle_points((), tr, (0.0, 0.0, 0.0), DEFAULT)) == 1


def _leg_in_the_way():
    w = World(name="leg in the way")
    w.add_wall([-1.0, -1.5], [4.0, -1.5], "plaster")
    w.add_circle([0.75, 0.02], 0.03, "wood")
    w.robot_pose = (0.0, 0.0, 0.0)
    return w


@pytest.mark.parametrize("avoid, desmear", [(True, False), (True, True), (False, False)])
def test_the_robot_does_not_drive_into_a_chair_leg(avoid, desmear):
    """The follower aims straight through a chair leg; with the avoidance on it goes round."""
    from dataclasses import replace

    from hll.loop import run_loop

    follow = replace(DEFAULT.follow, avoid=avoid, track_sector=None, avoid_desmear=desmear)
    cfg = replace(DEFAULT, follow=follow)
    sim = Simulator(_leg_in_the_way(), seed=0, config=cfg)
    plat = SimPlatform(sim)

    def fixes(tracker, pose, exs, config):  # the person 2 m ahead, beyond the leg, every cycle
        t = exs[-1].scan.timestamp
        tracker.update(t, [2.0, 0.0], sigma=0.02)
        return [(t, np.array([2.0, 0.0]), "legs")]

    run_loop(plat, cycles=4, config=cfg, fix_source=fixes, log=lambda line: None)
    assert sim.collided is (not avoid)


def test_the_paper_loop_drives_its_command():
    from hll.config import paper_loop

    assert DEFAULT.follow.avoid and not paper_loop(DEFAULT).follow.avoid
    assert FollowConfig().avoid


def test_the_robot_config_sets_the_footprint(tmp_path):
    from hll.hardware import load_robot_config
    from hll.run import robot_follow

    f = tmp_path / "robot.toml"
    f.write_text("[drive]\nfootprint_radius_m = 0.2\n")
    cfg = robot_follow(DEFAULT, load_robot_config(str(f)))
    assert cfg.follow.robot_radius == 0.2 and cfg.follow.distance == DEFAULT.follow.distance
    assert robot_follow(DEFAULT, None).follow.robot_radius == 0.12
    f.write_text("[drive]\nfootprint_radius_m = 0\n")
    with pytest.raises(ValueError, match="footprint_radius_m"):
        load_robot_config(str(f))


def test_the_robot_drive_caps_the_followers_speeds(tmp_path):
    """The follower commands no more than the drive drives (it would clip the rest)."""
    from hll.hardware import load_robot_config
    from hll.hardware.config import DriveConfig
    from hll.run import robot_follow

    f = tmp_path / "robot.toml"
    f.write_text("[drive]\nmax_linear_m_s = 0.2\nmax_angular_rad_s = 0.5\n")
    cfg = robot_follow(DEFAULT, load_robot_config(str(f)))
    assert cfg.follow.max_v == 0.2 and cfg.follow.max_omega == 0.5
    f.write_text("[drive]\nmax_linear_m_s = 1.0\nmax_angular_rad_s = 5.0\n")
    cfg = robot_follow(DEFAULT, load_robot_config(str(f)))  # a faster drive: the follower's own
    assert (cfg.follow.max_v, cfg.follow.max_omega) == (
        DEFAULT.follow.max_v,
        DEFAULT.follow.max_omega,
    )
    # the defaults agree: the robot as shipped drives the simulated loop's commands
    assert DriveConfig().max_linear_m_s >= DEFAULT.follow.max_v
    assert DriveConfig().max_angular_rad_s >= DEFAULT.follow.max_omega
    assert robot_follow(DEFAULT, None).follow == replace(DEFAULT.follow, robot_radius=0.12)
