"""Reproduction of paper Table III and Fig. 9: following a person in four maps.

One scenario per environment (Map1-4 ↔ ``corridor``, ``room``,
``concrete_wood``, ``stone_glass``): the full robot loop of ``python -m
hll.run`` (:func:`hll.loop.run_loop` on a :class:`hll.platform.SimPlatform`)
follows the simulated person for the paper's own duration of that map
(Table III: 3.88, 6.76, 6.44 and 3.37 min; the simulated person walks at
the paper's pace, about 0.055 m/s, so the paths come out at the order of
the paper's 11-22 m if the robot keeps up), at most
``config.experiment.table3_cycles`` cycles.  The person's paths loop, so
every world allows those lengths.  A run also ends when the loop loses the
legs for ``follow.lost_cycles`` cycles (``reason = "lost"``): the table then
reports what was travelled until then.

Figures, from :func:`hll.loop.summarize`: the robot's path length and the
time, the MAE in x and y and the RMSE between the robot's positions and
the nearest points of the person's true path (the paper's "points of the
ground truth path and the path of the robot"), and beyond the paper the
tracked person against the true one.  Fig. 9-style maps via
:func:`hll.mapplot.plot_run`.

Beyond the paper's four maps, *scenarios* are world files (``hll/data/worlds/*.json``,
see docs/worlds.md): a 90° turn, a U-turn, a second person crossing, chair and
table legs beside the path, a cat, ... (:func:`shipped_worlds`,
:func:`resolve_scenarios`).  A scenario whose person walks an open path is
followed until the person reaches its end (:func:`scenario_duration`).

Each scenario runs with one or both *loops* (:data:`LOOPS`): ``ours`` (the
config as given) and ``paper`` (:func:`hll.config.paper_loop`: the whole
sweep every time, SCE on the pair alone), on the same seeds, and the report
shows them side by side.

Run ``hll experiment table3 --help``.
"""

from __future__ import annotations

import functools
import glob
import json
import math
import os
import sys
import time
import zlib
from dataclasses import dataclass, replace
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from hll.cli import add_motion_error, add_ping_ms, add_settings
from hll.config import (
    DEFAULT,
    Config,
    paper_loop,
    settings_clash,
    with_motion_error,
    with_settings,
    with_sweep,
    with_track_sector,
)
from hll.experiments import command
from hll.experiments.campaign import execute, progress
from hll.optimize import METHODS
from hll.summary import BESIDE_DEG, loss_moment

PAPER_TABLE3 = {
    "Map1": (13.01, 3.88, 0.0647, 0.0655, 0.0652),
    "Map2": (22.49, 6.76, 0.0681, 0.0662, 0.0673),
    "Map3": (21.11, 6.44, 0.0668, 0.0657, 0.0663),
    "Map4": (11.09, 3.37, 0.0629, 0.0645, 0.0636),
}
"""Paper Table III: path length (m), time (min), MAE x, MAE y, RMSE (m)."""

MAPS = {"corridor": "Map1", "room": "Map2", "concrete_wood": "Map3", "stone_glass": "Map4"}
"""Our environment standing in for each of the paper's maps."""

JSON_NAME, MD_NAME = "table3.json", "table3.md"

WORLDS_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data",
                          "worlds")  # fmt: skip
"""The shipped scenario worlds: ``hll/data/worlds/*.json``."""

LOOPS: Dict[str, Callable[[Config], Config]] = {"ours": lambda c: c, "paper": paper_loop}
"""The loops a scenario can run with: ``ours`` (the config as given) and the paper's."""

ASSOCIATION_NOTES = {
    "config": "",
    "nearest": "the candidate nearest the prediction, no hypotheses",
    "truth": "the candidate nearest the simulator's truth (an experiment)",
    "truth-placed": "the candidate nearest the truth, placed at the truth (an experiment)",
    "truth-placed-one-leg": "the candidate nearest the truth, placed at the truth where its "
    "readings hit one leg alone (an experiment)",
    "oracle": "the true person in every sweep that passes them in range, no detection "
    "(an experiment)",
}
"""What each association means, for the report."""

ASSOCIATIONS = tuple(ASSOCIATION_NOTES)
"""How a scan's fix is chosen among its candidates (:func:`run_scenario`); the last four
are experiments that read the simulator's truth."""

