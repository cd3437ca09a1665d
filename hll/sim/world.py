"""Static worlds for the sonar simulator: walls, boxes, polygons, posts; JSON files.

A world holds reflectors of two kinds, each with a material name (see
``hll.config.DEFAULT_MATERIALS``):

- **segments**: walls, door frames, the faces of boxes and polygons;
- **circles**: vertical cylinders at sonar height, such as table and chair
  legs, posts and pillars.

It may also carry the *actors* of a scene: the robot's start pose, the
target person's path, a cat and a second person (see :class:`ActorSpec`).

World file (JSON, metres and degrees)
-------------------------------------

.. code-block:: json

    {
      "hll_world": 1,
      "name": "my room",
      "materials": [{"name": "tile", "specular": true, "max_incidence_deg": 8,
                     "p_detect": 0.98, "p_multipath": 0.1}],
      "walls":    [{"from": [0, 0], "to": [4, 0], "material": "concrete"}],
      "polygons": [{"points": [[1, 1], [1.4, 1], [1.2, 1.3]], "material": "cardboard",
                    "closed": true}],
      "boxes":    [{"center": [2, 1], "size": [0.6, 0.4], "angle_deg": 30,
                    "material": "steel"}],
      "circles":  [{"center": [3, 2], "radius": 0.02, "material": "wood"}],
      "robot":    {"pose": [0.5, 0.5, 0]},
      "person":   {"waypoints": [[1, 0.5], [3, 0.5]], "speed": 0.1, "loop": true,
                   "pause_s": 2, "leg_radius": 0.06},
      "cat":      {"waypoints": [[2, 2], [2.5, 1]], "speed": 0.2, "radius": 0.05},
      "person2":  {"waypoints": [[3, 3], [1, 3]], "speed": 0.3}
    }

Every key but ``hll_world`` is optional; ``materials`` adds to (or
replaces, by name) the built-in table.  A bad file raises
:class:`WorldFileError` naming the file and the offending key, e.g.
``room.json: walls[2].material: unknown material 'glas' (known: ...)``.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from hll.config import DEFAULT, MaterialConfig, SimConfig

PathLike = Union[str, "os.PathLike[str]"]

WORLD_FORMAT = 1


class WorldFileError(ValueError):
    """A world file that cannot be read; the message names the file and the key."""


SPEED_RANGE = (0.001, 10.0)
"""An actor's walking speed (m/s): a crawl to a sprint."""

PAUSE_MAX_S = 86400.0
"""An actor's longest pause (s) at a waypoint: a day (longer overflows the timetable)."""


