"""The simulator: range model invariants, materials, timing, truth, kinematics, CLI."""

from __future__ import annotations

import collections
import json
import math
from dataclasses import replace

import numpy as np
import pytest

from hll.config import DEFAULT, MaterialConfig
from hll.scan import Scan
from hll.sim import BUILTIN, ActorSpec, Simulator, World, cone_ranges
from hll.sim.cli import main as simulate_main

# the sensor-physics tests below were written for a 2° servo step (bearings
# at multiples of 2°); the default is 3°
SIM = replace(DEFAULT.sim, servo=replace(DEFAULT.sim.servo, step_deg=2.0))
EXACT = replace(SIM, sonar=replace(SIM.sonar, noise_std=0.0, noise_rel=0.0, p_spurious=0.0,
                                   resolution=0.0, incidence_soft_deg=0.0))  # fmt: skip
IDEAL = MaterialConfig("ideal", False, 90.0, 1.0, 0.0)


def one_post_world(x=0.5, y=0.1, r=0.02, material="ideal") -> World:
    w = World(name="post", materials={"ideal": IDEAL})
    w.add_circle((x, y), r, material)
    return w


@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_ranges_valid_quantised_and_labelled(name):
    sim = Simulator(name, seed=11)
    for _ in range(4):
        scan = sim.sweep()
        sim.follow_person()
        r = scan.ranges[scan.valid]
        assert np.all((r >= 0.02) & (r <= 0.80))
        q = r / 0.003
        assert np.allclose(q, np.round(q), atol=1e-6)
        labels = scan.truth["labels"]
        assert len(labels) == len(scan)
        assert [lab is None for lab in labels] == list(~scan.valid)
        assert set(labels) <= {None, "static", "leg0", "leg1", "cat", "person2", "artifact"}
        # at the default 60 ms ping no late echo can reach the next reading


def test_a_small_post_is_seen_over_exactly_the_cone_bearings():
    cfg = replace(EXACT, servo=replace(SIM.servo, step_deg=0.5))
    x, y, r = 0.5, 0.1, 0.02
    scan = Simulator(one_post_world(x, y, r), seed=0, config=cfg, person=False).sweep()
    d, beta = math.hypot(x, y), math.atan2(y, x)
    half = math.radians(15.0) + math.asin(r / d)
    off = np.abs(scan.bearings - beta)
    clear = np.abs(off - half) > 1e-4
    assert np.array_equal(scan.valid[clear], (off <= half)[clear])
    expect = cone_ranges(scan.bearings, [(x, y, r)])
    assert np.allclose(scan.ranges, expect, equal_nan=True)


def test_a_diffuse_post_drops_out_at_grazing_incidence_on_the_cone_edge():
    # wood echoes up to 60° incidence: at the cone edge sin(delta) <= (r/d) sin(60°)
    x, y, r = 0.5, 0.0, 0.05
    cfg = replace(EXACT, servo=replace(SIM.servo, step_deg=0.25),
                  materials=tuple(replace(m, p_detect=1.0) for m in SIM.materials))  # fmt: skip
    scan = Simulator(one_post_world(x, y, r, "wood"), seed=0, config=cfg, person=False).sweep()
    half = math.radians(15.0) + math.asin(r / 0.5 * math.sin(math.radians(60.0)))
    off = np.abs(scan.bearings)
    clear = np.abs(off - half) > 1e-3
    assert np.array_equal(scan.valid[clear], (off <= half)[clear])


