"""Scenario worlds (hll/data/worlds), ``table3 --scenarios``, and the paper's loop (``--paper``)."""

from __future__ import annotations

import json
import math
import os
from dataclasses import fields, replace

import numpy as np
import pytest

from hll import run
from hll.config import (
    DEFAULT,
    FollowConfig,
    paper_config,
    paper_loop,
    with_sweep,
    with_track_sector,
)
from hll.config.core import FOLLOW_BEYOND_PAPER, FOLLOW_KEPT_IN_PAPER_LOOP
from hll.experiments import table3
from hll.recording import cycle_scans, open_recording, read_recording
from hll.sim.actors import Mover, Walker
from hll.sim.world import World, WorldFileError

OURS = ("turn90", "uturn", "crossing", "chairs", "cat")
SHIPPED = table3.shipped_worlds()
GAIT = replace(DEFAULT.sim.gait, pace_jitter=0.0)


def _path(world: World, key: str):
    spec = getattr(world, key)
    if key == "cat":
        return Mover.from_spec(spec).path
    return Walker.from_spec(spec, GAIT).path


def _clearance(world: World, path, n: int = 1500) -> float:
    pts, _ = path.at(np.linspace(0.0, path.length, n))
    return min(world.clearance(*p) for p in pts)


# -- the world files ----------------------------------------------------------------------


def test_the_scenarios_are_shipped_and_packaged():
    assert set(OURS) <= set(SHIPPED)
    for name, path in SHIPPED.items():
        assert os.path.dirname(path) == table3.WORLDS_DIR and path.endswith(f"{name}.json")
    # the project file beside tests/ (the package may be installed elsewhere, as a wheel)
    with open(os.path.join(os.path.dirname(__file__), "..", "pyproject.toml")) as f:
        assert '"data/worlds/*.json"' in f.read()


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_every_shipped_world_loads_and_is_a_sensible_scene(name):
    """Valid file; the robot 0.45 m behind the person facing their way; paths clear of things."""
    with open(SHIPPED[name], encoding="utf-8") as fh:
        data = json.load(fh)
    w = World.from_json(SHIPPED[name])
    assert w.name == data["name"] == name and w.person is not None
    assert len(w.segments) >= 4  # walled in
    for m in [*w.segment_materials, *w.circle_materials]:
        w.material_table()[m]  # a known material
    # the robot: 0.45 m behind the person's start, facing their first leg of path
    (x0, y0), (x1, y1) = w.person.waypoints[:2]
    heading = math.atan2(y1 - y0, x1 - x0)
    rx, ry, rth = w.robot_pose
    assert math.hypot(x0 - rx, y0 - ry) == pytest.approx(0.45, abs=1e-3)
    assert math.atan2(y0 - ry, x0 - rx) == pytest.approx(heading, abs=1e-3)
    assert rth == pytest.approx(heading, abs=1e-6)
    assert w.clearance(rx, ry) > DEFAULT.sim.robot.radius + 0.1
    # every actor's (rounded) path keeps 0.3 m from walls and furniture
    for key in ("person", "person2", "cat"):
        if getattr(w, key) is not None:
            assert _clearance(w, _path(w, key)) >= 0.3 - 1e-3, key
    # and a round trip through the file format keeps the scene
    again = World.from_dict(w.to_dict())
    np.testing.assert_allclose(again.segments, w.segments)
    np.testing.assert_allclose(again.circles.reshape(-1, 3), w.circles.reshape(-1, 3))
    assert again.person == w.person and again.robot_pose == pytest.approx(w.robot_pose)


def _turn_deg(waypoints) -> list:
    w = np.asarray(waypoints)
    d = np.diff(w, axis=0)
    ang = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    return list((np.diff(ang) + 180) % 360 - 180)


