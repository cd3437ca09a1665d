"""The walking person: leg widths, the gait's poses, paths and pauses."""

from __future__ import annotations

import collections
from dataclasses import replace

import numpy as np
import pytest

from hll.config import DEFAULT
from hll.sim import BUILTIN, ActorSpec, Path, Simulator, Walker, leg_pose, leg_poses

GAIT = DEFAULT.sim.gait


def walker(loop=True, gait=GAIT, rng=None, **kw) -> Walker:
    spec = ActorSpec(((0, 0), (3, 0), (3, 2), (0, 2)), loop=loop, **kw)
    return Walker.from_spec(spec, gait, rng)


def seen_from_behind(w: Walker, t: np.ndarray, distance: float = 0.4) -> np.ndarray:
    """Leg centres in the frame of a sensor ``distance`` m behind the walking body."""
    legs, body = w.legs(t), w.pose(t)
    c, s = np.cos(body[:, 2]), np.sin(body[:, 2])
    sensor = body[:, :2] - distance * np.stack((c, s), -1)
    d = legs - sensor[:, None]
    return np.stack((c[:, None] * d[..., 0] + s[:, None] * d[..., 1],
                     -s[:, None] * d[..., 0] + c[:, None] * d[..., 1]), -1)  # fmt: skip


def test_every_paper_pose_occurs_along_a_walk():
    w = walker()
    t = np.arange(0.0, w.path.lap_time, 0.1)
    poses = collections.Counter(leg_poses(seen_from_behind(w, t), [w.leg_radius] * 2).tolist())
    for p in ("TLA", "SJM", "FWS", "TLT"):
        assert poses[p] > 0.03 * len(t), poses


def test_leg_width_constraint():
    for r in (0.049, 0.101):
        with pytest.raises(ValueError, match="10-20 cm"):
            walker(radius=r)
    assert walker(radius=0.05).leg_radius == 0.05
    for name in BUILTIN:
        sim = Simulator(name, seed=0)
        assert 0.05 <= sim.person.leg_radius <= 0.10
        assert 0.10 <= 2 * sim.sweep().truth["leg_radius"] <= 0.20


def test_legs_stay_apart_and_a_stance_foot_is_planted():
    w = walker()
    t = np.arange(0.0, 2 * w.path.lap_time, 0.05)
    legs = w.legs(t)
    sep = np.hypot(*(legs[:, 0] - legs[:, 1]).T)
    assert sep.min() >= 2 * w.leg_radius - 1e-9  # legs never overlap
    assert sep.max() <= 0.5
    speed = np.hypot(*np.diff(legs, axis=0).transpose(2, 0, 1)) / 0.05
    assert speed.max() < 1.0  # a slow walker's feet
    planted = (speed < 1e-9).mean()
    assert 0.4 < planted < 0.9  # stance 60 % of walking, plus the pauses


def test_body_moves_at_the_walking_speed_and_pauses():
    w = walker(gait=replace(GAIT, pace_jitter=0.0), speed=0.05, pause_s=4.0)
    s = w.path.progress(np.arange(0.0, w.path.lap_time, 0.5))
    v = np.diff(s) / 0.5
    assert np.isclose(v.max(), 0.05)
    assert (v == 0).mean() > 0.05  # pauses at the four corners
    st = w.path.standing(w.path._pause_start - w.path.t0 + 2.0)
    assert np.allclose(st, 1.0)  # mid-pause: feet side by side
    mid = w.path._pause_start[1] - w.path.t0 + 2.0
    lr = seen_from_behind(w, np.array([mid]))[0]
    assert leg_pose(lr, [w.leg_radius] * 2) == "TLA"


def test_pace_jitter_varies_the_speed_within_bounds():
    t = np.arange(0.0, 200.0, 0.25)
    a = walker(rng=np.random.default_rng(1), pause_s=0.0)
    b = walker(rng=np.random.default_rng(2), pause_s=0.0)
    v = np.diff(a.path.progress(t)) / 0.25
    j = GAIT.pace_jitter
    assert v.max() <= GAIT.speed * (1 + j) + 1e-9 and v.min() >= GAIT.speed * (1 - j) - 1e-9
    assert v.max() > GAIT.speed * (1 + 0.5 * j)  # it does vary
    assert not np.allclose(a.legs(t), b.legs(t))  # per-walker phases


def test_loop_path_is_continuous_across_laps():
    w = walker()
    t = np.array([w.path.lap_time - w.path.t0 - 1e-6, w.path.lap_time - w.path.t0 + 1e-6])
    legs = w.legs(t)
    assert np.abs(legs[1] - legs[0]).max() < 1e-4


def test_open_path_stops_at_the_end():
    w = walker(loop=False)
    a, b = w.legs(np.array([1e4, 2e4]))
    assert np.allclose(a, b)
    end = np.array([0.0, 2.0])
    assert np.hypot(*(a.mean(0) - end)) < 0.01


@pytest.mark.parametrize(
    "legs, pose",
    [
        ([(0.5, 0.11), (0.5, -0.11)], "TLA"),  # gap 10 cm
        ([(0.5, 0.065), (0.5, -0.065)], "TLT"),  # gap 1 cm
        ([(0.5, 0.11), (0.65, -0.11)], "SJM"),  # 15 cm ahead
        ([(0.5, 0.11), (0.8, -0.11)], "FWS"),  # 30 cm straddle
        ([(0.5, 0.2), (0.5, -0.2)], "other"),  # 28 cm apart
        ([(0.5, 0.1), (1.0, -0.1)], "other"),  # 50 cm
    ],
)
def test_pose_labels(legs, pose):
    assert leg_pose(legs, [0.06, 0.06]) == pose
    assert leg_poses(np.array([legs, legs]), [0.06, 0.06]).tolist() == [pose, pose]


def test_path_rejects_bad_input():
    with pytest.raises(ValueError):
        Path([(0, 0)], 0.1, 1.0)
    with pytest.raises(ValueError):
        Path([(0, 0), (1, 0)], 0.0, 1.0)
    with pytest.raises(ValueError):
        ActorSpec(((1, 1), (1, 1)))


BAD_PACES = [(5e-324, 1.0), (0.0, 1.0), (11.0, 1.0), (float("nan"), 1.0), (0.5, 1e308), (0.5, -1.0)]


@pytest.mark.parametrize("speed, pause", BAD_PACES)
def test_a_path_built_in_python_takes_the_world_files_ranges(speed, pause):
    """A subnormal speed or a huge pause made the timetable infinite (as in a world file)."""
    with pytest.raises(ValueError, match="speed must be in|pause_s must be in"):
        Path([(0.0, 0.0), (1.0, 0.0)], speed, pause)