DEFAULT_DURATION_S = 300.0
"""Seconds to follow in a scenario that is not a paper map and whose person loops."""


@dataclass(frozen=True)
class Scenario:
    """A scenario to run: a built-in map or a world file.

    Attributes
    ----------
    name : str
        Its name in the reports: the built-in map's (``corridor``) or the world file's stem
        (``turn90``).
    source : str
        What :class:`hll.sim.Simulator` is given: the built-in name or the file's path.
    """

    name: str
    source: str


def shipped_worlds() -> Dict[str, str]:
    """Stem → path of every shipped world file (``hll/data/worlds/*.json``), sorted by stem."""
    paths = sorted(glob.glob(os.path.join(WORLDS_DIR, "*.json")))
    return {os.path.splitext(os.path.basename(p))[0]: p for p in paths}


def resolve_scenarios(names: Sequence[str]) -> List[Scenario]:
    """The scenarios named by ``names``, each read and checked once.

    Parameters
    ----------
    names : sequence of str
        Each one of: a built-in map (``corridor``, ``room``, ``concrete_wood``,
        ``stone_glass``, or 1-4); the stem of a shipped world (``turn90``; see
        :func:`shipped_worlds`); a path to a world JSON file; or ``all``, the four
        maps and every shipped world.

    Returns
    -------
    list of Scenario
        In the order given (``all`` expanded in place).

    Raises
    ------
    ValueError
        For an unknown name (the message lists the known ones), a missing or
        invalid world file (:class:`hll.sim.world.WorldFileError` names the key),
        or two scenarios of one name.
    """
    from hll.sim.environments import ALIASES, BUILTIN
    from hll.sim.world import World

    shipped = shipped_worlds()
    out: List[Scenario] = []
    for raw in names:
        name = str(raw).strip()
        key = name.lower()
        key = ALIASES.get(key.removeprefix("env"), key)
        if key == "all":
            out += [Scenario(k, k) for k in BUILTIN]
            out += [Scenario(k, p) for k, p in shipped.items()]
            continue
        if key in BUILTIN:
            out.append(Scenario(key, key))
            continue
        if name in shipped:
            path = shipped[name]
        elif name.endswith(".json") or os.sep in name or os.path.isfile(name):
            path = name
            if not os.path.isfile(path):
                raise ValueError(f"scenario {name!r}: no such world file")
        else:
            known = ", ".join([*BUILTIN, *shipped])
            raise ValueError(
                f"unknown scenario {name!r} (known: {known}, all; or a path to a world JSON file)"
            )
        World.from_json(path)  # a WorldFileError (ValueError) names the file and the key
        out.append(Scenario(os.path.splitext(os.path.basename(path))[0], path))
    seen: Dict[str, str] = {}
    for sc in out:
        if sc.name in seen:
            raise ValueError(
                f"two scenarios are called {sc.name!r} ({seen[sc.name]} and {sc.source}); "
                "rename one world file"
            )
        seen[sc.name] = sc.source
    return out


def scenario_duration(source: str, config: Optional[Config] = None) -> float:
    """Seconds to follow in scenario ``source`` (a built-in name or a world file).

    A paper map: the paper's time of it (Table III).  A world whose person
    walks an open path: until they reach its end at their nominal pace
    (without the pace jitter, which shifts it by under a second), pauses
    included: a person who has arrived stands for good, which is not what the
    scenario tests.  Otherwise :data:`DEFAULT_DURATION_S`.
    """
    import numpy as np

    name = MAPS.get(source)
    if name in PAPER_TABLE3:
        return PAPER_TABLE3[name][1] * 60.0
    if not os.path.isfile(source):
        return DEFAULT_DURATION_S
    from hll.sim.actors import Walker
    from hll.sim.world import World

    cfg = config or DEFAULT
    spec = World.from_json(source, config=cfg.sim).person
    if spec is None or spec.loop:
        return DEFAULT_DURATION_S
    path = Walker.from_spec(spec, replace(cfg.sim.gait, pace_jitter=0.0)).path
    t = np.arange(0.0, path.lap_time + 1.0, 0.1)
    done = path.progress(t) >= path.length - 1e-9
    return float(t[np.argmax(done)]) if done.any() else float(path.lap_time)


