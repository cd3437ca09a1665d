"""A person who stops is still the person; leaving the view is searched for (issue #13, 1-3)."""

from dataclasses import replace

import numpy as np
import pytest

from hll.config import DEFAULT
from hll.follow import follow_track
from hll.loop import run_loop
from hll.pipeline import extract_legs
from hll.platform import SimPlatform
from hll.sim import Simulator
from hll.sim.world import ActorSpec, World
from hll.static_map import StaticMap
from hll.tracking import PersonTracker, to_world, track_scans

NO_JITTER = replace(
    DEFAULT, sim=replace(DEFAULT.sim, gait=replace(DEFAULT.sim.gait, pace_jitter=0))
)


def _corridor(person: ActorSpec, circles=()) -> World:
    w = World(name="test corridor")
    w.add_wall((-0.3, 1.5), (6.0, 1.5), "concrete")
    w.add_wall((-0.3, -1.5), (6.0, -1.5), "concrete")
    for c in circles:
        w.add_circle(c, 0.02, "wood")
    w.person, w.robot_pose = person, (0.55, 0.0, 0.0)
    return w


class Spy(SimPlatform):
    """A simulator platform that records the sweeps' sectors, the moves and the stops."""

    def __init__(self, sim):
        super().__init__(sim)
        self.sectors, self.moves, self.stops = [], [], 0

    def scan(self, sector=None):
        self.sectors.append(sector)
        return super().scan(sector)

    def drive(self, v, omega, duration):
        self.moves.append((v, omega))
        super().drive(v, omega, duration)

    def stop(self):
        self.stops += 1
        super().stop()


def test_a_person_standing_for_60_s_keeps_the_track_and_the_robot_waits():
    # walks 0.8 m, stands 80 s, walks 0.8 m on (no pace jitter: the pause is 80 s)
    spec = ActorSpec(((1.0, 0.0), (1.8, 0.0), (2.6, 0.0)), loop=False, pause_s=80.0, phase=0.01)
    sim = Simulator(_corridor(spec), seed=2, config=NO_JITTER)
    plat = Spy(sim)
    res = run_loop(plat, cycles=14, method="newton", seed=2, config=NO_JITTER, log=lambda s: None)
    assert res.reason == "cycles"  # never "lost"
    truth = np.array([c.person_truth for c in res.cycles])
    still = [c for c, p in zip(res.cycles, truth) if np.allclose(p, [1.8, 0.0], atol=0.05)]
    assert still[-1].time - still[0].time >= 60.0
    waiting = still[3:]  # once the robot has closed in (it turned and stepped for two cycles)
    assert waiting[-1].time - waiting[0].time >= 45.0
    # seen in every cycle: at 25-30 cm the standing legs fill the cone as one blob that
    # EFBLR does not take for legs, and FollowConfig.standing_close takes the clusters
    assert all(c.person_state in ("standing", "walking") for c in waiting)
    assert sum(c.person_state == "standing" for c in waiting) >= len(waiting) // 2
    assert all(abs(c.command[0]) < 0.05 and abs(c.command[1]) < 0.1 for c in waiting)
    for c in waiting:
        assert np.linalg.norm(np.subtract(c.track, c.person_truth)) < 0.3
        gap = np.linalg.norm(np.subtract(c.pose[:2], c.person_truth))
        assert 0.2 < gap < 0.8  # about its following distance (0.4 m), not run into them
    # they walk on and the robot goes on with them
    assert res.cycles[-1].pose[0] > still[-1].pose[0] + 0.4
    assert np.linalg.norm(np.subtract(res.cycles[-1].track, res.cycles[-1].person_truth)) < 0.3


