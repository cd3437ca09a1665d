"""The simulated drive's motion error: the loop dead-reckons, the figures see the truth."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from hll.config import DEFAULT
from hll.loop import CycleRecord, RunResult, run_loop
from hll.platform import SimPlatform, dead_reckon
from hll.sim import Simulator
from hll.summary import summarize
from hll.tracking import to_robot, to_world


def _config(error: float):
    robot = replace(DEFAULT.sim.robot, motion_error=error)
    return replace(DEFAULT, sim=replace(DEFAULT.sim, robot=robot))


def test_dead_reckon_is_the_unicycle_arc():
    assert np.allclose(dead_reckon((1.0, 2.0, 0.0), 0.2, 0.0, 3.0), (1.6, 2.0, 0.0))
    # a quarter circle of radius 1 from the origin facing +x ends at (1, 1) facing +y
    end = dead_reckon((0.0, 0.0, 0.0), math.pi / 2, math.pi / 2, 1.0)
    assert np.allclose(end, (1.0, 1.0, math.pi / 2))


def test_without_error_the_loop_sees_the_true_pose():
    p = SimPlatform(Simulator("room", seed=4, config=DEFAULT))
    p.drive(0.1, 0.2, 2.0)
    assert p.pose() == p.sim.robot_pose and p.pose_truth() == tuple(p.sim.robot_pose)


def test_with_error_the_drive_errs_and_the_pose_is_dead_reckoning():
    sim = Simulator("room", seed=4, config=_config(0.1))
    start = np.array(sim.robot_pose, dtype=float)
    p = SimPlatform(sim)
    p.drive(0.1, 0.2, 2.0)
    assert np.allclose(p.pose(), dead_reckon(start, 0.1, 0.2, 2.0))  # what it was told
    # what the drive did: the command off by the platform's own draws (seed 4's stream)
    e_v, e_w = np.random.default_rng(np.random.SeedSequence(4).spawn(6)[5]).normal(0, 0.1, 2)
    did = dead_reckon(start, 0.1 * (1 + e_v), 0.2 * (1 + e_w), 2.0)
    assert np.allclose(p.pose_truth(), did, atol=1e-9)
    assert not np.allclose(p.pose(), p.pose_truth(), atol=1e-3)


def test_the_error_is_reproducible_and_checked():
    a, b = (SimPlatform(Simulator("room", seed=7, config=_config(0.2))) for _ in range(2))
    for p in (a, b):
        p.drive(0.2, -0.1, 3.0)
    assert a.pose_truth() == b.pose_truth()
    for bad in (-0.1, 1.0, float("nan")):
        with pytest.raises(ValueError, match="motion_error"):
            Simulator("room", seed=0, config=_config(bad))


def test_summary_judges_the_track_from_the_true_pose():
    """A track that is right relative to the robot is right, whatever the dead reckoning."""
    truth_pose, dr_pose = [1.0, 0.5, 0.3], [1.2, 0.4, 0.1]
    person = np.array([1.6, 0.8])
    track = to_world(dr_pose, to_robot(truth_pose, person)).tolist()  # the loop's frame

    def rec(k: int) -> CycleRecord:
        return CycleRecord(
            cycle=k, time=float(k), pose=dr_pose, status="ok", pattern_reference=None,
            pattern_current=None, z=[0.0, 0.0, 0.0], nfev=0, legs_robot=None, track=track,
            track_cov=None, command=[0.0, 0.0], person_truth=person.tolist(), near_robot=None,
            gate=0.3, t_extract=0.0, t_match=0.0, t_acquire=0.0, t_sweeps=0.0,
            pose_truth=truth_pose,
        )  # fmt: skip

    res = RunResult()
    res.cycles = [rec(0), rec(1)]
    res.truth_path = [person.tolist(), (person + 0.1).tolist()]
    s = summarize(res)
    assert s["track_rmse_m"] < 1e-12 and s["track_end_ok"]
    assert s["path_length_m"] == 0.0  # the true path: the robot stood
    off = summarize(replace_cycles(res, pose_truth=None))  # judged in the loop's frame
    assert off["track_rmse_m"] > 0.1


def replace_cycles(res: RunResult, **kw) -> RunResult:
    out = RunResult()
    out.cycles = [replace(c, **kw) for c in res.cycles]
    out.truth_path = res.truth_path
    return out


def test_a_loop_with_motion_error_records_both_poses():
    sim = Simulator("corridor", seed=2, config=_config(0.1))
    res = run_loop(SimPlatform(sim), cycles=3, method="newton", seed=2, config=_config(0.1),
                   log=lambda s: None)  # fmt: skip
    moved = [c for c in res.cycles[1:] if c.pose != c.pose_truth]
    assert moved, "the drive errs, so dead reckoning and truth part after the first move"
    assert all(c.pose_truth is not None for c in res.cycles)


@pytest.mark.parametrize("bad", ["-0.1", "1", "nan"])
def test_run_and_table3_reject_a_bad_motion_error(capsys, tmp_path, bad):
    from hll.experiments import table3
    from hll.run import main

    assert main(["--sim", "--motion-error", bad, "--cycles", "1"]) == 2
    assert "--motion-error" in capsys.readouterr().err
    assert table3.main(["--motion-error", bad, "--out", str(tmp_path)]) == 2
    assert "motion error must be in [0, 1)" in capsys.readouterr().err


def test_the_motion_error_reaches_the_simulated_drive(tmp_path):
    """``--motion-error`` reaches the config (both loops) and ``hll.run`` runs with it."""
    import json

    from hll.config import paper_loop, with_motion_error
    from hll.run import main

    cfg = with_motion_error(DEFAULT, 0.15)
    assert cfg.sim.robot.motion_error == 0.15 and paper_loop(cfg).sim.robot.motion_error == 0.15
    out = tmp_path / "s.json"
    assert main(["--sim", "--motion-error", "0.15", "--cycles", "3", "--seed", "1",
                 "--json", str(out)]) == 0  # fmt: skip
    assert json.loads(out.read_text())["cycles"] == 3


def test_table3_says_the_drive_errs(tmp_path):
    from hll.experiments import table3

    cfg = _config(0.1)
    table3.run_table3(str(tmp_path), envs=["turn90"], cycles=1, duration=8.0, config=cfg,
                      show_progress=False)  # fmt: skip
    text = (tmp_path / "table3.md").read_text()
    assert "the drive errs by 10 % per move" in text
    table3.run_table3(str(tmp_path), envs=["turn90"], cycles=1, duration=8.0,
                      show_progress=False)  # fmt: skip
    assert "the drive errs" not in (tmp_path / "table3.md").read_text()