def _seed(base: int, env: str) -> int:
    """The run's seed: the base seed, the map's index (a scenario's name's CRC-32 beyond the
    four maps, so that scenarios do not share their random draws)."""
    import numpy as np

    k = list(MAPS).index(env) if env in MAPS else len(MAPS) + zlib.crc32(env.encode())
    return int(np.random.SeedSequence([int(base), k, 3]).generate_state(1)[0])


def _fix_source(
    association: str, sim: Any = None, motion_error: float = 0.0
) -> Optional[Callable[..., Any]]:
    """The ``fix_source`` of :func:`hll.loop.run_loop` for an association (:data:`ASSOCIATIONS`).

    ``sim``: the run's :class:`hll.sim.Simulator`, which ``"oracle"`` reads (without it,
    only the name is checked).  ``"oracle"`` places its fixes in the true world frame, so it
    is refused with a drive error (``motion_error`` > 0), where the loop's frame is dead
    reckoning.
    """
    if association not in ASSOCIATIONS:
        raise ValueError(
            f"unknown association {association!r}; available: {', '.join(ASSOCIATIONS)}"
        )
    if association == "oracle" and motion_error > 0:
        raise ValueError(
            "association 'oracle' gives fixes in the true world frame: it needs an exact "
            "drive (no --motion-error)"
        )
    if association == "config":
        return None  # the loop's own, by config.follow.hypotheses
    from hll.experiments import follow_oracle
    from hll.tracking import track_scans

    if association == "oracle":
        return None if sim is None else follow_oracle.oracle_fixes(sim, 0.0, None)
    if association == "nearest":
        return track_scans
    if association == "truth":
        choose = follow_oracle.truth_choice()
    else:
        choose = follow_oracle.truth_placed(only_one_leg=association.endswith("one-leg"))
    return functools.partial(track_scans, choose=choose)


def run_scenario(
    env: str,
    out: str,
    *,
    method: Optional[str] = None,
    cycles: Optional[int] = None,
    duration: Optional[float] = None,
    seed: int = 0,
    config: Optional[Config] = None,
    plot: bool = True,
    loop: str = "ours",
    association: str = "config",
) -> Dict[str, Any]:
    """Follow the person in ``env`` with the full loop; write the map; return the summary.

    Parameters
    ----------
    env : str
        A scenario (:func:`resolve_scenarios`): a built-in map, a shipped world's name or a
        world file.
    out : str
        Directory for ``fig9_<name>.png`` (``fig9_<name>_<loop>.png`` for a loop but ours).
    method : str, optional
        Matcher (default ``config.experiment.table3_method``, cednlgsa).
    cycles : int, optional
        Cycle cap (default ``config.experiment.table3_cycles``).
    duration : float, optional
        Simulated seconds to follow (default :func:`scenario_duration`: the paper's time of
        the map, or until the person reaches the end of an open path).
    seed : int
        Base seed (simulator and optimizer seeds derive from it and the scenario's name).
    config : Config, optional
        The loop's config, as given (``loop`` only labels the run).
    plot : bool
        Write the map (else ``png`` is None).
    loop : str
        The loop's name for the summary and the map's file name (see :data:`LOOPS`).
    association : str
        ``"config"``: the loop's own, as ``config.follow.hypotheses`` says
        (:class:`hll.hypotheses.Hypotheses`; the paper's loop: the nearest);
        ``"nearest"``: the candidate fix nearest the prediction, no hypotheses
        (:func:`hll.tracking.track_scans`); ``"truth"``: that, but the
        candidate nearest the simulator's truth, none beyond 0.35 m
        (:func:`hll.experiments.follow_oracle.truth_choice`), an experiment:
        the ceiling of any data association on the loop's own fixes;
        ``"truth-placed"``: that, and the fix placed at the truth
        (``"truth-placed-one-leg"``: only a fix whose readings hit one leg
        alone; :func:`~hll.experiments.follow_oracle.truth_placed`);
        ``"oracle"``: no detection at all, a fix at the true person for every
        sweep that passes them in range
        (:func:`~hll.experiments.follow_oracle.oracle_fixes`, no noise): the
        follower's ceiling.

    Returns
    -------
    dict
        :func:`hll.loop.summarize` plus ``env`` (the scenario's name), ``world`` (its
        source), ``map``, ``loop``, ``method``, ``seed``, ``duration_s``, ``png``,
        ``wall_s``, ``statuses`` (count per status), ``loss`` (where the track
        left the person for good, :func:`hll.summary.loss_moment`; None if it
        did not).
    """
    from hll.loop import run_loop, summarize
    from hll.mapplot import plot_run
    from hll.platform import SimPlatform
    from hll.sim import Simulator

    cfg = config or DEFAULT
    ex = cfg.experiment
    method = method or ex.table3_method
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; available: {', '.join(METHODS)}")
    (scenario,) = resolve_scenarios([env])
    env = scenario.name
    name = MAPS.get(env, env)
    if duration is None:
        duration = scenario_duration(scenario.source, cfg)
    s = _seed(seed, env)
    t0 = time.perf_counter()
    platform = SimPlatform(Simulator(scenario.source, seed=s, config=cfg))
    fix_source = _fix_source(association, platform.sim, cfg.sim.robot.motion_error)
    result = run_loop(
        platform,
        cycles=cycles or ex.table3_cycles,
        duration=duration,
        method=method,
        seed=s,
        config=cfg,
        log=lambda line: None,
        fix_source=fix_source,
    )
    wall = time.perf_counter() - t0
    summary = summarize(result)
    png = os.path.join(out, f"fig9_{env}.png" if loop == "ours" else f"fig9_{env}_{loop}.png")
    if plot:
        plot_run(
            result,
            png,
            platform=platform,
            title=f"{_label(name, env)}, {loop} loop, {method}: {summary.get('cycles', 0)} "
            f"cycles, {summary.get('path_length_m', 0.0):.1f} m ({result.reason})",
        )
    statuses: Dict[str, int] = {}
    for c in result.cycles:
        statuses[c.status] = statuses.get(c.status, 0) + 1
    summary.update(
        env=env,
        world=scenario.source,
        map=name,
        loop=loop,
        method=method,
        seed=s,
        duration_s=duration,
        png=os.path.basename(png) if plot else None,
        wall_s=wall,
        statuses=statuses,
        collisions=dict(platform.sim.collisions),
        association=association,
        loss=loss_moment(result, cfg.sim.sonar.max_range),
    )
    return summary


