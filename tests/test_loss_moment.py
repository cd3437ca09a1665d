"""Where a run lost the person: hll.summary.loss_moment and Table III's table of it."""

from __future__ import annotations

from typing import List, Optional

import pytest

from hll.experiments.table3 import _losses
from hll.loop import CycleRecord, RunResult
from hll.summary import BESIDE_DEG, TRACK_OK_M, loss_moment


def _rec(k: int, track: Optional[List[float]], person, pose=(0.0, 0.0, 0.0), fixes=()):
    return CycleRecord(
        cycle=k, time=10.0 * k, pose=list(pose), status="ok", pattern_reference=None,
        pattern_current=None, z=[0.0, 0.0, 0.0], nfev=0, legs_robot=None, track=track,
        track_cov=None, command=[0.0, 0.0], person_truth=list(person), near_robot=None,
        gate=0.3, t_extract=0.0, t_match=0.0, t_acquire=0.0, t_sweeps=0.0,
        fix_sources=list(fixes),
    )  # fmt: skip


def _run(*cycles: CycleRecord) -> RunResult:
    res = RunResult()
    res.cycles = list(cycles)
    return res


def test_the_loss_cycle_is_the_first_from_which_the_track_stays_off():
    person = [0.6, 0.0]
    far = [2.0, 2.0]
    res = _run(
        _rec(0, person, person),
        _rec(1, far, person),  # off once, then back on: not the loss
        _rec(2, person, person),
        _rec(3, far, person, fixes=["cluster"]),
        _rec(4, None, person),  # no track counts as off
        _rec(5, far, person),
    )
    got = loss_moment(res, reach=0.8)
    assert got is not None
    assert got["cycle"] == 3 and got["time_s"] == 30.0
    assert got["fixes"] == ["cluster"]
    assert got["range_m"] == pytest.approx(0.6) and got["bearing_deg"] == pytest.approx(0.0)
    assert got["where"] == "ahead"


def test_a_run_that_ends_on_the_person_or_has_no_truth_has_no_loss():
    person = [0.6, 0.0]
    near = [0.6 + 0.9 * TRACK_OK_M, 0.0]  # within TRACK_OK_M
    assert loss_moment(_run(_rec(0, [3.0, 0.0], person), _rec(1, near, person)), 0.8) is None
    blind = _rec(0, [3.0, 0.0], person)
    blind = CycleRecord(**{**blind.__dict__, "person_truth": None})
    assert loss_moment(_run(blind), 0.8) is None
    assert loss_moment(_run(), 0.8) is None


@pytest.mark.parametrize(
    "person, pose, where",
    [
        ([0.5, 0.0], (0.0, 0.0, 0.0), "ahead"),
        ([0.3, 0.4], (0.0, 0.0, 0.0), "beside"),  # 53° off the heading
        ([0.0, 0.5], (0.0, 0.0, 1.5707963267948966), "ahead"),  # the robot faces them
        ([0.5, -0.5], (0.0, 0.0, 0.0), "beside"),  # -45°, 0.71 m
        ([0.9, 0.0], (0.0, 0.0, 0.0), "beyond reach"),
        ([1.2, 1.0], (0.5, 0.5, 0.0), "beyond reach"),  # 0.86 m from the robot at (0.5, 0.5)
    ],
)
def test_where_is_counted_from_the_robot_pose(person, pose, where):
    got = loss_moment(_run(_rec(0, [5.0, 5.0], person, pose=pose)), reach=0.8)
    assert got is not None and got["where"] == where
    if where == "beside":
        assert abs(got["bearing_deg"]) >= BESIDE_DEG


def test_the_true_pose_places_the_person_when_dead_reckoning_errs():
    rec = _rec(0, [5.0, 5.0], [0.5, 0.0], pose=(0.0, 0.0, 1.0))  # dead reckoning: turned
    rec = CycleRecord(**{**rec.__dict__, "pose_truth": [0.0, 0.0, 0.0]})
    got = loss_moment(_run(rec), reach=0.8)
    assert got is not None and got["bearing_deg"] == pytest.approx(0.0)


def test_table3_tabulates_the_losses_of_the_runs_not_kept():
    def run(env, reason, end_ok, loss):
        return {"env": env, "map": {"room": "Map2"}.get(env, env), "loop": "ours",
                "reason": reason, "track_end_ok": end_ok, "loss": loss}  # fmt: skip

    beside = {"where": "beside", "fixes": ["cluster", "legs"]}
    summaries = [
        run("room", "duration", True, None),  # kept: not counted
        run("room", "duration", False, beside),
        run("room", "lost", False, {"where": "beyond reach", "fixes": []}),
        run("room", "lost", False, None),  # ended "lost" with the track on them
        run("chairs", "duration", False, {"where": "ahead", "fixes": ["standing"]}),
    ]
    rows = [line for line in _losses(summaries) if line.startswith("| ")]
    assert rows[0].startswith("| scenario | not kept | ahead | beside | beyond reach | no fix")
    cells = {r.split(" | ")[0][2:]: r.strip("| ").split(" | ")[1:] for r in rows[1:]}
    #                     not kept, ahead, beside, beyond, no fix, legs, cluster, standing, other
    assert cells["Map2 (room)"] == ["3", "0", "1", "1", "1", "1", "1", "0", "1"]
    assert cells["chairs"] == ["1", "1", "0", "0", "0", "0", "0", "1", "0"]
