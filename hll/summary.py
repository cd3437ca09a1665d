"""What a run did, in figures and lines: the per-cycle log line and the run summary."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Any, Dict, List, Optional, TextIO, cast

import numpy as np

from hll.tracking import to_robot, to_world

if TYPE_CHECKING:
    from hll.loop import CycleRecord, RunResult

TRACK_OK_M = 0.3
"""A track within this distance (m) of the true person is on them (:func:`summarize`)."""


def cycle_line(r: CycleRecord, total: Optional[int]) -> str:
    """One cycle as the loop logs it: status, patterns, z, track, command and compute time."""
    head = f"[{r.cycle + 1}/{total}]" if total else f"[{r.cycle + 1}]"
    z = cast(List[float], r.z)  # all floats where None is not in it
    zs = (
        f"z=({z[0] * 100:+6.1f} cm, {z[1] * 100:+6.1f} cm, {np.degrees(z[2]):+6.1f}°)"
        if None not in z
        else "z=—"
    )
    legs = "legs " + "/".join(str(p) for p in (r.pattern_reference, r.pattern_current))
    tr = "track —" if r.track is None else f"track ({r.track[0]:+.2f}, {r.track[1]:+.2f}) m"
    cmd = f"cmd v={r.command[0]:+.2f} m/s w={r.command[1]:+.2f} rad/s"
    state = f" {r.person_state}" if r.person_state else ""
    return (
        f"{head} t={r.time:7.1f}s {r.status:<17} {legs:<12} {zs} {tr}{state} {cmd} "
        f"({(r.t_extract + r.t_match) * 1e3:.1f} ms)"
    )


def summarize(result: RunResult) -> Dict[str, Any]:
    """Table III-style figures of a run.

    ``robot_path_*``: each robot position against the nearest point of the
    person's true path (the paper's "points of the ground truth path and the
    path of the robot"); ``track_*``: the tracked person position against
    the true one at the same time (localization accuracy);
    ``track_ok_fraction``: the share of cycles whose track is within
    :data:`TRACK_OK_M` of the person, ``track_end_ok``: whether the last one
    is.  They need the simulator's truth; times are the platform's.
    """
    cyc = result.cycles
    out: Dict[str, Any] = {"cycles": len(cyc), "reason": result.reason}
    if not cyc:
        return out
    # the robot's true path where known (the loop's own pose is dead reckoning
    # when the simulated drive errs, RobotSimConfig.motion_error)
    poses = np.array([c.pose if c.pose_truth is None else c.pose_truth for c in cyc])
    out["path_length_m"] = float(np.sum(np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1)))
    out["time_s"] = float(cyc[-1].time - cyc[0].time)
    out["ok_cycles"] = sum(c.status == "ok" for c in cyc)
    for key in ("t_extract", "t_match", "t_acquire", "t_sweeps"):
        v = np.array([getattr(c, key) for c in cyc])
        out[f"{key}_ms_mean"] = float(v.mean() * 1e3)
        out[f"{key}_ms_max"] = float(v.max() * 1e3)
    truth = np.array(result.truth_path)
    if len(truth) >= 2:
        dense = _densify(truth, 0.01)
        d = poses[:, None, :2] - dense[None, :, :]
        nearest = dense[np.argmin(np.einsum("ijk,ijk->ij", d, d), axis=1)]
        e = poses[:, :2] - nearest
        out["robot_path_mae_x_m"] = float(np.mean(np.abs(e[:, 0])))
        out["robot_path_mae_y_m"] = float(np.mean(np.abs(e[:, 1])))
        out["robot_path_rmse_m"] = float(np.sqrt(np.mean(np.sum(e**2, axis=1))))
        out["person_path_length_m"] = float(np.sum(np.linalg.norm(np.diff(truth, axis=0), axis=1)))
    errors = [x for x in map(_track_error, cyc) if x is not None]
    if errors:
        e = np.array(errors)
        out["track_mae_x_m"] = float(np.mean(np.abs(e[:, 0])))
        out["track_mae_y_m"] = float(np.mean(np.abs(e[:, 1])))
        out["track_rmse_m"] = float(np.sqrt(np.mean(np.sum(e**2, axis=1))))
        d = np.hypot(e[:, 0], e[:, 1])
        out["track_ok_fraction"] = float(np.mean(d < TRACK_OK_M))
        out["track_end_ok"] = bool(d[-1] < TRACK_OK_M)
    return out


BESIDE_DEG = 40.0
"""Degrees off the robot's heading from which a person is beside it (:func:`loss_moment`)."""


