"""Tracking the person and following them: a Kalman filter and a P controller."""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np

from hll.config import FollowConfig


def to_world(pose, xy) -> np.ndarray:
    """Points (..., 2) from the robot frame of ``pose`` = (x, y, heading) to the world."""
    x, y, th = pose
    c, s = np.cos(th), np.sin(th)
    p = np.asarray(xy, dtype=np.float64)
    return np.stack((x + c * p[..., 0] - s * p[..., 1], y + s * p[..., 0] + c * p[..., 1]), -1)


def to_robot(pose, xy) -> np.ndarray:
    """Points (..., 2) from the world into the robot frame of ``pose``."""
    x, y, th = pose
    c, s = np.cos(th), np.sin(th)
    d = np.asarray(xy, dtype=np.float64) - [x, y]
    return np.stack((c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]), -1)


class PersonTracker:
    """Constant-velocity Kalman filter of the leg pair's position in the world.

    State ``[x, y, vx, vy]``.  Each sweep may bring a position fix of the
    person (:func:`hll.loop.track_scans`), dated by its readings, and
    optionally a velocity from the matched z; the velocity is otherwise
    the filter's, from the fixes.
    """

    def __init__(self, config: FollowConfig = FollowConfig()) -> None:
        self.config = config
        self.x: Optional[np.ndarray] = None
        self.P = np.eye(4)
        self.t: Optional[float] = None
        self.misses = 0

    @property
    def position(self) -> Optional[np.ndarray]:
        """Estimated world position (2,), or None before the first fix."""
        return None if self.x is None else self.x[:2].copy()

    @property
    def position_cov(self) -> Optional[np.ndarray]:
        """Covariance (2, 2) of :attr:`position`."""
        return None if self.x is None else self.P[:2, :2].copy()

    @property
    def lost(self) -> bool:
        """True after ``lost_cycles`` cycles in a row without legs."""
        return self.misses >= self.config.lost_cycles

    def at(self, t: float) -> np.ndarray:
        """Predicted world position (2,) at time ``t`` (constant velocity)."""
        if self.x is None or self.t is None:
            raise ValueError("no track yet")
        return self.x[:2] + self.x[2:] * (t - self.t)

    def gate(self, t: float) -> float:
        """Radius (m) around :meth:`at` ``(t)`` within which legs are this person's.

        Three standard deviations of the predicted position plus one
        measurement, along its worst axis, clipped to ``config.gate``: it
        widens while the person goes unseen and narrows while they are
        tracked, so a look-alike a metre away is not taken for them.
        """
        c = self.config
        if self.x is None or self.t is None:
            return c.gate[1]
        p = self._propagated(t)[1][:2, :2] + np.eye(2) * c.sigma_position**2
        sigma = float(np.sqrt(np.max(np.linalg.eigvalsh(p))))
        return float(np.clip(3.0 * sigma, c.gate[0], c.gate[1]))

    def _propagated(self, t: float) -> Tuple[np.ndarray, np.ndarray]:
        """State and covariance carried to ``t`` by the constant-velocity model."""
        dt = max(0.0, t - self.t)
        f = np.eye(4)
        f[0, 2] = f[1, 3] = dt
        q = self.config.accel_noise**2
        g = np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]]) * q
        qm = np.zeros((4, 4))
        qm[np.ix_([0, 2], [0, 2])] = g
        qm[np.ix_([1, 3], [1, 3])] = g
        return f @ self.x, f @ self.P @ f.T + qm

    def predict(self, t: float) -> None:
        """Propagate the state to time ``t`` (s)."""
        if self.x is None or self.t is None:
            self.t = t
            return
        self.x, self.P = self._propagated(t)
        self.t = t

    def update(self, t: float, position, velocity=None, sigma: Optional[float] = None) -> None:
        """Fuse a world position (2,) and/or a velocity (2,) measured at ``t``.

        ``position`` may be None (a velocity alone, once a track exists);
        ``sigma`` (m) overrides ``config.sigma_position`` for this position.
        """
        c = self.config
        sp = c.sigma_position if sigma is None else float(sigma)
        if position is None and (velocity is None or self.x is None):
            raise ValueError("a first fix needs a position; an update needs something")
        if self.x is None:
            pos = np.asarray(position, dtype=np.float64)
            self.x = np.array([pos[0], pos[1], 0.0, 0.0])
            self.P = np.diag([sp**2] * 2 + [0.5**2] * 2)
            self.t = t
        else:
            self.predict(t)
        zs, hs, rs = [], [], []
        if position is not None:
            zs.append(np.asarray(position, dtype=np.float64))
            hs.append(np.eye(2, 4))
            rs.append(sp**2)
        if velocity is not None:
            zs.append(np.asarray(velocity, dtype=np.float64))
            hs.append(np.eye(2, 4, 2))
            rs.append(c.sigma_velocity**2)
        z = np.concatenate(zs)
        h = np.vstack(hs)
        r = np.diag(np.repeat(rs, 2))
        s = h @ self.P @ h.T + r
        k = np.linalg.solve(s, h @ self.P).T
        self.x = self.x + k @ (z - h @ self.x)
        self.P = (np.eye(4) - k @ h) @ self.P
        self.P = 0.5 * (self.P + self.P.T)
        self.misses = 0

    def miss(self, t: float) -> None:
        """A cycle without legs: predict only."""
        self.predict(t)
        self.misses += 1


def leg_velocity(z, leg_centre, dt: float) -> Optional[np.ndarray]:
    """Velocity (robot frame, m/s) of legs at ``leg_centre`` (current scan) from z.

    z maps current points onto reference ones, so the legs were at
    ``R(phi) c + t`` in the reference scan and are at ``c`` now.
    """
    if dt <= 0 or not np.all(np.isfinite(z)):
        return None
    c, s = np.cos(z[2]), np.sin(z[2])
    before = np.array(
        [c * leg_centre[0] - s * leg_centre[1] + z[0], s * leg_centre[0] + c * leg_centre[1] + z[1]]
    )
    return (np.asarray(leg_centre) - before) / dt


def follow_command(
    target_robot, config: FollowConfig = FollowConfig(), person_now=None
) -> Tuple[float, float]:
    """(v, omega) that keeps ``config.distance`` to a target (robot frame) and faces it.

    Forward speed is proportional to the distance error and scaled down
    while the target is off to the side (turn first); both are clipped to
    the limits.  Never drives backwards faster than ``max_v / 2``.  With
    ``person_now`` (where the person is at the start of the move, robot
    frame), a move of ``move_s`` never brings the robot nearer to that
    spot than ``min_gap``: a person who stops (at a door, a corner) is not
    run into.
    """
    tx, ty = float(target_robot[0]), float(target_robot[1])
    rho, bearing = np.hypot(tx, ty), np.arctan2(ty, tx)
    c = config
    v = c.k_v * (rho - c.distance) * max(0.0, np.cos(bearing))
    if person_now is not None:
        room = float(np.hypot(*np.asarray(person_now, dtype=np.float64)[:2])) - c.min_gap
        v = min(v, max(0.0, room) / c.move_s)
    w = c.k_omega * bearing
    return (
        float(np.clip(v, -0.5 * c.max_v, c.max_v)),
        float(np.clip(w, -c.max_omega, c.max_omega)),
    )