def test_diffuse_echoes_fade_towards_grazing_incidence():
    # a wooden wall 30 cm ahead; at bearing b the cone's near edge meets it at
    # incidence b - 15°: sure below 45°, fading over 45-60°, none beyond
    cfg = replace(SIM, sonar=replace(SIM.sonar, p_spurious=0.0))
    w = World(name="wall").add_wall((0.3, -3.0), (0.3, 3.0), "wood")
    seen = collections.defaultdict(list)
    for seed in range(40):
        scan = Simulator(w, seed=seed, config=cfg, person=False).sweep()
        for b, ok in zip(np.degrees(scan.bearings), scan.valid):
            seen[round(abs(b))].append(ok)
    rate = {b: np.mean(v) for b, v in seen.items()}
    assert min(rate[b] for b in rate if b <= 56) > 0.95
    assert 0.2 < rate[68] < 0.8
    assert max(rate[b] for b in rate if b >= 76) == 0.0


def wall_scan(material: str, seed=0, **servo) -> Scan:
    w = World(name="wall")
    w.add_wall((0.5, -3.0), (0.5, 3.0), material)  # normal along +x, 50 cm ahead
    cfg = replace(EXACT, servo=replace(SIM.servo, **servo))
    return Simulator(w, seed=seed, config=cfg, person=False).sweep()


def test_wall_at_normal_incidence_is_seen_and_glass_drops_out_obliquely():
    for material in ("glass", "concrete", "wood", "stone"):
        scan = wall_scan(material)
        i0 = int(np.argmin(np.abs(scan.bearings)))
        assert scan.ranges[i0] == pytest.approx(0.5)
        assert scan.truth["labels"][i0] == "static"
    glass = wall_scan("glass")
    deg = np.degrees(glass.bearings)
    # the specular lobe (5°) plus the half cone (15°): nothing real beyond 20°
    labels = np.array(glass.truth["labels"], dtype=object)
    real = labels == "static"
    assert np.all(np.abs(deg[real]) <= 20.0 + 1e-9)
    assert np.all(real[np.abs(deg) <= 19.0])
    oblique = np.abs(deg) > 21.0
    assert np.all((labels[oblique] == None) | (labels[oblique] == "artifact"))  # noqa: E711
    # wood scatters: seen obliquely up to 60° incidence at the cone's near edge
    wood = wall_scan("wood")
    seen = np.abs(np.degrees(wood.bearings[wood.valid]))
    assert seen.max() >= 50.0
    i = int(np.argmin(np.abs(np.degrees(wood.bearings) - 40.0)))
    assert wood.ranges[i] == pytest.approx(0.5 / math.cos(math.radians(25.0)))


def test_multipath_artifacts_are_longer_than_the_mirror():
    counts, ranges = 0, []
    for seed in range(30):
        scan = wall_scan("glass", seed=seed)
        for lab, r, b in zip(scan.truth["labels"], scan.ranges, scan.bearings):
            if lab == "artifact":
                counts += 1
                nearest = 0.5 / math.cos(max(abs(b) - math.radians(15.0), 0.0))
                ranges.append(r / nearest)
    assert counts > 0
    assert min(ranges) >= 1.3 - 1e-9 and max(ranges) <= 2.0 + 1e-9


def test_glass_blocks_what_is_behind_it():
    w = World(name="behind glass", materials={"ideal": IDEAL})
    w.add_wall((0.3, 0.3), (0.6, -0.3), "glass")  # oblique pane in front
    w.add_circle((0.7, 0.0), 0.05, "ideal")  # a post behind it
    cfg = replace(EXACT, materials=tuple(replace(m, p_multipath=0.0) for m in SIM.materials))
    scan = Simulator(w, seed=0, config=cfg, person=False).sweep()
    i0 = int(np.argmin(np.abs(scan.bearings)))
    assert np.isnan(scan.ranges[i0])  # neither pane (oblique) nor post (hidden)
    w2 = World(name="open", materials={"ideal": IDEAL}).add_circle((0.7, 0.0), 0.05, "ideal")
    scan2 = Simulator(w2, seed=0, config=cfg, person=False).sweep()
    assert scan2.ranges[i0] == pytest.approx(0.65)


