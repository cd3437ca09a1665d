"""The loop's state as Foxglove well-known messages (needs the ``viz`` extra).

Frames follow REP-103 (x forward, y left, z up, angles counter-clockwise)
and REP-105's naming: ``world`` (where the pose is integrated; on the robot
it is dead-reckoned), ``base_link`` (the robot, at its pose), ``sonar``
(the swept sensor, at ``FollowConfig.sonar_mount`` on the robot: ``base_link
→ sonar`` a translation, the identity by default).  Every function here is pure: a
cycle (:class:`hll.loop.CycleView`) in, ``(topic, message, log_time_ns)``
out, stamped on the platform's clock moved by ``offset`` seconds (the
epoch of the platform's time 0).
"""

from __future__ import annotations

import math
from typing import Any, Iterable, List, Optional, Sequence, Tuple

import numpy as np
from foxglove.messages import (
    ArrowPrimitive,
    Color,
    CylinderPrimitive,
    FrameTransform,
    FrameTransforms,
    KeyValuePair,
    LaserScan,
    LinePrimitive,
    LinePrimitiveLineType,
    Log,
    LogLevel,
    Point3,
    Pose,
    PoseInFrame,
    PosesInFrame,
    Quaternion,
    SceneEntity,
    SceneEntityDeletion,
    SceneEntityDeletionType,
    SceneUpdate,
    SpherePrimitive,
    TextPrimitive,
    Timestamp,
    Vector3,
)

from hll.loop import CycleView
from hll.pipeline import LegExtraction
from hll.scan import Scan

WORLD, BASE, SONAR = "world", "base_link", "sonar"

#: Topic → schema of every channel, in the order they are advertised.
TOPICS = {
    "/sonar/scan": "foxglove.LaserScan",
    "/tf": "foxglove.FrameTransforms",
    "/perception/clusters": "foxglove.SceneUpdate",
    "/perception/legs": "foxglove.SceneUpdate",
    "/tracking": "foxglove.SceneUpdate",
    "/robot/pose": "foxglove.PoseInFrame",
    "/robot/path": "foxglove.PosesInFrame",
    "/person/pose": "foxglove.PoseInFrame",
    "/person/path": "foxglove.PosesInFrame",
    "/person/truth": "foxglove.PosesInFrame",
    "/cmd": "hll.DriveCommand",
    "/log": "foxglove.Log",
}

#: JSON Schema of ``/cmd`` (the drive command; Foxglove has no well-known twist).
COMMAND_SCHEMA = {
    "title": "hll.DriveCommand",
    "type": "object",
    "properties": {
        "timestamp": {
            "type": "object",
            "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}},
        },
        "v": {"type": "number", "description": "forward speed (m/s)"},
        "w": {"type": "number", "description": "turn rate (rad/s, counter-clockwise)"},
        "state": {"type": "string", "description": "the person's state (walking, ...)"},
        "status": {"type": "string", "description": "the match's status"},
    },
}

#: Scale of the track's covariance ellipse: the 95 % region of a 2-D Gaussian.
ELLIPSE_K = math.sqrt(-2.0 * math.log(0.05))

Message = Tuple[str, Any, int]

_MOVING = Color(r=1.0, g=0.45, b=0.0, a=1.0)
_STATIC = Color(r=0.55, g=0.55, b=0.55, a=1.0)
_STANCE = Color(r=0.2, g=0.5, b=1.0, a=1.0)
_NOISE = Color(r=0.3, g=0.3, b=0.3, a=0.6)
_LEGS = Color(r=0.1, g=0.85, b=0.2, a=1.0)
_OTHER = Color(r=0.6, g=0.8, b=0.6, a=0.6)
_TRACK = Color(r=0.9, g=0.1, b=0.6, a=1.0)
_TRACK_FILL = Color(r=0.9, g=0.1, b=0.6, a=0.2)
_GATE = Color(r=1.0, g=0.85, b=0.0, a=0.8)
_CMD = Color(r=0.0, g=0.8, b=1.0, a=1.0)
_WHITE = Color(r=1.0, g=1.0, b=1.0, a=1.0)
_IDENTITY = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)


