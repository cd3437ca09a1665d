"""Moving things: paths with pauses, a walking person's two legs, a cat.

The person's gait is kinematic and driven by the distance walked, so a
pausing person's legs stand still.  With body progress ``s`` along the
path, stride ``lam = 2 * step_length`` and stance fraction ``beta``, each
foot's stride phase is ``u = s / lam (+ 1/2 for the right leg) mod 1``.
Relative to the body a stance foot slides back from ``+a`` to ``-a``
(``a = beta * step_length``) while the body passes over it, and a swing foot
moves forward from ``-a`` to ``+a`` (cosine easing) while the body covers
the remaining ``(1 - beta) * lam``; both feet are down around the
step-length straddle.  The swinging leg passes close to the stance one
(``swing_half_width`` instead of ``hip_half_width``).  Seen from a robot
behind the person this gives, over a stride: legs together as the swing
leg passes (TLT), a short offset (SJM), the full straddle (FWS); at each
waypoint the person stops and sets both feet side by side (TLA) for the
pause, easing in and out of that stance over ``GaitConfig.stance_ease_s``.

Poses are labelled from the geometry as seen from the sensor, with the
paper's EFBLR limits (Fig. 3): see :func:`leg_pose`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from hll.config import GaitConfig
from hll.sim.world import PAUSE_MAX_S, SPEED_RANGE, ActorSpec

POSES = ("TLA", "SJM", "FWS", "TLT", "other")


def _round_corners(w: np.ndarray, loop: bool, radius: float) -> Tuple[np.ndarray, np.ndarray]:
    """Polyline with corners replaced by quadratic Bezier arcs, and each waypoint's vertex index.

    A loop starts (and ends) half-way along its first segment, so that
    every waypoint, the first included, is a rounded corner.
    """
    if loop:
        mid = (w[0] + w[1]) / 2
        w = np.vstack((mid, w[1:], w[:1], mid))
        corners = range(1, len(w) - 1)
    else:
        corners = range(1, len(w) - 1)
    out = [w[0]]
    marks = [] if loop else [0]
    for i in corners:
        p, a, b = w[i], w[i - 1], w[i + 1]
        la, lb = float(np.linalg.norm(p - a)), float(np.linalg.norm(b - p))
        c = min(radius, la / 3, lb / 3)
        if c <= 1e-9:
            out.append(p)
            marks.append(len(out) - 1)
            continue
        p0 = p + (a - p) / la * c
        p2 = p + (b - p) / lb * c
        t = np.linspace(0.0, 1.0, 9)[:, None]
        arc = (1 - t) ** 2 * p0 + 2 * (1 - t) * t * p + t**2 * p2
        out.extend(arc)
        marks.append(len(out) - 5)
    out.append(w[-1])
    if not loop:
        marks.append(len(out) - 1)
    pts = np.asarray(out)
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = np.hypot(*(pts[1:] - pts[:-1]).T) > 1e-12
    idx = np.cumsum(keep) - 1
    marks_arr = idx[np.asarray(marks)]
    if loop:  # the first waypoint's corner is last on the polyline: list it first
        marks_arr = np.roll(marks_arr, 1)
    return pts[keep], marks_arr


class Path:
    """A walking path: rounded polyline, arc-length parameterised, with a timetable.

    Parameters
    ----------
    waypoints : array_like (M, 2)
        Path in the world frame (m).
    speed : float
        Walking speed (m/s).
    pause_s : float
        Standing time at each waypoint (s), the start included.
    loop : bool
        Close the path and go round forever (else stop at the end).
    phase : float
        Distance (m) already walked at time 0.
    jitter : float
        Relative pace variation in [0, 1): the actor's clock runs at
        ``1 + 0.6 j cos(w1 t + p1) + 0.4 j cos(w2 t + p2)`` times real time
        (periods 11.3 s and 4.7 s, phases from ``rng``), so speed and pause
        lengths vary by up to ±j and a gait is not sampled at one phase by
        regular sweeps.
    rng : numpy Generator, optional
        Draws the jitter's phases (zero phases without one).
    corner_radius : float
        Corners are cut this far (m) from each waypoint by a smooth arc.
    ease_s : float
        Time (s) to ease into and out of the standing stance of a pause.
    """

    def __init__(
        self,
        waypoints,
        speed: float,
        pause_s: float,
        loop: bool = True,
        phase: float = 0.0,
        jitter: float = 0.0,
        rng: Optional[np.random.Generator] = None,
        corner_radius: float = 0.25,
        ease_s: float = 0.6,
    ) -> None:
        if not (corner_radius >= 0 and ease_s > 0):
            raise ValueError("corner_radius must be >= 0 and ease_s > 0")
        self.ease_s = float(ease_s)
        if not 0.0 <= jitter < 1.0:
            raise ValueError(f"jitter must be in [0, 1), got {jitter!r}")
        ph = rng.uniform(0.0, 2 * np.pi, 2) if rng is not None else np.zeros(2)
        w1, w2 = 2 * np.pi / 11.3, 2 * np.pi / 4.7
        self._warp = (0.6 * jitter, w1, float(ph[0]), 0.4 * jitter, w2, float(ph[1]))
        w = np.asarray(waypoints, dtype=float).reshape(-1, 2)
        if len(w) < 2 or not np.all(np.isfinite(w)):
            raise ValueError("a path needs at least two finite waypoints")
        if not SPEED_RANGE[0] <= speed <= SPEED_RANGE[1]:
            raise ValueError(
                f"speed must be in [{SPEED_RANGE[0]}, {SPEED_RANGE[1]}] m/s, got {speed!r}"
            )
        if not 0 <= pause_s <= PAUSE_MAX_S:
            raise ValueError(f"pause_s must be in [0, {PAUSE_MAX_S:g}] s, got {pause_s!r}")
        self.loop = bool(loop)
        self.speed = float(speed)
        self.pause_s = float(pause_s)
        self.points, marks = _round_corners(w, self.loop, float(corner_radius))
        if len(self.points) < 2:
            raise ValueError("a path needs two distinct waypoints")
        seg = np.hypot(*(self.points[1:] - self.points[:-1]).T)
        self.cum = np.concatenate(([0.0], np.cumsum(seg)))
        self.length = float(self.cum[-1])
        self._tan = (self.points[1:] - self.points[:-1]) / seg[:, None]
        stops = self.cum[marks]  # arc lengths of the pauses, first waypoint first
        # timetable of one lap from s = 0: walk to each stop, pause there
        tk, sk = [0.0], [0.0]
        for q in np.sort(stops):
            if q > sk[-1]:
                tk.append(tk[-1] + (q - sk[-1]) / self.speed)
                sk.append(q)
            tk.append(tk[-1] + self.pause_s)
            sk.append(q)
        if self.length > sk[-1]:
            tk.append(tk[-1] + (self.length - sk[-1]) / self.speed)
            sk.append(self.length)
        self._tk, self._sk = np.asarray(tk), np.asarray(sk)
        self.lap_time = float(self._tk[-1])
        self._pause_start = self._tk[:-1][np.diff(self._sk) == 0]
        # time 0: at the first waypoint (start of its pause), plus ``phase`` metres
        start = self._time_at(float(stops[0]))
        if phase > 0:
            start = self._time_at(min(float(stops[0]) + float(phase), self.length))
        self.t0 = start

    def _time_at(self, s: float) -> float:
        """First time of the lap at which distance ``s`` is reached."""
        i = int(np.searchsorted(self._sk, s, side="left"))
        if i == 0:
            return 0.0
        if i >= len(self._sk):
            return self.lap_time
        s0, s1, t0, t1 = self._sk[i - 1], self._sk[i], self._tk[i - 1], self._tk[i]
        return float(t1 if s1 == s0 else t0 + (s - s0) / (s1 - s0) * (t1 - t0))

    def clock(self, t) -> np.ndarray:
        """The actor's own (jittered, monotone) clock at real time(s) ``t``, plus its start."""
        t = np.asarray(t, dtype=float)
        a1, w1, p1, a2, w2, p2 = self._warp
        if a1 or a2:
            t = (
                t
                + a1 / w1 * (np.sin(w1 * t + p1) - math.sin(p1))
                + a2 / w2 * (np.sin(w2 * t + p2) - math.sin(p2))
            )
        return t + self.t0

    def progress(self, t) -> np.ndarray:
        """Cumulative distance walked at time(s) ``t`` (m); grows lap after lap on a loop."""
        t = self.clock(t)
        if self.loop:
            lap, tt = np.divmod(t, self.lap_time)
            return lap * self.length + np.interp(tt, self._tk, self._sk)
        return np.interp(t, self._tk, self._sk)

    def standing(self, t) -> np.ndarray:
        """Blend weight in [0, 1] of the side-by-side standing stance at time(s) ``t``."""
        t = self.clock(t)
        starts = self._pause_start
        if starts.size == 0 or self.pause_s <= 0:
            return np.zeros(np.shape(t))
        tt = np.mod(t, self.lap_time) if self.loop else t
        k = np.searchsorted(starts, tt, side="right") - 1
        into = tt - starts[np.clip(k, 0, None)]
        inside = (k >= 0) & (into <= self.pause_s)
        edge = np.minimum(into, self.pause_s - into)
        if not self.loop:  # stopped for good at the end: no easing out
            last = k == starts.size - 1
            inside |= last
            edge = np.where(last, into, edge)
        x = np.clip(edge / min(self.ease_s, self.pause_s / 2), 0.0, 1.0)
        return np.where(inside, x * x * (3 - 2 * x), 0.0)

    def at(self, s) -> Tuple[np.ndarray, np.ndarray]:
        """Positions (..., 2) and unit tangents (..., 2) at cumulative distance(s) ``s``.

        On an open path, distances before the start or past the end are
        extrapolated along the first or last segment (a foot ahead of a
        person who stopped at the end).
        """
        s = np.asarray(s, dtype=float)
        if self.loop:
            s = np.mod(s, self.length)
        i = np.clip(np.searchsorted(self.cum, s, side="right") - 1, 0, len(self._tan) - 1)
        tan = self._tan[i]
        pos = self.points[i] + (s - self.cum[i])[..., None] * tan
        return pos, tan