def test_truth_labels_agree_with_the_leg_geometry():
    sim = Simulator("room", seed=4)
    checked = 0
    h = math.radians(15.0)
    for _ in range(6):
        scan = sim.sweep()
        per = np.asarray(scan.truth["legs_robot_per_reading"])  # (N, 2, 2)
        rad = scan.truth["leg_radius"]
        for k, lab in enumerate(scan.truth["labels"]):
            if lab not in ("leg0", "leg1"):
                continue
            c = per[k, int(lab[-1])]
            d = math.hypot(*c)
            off = abs(math.remainder(math.atan2(c[1], c[0]) - scan.bearings[k], 2 * math.pi))
            assert off <= h + math.asin(min(rad / d, 1.0)) + 1e-9  # the leg is in the cone
            expect = cone_ranges([scan.bearings[k]], [(c[0], c[1], rad)])[0]
            assert abs(scan.ranges[k] - expect) <= 4 * (0.003 + 0.01 * expect) + 0.0015
            checked += 1
        sim.follow_person()
    assert checked > 30


def test_truth_carries_poses_and_frames():
    sim = Simulator("room", seed=2)
    scan = sim.sweep()
    t = scan.truth
    for key in ("time", "reading_times", "robot_pose", "legs_world", "legs_robot", "pose",
                "labels", "person_pose", "cat_world", "leg_radius"):  # fmt: skip
        assert key in t
    x, y, th = t["robot_pose"]
    lw, lr = np.array(t["legs_world"]), np.array(t["legs_robot"])
    c, s = math.cos(th), math.sin(th)
    back = np.column_stack((x + c * lr[:, 0] - s * lr[:, 1], y + s * lr[:, 0] + c * lr[:, 1]))
    assert np.allclose(back, lw)
    assert t["pose"] in ("TLA", "SJM", "FWS", "TLT", "other")
    json.dumps(t)  # JSON-ready


def test_determinism_by_seed():
    a, b, c = (Simulator("stone_glass", seed=s) for s in (7, 7, 8))
    for _ in range(3):
        sa, sb, sc = a.sweep(), b.sweep(), c.sweep()
        assert np.array_equal(sa.ranges, sb.ranges, equal_nan=True)
        assert sa.truth == sb.truth
        a.follow_person(), b.follow_person(), c.follow_person()
    assert not np.array_equal(sa.ranges, sc.ranges, equal_nan=True)


# the echo-timing model off: every reading takes max(ping_cycle_s, move + settle_s)
FIXED = replace(SIM, sonar=replace(SIM.sonar, echo_range=0.0))


def test_readings_are_time_stamped_through_the_sweep():
    sim = Simulator("corridor", seed=0, config=FIXED)
    s1 = sim.sweep()
    assert np.array_equal(s1.times, np.asarray(s1.truth["reading_times"]))
    t = np.asarray(s1.truth["reading_times"])
    assert len(s1) == 91 and np.all(np.diff(s1.bearings) > 0)
    assert np.allclose(np.diff(t), 0.06)  # the ping cycle dominates a 2° step
    assert t[0] == s1.timestamp == 0.0
    flyback = 180.0 / 60.0 * 0.1 + 0.02
    assert sim.time == pytest.approx(91 * 0.06 + flyback)
    s2 = sim.sweep()
    assert s2.timestamp == pytest.approx(91 * 0.06 + flyback)
    # the legs move during a sweep: per-reading positions differ
    per = np.asarray(s1.truth["legs_robot_per_reading"])
    assert np.abs(per[-1] - per[0]).max() > 0.05
    # a slow servo dominates the ping cycle; alternate sweeps run backwards
    cfg = replace(FIXED, servo=replace(SIM.servo, step_deg=10.0, sec_per_60deg=0.6,
                                       alternate=True))  # fmt: skip
    sim = Simulator("corridor", seed=0, config=cfg)
    a, b = sim.sweep(), sim.sweep()
    ta, tb = np.asarray(a.truth["reading_times"]), np.asarray(b.truth["reading_times"])
    assert np.allclose(np.diff(ta), 0.12) and np.allclose(np.diff(tb), -0.12)
    assert np.all(np.diff(b.bearings) > 0)
    assert tb[-1] == pytest.approx(ta[-1] + 0.12)  # no fly-back: starts where it stopped
    assert tb[0] == pytest.approx(ta[-1] + 0.12 * 19)