def test_a_blind_cycle_near_a_standing_person_does_not_search_into_them():
    # the same standing person; without the close standing fix a cycle is blind at 25 cm
    cfg = replace(NO_JITTER, follow=replace(NO_JITTER.follow, standing_close=0.0))
    spec = ActorSpec(((1.0, 0.0), (1.8, 0.0), (2.6, 0.0)), loop=False, pause_s=80.0, phase=0.01)
    sim = Simulator(_corridor(spec), seed=2, config=cfg)
    res = run_loop(Spy(sim), cycles=8, method="newton", seed=2, config=cfg, log=lambda s: None)
    blind = [c for c in res.cycles if c.person_state == "unseen"]
    assert blind, "the case this test is about: a cycle without a fix near the person"
    for c in blind:
        near = np.linalg.norm(np.subtract(c.track, c.pose[:2]))
        assert near < cfg.follow.far_range
        assert abs(c.command[0]) < 0.05  # min_gap holds: no 0.3 m/s search at them
    assert not sim.collided


def test_the_static_memory_learns_a_chair_leg_and_rejects_it_as_a_fix():
    # a person standing at (1.1, 0.1), a chair leg at (1.0, -0.45): both static to SCE
    spec = ActorSpec(((1.1, 0.1), (3.0, 0.1)), loop=False, pause_s=1000.0)
    sim = Simulator(_corridor(spec, circles=[(1.0, -0.45)]), seed=0, config=NO_JITTER)
    sim.set_robot_pose(0.55, 0.0, 0.0)
    cfg = DEFAULT
    pose = sim.robot_pose
    person, chair = np.array([1.1, 0.1]), np.array([1.0, -0.45])

    def tracker_at(place):
        tr = PersonTracker(cfg.follow)
        tr.update(sim.time - 40.0, place - [0.4, 0.0])  # it walked here, then stood
        for dt in (30.0, 25.0, 20.0, 15.0, 10.0, 5.0, 0.0):
            tr.update(sim.time - dt, place)
        assert tr.is_person
        return tr

    tr = tracker_at(person)
    for _ in range(3):  # three cycles with the person tracked: the chair leg is learnt
        exs = extract_legs(*sim.pair(), config=cfg)
        track_scans(tr, pose, exs, cfg)  # fixes fused, then static clusters learnt
        assert np.linalg.norm(tr.position - person) < 0.15
    assert tr.static_map.known(chair)
    assert not tr.static_map.known(person)  # never where the tracked person is
    # the standing person is a fix; the chair leg, known static, is not
    exs = extract_legs(*sim.pair(), config=cfg)
    fixes = track_scans(tr, pose, exs, cfg)
    assert fixes and all(s == "standing" for _, _, s in fixes)
    assert all(np.linalg.norm(p - person) < 0.15 for _, p, _ in fixes)
    decoy = tracker_at(chair)
    decoy.static_map = tr.static_map
    assert track_scans(decoy, pose, exs, cfg) == []
    # without the memory the chair leg would be taken
    fresh = tracker_at(chair)
    assert not fresh.static_map.known(chair)
    assert [s for _, _, s in track_scans(fresh, pose, exs, cfg)] != []


def test_a_close_standing_blob_is_the_person_only_for_a_track_a_leg_pattern_fixed():
    # the 60 s standing scenario without the close fix: the blind cycle, with the robot
    # 25 cm from the standing person, and the tracker as it was before that cycle's fixes
    import copy

    off = replace(NO_JITTER, follow=replace(NO_JITTER.follow, standing_close=0.0))
    spec = ActorSpec(((1.0, 0.0), (1.8, 0.0), (2.6, 0.0)), loop=False, pause_s=80.0, phase=0.01)
    sim = Simulator(_corridor(spec), seed=2, config=off)
    seen = []

    def spy(tracker, pose, exs, config):
        before = copy.deepcopy(tracker)
        out = track_scans(tracker, pose, exs, config)
        seen.append((before, list(pose), exs, out))
        return out

    run_loop(SimPlatform(sim), cycles=6, method="newton", seed=2, config=off,
             log=lambda s: None, fix_source=spy)  # fmt: skip
    blind = [(tr, pose, exs) for tr, pose, exs, out in seen if not out and tr.is_person]
    assert blind, "the case this test is about: a blind cycle at a standing person"
    tr, pose, exs = blind[0]
    person = np.array([1.8, 0.0])
    assert tr.source in ("legs", "standing")
    fixes = track_scans(copy.deepcopy(tr), pose, exs, NO_JITTER)  # with the close fix
    assert fixes and all(src == "standing" for _, _, src in fixes)
    assert all(np.linalg.norm(p - person) < 0.15 for _, p, _ in fixes)
    # a track that a bare cluster moved last (it may sit on a wall end) is not held by a blob
    moved = copy.deepcopy(tr)
    moved.source = "cluster"
    assert track_scans(moved, pose, exs, NO_JITTER) == []