def _label(name: str, env: str) -> str:
    """``Map1 (corridor)`` for a paper map, the scenario's name otherwise."""
    return env if name == env else f"{name} ({env})"


def _f(v: Any, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{v:.{digits}f}"


def _loops(summaries: Sequence[Dict[str, Any]]) -> List[str]:
    return list(dict.fromkeys(s.get("loop", "ours") for s in summaries))


def _row_label(s: Dict[str, Any], loops: Sequence[str]) -> str:
    label = _label(s["map"], s["env"])
    return f"{label} · {s.get('loop', 'ours')}" if len(loops) > 1 else label


def _cell(v: Any, paper: float, digits: int) -> str:
    """``ours (paper)``, or ``ours`` where the paper has no figure (a new scenario)."""
    return _f(v, digits) if math.isnan(paper) else f"{_f(v, digits)} ({paper:.{digits}f})"


LOOP_NOTES = {
    "ours": "**ours**: the config as given (defaults: the sweep narrows to the person once "
    "tracked)",
    "paper": "**paper**: `hll.config.paper_loop` — the whole 180° sweep every time, SCE on the "
    "scan pair alone (no memory of the static world), the paper's cycle",
}


def markdown(
    summaries: Sequence[Dict[str, Any]],
    command: str = "",
    step_deg: Optional[float] = None,
    sector: Optional[Tuple[float, float]] = None,
    track_sector: Optional[float] = None,
    motion_error: float = 0.0,
) -> str:
    """Table III in the paper's layout, each cell "ours (paper)", plus run details.

    The tables show each scenario's first repetition (``rep`` 0, the one with a
    map), one row per loop (``summary["loop"]``, ours and/or the paper's);
    with more repetitions, a robustness table sums up all of them.  A
    scenario beyond the paper's maps has no "(paper)" figures.
    ``step_deg``, ``sector`` and ``track_sector`` describe our loop's sweep;
    a ``motion_error`` (``RobotSimConfig.motion_error``) and an association
    other than the loop's own (``summary["association"]``) are said.
    """
    every = list(summaries)
    summaries = [s for s in every if s.get("rep", 0) == 0]
    loops = _loops(every)
    setup = "" if step_deg is None else f" (servo step {step_deg:g}°)"
    if sector is not None:
        tracked = (
            "" if track_sector is None else (f", ±{track_sector:g}° around the person once tracked")
        )
        setup += f" (sweep {sector[0]:+g}° to {sector[1]:+g}°{tracked})"
    note = ASSOCIATION_NOTES.get(str(every[0].get("association", "config")), "") if every else ""
    if note:
        setup += f" (fixes: {note})"
    if motion_error:
        setup += (
            f" (the drive errs by {100 * motion_error:g} % per move and both loops dead-reckon; "
            "the figures use the true pose)"
        )
    lines = [
        "# Table III and Fig. 9 reproduction (simulator)",
        "",
        f"Command: `{command or 'hll experiment table3'}`{setup}",
        "",
        "Loops: " + "; ".join(LOOP_NOTES.get(k, f"**{k}**") for k in loops) + ".",
        "",
        "Each cell: **ours (paper)** — this run's figure and, for the paper's four maps, the "
        "paper's. MAE/RMSE: robot positions against the nearest point of the person's true "
        "path (as the paper measures). Time: simulated minutes from the first to the last "
        "cycle.",
        "",
        "| Experimental scenario | Path length traversed (m) | Time taken (min) | MAE x (m) "
        "| MAE y (m) | RMSE (m) |",
        "|---|---|---|---|---|---|",
    ]
    for s in summaries:
        p = PAPER_TABLE3.get(s["map"], (math.nan,) * 5)
        lines.append(
            f"| {_row_label(s, loops)} | {_cell(s.get('path_length_m'), p[0], 2)} | "
            f"{_cell(s.get('time_s', math.nan) / 60.0, p[1], 2)} | "
            f"{_cell(s.get('robot_path_mae_x_m'), p[2], 4)} | "
            f"{_cell(s.get('robot_path_mae_y_m'), p[3], 4)} | "
            f"{_cell(s.get('robot_path_rmse_m'), p[4], 4)} |"
        )
    lines += [
        "",
        "Run details (beyond the paper: the tracked person against the true one):",
        "",
        "| scenario | method | cycles | ended by | statuses | person walked (m) "
        "| track MAE x / y (m) | track RMSE (m) | wall (s) | map |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summaries:
        st = ", ".join(f"{k} {v}" for k, v in sorted(s.get("statuses", {}).items()))
        lines.append(
            f"| {_row_label(s, loops)} | {s['method']} | {s.get('cycles', 0)} | "
            f"{s.get('reason', '')} | {st} | {_f(s.get('person_path_length_m'), 2)} | "
            f"{_f(s.get('track_mae_x_m'))} / {_f(s.get('track_mae_y_m'))} | "
            f"{_f(s.get('track_rmse_m'))} | {s.get('wall_s', 0.0):.1f} | "
            + (f"![{s['env']}]({s['png']}) |" if s.get("png") else "— |")
        )
    if len(every) > len(summaries):
        lines += _robustness(every)
        lines += _losses(every)
    return "\n".join(lines) + "\n"


def kept(summary: Dict[str, Any]) -> bool:
    """Whether a run kept the person to the end: it ran its whole time (reason
    ``"duration"``) and ended with the track on them (``track_end_ok``)."""
    return bool(summary.get("reason") == "duration" and summary.get("track_end_ok"))


def _by_scenario(summaries: Sequence[Dict[str, Any]]) -> List[List[Dict[str, Any]]]:
    """The runs of each scenario and loop, in order of first appearance."""
    groups: Dict[Tuple[str, str], List[Dict[str, Any]]] = {}
    for s in summaries:
        groups.setdefault((s["env"], s.get("loop", "ours")), []).append(s)
    return list(groups.values())


def _robustness(summaries: Sequence[Dict[str, Any]]) -> List[str]:
    """Per scenario and loop over all repetitions: how often the loop kept the person."""
    import numpy as np

    loops = _loops(summaries)
    lines = [
        "",
        "Robustness over seeds (every repetition).  *Ran*: the loop ran for the scenario's "
        "whole time without losing the legs for `lost_cycles` cycles; *kept*: it also ended "
        "still tracking the person (track within 0.3 m of them) — a loop can run to the end "
        "tracking a chair.  *On person*: cycles whose track is within 0.3 m of the person.  "
        "Medians over the runs; robot-path MAE and RMSE as in Table III.  *Blocked*: runs in "
        "which the simulator stopped a move that would have hit a wall or obstacle / the "
        "person / the cat or a second person.",
        "",
        "| scenario | runs | ran | kept | on person (median) | median cycles "
        "| median path (m) | median MAE x / y (m) | median RMSE (m) | median track RMSE (m) "
        "| blocked: wall / person / other |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for runs in _by_scenario(summaries):
        ran = sum(s.get("reason") == "duration" for s in runs)
        n_kept = sum(kept(s) for s in runs)

        def med(key, runs=runs):
            v = [s[key] for s in runs if s.get(key) is not None]
            return float(np.median(v)) if v else math.nan

        lines.append(
            f"| {_row_label(runs[0], loops)} | {len(runs)} | {ran}/{len(runs)} | "
            f"{n_kept}/{len(runs)} | {100 * med('track_ok_fraction'):.0f} % | "
            f"{med('cycles'):.0f} | {_f(med('path_length_m'), 2)} | "
            f"{_f(med('robot_path_mae_x_m'))} / {_f(med('robot_path_mae_y_m'))} | "
            f"{_f(med('robot_path_rmse_m'))} | {_f(med('track_rmse_m'))} | "
            + " / ".join(
                str(sum(bool((s.get("collisions") or {}).get(k)) for s in runs))
                for k in ("static", "person", "other")
            )
            + " |"
        )
    return lines


LOSS_WHERE = ("ahead", "beside", "beyond reach")
LOSS_FIXES = (("legs", "leg pattern"), ("cluster", "cluster fix"), ("standing", "standing fix"))


def _losses(summaries: Sequence[Dict[str, Any]]) -> List[str]:
    """Per scenario and loop: where the runs not kept lost the person (``loss``)."""
    lines = [
        "",
        "Where the runs not kept lost the person: at the first cycle from which the track "
        "stays off them (0.3 m or more) to the end (`hll.summary.loss_moment`), the "
        f"person at the end of its second sweep *ahead* of the robot, *beside* it (at least "
        f"{BESIDE_DEG:.0f}° off its heading) or *beyond reach* of the sonar, and the fixes "
        "fused in that cycle (a cycle may have two).  *Other*: a run not kept whose last "
        'track is on the person (it ended "lost" while on them) or without the record.',
        "",
        "| scenario | not kept | ahead | beside | beyond reach | no fix | "
        + " | ".join(f"a {name}" for _, name in LOSS_FIXES)
        + " | other |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    loops = _loops(summaries)
    for every in _by_scenario(summaries):
        runs = [s for s in every if not kept(s)]
        if not runs:
            continue
        got = [s["loss"] for s in runs if isinstance(s.get("loss"), dict)]
        cells = [sum(g.get("where") == w for g in got) for w in LOSS_WHERE]
        cells.append(sum(not g.get("fixes") for g in got))
        cells += [sum(src in (g.get("fixes") or ()) for g in got) for src, _ in LOSS_FIXES]
        cells.append(len(runs) - len(got))
        lines.append(
            f"| {_row_label(runs[0], loops)} | {len(runs)} | "
            + " | ".join(str(c) for c in cells)
            + " |"
        )
    return lines


def run_table3(
    out: str,
    *,
    envs: Optional[Sequence[str]] = None,
    method: Optional[str] = None,
    cycles: Optional[int] = None,
    duration: Optional[float] = None,
    seed: int = 0,
    jobs: int = 1,
    command: str = "",
    config: Optional[Config] = None,
    reps: int = 1,
    show_progress: bool = True,
    loops: Sequence[str] = ("ours",),
    association: str = "config",
) -> List[Dict[str, Any]]:
    """Run the scenarios (in parallel with ``jobs`` > 1) and write the outputs.

    Writes ``table3.json`` (the summaries), ``table3.md`` and the maps
    ``fig9_<name>[_<loop>].png`` into ``out``.  ``reps`` > 1 runs each
    scenario again with base seeds ``seed + 1``, ``seed + 2``, ... (no maps),
    summed up in ``table3.md``'s robustness table; summaries carry their
    ``rep``.  Each loop of ``loops`` (:data:`LOOPS`) runs every scenario on
    the same seeds: ``ours`` with ``config``, ``paper`` with
    ``paper_loop(config)``.  ``show_progress``: a progress bar of the
    scenarios on stderr (a terminal only).

    Parameters
    ----------
    envs : sequence of str, optional
        Scenarios (:func:`resolve_scenarios`; default ``config.experiment.envs``, the four
        maps).
    association : str
        How each scan's fix is chosen (:data:`ASSOCIATIONS`, :func:`run_scenario`).

    Returns
    -------
    list of dict
        One summary per scenario, loop and repetition (see :func:`run_scenario`).

    Raises
    ------
    ValueError
        For an unknown scenario, loop or association, a bad world file, or ``reps`` < 1.
    """
    cfg = config or DEFAULT
    scenarios = resolve_scenarios(list(envs or cfg.experiment.envs))
    if reps < 1:
        raise ValueError(f"reps must be >= 1, got {reps}")
    bad = [k for k in loops if k not in LOOPS]
    if bad or not loops:
        raise ValueError(f"unknown loop(s) {bad!r}; available: {', '.join(LOOPS)}")
    os.makedirs(out, exist_ok=True)
    configs = {k: LOOPS[k](cfg) for k in dict.fromkeys(loops)}
    _fix_source(association, motion_error=cfg.sim.robot.motion_error)  # refused before any run
    kw = dict(method=method, cycles=cycles, duration=duration, association=association)
    runs = [(sc.source, r, k) for r in range(reps) for sc in scenarios for k in configs]

    def one(run):
        source, r, k = run
        out_r = run_scenario(
            source, out, seed=seed + r, plot=r == 0, config=configs[k], loop=k, **kw
        )
        out_r["rep"] = r
        return out_r

    summaries = list(
        progress(
            execute(one, runs, jobs=jobs),
            total=len(runs),
            label="table3",
            unit="scenario",
            enabled=show_progress,
        )
    )
    with open(os.path.join(out, JSON_NAME), "w", encoding="utf-8") as fh:
        json.dump(summaries, fh, indent=1)
    with open(os.path.join(out, MD_NAME), "w", encoding="utf-8") as fh:
        sv = cfg.sim.servo
        fh.write(
            markdown(
                summaries,
                command,
                sv.step_deg,
                (sv.start_deg, sv.stop_deg),
                cfg.follow.track_sector,
                cfg.sim.robot.motion_error,
            )
        )
    return list(summaries)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``hll experiment table3``: following scenarios, Table III and Fig. 9.

    Parameters
    ----------
    argv : sequence of str, optional
        Command-line arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 2 on bad arguments.
    """
    inv = command.Invocation.of("hll experiment table3", argv)
    ex = DEFAULT.experiment
    ap = command.parser(
        "Reproduce paper Table III and Fig. 9: the full follow loop in the paper's four maps "
        "and in scenario worlds, with our loop and the paper's.",
        "table3",
    )
    command.add_out_dir(ap, "results/table3")
    shipped = ", ".join(shipped_worlds())
    ap.add_argument(
        "--scenarios",
        "--envs",
        dest="scenarios",
        nargs="+",
        default=list(ex.envs),
        metavar="NAME",
        help="scenarios: a paper map (corridor, room, concrete_wood, stone_glass, or 1-4), a "
        f"shipped world ({shipped}), a path to a world JSON file (docs/worlds.md), or 'all' "
        "(the four maps and every shipped world); default the four maps",
    )
    lp = ap.add_mutually_exclusive_group()
    lp.add_argument(
        "--loops",
        nargs="+",
        choices=list(LOOPS),
        default=list(LOOPS),
        help="loops to run each scenario with, on the same seeds (default: %(default)s; "
        "the report shows them side by side)",
    )
    lp.add_argument(
        "--paper",
        action="store_const",
        dest="loops",
        const=["paper"],
        help="the paper's loop only (hll.config.paper_loop: the whole sweep every time, "
        "two-sweep SCE only); same as --loops paper",
    )
    ap.add_argument(
        "--method",
        default=ex.table3_method,
        choices=METHODS,
        help="matcher (default %(default)s, the paper's HLL-CMHS-sNDT)",
    )
    ap.add_argument(
        "--cycles",
        type=int,
        default=ex.table3_cycles,
        help="cycle cap per scenario (default %(default)s)",
    )
    ap.add_argument(
        "--duration",
        type=float,
        default=None,
        help="simulated seconds per scenario (default: the paper's time of a map; for a "
        "world whose person walks an open path, until they reach its end)",
    )
    command.add_seed(ap, ex.seed, "base seed")
    command.add_jobs(ap, "scenarios in parallel")
    command.add_no_progress(ap)
    ap.add_argument(
        "--reps",
        type=int,
        default=1,
        help="runs per scenario with seeds SEED, SEED+1, ... (default %(default)s; "
        "more adds a robustness table)",
    )
    ap.add_argument(
        "--step-deg",
        type=float,
        default=None,
        help=f"servo step of the simulated sweep (default {DEFAULT.sim.servo.step_deg:g}; "
        "both loops: the paper gives none)",
    )
    ap.add_argument(
        "--sector-deg",
        type=float,
        default=None,
        help="half-width of the simulated sweep (default 90, the paper's 180°; our loop only)",
    )
    add_ping_ms(ap)
    ap.add_argument(
        "--track-sector",
        type=float,
        default=None,
        metavar="DEG",
        help="while tracking, sweep ±DEG around the predicted bearing "
        f"(FollowConfig.track_sector, default {DEFAULT.follow.track_sector:g}; "
        "0: the whole sweep every time, as the paper; our loop only)",
    )
    add_motion_error(ap)
    add_settings(
        ap,
        "both loops, before the paper's loop sets its own fields; with --paper, "
        "setting one of those is an error",
    )
    ap.add_argument(
        "--association",
        choices=ASSOCIATIONS,
        default="config",
        help="how a scan's fix is chosen among its candidates: the loop's own (default: "
        "the followed track takes the nearest, with FollowConfig.hypotheses alternatives "
        "kept; the paper's loop: the nearest), the nearest with no hypotheses, or, as an "
        "experiment, the one nearest the simulator's truth and none beyond 0.35 m (the "
        "ceiling of any data association); truth-placed: that, placed at the truth "
        "(truth-placed-one-leg: only fixes whose readings hit one leg alone); oracle: a fix "
        "at the true person in every sweep that passes them in range (the follower's "
        "ceiling)",
    )
    a = ap.parse_args(inv.argv)
    if a.cycles < 1 or a.reps < 1:
        return inv.fail("--cycles and --reps must be >= 1")
    if "paper" in a.loops and "ours" not in a.loops:
        clash = paper_clash(a.track_sector, a.sector_deg)
        if clash:
            return inv.fail(
                f"the paper's loop {clash}; with --loops ours paper they set our loop only"
            )
    cfg = command.with_experiment(DEFAULT, seed=a.seed)
    try:
        cfg = with_sweep(
            cfg,
            step_deg=a.step_deg,
            half_deg=a.sector_deg,
            ping_s=a.ping_s,
        )
        cfg = with_track_sector(cfg, a.track_sector)
        cfg = with_motion_error(cfg, a.motion_error)
        cfg = with_settings(cfg, a.settings)
    except ValueError as exc:
        return inv.fail(exc)
    if "ours" not in a.loops:
        clash = settings_clash(cfg, a.settings, paper_loop)
        if clash:
            return inv.fail(f"--set: the paper's loop sets {clash}")
    try:
        summaries = run_table3(
            a.out,
            envs=a.scenarios,
            method=a.method,
            cycles=a.cycles,
            duration=a.duration,
            seed=a.seed,
            jobs=a.jobs,
            command=inv.line(),
            config=cfg,
            reps=a.reps,
            show_progress=not a.no_progress,
            loops=a.loops,
            association=a.association,
        )
    except ValueError as exc:
        return inv.fail(exc)
    for s in summaries:
        print(
            f"{_label(s['map'], s['env'])} [{s['loop']}] rep {s['rep']}: "
            f"{s.get('cycles', 0)} cycles, {s.get('reason')}, "
            f"path {s.get('path_length_m', 0.0):.2f} m, RMSE {_f(s.get('robot_path_rmse_m'))} m"
        )
    print(f"hll experiment table3: report {os.path.join(a.out, MD_NAME)}")
    return 0


def paper_clash(track_sector: Optional[float], sector_deg: Optional[float]) -> str:
    """Why sweep options contradict the paper's loop ("" if they do not).

    The paper sweeps the whole 180° every time: ``--track-sector`` other than 0
    and ``--sector-deg`` other than 90 are not the paper's loop.
    """
    if track_sector:
        return "sweeps the whole span every time: drop --track-sector (or give 0)"
    if sector_deg is not None and sector_deg != 90:
        return "sweeps the paper's 180°: drop --sector-deg (or give 90)"
    return ""


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