C = DEFAULT.sim.sonar.speed_of_sound
# a fast servo that needs no settling: the echo alone sets a reading's time
FAST = replace(EXACT, servo=replace(SIM.servo, sec_per_60deg=0.0, settle_s=0.0, ping_cycle_s=1e-3))


def test_no_echo_holds_the_pulse_for_the_timeout_then_the_servo_steps():
    sim = Simulator(World(name="empty"), seed=0, config=SIM, person=False)
    s = sim.sweep()
    move = 2.0 / 60.0 * 0.1
    period = max(0.06, 0.038 + move + 0.02)  # 61.3 ms: the timeout binds, not the 60 ms
    assert np.allclose(np.diff(s.times), period)
    assert s.truth["duration"] == pytest.approx(91 * period)
    assert not s.valid.any()


def test_an_echo_beyond_the_valid_span_still_ends_the_pulse():
    # a wall 1.5 m ahead: no reading (beyond 80 cm), but its echo ends the pulse
    w = World(name="far wall", materials={"ideal": IDEAL}).add_wall((1.5, -9), (1.5, 9), "ideal")
    s = Simulator(w, seed=0, config=FAST, person=False).sweep()
    assert not s.valid.any()
    deg = np.degrees(s.bearings)
    dt = np.diff(s.times)  # dt[i]: from reading i to i + 1
    # the cone's nearest wall point: the foot (1.5 m) within 15° of the axis, else
    # where the near cone edge meets the wall; beyond the 4 m the module hears, the timeout
    off = np.radians(np.maximum(np.abs(deg[:-1]) - 15.0, 0.0))
    r = 1.5 / np.cos(off)
    assert np.allclose(dt, np.where(r <= 4.0, 2 * r / C, 0.038))
    assert (r > 4.0).sum() == 7 and (r <= 0.8).sum() == 0  # dt of the last reading is not taken


def _crosstalk_world() -> World:
    # looking right (-90°): a post at 38 cm, a wall 1 m away behind it; left: nothing
    w = World(name="crosstalk", materials={"ideal": IDEAL})
    w.add_circle((0.0, -0.4), 0.02, "ideal")
    return w.add_wall((-3.0, -1.0), (3.0, -1.0), "ideal")


def test_fast_pings_hear_the_last_pings_late_echo_as_a_short_range():
    servo = replace(FAST.servo, start_deg=-90.0, stop_deg=90.0, step_deg=180.0)
    cfg = replace(FAST, servo=servo)
    s = Simulator(_crosstalk_world(), seed=0, config=cfg, person=False).sweep()
    p0 = 2 * 0.38 / C  # the post's echo ends the first pulse; the next ping follows at once
    assert s.times[1] - s.times[0] == pytest.approx(p0)
    assert s.ranges[0] == pytest.approx(0.38)
    # the wall's echo of the first ping reaches the second as 1.0 - c p0 / 2 = 0.62 m
    assert s.ranges[1] == pytest.approx(1.0 - C * p0 / 2)
    assert s.truth["labels"] == ["static", "crosstalk"]
    # with the HC-SR04's 60 ms cycle the echo has died out before the next ping
    slow = replace(cfg, servo=replace(servo, ping_cycle_s=0.06))
    s = Simulator(_crosstalk_world(), seed=0, config=slow, person=False).sweep()
    assert s.truth["labels"] == ["static", None]
    # and with the timing model off there is no late echo at any ping cycle
    off = replace(cfg, sonar=replace(cfg.sonar, echo_range=0.0))
    s = Simulator(_crosstalk_world(), seed=0, config=off, person=False).sweep()
    assert s.truth["labels"] == ["static", None]