def nanos(t: float, offset: float) -> int:
    """``t`` (platform s) + ``offset`` (s) as integer nanoseconds, 0 at the earliest."""
    v = (t + offset) * 1e9
    return max(0, int(round(v))) if math.isfinite(v) else 0


def stamp(ns: int) -> Timestamp:
    """A Foxglove timestamp of ``ns`` nanoseconds."""
    return Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)


def yaw(theta: float) -> Quaternion:
    """The rotation by ``theta`` (rad) about +z."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * theta), w=math.cos(0.5 * theta))


def _pose(x: float, y: float, theta: float = 0.0, z: float = 0.0) -> Pose:
    return Pose(position=Vector3(x=float(x), y=float(y), z=z), orientation=yaw(theta))


def scan_grid(scan: Scan) -> Tuple[float, float, np.ndarray]:
    """``(start_angle, end_angle, ranges)`` of a sweep on evenly spaced bearings.

    A ``LaserScan`` holds evenly spaced bearings.  Sweeps are (the servo's
    steps), and their readings pass as they are; should a configured sweep
    not be, each reading goes to the nearest bearing of a grid as fine as
    its closest pair (moving it by at most half that step), NaN between.
    """
    b = np.asarray(scan.bearings, dtype=np.float64)
    r = np.asarray(scan.ranges, dtype=np.float64)
    if b.size == 0:
        return 0.0, 0.0, r
    order = np.argsort(b, kind="stable")
    b, r = b[order], r[order]
    gaps = np.diff(b)
    if b.size > 2 and np.any(gaps > 0):
        step = float(np.min(gaps[gaps > 0]))
        if float(np.max(np.abs(gaps - step))) > 1e-6:
            n = int(round((b[-1] - b[0]) / step)) + 1
            grid = np.full(n, np.nan)
            grid[np.rint((b - b[0]) / step).astype(int)] = r
            return float(b[0]), float(b[0] + step * (n - 1)), grid
    return float(b[0]), float(b[-1]), r


def laser_scan(scan: Scan, ns: int, frame: str = SONAR) -> LaserScan:
    """One sweep as a ``LaserScan`` (:func:`scan_grid`; NaN where no echo came back)."""
    start, end, ranges = scan_grid(scan)
    return LaserScan(
        timestamp=stamp(ns),
        frame_id=frame,
        pose=_pose(0.0, 0.0),
        start_angle=start,
        end_angle=end,
        ranges=ranges.tolist(),
    )


def transforms(
    pose: Sequence[float], ns: int, mount: Sequence[float] = (0.0, 0.0)
) -> FrameTransforms:
    """``world → base_link`` at ``pose`` and ``base_link → sonar`` (``mount``, no rotation)."""
    ts = stamp(ns)
    return FrameTransforms(
        transforms=[
            FrameTransform(
                timestamp=ts,
                parent_frame_id=WORLD,
                child_frame_id=BASE,
                translation=Vector3(x=float(pose[0]), y=float(pose[1]), z=0.0),
                rotation=yaw(float(pose[2])),
            ),
            FrameTransform(
                timestamp=ts,
                parent_frame_id=BASE,
                child_frame_id=SONAR,
                translation=Vector3(x=float(mount[0]), y=float(mount[1]), z=0.0),
                rotation=_IDENTITY,
            ),
        ]
    )


def _clear(ts: Timestamp) -> List[SceneEntityDeletion]:
    return [SceneEntityDeletion(timestamp=ts, type=SceneEntityDeletionType.All)]


def _spheres(xy: np.ndarray, size: float, color: Color) -> List[SpherePrimitive]:
    d = Vector3(x=size, y=size, z=size)
    return [SpherePrimitive(pose=_pose(p[0], p[1]), size=d, color=color) for p in xy]


def _text(x: float, y: float, text: str, color: Color = _WHITE) -> TextPrimitive:
    return TextPrimitive(
        pose=_pose(x, y, z=0.15),
        billboard=True,
        font_size=12.0,
        scale_invariant=True,
        color=color,
        text=text,
    )


def _echo_points(scan: Scan, idx: np.ndarray) -> np.ndarray:
    r, b = scan.ranges[idx], scan.bearings[idx]
    ok = np.isfinite(r)
    return np.column_stack((r[ok] * np.cos(b[ok]), r[ok] * np.sin(b[ok])))


def cluster_entities(ex: LegExtraction, tag: str, ts: Timestamp) -> List[SceneEntity]:
    """Each DBSCAN cluster of one sweep, coloured by SCE's verdict, and the unclustered echoes.

    Orange: moving (kept for EFBLR); grey: static; blue: static but offered
    back as a standing leg.  ``tag`` (``"ref"``/``"cur"``) names the sweep.
    """
    scan, labels = ex.scan, np.asarray(ex.clusters.labels)
    out: List[SceneEntity] = []
    for k in range(ex.clusters.n_clusters):
        moving = bool(ex.moving[k]) if k < len(ex.moving) else False
        stance = bool(ex.stance[k]) if k < len(ex.stance) else False
        verdict = "moving" if moving else ("standing?" if stance else "static")
        color = _MOVING if moving else (_STANCE if stance else _STATIC)
        pts = _echo_points(scan, np.flatnonzero(labels == k))
        cx, cy = (float(v) for v in ex.clusters.centroids[k])
        out.append(
            SceneEntity(
                timestamp=ts,
                frame_id=SONAR,
                id=f"{tag}/cluster/{k}",
                metadata=[
                    KeyValuePair(key="sweep", value=tag),
                    KeyValuePair(key="verdict", value=verdict),
                ],
                spheres=_spheres(pts, 0.04 if tag == "cur" else 0.03, color),
                texts=[_text(cx, cy, f"{tag} {k}: {verdict}", color)] if tag == "cur" else [],
            )
        )
    noise = _echo_points(scan, np.flatnonzero(labels < 0))
    if len(noise):
        out.append(
            SceneEntity(
                timestamp=ts,
                frame_id=SONAR,
                id=f"{tag}/noise",
                metadata=[KeyValuePair(key="sweep", value=tag)],
                spheres=_spheres(noise, 0.02, _NOISE),
            )
        )
    return out


def leg_entities(ex: LegExtraction, tag: str, ts: Timestamp) -> List[SceneEntity]:
    """The target's leg points and centre (with its pattern's name) and the other patterns'."""
    out: List[SceneEntity] = []
    if ex.target is not None:
        c = np.asarray(ex.target.centre, dtype=np.float64)
        spheres = _spheres(np.asarray(ex.points).reshape(-1, 2), 0.05, _LEGS)
        texts = []
        if np.all(np.isfinite(c)):
            spheres += _spheres(c.reshape(1, 2), 0.12, _LEGS)
            texts.append(_text(c[0], c[1], f"{tag} {ex.target.kind}", _LEGS))
        out.append(
            SceneEntity(
                timestamp=ts,
                frame_id=SONAR,
                id=f"{tag}/target",
                metadata=[
                    KeyValuePair(key="sweep", value=tag),
                    KeyValuePair(key="pattern", value=str(ex.target.kind)),
                ],
                spheres=spheres,
                texts=texts,
            )
        )
    others = [
        np.asarray(p.centre, dtype=np.float64)
        for p in ex.patterns
        if p is not ex.target and np.all(np.isfinite(p.centre))
    ]
    if others:
        out.append(
            SceneEntity(
                timestamp=ts,
                frame_id=SONAR,
                id=f"{tag}/patterns",
                metadata=[KeyValuePair(key="sweep", value=tag)],
                spheres=_spheres(np.array(others), 0.08, _OTHER),
            )
        )
    return out