def leg_poses(legs, radii) -> np.ndarray:
    """The paper's leg pose (Fig. 3) of leg pairs seen from the sensor at the origin.

    Parameters
    ----------
    legs : array_like (..., 2, 2)
        Leg-pair centres (m) in the sensor frame.
    radii : array_like (2,)
        Leg radii (m).

    Returns
    -------
    ndarray of str (...)
        With ``dd`` the difference of the legs' nearest ranges and ``gap``
        the free space between them across the line of sight:
        ``"SJM"`` for 10 <= dd <= 20 cm (one leg a short step ahead),
        ``"FWS"`` for 20 < dd <= 40 cm (straddle), and for dd < 10 cm
        ``"TLT"`` (together) if gap < 7 cm and the pair is at most 40 cm
        wide, ``"TLA"`` (apart) if 7 <= gap <= 17 cm; else ``"other"``.
        These are the paper's limits on stp(J), stp(F), sin and tog.
    """
    c = np.asarray(legs, dtype=float)
    r = np.asarray(radii, dtype=float).reshape(-1) * np.ones(2)
    rng = np.hypot(c[..., 0], c[..., 1]) - r
    dd = np.abs(rng[..., 0] - rng[..., 1])
    mid = c.mean(axis=-2)
    nm = np.hypot(mid[..., 0], mid[..., 1])
    safe = np.where(nm > 0, nm, 1.0)
    ex, ey = np.where(nm > 0, mid[..., 0] / safe, 1.0), np.where(nm > 0, mid[..., 1] / safe, 0.0)
    lat = -ey[..., None] * c[..., 0] + ex[..., None] * c[..., 1]
    sep = np.abs(lat[..., 0] - lat[..., 1])
    gap = sep - r[0] - r[1]
    tog = sep + r[0] + r[1]
    return np.select(
        [
            (dd >= 0.10) & (dd <= 0.20),
            (dd > 0.20) & (dd <= 0.40),
            (dd < 0.10) & (gap < 0.07) & (tog <= 0.40),
            (dd < 0.10) & (gap >= 0.07) & (gap <= 0.17),
        ],
        ["SJM", "FWS", "TLT", "TLA"],
        "other",
    )