def test_the_timing_model_leaves_the_readings_draws_alone():
    # its draws come from a stream of their own: in a world where every reading
    # has an echo within 4 m and the 60 ms cycle binds, on or off gives the same sweep
    w = World(name="walls 60 cm around", materials={"ideal": IDEAL})
    for a, b in (((-0.6, -0.6), (0.6, -0.6)), ((0.6, -0.6), (0.6, 0.6)), ((0.6, 0.6), (-0.6, 0.6))):
        w.add_wall(a, b, "ideal")
    a = Simulator(w, seed=4, config=SIM, person=False).sweep()
    b = Simulator(w, seed=4, config=FIXED, person=False).sweep()
    assert np.array_equal(a.ranges, b.ranges, equal_nan=True)
    assert np.allclose(a.times, b.times, rtol=0, atol=1e-12)
    assert a.valid.all()


def test_held_sweeps_give_the_static_protocol():
    sim = Simulator("room", seed=3)
    sim.sweep()
    a, b = sim.sweep(hold=True), sim.sweep(hold=True)
    assert a.truth["held"] and b.truth["held"]
    assert a.truth["legs_world"] == b.truth["legs_world"]  # one leg posture: zero motion
    per = np.asarray(a.truth["legs_robot_per_reading"])
    assert np.abs(per - per[0]).max() == 0.0
    assert b.timestamp > a.timestamp  # real time goes on
    assert not np.array_equal(a.ranges, b.ranges, equal_nan=True)  # fresh noise
    c = sim.sweep()  # the person walks on from where they stood
    first = np.asarray(c.truth["legs_robot_per_reading"])[0]
    assert np.abs(first - per[0]).max() < 0.02
    assert np.abs(np.asarray(c.truth["legs_robot_per_reading"])[-1] - per[0]).max() > 0.01


def _rigid(z, pts):
    c, s = math.cos(z[2]), math.sin(z[2])
    return np.asarray(pts) @ np.array([[c, s], [-s, c]]) + z[:2]  # R(phi) m + t


@pytest.mark.parametrize("centre", [None, (0.0, 0.0), (0.4, -0.2)])
def test_displaced_person_has_a_known_z(centre):
    sim = Simulator("room", seed=3)
    sim.follow_person()
    a = sim.sweep(hold=True)
    z = sim.displace_person(0.04, -0.03, math.radians(20.0), centre=centre)
    b = sim.sweep(hold=True)
    ref, cur = np.array(a.truth["legs_robot"]), np.array(b.truth["legs_robot"])
    assert np.abs(cur - ref).max() > 0.02  # the legs really moved ...
    assert np.allclose(_rigid(z, cur), ref, atol=1e-12)  # ... and z maps them back (Eq. 5)
    assert z[2] == pytest.approx(-math.radians(20.0))
    # the leg pair moved rigidly: its span is kept; the rotation is about the centre
    assert np.hypot(*(cur[0] - cur[1])) == pytest.approx(np.hypot(*(ref[0] - ref[1])))
    if centre is None:  # about the legs' midpoint: only the translation moves it
        assert np.allclose(cur.mean(0) - ref.mean(0), (0.04, -0.03))
    # the displaced legs are what is sensed: labels agree with the moved geometry
    per = np.asarray(b.truth["legs_robot_per_reading"])
    assert np.allclose(per, cur) and np.allclose(sim.legs_world(), b.truth["legs_world"])
    pose_a, pose_b = a.truth["person_pose"], b.truth["person_pose"]
    assert math.remainder(pose_b[2] - pose_a[2], 2 * math.pi) == pytest.approx(math.radians(20))


