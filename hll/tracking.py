"""Where the person is: the track, and the fixes that feed it.

:class:`PersonTracker` is a constant-velocity Kalman filter of the leg
pair's world position.  Each scan's extraction (:func:`hll.pipeline.extract_legs`)
gives it at most one fix: before a track exists, EFBLR's target; once
tracked, the leg pattern or leg-like cluster nearest to the prediction
(:func:`track_scans`).  Fixes are placed at the legs' centres
(:func:`leg_position`) and dated by the readings they come from.

A person who stops is still the person: the tracker keeps a static-world
memory (:class:`hll.static_map.StaticMap`, learnt from SCE's static
clusters away from the track), and once the track has walked
(``follow.walk_m``), a static leg-sized cluster in its gate at a place not
known static is a ``"standing"`` fix.  While unseen the gate widens to
``follow.search_gate`` for leg patterns; the track is lost only after
``follow.search_s`` without a fix.

The ``pose`` these functions take is the sonar's (:func:`sensor_pose`), so
"robot frame" here is the frame of the scans; it is the robot's own when
the sonar turns on the rotation centre (``follow.sonar_mount`` (0, 0)).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable, List, Optional, Sequence, Tuple

import numpy as np

from hll.config import Config, FollowConfig
from hll.scan import Scan
from hll.static_map import StaticMap

if TYPE_CHECKING:
    from hll.legs import LegPattern
    from hll.match import Localization
    from hll.pipeline import LegExtraction

Fix = Tuple[float, np.ndarray, str]
"""A fused fix: (time (s), world position (2,), source: ``"legs"``, ``"cluster"``, ...)."""

Candidate = Tuple[float, np.ndarray, np.ndarray, str]
"""A possible fix of one scan: (distance to the prediction (m, handicap included),
position (robot frame), reading indices, source)."""


def to_world(pose, xy) -> np.ndarray:
    """Points (..., 2) from the robot frame of ``pose`` = (x, y, heading) to the world."""
    x, y, th = pose
    c, s = np.cos(th), np.sin(th)
    p = np.asarray(xy, dtype=np.float64)
    return np.stack((x + c * p[..., 0] - s * p[..., 1], y + s * p[..., 0] + c * p[..., 1]), -1)


def sensor_pose(pose, mount):
    """The sonar's pose (x, y, heading) on a robot at ``pose`` with the sonar at ``mount``.

    ``mount`` (m) is the sonar's axis ahead of the robot's rotation centre
    and to its left (``FollowConfig.sonar_mount``); the sonar faces the
    robot's heading.  Scans are in the frame of this pose, moves in the
    robot's.  ``pose`` itself when ``mount`` is (0, 0).
    """
    dx, dy = float(mount[0]), float(mount[1])
    if dx == 0.0 and dy == 0.0:
        return pose
    x, y = to_world(pose, (dx, dy))
    return (float(x), float(y), float(pose[2]))


def to_robot(pose, xy) -> np.ndarray:
    """Points (..., 2) from the world into the robot frame of ``pose``."""
    x, y, th = pose
    c, s = np.cos(th), np.sin(th)
    d = np.asarray(xy, dtype=np.float64) - [x, y]
    return np.stack((c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]), -1)


class PersonTracker:
    """Constant-velocity Kalman filter of the leg pair's position in the world.

    State ``[x, y, vx, vy]``.  Each sweep may bring a position fix of the
    person (:func:`track_scans`), dated by its readings, and
    optionally a velocity from the matched z; the velocity is otherwise
    the filter's, from the fixes.  It also holds the track's history (how
    far it has walked, when it was last seen, its last fix's source) and the
    static-world memory :attr:`static_map`.

    Its arrays are replaced, never written in place, so a shallow copy is
    an independent track sharing the static memory (:mod:`hll.hypotheses`
    branches tracks so).
    """

    def __init__(self, config: FollowConfig = FollowConfig()) -> None:
        self.config = config
        self.x: Optional[np.ndarray] = None
        self.P = np.eye(4)
        self.t: Optional[float] = None
        self.misses = 0
        self.t_seen: Optional[float] = None
        self.t_miss: Optional[float] = None
        self.t_first_miss: Optional[float] = None
        self.origin: Optional[np.ndarray] = None
        self.last_fix: Optional[np.ndarray] = None
        self.walked = 0.0
        self.source: Optional[str] = None
        self.static_map = StaticMap(
            config.static_cell, config.static_cycles, config.static_tolerance
        )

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
        """True after ``lost_cycles`` cycles and ``search_s`` seconds without a fix.

        Never seen at all: ``search_s`` counted from the first cycle without one.
        """
        c = self.config
        if self.misses < c.lost_cycles:
            return False
        since = self.t_seen if self.t_seen is not None else self.t_first_miss
        return (self.t_miss or 0.0) - (since or 0.0) >= c.search_s

    @property
    def is_person(self) -> bool:
        """Whether the track has walked ``walk_m`` from where it started (sticky)."""
        return self.walked >= self.config.walk_m

    @property
    def state(self) -> str:
        """``"none"``, ``"unseen"`` (searching), ``"standing"`` or ``"walking"``."""
        if self.x is None:
            return "none"
        if self.misses:
            return "unseen"
        return "standing" if self.source == "standing" else "walking"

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
        top = c.search_gate if self.misses else c.gate[1]
        return float(np.clip(3.0 * sigma, c.gate[0], max(top, c.gate[1])))

    def _propagated(self, t: float) -> Tuple[np.ndarray, np.ndarray]:
        """State and covariance carried to ``t`` by the constant-velocity model."""
        x, t0 = self.x, self.t
        if x is None or t0 is None:
            raise ValueError("no track yet")
        dt = max(0.0, t - t0)
        f = np.eye(4)
        f[0, 2] = f[1, 3] = dt
        q = self.config.accel_noise**2
        g = np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]]) * q
        qm = np.zeros((4, 4))
        qm[np.ix_([0, 2], [0, 2])] = g
        qm[np.ix_([1, 3], [1, 3])] = g
        return f @ x, f @ self.P @ f.T + qm

    def log_likelihood(self, t: float, position, sigma: Optional[float] = None) -> float:
        """Log density of a world position fix (2,) at ``t`` under the track's prediction.

        The innovation's Gaussian: the predicted position's covariance plus
        the fix's (``sigma``, default ``config.sigma_position``).
        """
        sp = self.config.sigma_position if sigma is None else float(sigma)
        cov = self._propagated(t)[1][:2, :2] + np.eye(2) * sp**2
        d = np.asarray(position, dtype=np.float64) - self.at(t)
        _, logdet = np.linalg.slogdet(cov)
        return float(-0.5 * d @ np.linalg.solve(cov, d) - 0.5 * logdet - np.log(2 * np.pi))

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
        if position is not None:
            self.t_seen = t
            self.last_fix = self.x[:2].copy()
            if self.origin is None:
                self.origin = self.last_fix
            self.walked = max(self.walked, float(np.linalg.norm(self.last_fix - self.origin)))

    def miss(self, t: float) -> None:
        """A cycle without legs: predict only."""
        self.predict(t)
        self.misses += 1
        self.t_miss = t
        if self.t_first_miss is None:  # never seen: the search counts from here
            self.t_first_miss = t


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


def expected_legs(
    tracker: PersonTracker, pose, t: float, config: Config
) -> Tuple[Optional[np.ndarray], float]:
    """``(near, gate)``: where the track puts the legs at ``t``, and how far from there.

    ``near`` is in the robot frame of ``pose``, ``gate`` is
    :meth:`PersonTracker.gate`; without a track: ``(None, follow.gate[0])``.
    """
    if tracker.position is None:
        return None, config.follow.gate[0]
    return to_robot(pose, tracker.at(t)), tracker.gate(t)


def _place(scan: Scan, idx: np.ndarray, config: Config) -> np.ndarray:
    """Where readings ``idx`` put a leg pair's centre (robot frame): see :func:`leg_position`."""
    r, b = scan.ranges[idx], scan.bearings[idx]
    rho = float(np.median(r)) + 0.25 * (config.legs.wid[0] + config.legs.wid[1])
    beta = float(np.arctan2(np.mean(np.sin(b)), np.mean(np.cos(b))))
    return np.array([rho * np.cos(beta), rho * np.sin(beta)])


def leg_position(ex: LegExtraction, config: Config) -> np.ndarray:
    """The target's position (robot frame): the mean of its legs' centres.

    A sonar reading is the *nearest surface* inside the cone, placed on the
    beam axis, so each leg of the pattern (each segment of
    :attr:`hll.legs.LegPattern.segments`) is an arc at the leg's surface:
    its centre lies a leg radius (half the middle of the ``wid`` limits)
    beyond the arc's median range, along the arc's mean bearing.  Averaging
    the legs, rather than all readings, keeps the near leg of a
    two-legs-apart pattern from outweighing the far one.  Leg centres
    further apart than the largest FWS stride plus a leg are not a
    person's: then only one counts, the moving one if SCE moved only one
    (see :func:`pattern_position`).
    """
    if ex.target is None:
        raise ValueError("the extraction found no target")
    return pattern_position(ex.scan, ex.target, config, ex.refined.valid)


def pattern_position(
    scan: Scan,
    pattern: LegPattern,
    config: Config,
    moving: Optional[np.ndarray] = None,
    near=None,
) -> np.ndarray:
    """:func:`leg_position` of any leg pattern found in ``scan``.

    When the two legs' centres are too far apart for a person, one of them
    is something else (a chair leg offered to EFBLR as a stance leg): the
    leg whose readings SCE found moving (``moving``, per reading: the
    extraction's ``refined.valid``) is kept
    when only one is; otherwise the one nearer ``near`` (robot frame), or
    without it the one nearer the sonar.
    """
    centres, moved = [], []
    for a, z in pattern.segments:
        idx = np.arange(a, z + 1)
        idx = idx[scan.valid[idx]]
        if idx.size:
            centres.append(_place(scan, idx, config))
            moved.append(bool(moving is not None and np.any(moving[idx])))
    if not centres:
        return _place(scan, pattern.indices, config)
    apart = config.legs.stp_f[1] + config.legs.wid[0]
    if len(centres) == 2 and np.linalg.norm(centres[1] - centres[0]) > apart:
        # no person's legs are this far apart: the pattern took something
        # else for one leg
        if moved[0] != moved[1]:
            return centres[0] if moved[0] else centres[1]
        ref = np.zeros(2) if near is None else np.asarray(near, dtype=np.float64)
        return min(centres, key=lambda c: float(np.linalg.norm(c - ref)))
    return np.mean(centres, axis=0)


def _stance(ex: LegExtraction, k: int) -> bool:
    return bool(ex.stance.size > k and ex.stance[k])


def cluster_fix(
    ex: LegExtraction, near, gate: float, config: Config
) -> Optional[Tuple[np.ndarray, np.ndarray]]:
    """``(position, indices)``: the person (robot frame) from clusters near the track, or None.

    The fallback when EFBLR recognises no leg pattern in a scan (one leg
    hidden behind the other, a pose between patterns, legs merged into one
    cluster at close range, the stance leg removed by SCE) but the person
    is tracked: the DBSCAN clusters that SCE kept as moving (C_mov), or,
    with ``follow.stance_clusters``, that are static but next to a moving
    one (a stance leg: :func:`hll.clustering.stance_candidates`), no wider
    than a pair of legs seen through the cone (``2 * wid[1]`` plus the
    cone's smear at their range, so a long wall is never taken), placed
    like :func:`leg_position` places a pattern, within ``gate`` of
    ``near``.  The nearest to ``near``, with any other such cluster within
    ``2 * wid[1]`` of it (the other leg), is the fix.  Static clusters
    count only as a stance leg: taken as fixes, chairs and boxes capture
    the track (a standing person's come from :func:`standing_fix`).  A
    stance leg is only the other leg of a moving cluster of the fix (with
    ``follow.stance_alone`` off, the default): a chair leg beside the
    person's swinging leg is "next to a moving one" too, and alone it is
    taken where the person has walked out of the sonar's reach.
    """
    stance = config.follow.stance_clusters

    def keep(k: int) -> bool:
        return bool(ex.moving[k] or (stance and _stance(ex, k)))

    cand = _leg_candidates(ex, near, gate, config, keep)
    if not cand:
        return None
    if config.follow.stance_alone:
        return _grouped(ex.scan, cand, config)
    moving = [c for c in cand if ex.moving[ex.clusters.labels[c[2][0]]]]
    if not moving:
        return None
    return _grouped(ex.scan, cand, config, anchor=min(moving, key=lambda c: c[0]))


def standing_fix(
    ex: LegExtraction,
    near,
    gate: float,
    config: Config,
    known: Callable[[np.ndarray], bool],
    close: bool = True,
) -> Optional[Tuple[np.ndarray, np.ndarray]]:
    """``(position, indices)`` of a person standing near the track, or None.

    A person who stops forms static clusters, and SCE deletes them.  The
    static, leg-sized clusters within ``gate`` of ``near`` (robot frame)
    whose placed centre ``known`` (robot-frame position -> bool;
    :meth:`hll.static_map.StaticMap.known` in the world) does not report as
    known static are searched by EFBLR (still-object limits) and the leg
    pattern nearest to ``near`` is the fix: a box or a wall end unseen
    before is not a pair of legs.  With ``follow.standing_pattern`` off,
    or, with ``close``, when the candidate nearest to ``near`` is nearer
    the sonar than ``follow.standing_close`` (legs there are one blob in
    the cone), the clusters themselves, grouped and placed like
    :func:`cluster_fix`.
    """
    cand = _leg_candidates(ex, near, gate, config, lambda k: not ex.moving[k], known)
    if not cand:
        return None
    if not config.follow.standing_pattern:
        return _grouped(ex.scan, cand, config)
    nearest = min(cand, key=lambda c: c[0])
    if close and float(np.median(ex.scan.ranges[nearest[2]])) < config.follow.standing_close:
        return _grouped(ex.scan, cand, config)  # legs this near are one blob to EFBLR
    from hll.legs import find_leg_patterns

    scan = ex.scan
    keep = np.zeros(len(scan), dtype=bool)
    for c in cand:
        keep[c[2]] = True
    only = Scan(scan.bearings, np.where(keep, scan.ranges, np.nan), scan.timestamp)
    best = None
    for pat in find_leg_patterns(only, config.legs):
        pos = pattern_position(scan, pat, config, near=near)
        d = float(np.linalg.norm(pos - np.asarray(near, dtype=np.float64)))
        if d <= gate and (best is None or d < best[0]):
            best = (d, pos, pat.indices)
    return None if best is None else (best[1], best[2])


def _leg_candidates(
    ex: LegExtraction,
    near,
    gate: float,
    config: Config,
    keep: Callable[[int], bool],
    reject: Optional[Callable[[np.ndarray], bool]] = None,
) -> List[Tuple[float, np.ndarray, np.ndarray]]:
    """``(distance, place, indices)`` of leg-sized clusters ``keep`` allows within ``gate``."""
    if near is None or ex.clusters.n_clusters == 0:
        return []
    near = np.asarray(near, dtype=np.float64)
    scan, lab = ex.scan, ex.clusters.labels
    wid_max, tan_cone = config.legs.wid[1], np.tan(config.legs.beam_half_angle)
    cand = []
    for k in range(ex.clusters.n_clusters):
        if not keep(k):
            continue
        idx = np.flatnonzero(lab == k)
        r, b = scan.ranges[idx], scan.bearings[idx]
        xy = np.column_stack((r * np.cos(b), r * np.sin(b)))
        width = float(np.max(np.linalg.norm(xy - xy[0], axis=1)))
        if width > 2 * wid_max + 2 * float(np.max(r)) * tan_cone:
            continue
        pos = _place(scan, idx, config)
        d = float(np.linalg.norm(pos - near))
        if d <= gate and not (reject is not None and reject(pos)):
            cand.append((d, pos, idx))
    return cand


def _grouped(scan: Scan, cand, config: Config, anchor=None) -> Tuple[np.ndarray, np.ndarray]:
    """``anchor`` (default: the nearest candidate) and the others within ``2 * wid[1]``, placed."""
    cand = sorted(cand, key=lambda c: c[0])
    at, wid_max = (cand[0] if anchor is None else anchor)[1], config.legs.wid[1]
    idx = np.concatenate([c[2] for c in cand if np.linalg.norm(c[1] - at) <= 2 * wid_max])
    return _place(scan, idx, config), idx


def fix_sigma(scan: Scan, idx: np.ndarray, config: Config) -> float:
    """Standard deviation (m) of a fix from readings ``idx``.

    Near the sonar's 80 cm limit the far leg, and the far side of the near
    one, are cut off: the readings left are the nearest surface only and
    the fix falls short, by 15 cm at 0.9 m in the simulator.  A fix whose
    median range exceeds ``follow.far_range`` gets ``follow.sigma_far``,
    so that it does not drag the track (and its velocity) back.
    """
    f = config.follow
    far = float(np.median(scan.ranges[idx])) > f.far_range
    return f.sigma_far if far else f.sigma_position


def track_scans(
    tracker: PersonTracker,
    pose,
    exs: Sequence[LegExtraction],
    config: Config,
    choose: Optional[Callable[[LegExtraction, Sequence[Candidate]], Optional[Candidate]]] = None,
) -> List[Fix]:
    """Fuse each scan's fix of the person into ``tracker``, in time order.

    A sweep takes seconds and the person walks meanwhile, so each scan
    gives at most one fix, dated by the readings it comes from
    (:meth:`hll.Scan.time_of`).  Before a track exists: EFBLR's target
    (``"legs"``).  Once tracked: whichever of the scan's leg patterns
    (``"legs"``), the clusters near the track (``"cluster"``,
    :func:`cluster_fix`; handicapped by ``follow.cluster_margin``) and, for
    a track that has walked, static clusters at places the static memory
    does not know (``"standing"``, :func:`standing_fix`; handicapped the
    same) lies nearest to where the track predicts the person at that scan,
    within :meth:`PersonTracker.gate` — recognition finds the person,
    proximity keeps them (:func:`fix_candidates`, :func:`nearest`; an
    experiment may ``choose`` otherwise: ``(extraction, candidates) ->
    candidate or None``).  The second scan is gated by the track already
    updated with the first.  Then the scans' static clusters away from the
    track are added to ``tracker.static_map`` (:func:`learn_static`).

    Returns
    -------
    list of (t, world position (2,), source)
        The fixes fused.
    """
    out = []
    for ex in exs:
        fix = scan_fix(tracker, pose, ex, config, choose or nearest)
        if fix is not None:
            out.append(fuse(tracker, pose, ex, fix, config))
    learn_static(tracker, pose, exs, config)
    return out


def fuse(
    tracker: PersonTracker,
    pose,
    ex: LegExtraction,
    fix: Tuple[np.ndarray, np.ndarray, str],
    config: Config,
    sigma: Optional[float] = None,
) -> Fix:
    """Fuse one scan's ``(position (robot frame), indices, source)`` into ``tracker``.

    Dated by its readings, in the world frame, trusted to ``sigma`` (m;
    default :func:`fix_sigma`).
    """
    pos, idx, source = fix
    t, p = ex.scan.time_of(idx), to_world(pose, pos)
    if sigma is None:
        sigma = fix_sigma(ex.scan, idx, config)
    tracker.update(t, p, sigma=sigma)
    tracker.source = source
    return t, p, source


def learn_static(
    tracker: PersonTracker, pose, exs: Sequence[LegExtraction], config: Config
) -> None:
    """Add one cycle's static clusters, away from the person, to ``tracker.static_map``.

    Every reading and the placed centre of each cluster SCE found static
    (stance candidates excluded: they may be the person's stance leg),
    in the world frame, unless the centre lies within
    ``max(follow.static_exclude, gate)`` of where the track puts the person
    at that scan or of its last fix: evidence is never gathered where the
    tracked person is.
    """
    f = config.follow
    pts = []
    for ex in exs:
        scan, lab = ex.scan, ex.clusters.labels
        if ex.clusters.n_clusters == 0:
            continue
        here, radius = [], 0.0
        if tracker.position is not None:
            t_scan = scan.time_of(np.flatnonzero(scan.valid))
            radius = max(f.static_exclude, tracker.gate(t_scan))
            here = [tracker.at(t_scan)] + ([] if tracker.last_fix is None else [tracker.last_fix])
        for k in range(ex.clusters.n_clusters):
            if ex.moving[k] or _stance(ex, k):
                continue
            idx = np.flatnonzero(lab == k)
            centre = to_world(pose, _place(scan, idx, config))
            if any(np.linalg.norm(centre - h) <= radius for h in here):
                continue
            r, b = scan.ranges[idx], scan.bearings[idx]
            xy = to_world(pose, np.column_stack((r * np.cos(b), r * np.sin(b))))
            pts.append(np.vstack((xy, centre)))
    tracker.static_map.add(pts)


def fix_candidates(
    tracker: PersonTracker, pose, ex: LegExtraction, config: Config
) -> List[Candidate]:
    """Every possible fix of the tracked person in one scan, within the track's gate.

    Each leg pattern (``"legs"``), the clusters near the track (``"cluster"``,
    :func:`cluster_fix`) and, for a track that has walked, static clusters
    at places the static memory does not know (``"standing"``,
    :func:`standing_fix`), with their distance to where the track predicts
    the person at the scan's time; clusters and standing fixes carry
    ``follow.cluster_margin`` on top.  Needs a track.
    """
    f = config.follow
    t_scan = ex.scan.time_of(np.flatnonzero(ex.scan.valid))
    near = to_robot(pose, tracker.at(t_scan))
    gate = tracker.gate(t_scan)
    near_gate = min(gate, f.gate[1])  # beyond it (searching), leg patterns only
    cand: List[Candidate] = []
    for pat in ex.patterns:
        pos = pattern_position(ex.scan, pat, config, ex.refined.valid, near)
        cand.append((float(np.linalg.norm(pos - near)), pos, pat.indices, "legs"))
    got = cluster_fix(ex, near, near_gate, config)
    if got is not None:
        pos, idx = got
        d = float(np.linalg.norm(pos - near)) + f.cluster_margin
        cand.append((d, pos, idx, "cluster"))
    if f.standing_fixes and tracker.is_person:
        smap = tracker.static_map

        def known(p: np.ndarray) -> bool:
            return smap.known(to_world(pose, p))

        # the close blob only for a track a leg pattern last fixed: one a bare cluster
        # fix has moved (onto a wall end SCE called moving) is not held there
        close = tracker.source in ("legs", "standing")
        got = standing_fix(ex, near, near_gate, config, known, close)
        if got is not None:
            pos, idx = got
            d = float(np.linalg.norm(pos - near)) + f.cluster_margin
            cand.append((d, pos, idx, "standing"))
    return [c for c in cand if c[0] <= gate]


def nearest(ex: LegExtraction, candidates: Sequence[Candidate]) -> Optional[Candidate]:
    """The loop's choice among :func:`fix_candidates`: the nearest to the prediction."""
    return min(candidates, key=lambda c: c[0]) if candidates else None


def scan_fix(
    tracker: PersonTracker,
    pose,
    ex: LegExtraction,
    config: Config,
    choose: Callable[[LegExtraction, Sequence[Candidate]], Optional[Candidate]] = nearest,
) -> Optional[Tuple[np.ndarray, np.ndarray, str]]:
    """``(position (robot frame), indices, source)`` of one scan's fix, or None."""
    if tracker.position is None:  # no track: EFBLR's choice of target
        if ex.target is None:
            return None
        return leg_position(ex, config), ex.target.indices, "legs"
    got = choose(ex, fix_candidates(tracker, pose, ex, config))
    return None if got is None else got[1:]


def z_velocity(
    loc: Localization, er: LegExtraction, ec: LegExtraction, pose, config: Config
) -> Optional[np.ndarray]:
    """The legs' world velocity from the matched z, or None.

    z maps the current leg points onto the reference ones; applied at the
    current target position over the time between the two fixes.  Under a
    30° cone z's rotation is the weak axis (at 0.6 m every 0.1 rad is 6 cm
    sideways), so the loop uses it only with ``velocity_source="z"``.
    """
    if er.target is None or ec.target is None or loc.status not in ("ok", "not_converged"):
        return None
    dt = ec.scan.time_of(ec.target.indices) - er.scan.time_of(er.target.indices)
    vel = leg_velocity(loc.z, leg_position(ec, config), dt)
    if vel is None or np.hypot(*vel) > config.follow.max_speed:
        return None
    return to_world((0.0, 0.0, pose[2]), vel)