def test_static_map_counts_cycles_not_points():
    m = StaticMap(cell=0.05, min_cycles=2, tolerance=0.05)
    m.add([np.array([[1.0, 1.0], [1.01, 1.01], [1.02, 1.0]])])
    assert m.count([1.0, 1.0]) == 1 and not m.known([1.0, 1.0])
    m.add([np.array([[1.04, 1.0]])])
    assert m.known([1.0, 1.0]) and m.known([1.06, 1.0])  # within the tolerance
    assert not m.known([1.3, 1.0]) and m.cycles == 2


def test_an_unseen_person_is_searched_for_then_lost_with_the_motors_stopped():
    # one fix to the left of the robot, then nothing: the fix source sees no one again
    cfg = DEFAULT
    sim = Simulator("corridor", seed=0, person=False)
    sim.set_robot_pose(0.5, 0.0, 0.0)
    plat = Spy(sim)
    calls = []

    def fixes(tracker, pose, exs, config):
        calls.append(plat.now())
        if len(calls) > 1:
            return []
        p = to_world(pose, [0.6, 0.5])
        t = exs[1].scan.timestamp
        tracker.update(t - 4.0, p - [0.1, 0.0])
        tracker.update(t, p)
        return [(t, p, "legs")]

    res = run_loop(plat, cycles=20, method="newton", seed=0, config=cfg, log=lambda s: None,
                   fix_source=fixes)  # fmt: skip
    assert res.reason == "lost"
    assert res.cycles[1].person_state == "unseen"
    # it turned toward the predicted bearing (left first), and keeps turning toward it
    assert res.cycles[2].pose[2] > 0.3
    for c in res.cycles[1:-1]:
        x, y, th = c.pose
        bearing = np.angle(np.exp(1j * (np.arctan2(c.track[1] - y, c.track[0] - x) - th)))
        if abs(bearing) > np.radians(10):
            assert np.sign(c.command[1]) == np.sign(bearing)
    assert plat.sectors[2] is not None  # tracked: a sector around them
    assert set(plat.sectors[4:]) == {None}  # searching (from the first miss): the whole span
    t_fix = res.cycles[0].time
    assert res.cycles[-2].time - t_fix < cfg.follow.search_s <= res.cycles[-1].time - t_fix
    assert len(res.cycles) >= 1 + cfg.follow.lost_cycles
    assert res.cycles[-1].command == [0.0, 0.0] and plat.stops >= 1
    assert len(plat.moves) == len(res.cycles) - 1  # no move after the search failed


def test_searching_turns_toward_the_predicted_bearing_and_widens_the_gate():
    cfg = DEFAULT.follow
    tr = PersonTracker(cfg)
    tr.update(0.0, [0.0, 0.6])
    tr.update(4.0, [0.0, 0.8])  # walking to the left of a robot at the origin facing +x
    v, w = follow_track(tr, (0.0, 0.0, 0.0), lambda: 4.0, 2.0, False, cfg)
    assert w == pytest.approx(cfg.k_omega * np.pi / 2)  # the person is at +90°: turn left
    assert v == pytest.approx(0.0, abs=0.02)
    before = tr.gate(40.0)
    tr.miss(8.0)
    assert tr.gate(40.0) > before and tr.gate(40.0) <= cfg.search_gate
    assert not tr.lost
    tr.miss(30.0)
    assert tr.lost  # two cycles and more than search_s unseen