def test_displacements_compose_in_the_robot_frame_and_reset():
    sim = Simulator("corridor", seed=1)
    sim.set_robot_pose(0.3, 0.1, 0.7)  # the robot frame is not the world's
    a = sim.sweep(hold=True)
    z1 = sim.displace_person(0.02, 0.05, 0.1, centre=(0.0, 0.0))
    z2 = sim.displace_person(-0.03, 0.01, -0.25)
    b = sim.sweep(hold=True)
    ref, cur = np.array(a.truth["legs_robot"]), np.array(b.truth["legs_robot"])
    assert np.allclose(_rigid(z1, _rigid(z2, cur)), ref)
    assert sim.person_displacement[2] == pytest.approx(0.1 - 0.25)
    sim.reset_person_displacement()
    assert sim.person_displacement == (0.0, 0.0, 0.0)
    c = sim.sweep(hold=True)
    assert np.allclose(c.truth["legs_world"], a.truth["legs_world"])
    # defaults untouched: no displacement, same scans as a fresh simulator
    s1, s2 = Simulator("room", seed=5), Simulator("room", seed=5)
    s2.displace_person(0.0, 0.0, 0.0)
    assert np.array_equal(s1.sweep().ranges, s2.sweep().ranges, equal_nan=True)
    with pytest.raises(ValueError):
        Simulator("room", seed=5, person=False).displace_person(0.1, 0.0, 0.0)
    with pytest.raises(ValueError):
        sim.displace_person(float("nan"), 0.0, 0.0)


def test_unicycle_kinematics_and_collisions():
    w = World(name="box").add_polygon([(-1, -1), (1, -1), (1, 1), (-1, 1)], "concrete")
    sim = Simulator(w, seed=0, person=False)
    assert sim.move_robot(0.2, 0.0, 1.0)
    assert np.allclose(sim.robot_pose, (0.2, 0.0, 0.0))
    assert sim.time == pytest.approx(1.0)
    sim.set_robot_pose(0.0, 0.0, 0.0)
    assert sim.move_robot(0.1, 0.5, math.pi)  # a quarter circle of radius 0.2
    assert np.allclose(sim.robot_pose[:2], (0.2, 0.2), atol=1e-9)
    assert sim.robot_pose[2] == pytest.approx(math.pi / 2)
    sim.set_robot_pose(0.0, 0.0, 0.0)
    assert not sim.move_robot(0.5, 0.0, 4.0)  # drives into the wall at x = 1
    assert sim.collided
    x = sim.robot_pose[0]
    assert 1.0 - 0.12 - 0.011 <= x < 1.0 - 0.12
    assert not sim.collides()
    assert sim.collides((0.95, 0.0, 0.0))
    assert sim.collisions == {"static": 1, "person": 0, "other": 0}


def test_blocked_moves_are_counted_by_what_blocked_them():
    """The person's legs, the cat, a wall: each blocked move counted once, by kind."""
    w = World(name="cat", materials={"ideal": IDEAL})
    w.person = ActorSpec(((0.0, 0.0), (0.0, 0.01)), speed=0.001)
    w.cat = ActorSpec(((0.5, 0.6), (0.5, 0.61)), speed=0.001)
    w.add_wall((-1.0, -1.0), (-1.0, 1.0), "ideal")
    sim = Simulator(w, seed=0)
    legs = sim._person_legs(np.array([sim.time]))[0]
    target = legs.mean(axis=0)
    sim.set_robot_pose(target[0] - 0.4, target[1], 0.0)
    assert not sim.move_robot(0.3, 0.0, 2.0)  # into the person
    assert sim.collisions == {"static": 0, "person": 1, "other": 0}
    sim.set_robot_pose(0.5, 0.2, math.pi / 2)
    assert not sim.move_robot(0.3, 0.0, 2.0)  # into the cat
    sim.set_robot_pose(-0.7, 0.0, math.pi)
    assert not sim.move_robot(0.3, 0.0, 2.0)  # into the wall
    assert sim.collisions == {"static": 1, "person": 1, "other": 1}