def leg_pose(legs, radii) -> str:
    """:func:`leg_poses` of one pair (2, 2)."""
    return str(leg_poses(np.asarray(legs, dtype=float).reshape(2, 2), radii))


@dataclass
class Walker:
    """A walking person: two legs (vertical cylinders) following a :class:`Path`.

    Parameters
    ----------
    path : Path
    gait : GaitConfig
    leg_radius : float, optional
        Overrides ``gait.leg_radius``.
    """

    path: Path
    gait: GaitConfig
    leg_radius: Optional[float] = None

    def __post_init__(self) -> None:
        r = self.gait.leg_radius if self.leg_radius is None else float(self.leg_radius)
        if not 0.05 <= r <= 0.10:
            raise ValueError(f"leg radius must be 0.05-0.10 m (legs 10-20 cm wide), got {r!r}")
        self.leg_radius = r
        g = self.gait
        if not (0.5 < g.stance_fraction < 1.0) or g.step_length <= 0:
            raise ValueError("gait: stance_fraction must be in (0.5, 1) and step_length > 0")

    @classmethod
    def from_spec(
        cls, spec: ActorSpec, gait: GaitConfig, rng: Optional[np.random.Generator] = None
    ) -> Walker:
        """A walker on ``spec``'s path, with the gait's defaults where the spec gives none.

        ``rng`` draws the phases of the pace jitter (``gait.pace_jitter``).
        """
        path = Path(
            spec.waypoints,
            gait.speed if spec.speed is None else spec.speed,
            gait.pause_s if spec.pause_s is None else spec.pause_s,
            spec.loop,
            spec.phase,
            gait.pace_jitter,
            rng,
            gait.corner_radius,
            gait.stance_ease_s,
        )
        return cls(path, gait, spec.radius)

    def legs(self, t) -> np.ndarray:
        """Leg centres (..., 2, 2) in the world frame at time(s) ``t``: [left, right]."""
        g = self.gait
        s = self.path.progress(t)
        lam = 2.0 * g.step_length
        d = 1.0 - g.stance_fraction
        a = g.stance_fraction * g.step_length
        out = []
        for side, offset in ((1.0, 0.0), (-1.0, 0.5)):
            u = np.mod(s / lam + offset, 1.0)
            swing = u < d
            us = np.where(swing, u / d, 0.0)
            rel = np.where(
                swing,
                -a + 2 * a * (1 - np.cos(np.pi * us)) / 2,
                a - (u - d) / (1 - d) * 2 * a,
            )
            half = np.where(
                swing,
                g.hip_half_width - (g.hip_half_width - g.swing_half_width) * np.sin(np.pi * us),
                g.hip_half_width,
            )
            pos, tan = self.path.at(s + rel)
            normal = np.stack((-tan[..., 1], tan[..., 0]), axis=-1)
            foot = pos + side * half[..., None] * normal
            # standing: feet side by side at the body
            bpos, btan = self.path.at(s)
            bnorm = np.stack((-btan[..., 1], btan[..., 0]), axis=-1)
            stand = bpos + side * g.hip_half_width * bnorm
            w = self.path.standing(t)[..., None]
            out.append((1 - w) * foot + w * stand)
        return np.stack(out, axis=-2)

    def pose(self, t) -> np.ndarray:
        """Body pose(s) (..., 3): x, y (m) and heading (rad) in the world frame."""
        pos, tan = self.path.at(self.path.progress(t))
        return np.concatenate((pos, np.arctan2(tan[..., 1:2], tan[..., 0:1])), axis=-1)


@dataclass
class Mover:
    """A single circle (a cat) following a :class:`Path` (no gait)."""

    path: Path
    radius: float = 0.05

    @classmethod
    def from_spec(
        cls, spec: ActorSpec, jitter: float = 0.0, rng: Optional[np.random.Generator] = None
    ) -> Mover:
        """A cat on ``spec``'s path: 0.2 m/s, 1 s pauses, radius 5 cm unless given."""
        path = Path(
            spec.waypoints,
            0.2 if spec.speed is None else spec.speed,
            1.0 if spec.pause_s is None else spec.pause_s,
            spec.loop,
            spec.phase,
            jitter,
            rng,
        )
        return cls(path, 0.05 if spec.radius is None else spec.radius)

    def position(self, t) -> np.ndarray:
        """Centre(s) (..., 2) in the world frame at time(s) ``t``."""
        return self.path.at(self.path.progress(t))[0]