def ellipse(
    centre: Sequence[float], cov: Sequence[Sequence[float]], k: float = ELLIPSE_K, n: int = 48
) -> Optional[Tuple[np.ndarray, float, float, float]]:
    """Outline (n, 2), semi-axes and orientation of ``centre``'s ``k``-sigma covariance ellipse.

    None when ``cov`` is not a finite symmetric 2 x 2 (the first two rows and
    columns of a larger one are taken).
    """
    c = np.asarray(cov, dtype=np.float64)
    if c.ndim != 2 or c.shape[0] < 2 or c.shape[1] < 2:
        return None
    c = c[:2, :2]
    if not np.all(np.isfinite(c)):
        return None
    w, v = np.linalg.eigh(0.5 * (c + c.T))
    a, b = (k * math.sqrt(max(float(x), 0.0)) for x in (w[1], w[0]))
    angle = math.atan2(float(v[1, 1]), float(v[0, 1]))
    t = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    ca, sa = math.cos(angle), math.sin(angle)
    ex, ey = a * np.cos(t), b * np.sin(t)
    pts = np.column_stack((centre[0] + ca * ex - sa * ey, centre[1] + sa * ex + ca * ey))
    return pts, a, b, angle


def _loop(pts: Iterable[Sequence[float]], color: Color, z: float = 0.0) -> LinePrimitive:
    return LinePrimitive(
        type=LinePrimitiveLineType.LineLoop,
        pose=_pose(0.0, 0.0),
        thickness=2.0,
        scale_invariant=True,
        points=[Point3(x=float(p[0]), y=float(p[1]), z=z) for p in pts],
        color=color,
    )