def test_each_scenario_has_its_feature():
    w = {k: World.from_json(SHIPPED[k]) for k in OURS}
    # a 90° turn with the inner corner's wall within 0.5 m of the person's path
    assert [abs(a) for a in _turn_deg(w["turn90"].person.waypoints)] == pytest.approx([90])
    assert _clearance(w["turn90"], _path(w["turn90"], "person")) < 0.5
    # a U-turn: two 90° turns the same way, back along the way out
    turns = _turn_deg(w["uturn"].person.waypoints)
    assert sum(turns) == pytest.approx(180) and len(turns) == 2
    # chair and table legs 0.3 m from the path (leg surface to the path's centre line)
    ch = w["chairs"]
    assert len(ch.circles) >= 16
    assert _clearance(ch, _path(ch, "person")) == pytest.approx(0.3, abs=2e-3)
    pts, _ = _path(ch, "person").at(np.linspace(0, _path(ch, "person").length, 1500))
    near = [k for k, (cx, cy, r) in enumerate(ch.circles)
            if np.min(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy)) - r < 0.31]  # fmt: skip
    assert len(near) >= 6  # several pieces of furniture, not one leg
    # a cat that comes within 0.3 m of the person's path
    c = w["cat"]
    person, cat = _path(c, "person"), _path(c, "cat")
    pp, _ = person.at(np.linspace(0, person.length, 800))
    cp, _ = cat.at(np.linspace(0, cat.length, 800))
    gap = np.min(np.hypot(*(pp[:, None, :] - cp[None, :, :]).transpose(2, 0, 1)))
    assert gap < 0.3 and c.cat.radius is not None and 0.04 <= c.cat.radius <= 0.1


def test_the_second_person_crosses_between_the_robot_and_the_target():
    """At walking pace (no jitter), person 2 crosses the target's line 0.1-0.4 m behind them."""
    w = World.from_json(SHIPPED["crossing"])
    target, other = _path(w, "person"), _path(w, "person2")
    t = np.arange(0.0, 160.0, 0.05)
    tp, _ = target.at(target.progress(t))
    op, _ = other.at(other.progress(t))
    y = tp[0, 1]  # the target walks along y = const
    crossing = np.flatnonzero(np.diff(np.sign(op[:, 1] - y)) != 0)
    assert len(crossing) == 2
    for k in crossing:
        behind = tp[k, 0] - op[k, 0]
        assert 0.1 <= behind <= 0.4, (t[k], behind)


def test_scenario_duration_is_the_walk_to_the_end_of_an_open_path():
    w = World.from_json(SHIPPED["turn90"])
    path = _path(w, "person")
    assert not w.person.loop and w.person.pause_s == 0
    d = table3.scenario_duration(SHIPPED["turn90"])
    assert d == pytest.approx(path.length / GAIT.speed, abs=0.2)
    assert table3.scenario_duration("room") == pytest.approx(6.76 * 60)
    assert table3.scenario_duration("nowhere") == table3.DEFAULT_DURATION_S


# -- --scenarios --------------------------------------------------------------------------


def test_resolve_scenarios_names_paths_and_all(tmp_path):
    got = table3.resolve_scenarios(["corridor", "2", "turn90"])
    assert [s.name for s in got] == ["corridor", "room", "turn90"]
    assert got[0].source == "corridor" and got[2].source == SHIPPED["turn90"]
    mine = tmp_path / "my_office.json"
    World.from_json(SHIPPED["chairs"]).to_json(mine)
    (s,) = table3.resolve_scenarios([str(mine)])
    assert s == table3.Scenario("my_office", str(mine))
    every = table3.resolve_scenarios(["all"])
    assert [s.name for s in every] == [*table3.MAPS, *SHIPPED]


def test_resolve_scenarios_rejects_what_it_cannot_run(tmp_path):
    with pytest.raises(ValueError, match=r"unknown scenario 'turn45' \(known: corridor.*turn90"):
        table3.resolve_scenarios(["turn45"])
    with pytest.raises(ValueError, match="no such world file"):
        table3.resolve_scenarios([str(tmp_path / "gone.json")])
    bad = tmp_path / "bad.json"
    bad.write_text('{"hll_world": 1, "walls": [{"from": [0, 0], "to": [1, 0], "material": "x"}]}')
    with pytest.raises(WorldFileError, match=r"bad.json: walls\[0\].material: unknown material"):
        table3.resolve_scenarios([str(bad)])
    twin = tmp_path / "turn90.json"
    World.from_json(SHIPPED["turn90"]).to_json(twin)
    with pytest.raises(ValueError, match="two scenarios are called 'turn90'"):
        table3.resolve_scenarios(["turn90", str(twin)])