def test_distractors_are_labelled():
    w = World(name="cat", materials={"ideal": IDEAL})
    w.cat = ActorSpec(((0.4, -0.3), (0.4, 0.3)), speed=0.1)
    w.person2 = ActorSpec(((0.6, 0.6), (0.6, -0.6)), speed=0.1)
    sim = Simulator(w, seed=0)
    labels = set()
    for _ in range(3):
        labels |= set(sim.sweep().truth["labels"])
    assert {"cat", "person2"} <= labels
    assert Simulator("room", seed=0, cat=False).cat is None
    with pytest.raises(ValueError, match="no cat"):
        Simulator("corridor", cat=True)


def test_scanner_seam():
    from hll.hardware.scanner import Scanner

    with Simulator("room", seed=0) as sim:
        assert isinstance(sim, Scanner)
        assert isinstance(sim.scan(), Scan)
        ref, cur = sim.pair()
        assert cur.timestamp > ref.timestamp


def test_bad_config_is_a_value_error():
    with pytest.raises(ValueError, match="half_angle"):
        Simulator("room", config=replace(SIM, sonar=replace(SIM.sonar, half_angle_deg=95.0)))
    with pytest.raises(ValueError, match="step_deg"):
        Simulator("room", config=replace(SIM, servo=replace(SIM.servo, step_deg=0.0)))


def test_simulate_cli(tmp_path, capsys):
    out = tmp_path / "run"
    rc = simulate_main(["simulate", "--env", "room", "--scans", "4", "--seed", "3",
                        "--out", str(out)])  # fmt: skip
    assert rc == 0
    truth = json.loads((out / "truth.json").read_text())
    assert [s["file"] for s in truth["scans"]] == [f"scan_{i:04d}.csv" for i in range(4)]
    assert [s["group"] for s in truth["scans"]] == [0, 0, 1, 1]
    assert [s["role"] for s in truth["scans"]] == ["ref", "cur"] * 2
    sim = Simulator("room", seed=3)
    for i, rec in enumerate(truth["scans"]):
        if i == 2:
            sim.follow_person(distance=0.18)
        scan = Scan.from_csv(out / rec["file"])
        again = sim.sweep()
        assert np.allclose(scan.ranges, again.ranges, atol=1e-6, equal_nan=True)
        assert scan.timestamp == pytest.approx(rec["time"])
        assert rec["labels"] == again.truth["labels"]
    static = tmp_path / "static"
    argv = ["--env", "corridor", "--scans", "6", "--protocol", "static", "--out", str(static)]
    assert simulate_main(argv) == 0
    recs = json.loads((static / "truth.json").read_text())["scans"]
    assert [r["role"] for r in recs] == ["ref", "cur", "motion"] * 2
    assert recs[0]["legs_world"] == recs[1]["legs_world"] != recs[2]["legs_world"]
    assert simulate_main(["--env", "moon", "--scans", "1", "--out", str(out)]) == 2
    assert "unknown environment" in capsys.readouterr().err


def test_stats_and_render_smoke(tmp_path):
    from hll.sim.stats import environment_stats

    s = environment_stats("corridor", pairs=2, seed=0)
    assert 0 <= s["dropout"] <= 1 and 0 < s["echo"] <= 1
    assert abs(sum(s["poses"].values()) - 1) < 1e-9
    pytest.importorskip("matplotlib")
    from hll.sim.render import render

    sim = Simulator("stone_glass", seed=0)
    render(sim, sim.sweep(), tmp_path / "w.png")
    assert (tmp_path / "w.png").stat().st_size > 10_000


def test_a_sector_sweep_reads_only_its_bearings_in_less_time():
    sim = Simulator("corridor", seed=2)
    full = sim.sweep()
    part = sim.sweep(sector=(20.0, 30.0))
    deg = np.degrees(part.bearings)
    assert deg.min() >= -10 - 1e-9 and deg.max() <= 50 + 1e-9 and len(part) < len(full)
    assert part.times[-1] - part.times[0] < full.times[-1] - full.times[0]