@dataclass(frozen=True)
class ActorSpec:
    """A moving thing's path: a person (two legs) or a cat (one circle).

    Attributes
    ----------
    waypoints : tuple of (x, y)
        Path in the world frame (m); at least two points.
    speed : float, optional
        Walking speed (m/s), in [0.001, 10] (slower, a path's timetable
        overflows: 5e-324 m/s made its times infinite); ``None``: the gait
        default (person) or 0.2 m/s (cat).
    loop : bool
        Walk back to the first waypoint and go round again (else stop at
        the last one).
    pause_s : float, optional
        Standing time at each waypoint (s), at most a day (86 400 s);
        ``None``: the gait default.
    radius : float, optional
        Leg radius (person) or body radius (cat), m.
    phase : float
        Start offset along the path (m): where the actor is at time 0.
    """

    waypoints: Tuple[Tuple[float, float], ...]
    speed: Optional[float] = None
    loop: bool = True
    pause_s: Optional[float] = None
    radius: Optional[float] = None
    phase: float = 0.0

    def __post_init__(self) -> None:
        w = tuple((float(p[0]), float(p[1])) for p in self.waypoints)
        if len(w) < 2:
            raise ValueError("a path needs at least two waypoints")
        if not all(math.isfinite(v) for p in w for v in p):
            raise ValueError("waypoints must be finite")
        length = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(w[:-1], w[1:]))
        if not length >= 1e-6:
            raise ValueError("a path needs two distinct waypoints (at least 1 µm of path)")
        object.__setattr__(self, "waypoints", w)
        for name in ("speed", "pause_s", "radius"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if self.pause_s is not None and self.pause_s > PAUSE_MAX_S:
            raise ValueError(
                f"pause_s must be at most a day ({PAUSE_MAX_S:g} s), got {self.pause_s!r}"
            )
        if self.speed is not None and not SPEED_RANGE[0] <= self.speed <= SPEED_RANGE[1]:
            raise ValueError(
                f"speed must be in [{SPEED_RANGE[0]}, {SPEED_RANGE[1]}] m/s, got {self.speed!r}"
            )
        if self.radius is not None and self.radius <= 0:
            raise ValueError(f"radius must be > 0, got {self.radius!r}")


def _box_points(center, size, angle_rad: float) -> np.ndarray:
    w, h = float(size[0]) / 2, float(size[1]) / 2
    corners = np.array([[-w, -h], [w, -h], [w, h], [-w, h]])
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return corners @ np.array([[c, s], [-s, c]]) + np.asarray(center, dtype=float)


@dataclass
class World:
    """Static reflectors plus (optionally) the actors of a scene.

    Build one with :meth:`add_wall`, :meth:`add_box`, :meth:`add_polygon`,
    :meth:`add_circle`, or read it with :meth:`from_json`.

    Attributes
    ----------
    name : str
        A label.
    segments : ndarray (S, 4)
        (x0, y0, x1, y1) per segment (m).
    segment_materials : list of str
    circles : ndarray (K, 3)
        (cx, cy, radius) per circle (m).
    circle_materials : list of str
    robot_pose : tuple (x, y, heading_rad)
        Start pose of the robot.
    person, cat, person2 : ActorSpec, optional
        The target person, and the distractors.
    materials : dict
        Materials defined by this world (override the config's by name).
    """

    name: str = "world"
    segments: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    segment_materials: List[str] = field(default_factory=list)
    circles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    circle_materials: List[str] = field(default_factory=list)
    robot_pose: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    person: Optional[ActorSpec] = None
    cat: Optional[ActorSpec] = None
    person2: Optional[ActorSpec] = None
    materials: Dict[str, MaterialConfig] = field(default_factory=dict)

    # -- building ------------------------------------------------------------

    def _check_material(self, material: str, config: Optional[SimConfig] = None) -> None:
        if material in self.materials:
            return
        (config or DEFAULT.sim).material(material)  # KeyError naming the known ones

    def add_wall(
        self, p0: Sequence[float], p1: Sequence[float], material: str, *, _checked: bool = False
    ) -> World:
        """Add a wall segment from ``p0`` to ``p1`` (m) of a material known to the default config
        or to this world."""
        if not _checked:
            self._check_material(material)
        seg = np.array([[p0[0], p0[1], p1[0], p1[1]]], dtype=float)
        if not np.all(np.isfinite(seg)):
            raise ValueError("wall end points must be finite")
        if seg[0, 0] == seg[0, 2] and seg[0, 1] == seg[0, 3]:
            raise ValueError("a wall needs two distinct end points")
        self.segments = np.vstack((self.segments, seg))
        self.segment_materials.append(material)
        return self

    def add_polygon(
        self, points, material: str, *, closed: bool = True, _checked: bool = False
    ) -> World:
        """Add a polyline (``closed``: a polygon) of faces of one material."""
        p = np.asarray(points, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
            raise ValueError("a polygon needs at least two (x, y) points")
        q = np.vstack((p, p[:1])) if closed and len(p) > 2 else p
        for a, b in zip(q[:-1], q[1:]):
            self.add_wall(a, b, material, _checked=_checked)
        return self

    def add_box(
        self,
        center: Sequence[float],
        size: Sequence[float],
        material: str,
        *,
        angle: float = 0.0,
        _checked: bool = False,
    ) -> World:
        """Add a rectangle ``size`` = (length, width) m at ``center``, turned ``angle`` rad."""
        if len(size) != 2 or not all(math.isfinite(v) and v > 0 for v in size):
            raise ValueError(f"box size must be two positive numbers, got {size!r}")
        return self.add_polygon(
            _box_points(center, size, angle), material, closed=True, _checked=_checked
        )

    def add_circle(
        self, center: Sequence[float], radius: float, material: str, *, _checked: bool = False
    ) -> World:
        """Add a vertical cylinder (post, table or chair leg) of ``radius`` m."""
        if not _checked:
            self._check_material(material)
        c = np.array([[center[0], center[1], radius]], dtype=float)
        if not np.all(np.isfinite(c)) or radius <= 0:
            raise ValueError("a circle needs a finite centre and a radius > 0")
        self.circles = np.vstack((self.circles, c))
        self.circle_materials.append(material)
        return self

    def material_table(self, config: Optional[SimConfig] = None) -> Dict[str, MaterialConfig]:
        """All materials by name: the config's, overridden by this world's."""
        table = {m.name: m for m in (config or DEFAULT.sim).materials}
        table.update(self.materials)
        return table

    def bounds(self) -> Tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of the static reflectors (m)."""
        xs = [self.segments[:, 0], self.segments[:, 2], self.circles[:, 0]]
        ys = [self.segments[:, 1], self.segments[:, 3], self.circles[:, 1]]
        x, y = np.concatenate(xs), np.concatenate(ys)
        if x.size == 0:
            return (-1.0, -1.0, 1.0, 1.0)
        return (float(x.min()), float(y.min()), float(x.max()), float(y.max()))

    def clearance(self, x: float, y: float) -> float:
        """Distance (m) from (x, y) to the nearest static reflector's surface."""
        best = math.inf
        if len(self.segments):
            a, b = self.segments[:, :2], self.segments[:, 2:]
            d = b - a
            len2 = (d**2).sum(1)
            dot = (x - a[:, 0]) * d[:, 0] + (y - a[:, 1]) * d[:, 1]
            t = np.clip(dot / np.where(len2 > 0, len2, 1.0), 0, 1)
            px, py = a[:, 0] + t * d[:, 0], a[:, 1] + t * d[:, 1]
            best = float(np.hypot(px - x, py - y).min())
        if len(self.circles):
            c = self.circles
            best = min(best, float((np.hypot(c[:, 0] - x, c[:, 1] - y) - c[:, 2]).min()))
        return best

    # -- files ---------------------------------------------------------------

    def to_dict(self) -> Dict[str, Any]:
        """The world as a JSON-ready dict (the file format above)."""
        out: Dict[str, Any] = {"hll_world": WORLD_FORMAT, "name": self.name}
        if self.materials:
            out["materials"] = [asdict(m) for m in self.materials.values()]
        out["walls"] = [
            {"from": [float(s[0]), float(s[1])], "to": [float(s[2]), float(s[3])], "material": m}
            for s, m in zip(self.segments, self.segment_materials)
        ]
        out["circles"] = [
            {"center": [float(c[0]), float(c[1])], "radius": float(c[2]), "material": m}
            for c, m in zip(self.circles, self.circle_materials)
        ]
        x, y, th = self.robot_pose
        out["robot"] = {"pose": [float(x), float(y), math.degrees(th)]}
        for key in ("person", "cat", "person2"):
            spec = getattr(self, key)
            if spec is not None:
                d = asdict(spec)
                d["waypoints"] = [list(p) for p in spec.waypoints]
                out[key] = {k: v for k, v in d.items() if v is not None}
        return out

    def to_json(self, path: PathLike) -> None:
        """Write the world file (boxes and polygons are written as their walls)."""
        with open(os.fspath(path), "w", encoding="utf-8") as fh:
            json.dump(self.to_dict(), fh, indent=1)
            fh.write("\n")

    @classmethod
    def from_dict(
        cls, data: Any, *, source: str = "<dict>", config: Optional[SimConfig] = None
    ) -> World:
        """Build a world from the file format's dict; errors name ``source`` and the key."""
        return _Reader(source, config or DEFAULT.sim).world(data)

    @classmethod
    def from_json(cls, path: PathLike, *, config: Optional[SimConfig] = None) -> World:
        """Read a world file (see the module docstring)."""
        name = os.fspath(path)
        try:
            with open(name, encoding="utf-8") as fh:
                data = json.load(fh)
        except (OSError, UnicodeDecodeError) as exc:
            raise WorldFileError(f"{name}: cannot read: {exc}") from exc
        except json.JSONDecodeError as exc:
            raise WorldFileError(f"{name}: not JSON: {exc}") from exc
        return cls.from_dict(data, source=name, config=config)


class _Reader:
    """Validates a world dict key by key; every error names file and key."""

    def __init__(self, source: str, config: SimConfig) -> None:
        self.source = source
        self.config = config

    def fail(self, key: str, msg: str) -> WorldFileError:
        return WorldFileError(f"{self.source}: {key}: {msg}")

    def obj(self, v: Any, key: str, allowed: Sequence[str], required: Sequence[str] = ()) -> dict:
        if not isinstance(v, dict):
            raise self.fail(key, f"expected an object, got {type(v).__name__}")
        for k in v:
            if k not in allowed:
                raise self.fail(f"{key}.{k}", f"unknown key (allowed: {', '.join(allowed)})")
        for k in required:
            if k not in v:
                raise self.fail(f"{key}.{k}", "missing")
        return v

    def num(self, v: Any, key: str, *, positive: bool = False, nonneg: bool = False) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.fail(key, f"expected a finite number, got {v!r}")
        if positive and v <= 0:
            raise self.fail(key, f"must be > 0, got {v!r}")
        if nonneg and v < 0:
            raise self.fail(key, f"must be >= 0, got {v!r}")
        return float(v)

    def point(self, v: Any, key: str, n: int = 2) -> List[float]:
        if not isinstance(v, (list, tuple)) or len(v) != n:
            raise self.fail(key, f"expected a list of {n} numbers, got {v!r}")
        return [self.num(x, f"{key}[{i}]") for i, x in enumerate(v)]

    def points(self, v: Any, key: str, minimum: int) -> List[List[float]]:
        if not isinstance(v, list) or len(v) < minimum:
            raise self.fail(key, f"expected a list of at least {minimum} [x, y] points")
        return [self.point(p, f"{key}[{i}]") for i, p in enumerate(v)]

    def listof(self, data: dict, key: str) -> list:
        v = data.get(key, [])
        if not isinstance(v, list):
            raise self.fail(key, f"expected a list, got {type(v).__name__}")
        return v

    def material(self, v: Any, key: str, table: Dict[str, MaterialConfig]) -> str:
        if not isinstance(v, str):
            raise self.fail(key, f"expected a material name, got {v!r}")
        if v not in table:
            raise self.fail(key, f"unknown material {v!r} (known: {', '.join(sorted(table))})")
        return v

    def actor(self, v: Any, key: str) -> ActorSpec:
        allowed = ("waypoints", "speed", "loop", "pause_s", "radius", "phase")
        d = self.obj(v, key, allowed, ("waypoints",))
        kw: Dict[str, Any] = {"waypoints": self.points(d["waypoints"], f"{key}.waypoints", 2)}
        for k in ("speed", "radius"):
            if k in d:
                kw[k] = self.num(d[k], f"{key}.{k}", positive=True)
        if key != "cat" and not 0.05 <= kw.get("radius", 0.06) <= 0.10:
            raise self.fail(f"{key}.radius", "a leg's radius is 0.05-0.10 m (10-20 cm wide)")
        if "pause_s" in d:
            kw["pause_s"] = self.num(d["pause_s"], f"{key}.pause_s", nonneg=True)
        if "phase" in d:
            kw["phase"] = self.num(d["phase"], f"{key}.phase", nonneg=True)
        if "loop" in d:
            if not isinstance(d["loop"], bool):
                raise self.fail(f"{key}.loop", f"expected true or false, got {d['loop']!r}")
            kw["loop"] = d["loop"]
        try:
            return ActorSpec(**kw)
        except ValueError as exc:
            raise self.fail(key, str(exc)) from None

    def world(self, data: Any) -> World:
        allowed = (
            "hll_world", "name", "materials", "walls", "polygons", "boxes", "circles",
            "robot", "person", "cat", "person2",
        )  # fmt: skip
        data = self.obj(data, "(top level)", allowed, ("hll_world",))
        if data["hll_world"] != WORLD_FORMAT:
            raise self.fail("hll_world", f"unsupported format {data['hll_world']!r}")
        w = World(name=str(data.get("name", os.path.basename(self.source))))
        table = {m.name: m for m in self.config.materials}
        fields = ("name", "specular", "max_incidence_deg", "p_detect", "p_multipath")
        for i, m in enumerate(self.listof(data, "materials")):
            key = f"materials[{i}]"
            d = self.obj(m, key, fields, ("name", "specular", "max_incidence_deg"))
            if not isinstance(d["name"], str) or not isinstance(d["specular"], bool):
                raise self.fail(key, "name must be a string and specular true or false")
            inc = self.num(d["max_incidence_deg"], f"{key}.max_incidence_deg", nonneg=True)
            if inc > 90:
                raise self.fail(f"{key}.max_incidence_deg", f"must be <= 90, got {inc!r}")
            probs = {}
            for k in ("p_detect", "p_multipath"):
                if k in d:
                    p = self.num(d[k], f"{key}.{k}", nonneg=True)
                    if p > 1:
                        raise self.fail(f"{key}.{k}", f"a probability must be <= 1, got {p!r}")
                    probs[k] = p
            mat = MaterialConfig(d["name"], d["specular"], inc, **probs)
            table[mat.name] = mat
            w.materials[mat.name] = mat
        for i, v in enumerate(self.listof(data, "walls")):
            key = f"walls[{i}]"
            d = self.obj(v, key, ("from", "to", "material"), ("from", "to", "material"))
            p0, p1 = self.point(d["from"], f"{key}.from"), self.point(d["to"], f"{key}.to")
            if p0 == p1:
                raise self.fail(key, "a wall needs two distinct end points")
            w.add_wall(
                p0, p1, self.material(d["material"], f"{key}.material", table), _checked=True
            )
        for i, v in enumerate(self.listof(data, "polygons")):
            key = f"polygons[{i}]"
            d = self.obj(v, key, ("points", "material", "closed"), ("points", "material"))
            pts = self.points(d["points"], f"{key}.points", 2)
            closed = d.get("closed", True)
            if not isinstance(closed, bool):
                raise self.fail(f"{key}.closed", f"expected true or false, got {closed!r}")
            q = pts + pts[:1] if closed and len(pts) > 2 else pts
            if any(a == b for a, b in zip(q[:-1], q[1:])):
                raise self.fail(f"{key}.points", "two consecutive points coincide")
            mat_name = self.material(d["material"], f"{key}.material", table)
            w.add_polygon(pts, mat_name, closed=closed, _checked=True)
        for i, v in enumerate(self.listof(data, "boxes")):
            key = f"boxes[{i}]"
            d = self.obj(v, key, ("center", "size", "angle_deg", "material"),
                         ("center", "size", "material"))  # fmt: skip
            c = self.point(d["center"], f"{key}.center")
            sz = self.point(d["size"], f"{key}.size")
            if min(sz) <= 0:
                raise self.fail(f"{key}.size", f"must be positive, got {sz!r}")
            ang = math.radians(self.num(d.get("angle_deg", 0.0), f"{key}.angle_deg"))
            mat_name = self.material(d["material"], f"{key}.material", table)
            w.add_box(c, sz, mat_name, angle=ang, _checked=True)
        for i, v in enumerate(self.listof(data, "circles")):
            key = f"circles[{i}]"
            d = self.obj(v, key, ("center", "radius", "material"), ("center", "radius", "material"))
            c = self.point(d["center"], f"{key}.center")
            r = self.num(d["radius"], f"{key}.radius", positive=True)
            mat_name = self.material(d["material"], f"{key}.material", table)
            w.add_circle(c, r, mat_name, _checked=True)
        if "robot" in data:
            d = self.obj(data["robot"], "robot", ("pose",), ("pose",))
            x, y, hd = self.point(d["pose"], "robot.pose", 3)
            w.robot_pose = (x, y, math.radians(hd))
        for key in ("person", "cat", "person2"):
            if key in data:
                setattr(w, key, self.actor(data[key], key))
        return w


def with_actors(world: World, **kw: Any) -> World:
    """A shallow copy of ``world`` with some actor fields replaced."""
    return replace(world, **kw)