def loss_moment(result: RunResult, reach: float) -> Optional[Dict[str, Any]]:
    """Where the person was when the track left them for good, or None.

    The *loss cycle* is the first from which every cycle's track lies
    farther than :data:`TRACK_OK_M` from the true person (a cycle without
    a track counts as off them).  Needs the simulator's truth.

    Parameters
    ----------
    result : RunResult
    reach : float
        The sonar's range (m): a person farther from the robot is out of
        its reach.

    Returns
    -------
    dict or None
        ``cycle``, ``time_s``; ``range_m`` and ``bearing_deg``, the person
        from the robot's true pose at that cycle's record (the end of its
        second sweep, before its move); ``fixes``, the sources of
        the fixes fused in it; ``where``: ``"beyond reach"`` (farther than
        ``reach``), ``"beside"`` (at least :data:`BESIDE_DEG` off the
        heading) or ``"ahead"``.  None when the last cycle's track is on
        the person, or no cycle has the truth.
    """
    cyc = [c for c in result.cycles if c.person_truth is not None]
    if not cyc:
        return None
    off = [x is None or float(np.hypot(*x)) >= TRACK_OK_M for x in map(_track_error, cyc)]
    if not off[-1]:
        return None
    k = len(off)
    while k > 0 and off[k - 1]:
        k -= 1
    c = cyc[k]
    pose = c.pose if c.pose_truth is None else c.pose_truth
    rel = to_robot(pose, cast(List[float], c.person_truth))
    rng, bearing = float(np.hypot(*rel)), float(np.degrees(np.arctan2(rel[1], rel[0])))
    where = "beyond reach" if rng > reach else "beside" if abs(bearing) >= BESIDE_DEG else "ahead"
    return {
        "cycle": c.cycle,
        "time_s": float(c.time),
        "range_m": rng,
        "bearing_deg": bearing,
        "fixes": list(c.fix_sources),
        "where": where,
    }


def _track_error(c: CycleRecord) -> Optional[np.ndarray]:
    """Track minus true person (2,), in the true world frame; None without either."""
    if not c.track or not c.person_truth:
        return None
    return np.subtract(_believed(c), c.person_truth)


def _believed(c: CycleRecord) -> List[float]:
    """Where the track puts the person, in the true world frame.

    The track is kept in the loop's frame (its pose); where that pose is
    dead reckoning off the true one, the person is where the track puts
    them relative to the robot, from the robot's true pose.
    """
    track = cast(List[float], c.track)  # only cycles with a track are asked
    if c.pose_truth is None or list(c.pose_truth) == list(c.pose):
        return track
    return to_world(c.pose_truth, to_robot(c.pose, track)).tolist()


def _densify(path: np.ndarray, step: float) -> np.ndarray:
    pts = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        pts.extend(a + (b - a) * (np.arange(1, n + 1)[:, None] / n))
    return np.array(pts)


def print_summary(summary: Dict[str, Any], out: Optional[TextIO] = None) -> None:
    """The summary as a small table (units in the names), on ``out`` (stdout)."""
    out = sys.stdout if out is None else out
    print("summary", file=out)
    for k, v in summary.items():
        print(f"  {k:<24} {v:.4f}" if isinstance(v, float) else f"  {k:<24} {v}", file=out)
