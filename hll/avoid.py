"""Not driving into things: the next move checked against what the sonar saw.

The follower's command (:func:`hll.follow.follow_track`) aims at the person
and knows nothing of the chair leg on the way.  :func:`safe_command`
simulates the move's arc (unicycle kinematics over ``follow.move_s``)
against obstacle points (:func:`obstacle_points`: the pair's readings, in
the robot frame the robot still stands in, and the static memory's known
places nearby) and keeps the command if the robot's footprint stays
``follow.robot_radius + follow.clearance`` from all of them.  Otherwise it
takes, from a small grid of speeds and turn rates (a dynamic window), the
clear arc that ends nearest to where the command would have ended, among
those that keep the person in the sonar's view (``follow.avoid_turn``): it
waits for a second person to pass rather than turn its back on the one it
follows.

A reading is placed on the beam's axis while its echo may come from
anywhere in the 30° cone; a sweep sees an object from every bearing whose
cone holds it, so the placed readings spread over the cone's width around
it, and the true place is among them: avoiding all of them is
conservative.  With ``follow.avoid_desmear`` (off by default) each run of
readings of one range is cut back by the cone's effective half-angle at
both ends (:func:`desmeared`): a chair leg is where the middle of its run
points, not a 30° arc across the gap beside it.
The person's own legs are not obstacles here (``follow.min_gap`` keeps the
robot off them): their cone shadow (:func:`person_shadow`) is left out,
but for what lies within the footprint's clearance (a track gone astray
onto a wall end would otherwise hide the wall the robot scrapes).
Only readings both sweeps of the pair saw count, so one false echo does not
stop the robot.  See docs/tuning.md#followconfig-avoid for what it measured.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Iterable, Optional, Tuple

import numpy as np

from hll.clustering import _within
from hll.config import Config, FollowConfig
from hll.scan import bearing_step
from hll.tracking import sensor_pose, to_robot

if TYPE_CHECKING:
    from hll.scan import Scan
    from hll.tracking import PersonTracker

__all__ = ["arc", "desmeared", "obstacle_points", "person_shadow", "safe_command"]

_STEPS = 12
"""Points per simulated arc (plus its start): 2.5 cm apart at 0.1 m/s over 3 s."""


def obstacle_points(
    scans: Iterable[Scan],
    tracker: Optional[PersonTracker],
    pose,
    config: Config,
    reach: float = 1.5,
) -> np.ndarray:
    """Obstacle points (n, 2) in the robot frame of ``pose``.

    The valid readings of ``scans`` (taken at ``pose``, from the sonar at
    ``follow.sonar_mount`` on the robot) that a reading of
    another of the scans confirms within ``follow.confirm`` (m): a single
    false echo does not stop the robot; with ``follow.avoid_desmear``, only
    those :func:`desmeared` keeps; and, from
    ``tracker.static_map``, the centres of cells known static within
    ``reach`` (m) of the robot; without each scan's person shadow
    (:func:`person_shadow`, where ``tracker`` puts the person at the scan's
    time), except readings within ``follow.robot_radius +
    follow.clearance`` of the rotation centre: the robot does not push
    into what it nearly touches, be it the person or a wall beside a track
    gone astray.
    """
    track = tracker if tracker is not None and tracker.position is not None else None
    sonar = sensor_pose(pose, config.follow.sonar_mount)
    mount = np.asarray(config.follow.sonar_mount, dtype=np.float64)
    touch = config.follow.robot_radius + config.follow.clearance
    pts = []
    for s in scans:
        xy = s.points() + mount  # into the robot's frame (the sonar faces ahead)
        if config.follow.avoid_desmear:
            keep = desmeared(s, config.legs.beam_half_angle, config.cluster.rd_th)
        else:
            keep = np.ones(len(xy), dtype=bool)
        if track is not None and len(xy):
            ok = s.valid
            person = to_robot(sonar, track.at(s.time_of(np.flatnonzero(ok))))
            shade = person_shadow(s.ranges[ok], s.bearings[ok], person, config)
            shade &= np.hypot(xy[:, 0], xy[:, 1]) >= touch  # what it nearly touches, it sees
            keep &= ~shade
        pts.append(xy[keep])
    if len(pts) > 1:
        pts = [
            _confirmed(p, pts[:i] + pts[i + 1 :], config.follow.confirm) for i, p in enumerate(pts)
        ]
    if track is not None:
        local = to_robot(pose, track.static_map.known_points())
        pts.append(local[np.hypot(local[:, 0], local[:, 1]) <= reach])
    return np.vstack(pts) if pts else np.zeros((0, 2))


def desmeared(scan: Scan, half_angle: float, like: float) -> np.ndarray:
    """Which valid readings of ``scan`` (``scan.points()``'s order) are an object, not its smear.

    The sonar reports the nearest echo within its cone on the beam's axis,
    so an object is seen at its range from every bearing within
    ``half_angle`` of it: a run of neighbouring readings whose ranges differ
    by at most ``like`` (m) from one to the next is one object widened by
    ``half_angle`` (rad) at each end.  The run's readings more than
    ``half_angle`` inside both ends are kept; of a run narrower than that,
    the one(s) nearest its middle.  An end at the sweep's first or last
    bearing is not cut (the object may go on beyond the sweep), and a
    bearing without an echo ends a run.

    Parameters
    ----------
    scan : Scan
    half_angle : float
        The cone's effective half-angle (rad): ``legs.beam_half_angle``.
    like : float
        Largest range step (m) within one object's run.

    Returns
    -------
    (n_valid,) bool ndarray
    """
    idx = np.flatnonzero(scan.valid)
    keep = np.zeros(idx.size, dtype=bool)
    if idx.size == 0:
        return keep
    every = np.sort(scan.bearings)
    step = bearing_step(every)
    order = np.argsort(scan.bearings[idx], kind="stable")
    b, r = scan.bearings[idx][order], scan.ranges[idx][order]
    ends = np.flatnonzero((np.abs(np.diff(r)) > like) | (np.diff(b) > 1.5 * step)) + 1
    eps = 1e-9
    for run in np.split(np.arange(b.size), ends):
        lo, hi = b[run[0]], b[run[-1]]
        cut_lo = 0.0 if lo <= every[0] + eps else half_angle
        cut_hi = 0.0 if hi >= every[-1] - eps else half_angle
        inside = (b[run] >= lo + cut_lo - eps) & (b[run] <= hi - cut_hi + eps)
        if not inside.any():
            off = np.abs(b[run] - 0.5 * (lo + hi))
            inside = off <= off.min() + eps
        keep[order[run[inside]]] = True
    return keep


def _confirmed(p: np.ndarray, others, radius: float) -> np.ndarray:
    """The points of ``p`` with a point of ``others`` within ``radius`` (:func:`_within`)."""
    other = np.vstack(others)
    if p.size == 0 or other.size == 0:
        return p[:0]
    return p[_within(p, other, radius)]


def person_shadow(ranges, bearings, person, config: Config) -> np.ndarray:
    """Which readings (``ranges``, ``bearings``) the person at ``person`` may cause.

    ``person`` is in the readings' frame (the sonar's).

    The sonar smears legs over the cone's width at their range: the readings
    no nearer than ``follow.person_clear`` before the person, within the
    cone's half-angle (``legs.beam_half_angle``) plus the angle
    ``person_clear`` subtends there of their bearing.  ``follow.min_gap``
    keeps the robot off the person; what lies behind them is not reached.
    """
    clear = config.follow.person_clear
    rho = float(np.hypot(*person))
    wedge = config.legs.beam_half_angle + np.arcsin(min(1.0, clear / max(rho, 1e-9)))
    off = np.angle(np.exp(1j * (np.asarray(bearings) - np.arctan2(person[1], person[0]))))
    return (np.asarray(ranges) >= rho - clear) & (np.abs(off) <= wedge)


def arc(v, w, duration: float, steps: int = _STEPS) -> np.ndarray:
    """Positions (..., steps + 1, 2) of unicycle moves ``(v, w)`` from the origin, facing +x.

    ``v`` and ``w`` broadcast together; the first point is the start.
    """
    v, w = np.broadcast_arrays(np.asarray(v, dtype=np.float64), np.asarray(w, dtype=np.float64))
    s = np.linspace(0.0, duration, steps + 1)
    th = w[..., None] * s
    straight = np.abs(w[..., None]) < 1e-9
    ws = np.where(straight, 1.0, w[..., None])
    x = np.where(straight, v[..., None] * s, v[..., None] / ws * np.sin(th))
    y = np.where(straight, 0.0, v[..., None] / ws * (1.0 - np.cos(th)))
    return np.stack((x, y), -1)


def _clear(paths: np.ndarray, obstacles: np.ndarray, radius: float) -> np.ndarray:
    """Which ``paths`` (k, m, 2) keep ``radius`` from every obstacle, or go no nearer to it.

    An obstacle already within ``radius`` of the start (the robot stands
    next to it) only forbids getting closer.
    """
    ok = np.ones(paths.shape[0], dtype=bool)
    if obstacles.size == 0:
        return ok
    start = np.hypot(obstacles[:, 0], obstacles[:, 1])
    touching, far = obstacles[start < radius], obstacles[start >= radius]
    moved = paths[:, 1:, :]
    if len(far):
        from scipy.spatial import cKDTree

        d, _ = cKDTree(far).query(moved.reshape(-1, 2), distance_upper_bound=radius)
        ok &= np.all(d.reshape(moved.shape[:2]) >= radius, axis=1)
    if len(touching):
        d = np.linalg.norm(moved[:, :, None, :] - touching[None, None], axis=-1)
        ok &= np.all(d >= start[start < radius] - 1e-3, axis=(1, 2))
    return ok


def safe_command(
    v: float, w: float, obstacles: np.ndarray, config: FollowConfig
) -> Tuple[float, float]:
    """``(v, w)``, or the nearest move to it that keeps the robot off ``obstacles``.

    Parameters
    ----------
    v, w : float
        The follower's command (m/s, rad/s) for a move of ``config.move_s``.
    obstacles : ndarray (n, 2)
        Points in the robot frame (:func:`obstacle_points`).
    config : FollowConfig
        ``robot_radius``, ``clearance``, ``max_v``, ``max_omega``, ``move_s``.

    Returns
    -------
    (float, float)
        The command itself if its arc is clear; else the clear arc of a grid
        of ``v`` in [0, max_v] and ``w`` in [-max_omega, max_omega] whose end
        is nearest to the command's end (ties: the smaller turn), among those
        that end facing within ``avoid_turn`` degrees of the command's final
        heading (waiting, ``v = 0``, among them; a round robot always can);
        with ``avoid_turn`` None, any heading, and if none is clear a turn in
        place, ``(0, w)``.
    """
    c = config
    radius = c.robot_radius + c.clearance
    obstacles = np.asarray(obstacles, dtype=np.float64).reshape(-1, 2)
    if v <= 0.0:  # standing or backing off: nothing ahead to hit
        return float(v), float(w)
    reach = max(v, c.max_v) * c.move_s + radius
    near = obstacles[np.hypot(obstacles[:, 0], obstacles[:, 1]) <= reach]
    if _clear(arc(v, w, c.move_s)[None], near, radius)[0]:
        return float(v), float(w)
    vs = np.linspace(0.0, c.max_v, 8)[1:]
    ws = np.linspace(-c.max_omega, c.max_omega, 17)
    if c.avoid_turn is not None:  # waiting, and the command's own turn, are moves too
        vs = np.concatenate(([0.0], vs))
        ws = np.union1d(ws, np.clip(w, -c.max_omega, c.max_omega))
    gv, gw = (g.ravel() for g in np.meshgrid(vs, ws))
    paths = arc(gv, gw, c.move_s)
    ok = _clear(paths, near, radius)
    if c.avoid_turn is not None:
        ok &= np.abs(gw - w) * c.move_s <= np.radians(c.avoid_turn)
    if not np.any(ok):
        return 0.0, float(w)
    goal = arc(v, w, c.move_s)[-1]
    cost = np.linalg.norm(paths[:, -1] - goal, axis=1) + 1e-3 * np.abs(gw - w)
    k = int(np.argmin(np.where(ok, cost, np.inf)))
    return float(gv[k]), float(gw[k])