def tracking_entities(view: CycleView, ts: Timestamp) -> List[SceneEntity]:
    """The track with its 95 % covariance ellipse (world), the gate and the command (robot)."""
    rec = view.record
    out: List[SceneEntity] = []
    if rec.track is not None:
        tx, ty = float(rec.track[0]), float(rec.track[1])
        ent: dict = {"spheres": _spheres(np.array([[tx, ty]]), 0.1, _TRACK), "lines": []}
        ent["texts"] = [_text(tx, ty, f"person {rec.person_state}".strip(), _TRACK)]
        ell = None if rec.track_cov is None else ellipse((tx, ty), rec.track_cov)
        cylinders = []
        if ell is not None:
            pts, a, b, angle = ell
            ent["lines"] = [_loop(pts, _TRACK)]
            cylinders = [
                CylinderPrimitive(
                    pose=_pose(tx, ty, angle),
                    size=Vector3(x=2 * a, y=2 * b, z=0.01),
                    bottom_scale=1.0,
                    top_scale=1.0,
                    color=_TRACK_FILL,
                )
            ]
        out.append(
            SceneEntity(
                timestamp=ts,
                frame_id=WORLD,
                id="track",
                metadata=[KeyValuePair(key="state", value=rec.person_state)],
                cylinders=cylinders,
                **ent,
            )
        )
    if rec.near_robot is not None and rec.gate and math.isfinite(rec.gate):
        nx, ny = (float(v) for v in rec.near_robot[:2])
        t = np.linspace(0.0, 2.0 * math.pi, 36, endpoint=False)
        circle = np.column_stack((nx + rec.gate * np.cos(t), ny + rec.gate * np.sin(t)))
        out.append(
            SceneEntity(
                timestamp=ts, frame_id=SONAR, id="gate", lines=[_loop(circle, _GATE)], texts=[]
            )
        )
    v, w = (float(x) for x in rec.command[:2])
    out.append(
        SceneEntity(
            timestamp=ts,
            frame_id=BASE,
            id="command",
            metadata=[
                KeyValuePair(key="v", value=f"{v:+.3f}"),
                KeyValuePair(key="w", value=f"{w:+.3f}"),
            ],
            arrows=[
                ArrowPrimitive(
                    # the way the command turns the robot: along the arc's tangent mid-move
                    pose=_pose(0.0, 0.0, 0.5 * w),
                    shaft_length=max(abs(v), 0.02),
                    shaft_diameter=0.02,
                    head_length=0.05,
                    head_diameter=0.05,
                    color=_CMD,
                )
            ],
            texts=[_text(0.0, -0.15, f"v={v:+.2f} m/s w={w:+.2f} rad/s", _CMD)],
        )
    )
    return out


