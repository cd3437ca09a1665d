"""The four built-in environments, modelled on the paper's §VI-A.

1. ``corridor``: a 1.5 m wide, 10 m long corridor with smooth concrete
   walls and wooden doors in door frames (jambs protruding 4 cm) on both
   sides; the person walks down it and back.
2. ``room``: an unstructured 5 x 4 m room (painted plaster walls) with two
   wooden tables, wooden chairs and cardboard boxes; a cat wanders about.
3. ``concrete_wood``: a 6 x 4.5 m space mixing concrete walls, concrete
   pillars and a concrete ledge with wooden wall panels and wooden doors;
   a second person walks across it.
4. ``stone_glass``: a 5 x 4.5 m space with rough stone walls, glass doors
   and a glass partition, steel cabinets, a steel table and steel chairs;
   a cat wanders about.

Coordinates are metres in the world frame.  Every environment gives the
robot's start pose (0.45 m behind the person, facing the direction they
walk) and the actors' paths, clear of the furniture by at least 0.3 m.
"""

from __future__ import annotations

import math
from typing import Callable, Dict, List, Tuple

from hll.sim.world import ActorSpec, World


def _legs_of(world: World, center, size, leg_r: float, material: str, angle: float = 0.0):
    """Four legs of a table or chair of footprint ``size``, inset by 3 cm."""
    w, h = size[0] / 2 - 0.03, size[1] / 2 - 0.03
    c, s = math.cos(angle), math.sin(angle)
    for dx, dy in ((-w, -h), (w, -h), (w, h), (-w, h)):
        world.add_circle(
            (center[0] + c * dx - s * dy, center[1] + s * dx + c * dy), leg_r, material
        )


def _wall_with_doors(
    world: World,
    y: float,
    x0: float,
    x1: float,
    doors: List[Tuple[float, float]],
    wall: str,
    door: str,
    *,
    side: float,
    recess: float = 0.10,
    jamb: Tuple[float, float] = (0.06, 0.04),
):
    """A wall along y = const from x0 to x1 with door openings (centre, width).

    ``side`` is +1 if the wall's far side is +y.  Each door is a panel of
    ``door`` material set ``recess`` m back, with wooden reveals and jambs
    protruding ``jamb[1]`` m into the room.
    """
    x = x0
    for xc, width in sorted(doors):
        a, b = xc - width / 2, xc + width / 2
        world.add_wall((x, y), (a, y), wall)
        yd = y + side * recess
        world.add_wall((a, y), (a, yd), "wood")
        world.add_wall((a, yd), (b, yd), door)
        world.add_wall((b, yd), (b, y), "wood")
        for xj in (a - jamb[0] / 2, b + jamb[0] / 2):
            world.add_box((xj, y - side * jamb[1] / 2), (jamb[0], jamb[1]), "wood")
        x = b
    world.add_wall((x, y), (x1, y), wall)


def corridor() -> World:
    """Environment 1: a corridor with door frames and smooth concrete walls."""
    w = World(name="corridor")
    _wall_with_doors(w, 0.75, -0.3, 10.3, [(2.5, 0.9), (6.5, 0.9)], "concrete", "wood", side=1)
    _wall_with_doors(w, -0.75, -0.3, 10.3, [(4.5, 0.9), (8.5, 0.9)], "concrete", "wood", side=-1)
    w.add_wall((-0.3, -0.75), (-0.3, 0.75), "concrete")
    w.add_wall((10.3, -0.75), (10.3, 0.75), "concrete")
    # down the left half and back along the right one: a U-turn wide enough
    # (0.8 m between the lanes) for a follower to turn with the person
    w.person = ActorSpec(((1.0, 0.35), (9.0, 0.35), (9.6, 0.0), (9.0, -0.4), (1.0, -0.4)))
    w.robot_pose = (0.55, 0.35, 0.0)
    return w


