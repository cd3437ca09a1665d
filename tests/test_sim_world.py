"""Worlds: building, JSON files (round trip, errors), built-in environments, fuzzing."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hll.sim import BUILTIN, ActorSpec, Simulator, World, WorldFileError, environment


def small_world() -> World:
    w = World(name="test")
    w.add_wall((0, 0), (3, 0), "concrete")
    w.add_box((1.5, 1.0), (0.4, 0.3), "steel", angle=0.3)
    w.add_polygon([(2, 2), (2.4, 2), (2.2, 2.3)], "cardboard")
    w.add_circle((0.5, 1.5), 0.02, "wood")
    w.robot_pose = (0.5, 0.5, 0.25)
    w.person = ActorSpec(((1, 0.5), (2.5, 0.5)), speed=0.1, loop=False, radius=0.07)
    w.cat = ActorSpec(((0.5, 2.5), (2.5, 2.5)), speed=0.2)
    return w


def test_json_round_trip(tmp_path):
    w = small_world()
    path = tmp_path / "w.json"
    w.to_json(path)
    back = World.from_json(path)
    assert back.name == "test"
    assert np.allclose(back.segments, w.segments) and np.allclose(back.circles, w.circles)
    assert back.segment_materials == w.segment_materials
    assert back.circle_materials == w.circle_materials
    assert np.allclose(back.robot_pose, w.robot_pose)
    assert back.person == w.person and back.cat == w.cat and back.person2 is None


@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_builtin_environment_round_trips_to_identical_sweeps(name, tmp_path):
    path = tmp_path / f"{name}.json"
    environment(name).to_json(path)
    a = Simulator(name, seed=5)
    b = Simulator(str(path), seed=5)
    for _ in range(2):
        sa, sb = a.sweep(), b.sweep()
        assert np.array_equal(sa.ranges, sb.ranges, equal_nan=True)
        assert sa.truth["labels"] == sb.truth["labels"]


def test_environment_aliases_and_unknown_name():
    assert environment("3").name == "concrete_wood"
    assert environment("env4").name == "stone_glass"
    with pytest.raises(ValueError, match="unknown environment 'moon'.*corridor"):
        environment("moon")


def test_materials_of_the_paper_environments():
    mats = {n: set(BUILTIN[n]().segment_materials) | set(BUILTIN[n]().circle_materials)
            for n in BUILTIN}  # fmt: skip
    assert {"concrete", "wood"} <= mats["corridor"]
    assert {"wood", "cardboard"} <= mats["room"]
    assert {"concrete", "wood"} <= mats["concrete_wood"]
    assert {"stone", "glass", "steel"} <= mats["stone_glass"]


def write(tmp_path, data, name="bad.json"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


@pytest.mark.parametrize(
    "data, key",
    [
        ("{not json", "not JSON"),
        ({"walls": []}, "hll_world: missing"),
        ({"hll_world": 2}, "hll_world: unsupported"),
        ({"hll_world": 1, "wals": []}, "wals: unknown key"),
        ({"hll_world": 1, "walls": {}}, "walls: expected a list"),
        ({"hll_world": 1, "walls": [{"from": [0, 0], "to": [1, 0], "material": "glas"}]},
         "walls[0].material: unknown material 'glas'"),
        ({"hll_world": 1, "walls": [{"from": [0, 0], "to": [0, 0], "material": "glass"}]},
         "walls[0]: a wall needs two distinct"),
        ({"hll_world": 1, "walls": [{"from": [0], "to": [1, 0], "material": "glass"}]},
         "walls[0].from: expected a list of 2"),
        ({"hll_world": 1, "circles": [{"center": [0, 0], "radius": -1, "material": "wood"}]},
         "circles[0].radius: must be > 0"),
        ({"hll_world": 1, "circles": [{"center": [0, "a"], "radius": 1, "material": "wood"}]},
         "circles[0].center[1]: expected a finite number"),
        ({"hll_world": 1, "boxes": [{"center": [0, 0], "size": [1, 0], "material": "wood"}]},
         "boxes[0].size: must be positive"),
        ({"hll_world": 1, "person": {"waypoints": [[0, 0]]}}, "person.waypoints: expected a list"),
        ({"hll_world": 1, "person": {"waypoints": [[0, 0], [1, 0]], "speed": 0}},
         "person.speed: must be > 0"),
        # a subnormal speed made the timetable infinite (hypothesis found it; a warning, no error)
        ({"hll_world": 1, "person": {"waypoints": [[0, 0], [1, 0]], "speed": 5e-324}},
         "person: speed must be in [0.001, 10.0] m/s"),
        ({"hll_world": 1, "cat": {"waypoints": [[0, 0], [1, 0]], "speed": 40}},
         "cat: speed must be in [0.001, 10.0] m/s"),
        ({"hll_world": 1, "person": {"waypoints": [[0, 0], [1, 0]], "pause_s": 1e308}},
         "person: pause_s must be at most a day"),
        ({"hll_world": 1, "cat": {"waypoints": [[0, 0], [1, 0]], "loop": "yes"}},
         "cat.loop: expected true or false"),
        ({"hll_world": 1, "robot": {"pose": [0, 0]}}, "robot.pose: expected a list of 3"),
        ({"hll_world": 1, "person": {"waypoints": [[0, 0], [1, 0]], "radius": 0.2}},
         "person.radius: a leg's radius is 0.05-0.10 m"),
        ({"hll_world": 1, "person2": {"waypoints": [[0, 0], [0, 1e-9]]}},
         "person2: a path needs two distinct waypoints"),
        ({"hll_world": 1, "materials": [{"name": "x", "specular": True,
                                         "max_incidence_deg": 5, "p_detect": 2}]},
         "materials[0].p_detect: a probability must be <= 1"),
        ([1, 2], "(top level): expected an object"),
    ],
)  # fmt: skip
def test_malformed_world_files_name_file_and_key(tmp_path, data, key):
    path = write(tmp_path, data)
    with pytest.raises(WorldFileError) as err:
        World.from_json(path)
    assert str(err.value).startswith(str(path))
    assert key in str(err.value)


def test_missing_file_is_a_world_file_error(tmp_path):
    with pytest.raises(WorldFileError, match="cannot read"):
        World.from_json(tmp_path / "nope.json")


def test_custom_material_in_file(tmp_path):
    data = {
        "hll_world": 1,
        "materials": [{"name": "tile", "specular": True, "max_incidence_deg": 8}],
        "walls": [{"from": [0.5, -1], "to": [0.5, 1], "material": "tile"}],
    }
    w = World.from_json(write(tmp_path, data, "tile.json"))
    assert w.material_table()["tile"].specular
    scan = Simulator(w, seed=0).sweep()
    assert scan.valid.any()


def test_clearance():
    w = World().add_wall((0, 0), (2, 0), "wood").add_circle((1, 1), 0.1, "wood")
    assert w.clearance(1.0, 0.3) == pytest.approx(0.3)
    assert w.clearance(1.0, 0.85) == pytest.approx(0.05)


# -- fuzzing ----------------------------------------------------------------------

scalar = st.one_of(
    st.integers(-3, 3), st.floats(-3, 3), st.just(float("nan")), st.text(max_size=3),
    st.booleans(), st.none(),
)  # fmt: skip
KEYS = ["from", "to", "material", "center", "radius", "size", "points", "waypoints", "pose",
        "speed", "loop", "pause_s", "phase", "closed", "angle_deg", "x"]  # fmt: skip
values = st.recursive(
    scalar,
    lambda c: st.lists(c, max_size=4) | st.dictionaries(st.sampled_from(KEYS), c, max_size=4),
    max_leaves=12,
)
top = st.dictionaries(
    st.sampled_from(["hll_world", "walls", "boxes", "polygons", "circles", "robot", "person",
                     "cat", "person2", "materials", "name"]),
    values, max_size=5,
).map(lambda d: {**d, "hll_world": 1} if d.get("hll_world") is None else d)  # fmt: skip


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(top)
def test_fuzzed_world_dicts_raise_only_world_file_errors(data):
    try:
        w = World.from_dict(data, source="fuzz.json")
    except WorldFileError as exc:
        assert str(exc).startswith("fuzz.json: ")
        return
    Simulator(w, seed=0).sweep()  # a world that loads also simulates


pt = st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5))
mats = st.sampled_from(["concrete", "glass", "steel", "wood", "cardboard", "stone", "plaster"])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(st.tuples(pt, pt, mats), max_size=8),
    st.lists(st.tuples(pt, st.floats(0.005, 0.4), mats), max_size=6),
    st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-math.pi, math.pi)),
    st.one_of(st.none(), st.lists(pt, min_size=2, max_size=4)),
)
def test_random_worlds_simulate_within_the_invariants(walls, circles, pose, path):
    w = World(name="random")
    try:
        for a, b, m in walls:
            w.add_wall(a, b, m)
        for c, r, m in circles:
            w.add_circle(c, r, m)
        w.robot_pose = pose
        if path is not None:
            w.person = ActorSpec(tuple(path))
        sim = Simulator(w, seed=1)
    except ValueError:
        return
    scan = sim.sweep()
    r = scan.ranges[scan.valid]
    assert np.all((r >= 0.02) & (r <= 0.80))
    labels = scan.truth["labels"]
    assert [lab is None for lab in labels] == list(~scan.valid)


@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_builtin_paths_keep_clear_of_the_furniture(name):
    from hll.sim import Path

    w = environment(name)
    for key, need in (("person", 0.25), ("person2", 0.25), ("cat", 0.1)):
        spec = getattr(w, key)
        if spec is None:
            continue
        path = Path(spec.waypoints, 0.1, 0.0, spec.loop)
        pos, _ = path.at(np.linspace(0.0, path.length, 300))
        assert min(w.clearance(*p) for p in pos) >= need, key
    x, y, _ = w.robot_pose
    assert w.clearance(x, y) > DEFAULT_ROBOT_RADIUS


DEFAULT_ROBOT_RADIUS = 0.12


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_one_corrupted_field_of_a_valid_file_is_named(data):
    d = json.loads(json.dumps(small_world().to_dict()))
    node, path = d, []
    while isinstance(node, (dict, list)) and node:
        keys = sorted(node) if isinstance(node, dict) else list(range(len(node)))
        k = data.draw(st.sampled_from(keys))
        path.append(k)
        if not isinstance(node[k], (dict, list)) or data.draw(st.booleans()):
            node[k] = data.draw(scalar)
            break
        node = node[k]
    try:
        w = World.from_dict(d, source="mut.json")
    except WorldFileError as exc:
        assert str(exc).startswith("mut.json: ")
        return
    Simulator(w, seed=0).sweep()