def test_table3_cli_rejects_an_unknown_scenario_clearly(tmp_path, capsys):
    assert table3.main(["--scenarios", "turn45", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "unknown scenario 'turn45'" in err and "world JSON file" in err
    assert not (tmp_path / "table3.md").exists()
    assert table3.main(["--paper", "--track-sector", "30", "--out", str(tmp_path)]) == 2
    assert "drop --track-sector" in capsys.readouterr().err


def test_table3_runs_a_scenario_with_both_loops(tmp_path):
    out = table3.run_table3(
        str(tmp_path), envs=["turn90"], cycles=1, duration=8.0, loops=("ours", "paper")
    )
    assert [(s["env"], s["loop"]) for s in out] == [("turn90", "ours"), ("turn90", "paper")]
    assert out[0]["seed"] == out[1]["seed"] and out[0]["world"] == SHIPPED["turn90"]
    assert {s["png"] for s in out} == {"fig9_turn90.png", "fig9_turn90_paper.png"}
    md = (tmp_path / "table3.md").read_text()
    rows = [line for line in md.splitlines() if line.startswith("| turn90 · ")]
    assert len(rows) == 4  # Table III and the run details, one row per loop
    assert "(" not in rows[0]  # no paper figures for a scenario the paper did not run
    assert "**paper**: `hll.config.paper_loop`" in md
    with pytest.raises(ValueError, match="unknown loop"):
        table3.run_table3(str(tmp_path), envs=["turn90"], cycles=1, loops=("theirs",))


# -- the paper's loop ---------------------------------------------------------------------


def test_paper_loop_switches_off_what_goes_beyond_the_paper():
    narrow = with_sweep(with_track_sector(DEFAULT, 30), half_deg=45)
    p = paper_loop(narrow)
    for name, value in FOLLOW_BEYOND_PAPER.items():
        assert getattr(p.follow, name) == value
    assert p.follow.track_sector is None
    assert (p.sim.servo.start_deg, p.sim.servo.stop_deg) == (-90.0, 90.0)
    assert p.sim.servo.step_deg == narrow.sim.servo.step_deg  # the paper gives no step
    assert paper_loop(p) == p
    # on today's defaults: "--track-sector 0" without the memory and the search
    follow = replace(DEFAULT.follow, **FOLLOW_BEYOND_PAPER)
    method = paper_config(with_track_sector(DEFAULT, 0))
    assert paper_loop(DEFAULT) == replace(method, follow=follow) != DEFAULT


def test_every_follow_setting_is_classified_for_the_paper_loop():
    """A new FollowConfig field must say whether it goes beyond the paper (core.py)."""
    names = {f.name for f in fields(FollowConfig)}
    assert not set(FOLLOW_BEYOND_PAPER) & FOLLOW_KEPT_IN_PAPER_LOOP
    assert set(FOLLOW_BEYOND_PAPER) | FOLLOW_KEPT_IN_PAPER_LOOP == names


def _sweep_spans(directory) -> list:
    _, lines = read_recording(str(directory))
    rec = open_recording(str(directory))
    spans = []
    for line in lines:
        for scan in cycle_scans(rec, line)[:2]:
            b = np.degrees(scan.bearings)
            spans.append((float(b.min()), float(b.max())))
    return spans


def _run_json(tmp_path, name, *args):
    rec, js = tmp_path / f"{name}_rec", tmp_path / f"{name}.json"
    argv = ["--sim", "--cycles", "2", "--seed", "1", "--json", str(js), "--record", str(rec)]
    assert run.main([*argv, *args]) == 0
    with open(js, encoding="utf-8") as fh:
        summary = {k: v for k, v in json.load(fh).items() if not k.startswith("t_")}
    return summary, _sweep_spans(rec)


def test_run_paper_sweeps_the_whole_span_and_equals_track_sector_0(tmp_path, capsys):
    paper, spans = _run_json(tmp_path, "paper", "--paper")
    assert "the paper's loop" in capsys.readouterr().out
    assert len(spans) == 4 and all(lo <= -89 and hi >= 89 for lo, hi in spans)
    whole, _ = _run_json(tmp_path, "ts0", "--track-sector", "0")
    # the same robot and track, wall-clock times aside; "ok" differs: the paper's
    # status is the optimizer's convergence, ours the evidence (MatchConfig.status)
    assert {k: v for k, v in paper.items() if k != "ok_cycles"} == {
        k: v for k, v in whole.items() if k != "ok_cycles"
    }
    ours, ours_spans = _run_json(tmp_path, "ours")
    assert any(hi - lo < 170 for lo, hi in ours_spans)  # ours narrows: the check can fail
    assert run.main(["--sim", "--cycles", "1", "--paper", "--sector-deg", "60"]) == 2
    assert "drop --sector-deg" in capsys.readouterr().err


def test_run_env_takes_a_shipped_scenario_by_name(capsys):
    assert run.main(["--sim", "--cycles", "1", "--env", "cat"]) == 0
    assert "environment cat," in capsys.readouterr().out
    assert "docs/worlds.md" in run.build_parser().format_help()