def room() -> World:
    """Environment 2: an unstructured room with tables, chairs and cardboard boxes."""
    w = World(name="room")
    w.add_polygon([(0, 0), (5, 0), (5, 4), (0, 4)], "plaster")
    # two wooden tables, chairs around them
    for center, size in (((1.9, 3.15), (1.2, 0.7)), ((4.3, 0.9), (0.8, 0.8))):
        _legs_of(w, center, size, 0.025, "wood")
    for center, ang in (((1.5, 2.55), 0.0), ((2.35, 2.6), 0.2), ((3.85, 1.75), 1.4)):
        _legs_of(w, center, (0.42, 0.42), 0.015, "wood", ang)
    # cardboard boxes, some against walls, one in the open
    w.add_box((0.35, 0.3), (0.5, 0.4), "cardboard")
    w.add_box((0.3, 3.6), (0.4, 0.45), "cardboard", angle=0.1)
    w.add_box((4.65, 3.55), (0.5, 0.6), "cardboard", angle=-0.15)
    w.add_box((2.6, 1.35), (0.35, 0.3), "cardboard", angle=0.5)
    w.person = ActorSpec(((0.9, 1.0), (2.0, 0.55), (3.3, 0.5), (3.2, 2.2), (1.0, 1.9)))
    w.cat = ActorSpec(((2.2, 1.9), (1.1, 1.5), (0.7, 2.6), (1.0, 2.1)), speed=0.25, pause_s=3.0)
    w.robot_pose = (0.5, 1.2, -0.4)
    return w


def concrete_wood() -> World:
    """Environment 3: concrete walls and structures with wooden walls and doors."""
    w = World(name="concrete_wood")
    _wall_with_doors(w, 0.0, 0.0, 6.0, [(3.0, 0.9)], "concrete", "wood", side=-1)
    w.add_wall((6.0, 0.0), (6.0, 2.0), "concrete")
    w.add_wall((6.0, 2.0), (6.0, 4.5), "wood")  # wooden panelling
    _wall_with_doors(w, 4.5, 0.0, 6.0, [(1.5, 0.9), (4.6, 0.9)], "wood", "wood", side=1)
    w.add_wall((0.0, 4.5), (0.0, 0.0), "concrete")
    for c in ((2.0, 2.2), (4.0, 2.2)):  # concrete pillars
        w.add_box(c, (0.35, 0.35), "concrete")
    w.add_box((5.6, 3.2), (0.8, 0.3), "concrete", angle=math.pi / 2)  # a concrete ledge
    w.add_box((0.25, 3.6), (0.5, 0.9), "wood")  # a wooden cupboard
    w.person = ActorSpec(((0.8, 1.0), (5.0, 1.0), (5.0, 3.4), (3.0, 3.5), (0.9, 3.2)))
    w.person2 = ActorSpec(((3.0, 0.6), (3.0, 4.0)), speed=0.35, pause_s=4.0)
    w.robot_pose = (0.35, 1.0, 0.0)
    return w


def stone_glass() -> World:
    """Environment 4: stone walls, glass doors and steel furniture."""
    w = World(name="stone_glass")
    _wall_with_doors(w, 0.0, 0.0, 5.0, [(2.5, 1.0)], "stone", "glass", side=-1, recess=0.05)
    w.add_wall((5.0, 0.0), (5.0, 4.5), "stone")
    _wall_with_doors(w, 4.5, 0.0, 5.0, [(1.2, 0.9), (3.8, 0.9)], "stone", "glass", side=1)
    w.add_wall((0.0, 4.5), (0.0, 0.0), "stone")
    w.add_wall((2.8, 2.6), (4.2, 2.6), "glass")  # a glass partition
    w.add_box((4.7, 1.0), (0.9, 0.45), "steel", angle=math.pi / 2)  # steel cabinets
    w.add_box((0.3, 2.5), (0.6, 0.45), "steel", angle=math.pi / 2)
    _legs_of(w, (1.6, 3.4), (1.0, 0.6), 0.02, "steel")  # steel table and chairs
    for c in ((1.2, 2.8), (2.0, 2.8)):
        _legs_of(w, c, (0.4, 0.4), 0.012, "steel")
    w.person = ActorSpec(((1.0, 0.8), (3.8, 0.8), (3.8, 2.0), (2.4, 1.9), (1.0, 1.7)))
    w.cat = ActorSpec(((3.5, 3.5), (2.2, 2.3), (4.0, 3.9)), speed=0.2, pause_s=4.0)
    w.robot_pose = (0.55, 0.8, 0.0)
    return w


BUILTIN: Dict[str, Callable[[], World]] = {
    "corridor": corridor,
    "room": room,
    "concrete_wood": concrete_wood,
    "stone_glass": stone_glass,
}

ALIASES = {"1": "corridor", "2": "room", "3": "concrete_wood", "4": "stone_glass"}


def environment(name: str) -> World:
    """A fresh copy of the built-in environment ``name`` (or its number, "1"-"4").

    Raises
    ------
    ValueError
        For an unknown name; the message lists the known ones.
    """
    key = ALIASES.get(str(name).strip().lower().removeprefix("env"), str(name).strip().lower())
    if key not in BUILTIN:
        raise ValueError(f"unknown environment {name!r} (known: {', '.join(BUILTIN)}, or 1-4)")
    return BUILTIN[key]()