def _poses(points: Iterable[Sequence[float]]) -> List[Pose]:
    return [_pose(p[0], p[1], p[2] if len(p) > 2 else 0.0) for p in points]


def cycle_messages(
    view: CycleView,
    offset: float,
    robot_path: Sequence[Sequence[float]] = (),
    person_path: Sequence[Sequence[float]] = (),
    truth_path: Sequence[Sequence[float]] = (),
) -> List[Message]:
    """Every message of one cycle, ``(topic, message, log_time_ns)``, in time order.

    The two sweeps and their transforms at each sweep's time; the scene,
    poses, paths and the command at the cycle's time (the current sweep's).
    The paths are what the caller has kept (:class:`hll.viz.publisher.VizPublisher`
    bounds them); empty ones are left out, as are the person's pose without a
    track and the truth off the simulator.
    """
    rec = view.record
    pose = [float(v) for v in rec.pose[:3]]
    out: List[Message] = []
    for scan in (view.ref, view.cur):
        ns = nanos(scan.timestamp, offset)
        out.append(("/tf", transforms(pose, ns, view.mount), ns))
        out.append(("/sonar/scan", laser_scan(scan, ns), ns))
    ns = nanos(rec.time, offset)
    ts = stamp(ns)
    scene = cluster_entities(view.er, "ref", ts) + cluster_entities(view.ec, "cur", ts)
    out.append(("/perception/clusters", SceneUpdate(deletions=_clear(ts), entities=scene), ns))
    legs = leg_entities(view.er, "ref", ts) + leg_entities(view.ec, "cur", ts)
    out.append(("/perception/legs", SceneUpdate(deletions=_clear(ts), entities=legs), ns))
    tracking = tracking_entities(view, ts)
    out.append(("/tracking", SceneUpdate(deletions=_clear(ts), entities=tracking), ns))
    out.append(("/robot/pose", PoseInFrame(timestamp=ts, frame_id=WORLD, pose=_pose(*pose)), ns))
    for topic, path in (
        ("/robot/path", robot_path),
        ("/person/path", person_path),
        ("/person/truth", truth_path),
    ):
        if len(path):
            out.append((topic, PosesInFrame(timestamp=ts, frame_id=WORLD, poses=_poses(path)), ns))
    if rec.track is not None:
        track = _pose(rec.track[0], rec.track[1])
        out.append(("/person/pose", PoseInFrame(timestamp=ts, frame_id=WORLD, pose=track), ns))
    out.append(("/cmd", command(rec, ns), ns))
    return out


def command(rec: Any, ns: int) -> dict:
    """The ``/cmd`` message (:data:`COMMAND_SCHEMA`) of a cycle record."""
    return {
        "timestamp": {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000},
        "v": float(rec.command[0]),
        "w": float(rec.command[1]),
        "state": str(rec.person_state),
        "status": str(rec.status),
    }


def log_message(text: str, ns: int, name: str = "hll.loop", level: Optional[str] = None) -> Log:
    """A line of the loop (or of its status) as a ``Log``.

    ``level`` (``"debug"``, ``"info"``, ``"warning"``) defaults to info for a
    cycle line (starting ``[``) and warning for another line of the loop
    (lost, interrupted, terminated).
    """
    if level is None:
        level = "info" if text.startswith("[") else "warning"
    lv = {"debug": LogLevel.Debug, "info": LogLevel.Info, "warning": LogLevel.Warning}[level]
    return Log(timestamp=stamp(ns), level=lv, message=text, name=name)
