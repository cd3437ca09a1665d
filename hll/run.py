"""``python -m hll.run``: the robot program — follow the person in front.

On a Raspberry Pi with a reachable pigpio daemon (or lgpio on a Pi 5) it
drives the real robot; anywhere else it runs the same loop on the
simulator, and says so on its first line.  ``--replay DIR`` re-runs the
estimator on a recording without moving anything.  ``--env`` takes a
built-in map, a shipped scenario's name or a world JSON file
(docs/worlds.md); ``--paper`` runs the paper's loop
(:func:`hll.config.paper_loop`).
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
from dataclasses import replace
from typing import Any, Callable, List, Optional, TextIO, Tuple

import numpy as np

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
from hll.loop import estimate_cycle, random_source, run_loop
from hll.optimize import METHODS
from hll.platform import HardwarePlatform, Platform, SimPlatform, on_raspberry_pi
from hll.summary import print_summary, summarize
from hll.viz import cli as viz_cli


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m hll.run",
        description="Follow a person with a swept sonar (simulated off the Raspberry Pi).",
    )
    ap.add_argument("--sim", action="store_true", help="use the simulator even on a Pi")
    ap.add_argument(
        "--env",
        default="corridor",
        metavar="NAME|FILE.json",
        help="simulated world: a built-in map (corridor, room, concrete_wood, stone_glass, "
        "or 1-4), a shipped scenario (turn90, uturn, crossing, chairs, cat, ...: "
        "hll/data/worlds/), or a world JSON file of your own — walls, boxes, chair legs, "
        "materials, the robot's start and the people's paths; format in docs/worlds.md "
        "(default corridor)",
    )
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--cycles", type=int, help="scan pairs to run (default 20)")
    g.add_argument("--duration", type=float, help="seconds to run")
    ap.add_argument("--method", default="cednlgsa", choices=METHODS, help="scan matcher")
    ap.add_argument("--seed", type=int, default=0, help="base seed (simulator and optimizer)")
    ap.add_argument(
        "--step-deg",
        type=float,
        default=None,
        help=f"servo step of the simulated sweep (default {DEFAULT.sim.servo.step_deg:g}; "
        "3 keeps a walker in range longer)",
    )
    ap.add_argument(
        "--sector-deg",
        type=float,
        default=None,
        help="half-width of the simulated sweep (default 90, the paper's 180°; 60 sweeps "
        "in 2/3 of the time, see the README; on the robot: [sweep] in the TOML config)",
    )
    add_ping_ms(ap)
    add_motion_error(ap)
    add_settings(
        ap,
        "on the robot and in the simulator; the options above, and on the robot its TOML's "
        "footprint and speed limits, win over it; with --paper, setting a field the "
        "paper's loop sets is an error",
    )
    ap.add_argument(
        "--track-sector",
        type=float,
        default=None,
        metavar="DEG",
        help="while tracking, sweep ±DEG around the person's predicted bearing (default "
        f"{DEFAULT.follow.track_sector:g}; 0: the whole sweep every time, as the paper)",
    )
    ap.add_argument(
        "--paper",
        action="store_true",
        help="the paper's loop (hll.config.paper_loop): the whole 180° sweep every time, "
        "two-sweep SCE only, no memory of the static world (default: ours)",
    )
    ap.add_argument("--config", help="robot TOML config (pins, sonar, servo, drive)")
    ap.add_argument(
        "--record",
        metavar="DIR",
        help="record scans, poses and estimates into DIR (new or empty; see --force)",
    )
    ap.add_argument(
        "--force",
        action="store_true",
        help="with --record: replace the recording already in DIR (other files are kept)",
    )
    ap.add_argument(
        "--replay",
        metavar="DIR",
        help="re-run the estimator on a recording; exit 0 when every cycle reproduces it, "
        "1 when one does not, 2 when DIR is not a recording or is damaged",
    )
    ap.add_argument("--plot", metavar="PNG", help="write a map of the run (needs matplotlib)")
    ap.add_argument("--json", metavar="FILE", help="write the summary as JSON")
    ap.add_argument("--view", action="store_true", help="serve a live Foxglove view (.[viz])")
    ap.add_argument("--view-port", type=int, default=8765, help="its port (default 8765)")
    ap.add_argument(
        "--view-host", default="127.0.0.1", help="its address (default loopback; else a warning)"
    )
    ap.add_argument("--mcap", metavar="FILE", help="write the view's channels to an MCAP file")
    return ap


def _world_source(env: str) -> str:
    """``env``, or the path of the shipped world (``hll/data/worlds/<env>.json``) of that name."""
    from hll.experiments.table3 import shipped_worlds

    return shipped_worlds().get(env, env)


def _open_hardware(config_path: Optional[str]) -> Tuple[HardwarePlatform, Any]:
    """The robot, and its :class:`hll.hardware.RobotConfig` (None: the defaults)."""
    from hll.hardware import Drive, load_robot_config, open_scanner

    cfg = load_robot_config(config_path) if config_path else None  # ConfigError: main's
    scanner = open_scanner(cfg)
    try:
        drive = Drive(None if cfg is None else cfg.drive)
    except BaseException:
        scanner.close()
        raise
    return HardwarePlatform(scanner, drive), cfg


def robot_follow(base: Config, robot: Any) -> Config:
    """``base`` with what the robot's config fixes of the follow loop: footprint and speeds.

    ``robot`` is a :class:`hll.hardware.RobotConfig` or None (its defaults):
    ``[drive] footprint_radius_m`` becomes ``FollowConfig.robot_radius``,
    the radius the obstacle avoidance keeps clear, ``sonar_x_m`` and
    ``sonar_y_m`` become ``FollowConfig.sonar_mount``, and the follower's speed
    limits (``max_v``, ``max_omega``) go no higher than the drive's
    (``max_linear_m_s``, ``max_angular_rad_s``): the drive would clip a
    faster command, and the avoidance would check a move the robot does not
    make.
    """
    from hll.hardware.config import DriveConfig

    drive = DriveConfig() if robot is None else robot.drive
    f = base.follow
    return replace(
        base,
        follow=replace(
            f,
            robot_radius=drive.footprint_radius_m,
            sonar_mount=(drive.sonar_x_m, drive.sonar_y_m),
            max_v=min(f.max_v, drive.max_linear_m_s),
            max_omega=min(f.max_omega, drive.max_angular_rad_s),
        ),
    )


def _same(a: Any, b: Any) -> bool:
    """Recorded ``a`` and replayed ``b`` agree: equal, numbers within 1e-9, None for None."""
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if a is None or b is None or isinstance(a, (str, bool)) or isinstance(b, (str, bool)):
        return a == b
    return abs(float(a) - float(b)) <= REPLAY_TOLERANCE


#: Largest difference of a replayed number from the recorded one (z: m and rad).
REPLAY_TOLERANCE = 1e-9


def replay(directory: str, log: Callable[[str], None] = print) -> int:
    """Re-run extraction and matching on a recording; compare with what was recorded.

    Each cycle's checksum (:mod:`hll.recording`) is verified, so an edit of
    any recorded field or scan shows, and the fields the estimator gives
    are recomputed and compared: ``status``, ``z`` (all three, null where
    the run had none), ``nfev`` and the two leg patterns.  A damaged cycle
    (a bad line, a missing key, a scan missing or not a scan, a path out of
    the recording) gives one line on stderr naming the file and the cycle,
    and ends the replay: the cycles after it drew their random numbers
    after it.  A torn last line (the run ended while writing it) is
    reported after the intact cycles before it are replayed.

    Returns
    -------
    int
        0 when every cycle reproduces its recording; 1 when one does not
        (a recomputed field differs); 2 when ``directory`` is not a
        recording or is damaged (a checksum that does not hold included).
    """
    from hll.recording import RecordingError, check_cycle, cycle_scans, open_recording

    def fail(msg: str) -> None:
        print(f"hll.run --replay: {msg}", file=sys.stderr)

    try:
        rec = open_recording(directory)
    except RecordingError as exc:
        fail(f"not a recording: {exc}")
        return 2
    method, seed = rec.meta.get("method", "cednlgsa"), rec.meta.get("seed")
    rng = random_source(method, seed)  # replayed in order: the same draws as the run
    if rec.format < 2:
        log(f"{rec.cycles_path}: format 1, no checksums: only recomputed fields are compared")
    worst, differ, damaged, done = 0.0, 0, False, 0
    for i, (lineno, value) in enumerate(rec.lines):
        try:
            c = check_cycle(rec, lineno, value, i)
            ref, cur, sum_ok = cycle_scans(rec, c, lineno)
            loc, er, ec, _, _ = estimate_cycle(
                ref,
                cur,
                method=method,
                seed=None,
                rng=rng,
                near_robot=c["near_robot"],
                gate=c["gate"],
                config=DEFAULT,
            )
        except RecordingError as exc:
            fail(f"{exc}; replay stopped (later cycles depend on it)")
            damaged = True
            break
        except (ValueError, TypeError) as exc:  # a recorded value the estimator refuses
            fail(f"{rec.cycles_path}:{lineno} (cycle {i}): cannot replay: {exc}")
            damaged = True
            break
        done += 1
        got = {
            "status": loc.status,
            "z": [float(q) if np.isfinite(q) else None for q in loc.z],
            "nfev": int(loc.nfev),
            "pattern_reference": er.pattern,
            "pattern_current": ec.pattern,
        }
        bad = [k for k in got if not _same(c[k], got[k])]
        if all(v is not None for v in c["z"] + got["z"]):
            dz = float(np.max(np.abs(np.array(got["z"]) - np.array(c["z"]))))
            worst = max(worst, dz)
        else:
            dz = 0.0 if "z" not in bad else np.inf
        note = (
            "" if not bad else "; differs: " + ", ".join(f"{k} {c[k]!r} -> {got[k]!r}" for k in bad)
        )
        log(
            f"cycle {i}: {loc.status} (recorded {c['status']}), |dz|max={dz:.2e}, "
            f"pose {np.round(c['pose'], 3).tolist()}{note}"
        )
        if bad:
            differ += 1
            worst = np.inf
        if sum_ok is False:
            fail(
                f"{rec.cycles_path}:{lineno} (cycle {i}): checksum mismatch: the line or its "
                f"scans ({', '.join(c['scans'])}) changed since they were recorded"
            )
            damaged = True
    total = len(rec.lines)
    log(
        f"replayed {done} of {total} cycles; largest difference from the recording: {worst:.2e}"
        if done < total
        else f"replayed {done} cycles; largest difference from the recording: {worst:.2e}"
    )
    if differ:
        log(f"{differ} cycle(s) did not reproduce their recording")
    if rec.torn is not None:
        fail(
            f"{rec.cycles_path}:{rec.torn}: torn last line (the run ended while writing it), "
            f"not replayed; the {total} cycle(s) before it were checked"
        )
    if damaged:
        return 2
    return 1 if differ else 0


def warm_up(config=DEFAULT) -> None:
    """Pay extraction's first-call costs on two synthetic sweeps.

    The first :func:`hll.pipeline.extract_legs` of a process imports
    scikit-learn (1–2 s on a Pi, ~1 s here) and runs numpy's paths for the
    first time; later ones take ~8 ms.  Nothing random is drawn and no
    state is kept but the imported modules, so results do not change.
    """
    from hll import _lazy
    from hll.pipeline import extract_legs
    from hll.scan import Scan

    _lazy.load("scipy.fft")  # the chaos prefill's, first: it runs during the first sweep
    _lazy.load("sklearn.cluster")
    bearings = np.radians(np.arange(-90.0, 90.0 + 1e-9, 3.0))
    ranges = np.where(np.abs(bearings) < 0.1, 1.0, 3.0)  # a wall, something in front
    extract_legs(Scan(bearings, ranges, 0.0), Scan(bearings, ranges, 1.0), config=config)


def start_warm_up(config=DEFAULT) -> threading.Thread:
    """:func:`warm_up` in a daemon thread (while the platform opens and the servo sweeps).

    An error there is dropped: the loop meets it again, where it is reported.
    """

    def work() -> None:
        try:
            warm_up(config)
        except Exception:  # noqa: BLE001 - the loop's own first extraction reports it
            pass

    th = threading.Thread(target=work, name="hll-warm-up", daemon=True)
    th.start()
    return th


class StatusLine:
    """One live line of what the loop is doing, with cycles done, rate and ETA.

    A tqdm bar without the bar: ``cycle 3: sweep 2/2 | 2/20 cycles
    [00:17<02:33, 8.51s/cycle]``.  :meth:`show` replaces its text;
    :meth:`log` prints a permanent line above it, and a cycle line (one
    starting ``[``, :func:`hll.summary.cycle_line`) counts a cycle done.
    On a stream that is not a terminal (a log file, a pipe) only the
    :meth:`log` lines are written, and tqdm is not imported.

    Parameters
    ----------
    stream : file, optional
        Where to write (default ``sys.stdout``).
    total : int, optional
        Cycles to run (``--cycles``), for the ETA; None for a run of a duration.
    """

    def __init__(self, stream: Optional[TextIO] = None, total: Optional[int] = None) -> None:
        self.stream = sys.stdout if stream is None else stream
        self.live = bool(getattr(self.stream, "isatty", lambda: False)())
        self._bar: Any = None
        if self.live:
            from tqdm import tqdm  # type: ignore[import-untyped]

            count = "{n_fmt}/{total_fmt}" if total else "{n_fmt}"
            eta = "<{remaining}" if total else ""
            self._bar = tqdm(
                total=total,
                desc="starting",
                file=self.stream,
                unit="cycle",
                bar_format="{desc} | " + count + " cycles [{elapsed}" + eta + ", {rate_fmt}]",
                dynamic_ncols=True,
                mininterval=0,
                leave=False,
            )

    def show(self, text: str) -> None:
        """Replace the live line's text with ``text``."""
        if self._bar is not None:
            self._bar.set_description_str(text)

    def clear(self) -> None:
        """Remove the live line (for good)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def log(self, line: str) -> None:
        """Print ``line`` for good, above the live line."""
        if self._bar is None:
            print(line, file=self.stream, flush=True)
            return
        self._bar.write(line, file=self.stream)
        if line.startswith("["):
            self._bar.update()


def _tee(*sinks: Callable[[str], None]) -> Callable[[str], None]:
    def both(text: str) -> None:
        for sink in sinks:
            sink(text)

    return both


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point of ``python -m hll.run``."""
    args = build_parser().parse_args(argv)
    missing = viz_cli.check(args)  # --view/--mcap without the viz extra
    if missing:
        print(missing, file=sys.stderr)
        return 2
    if args.replay:
        return replay(args.replay)
    if args.paper:
        from hll.experiments.table3 import paper_clash

        clash = paper_clash(args.track_sector, args.sector_deg)
        if clash:
            print(f"hll.run: --paper: the paper's loop {clash}", file=sys.stderr)
            return 2
    if args.force and not args.record:
        print("hll.run: --force goes with --record DIR", file=sys.stderr)
        return 2
    if args.record:
        from hll.recording import RecordingError, prepare_directory

        try:
            prepare_directory(args.record, force=args.force)
        except RecordingError as exc:
            print(f"hll.run: --record: {exc}", file=sys.stderr)
            return 2
    try:
        base = with_settings(DEFAULT, args.settings)
    except ValueError as exc:
        print(f"hll.run: {exc}", file=sys.stderr)
        return 2
    if args.paper:
        clash = settings_clash(base, args.settings, paper_loop)
        if clash:
            print(f"hll.run: --paper: --set: the paper's loop sets {clash}", file=sys.stderr)
            return 2
    try:
        base = with_track_sector(base, args.track_sector)
    except ValueError as exc:
        print(f"hll.run: --track-sector: {exc}", file=sys.stderr)
        return 2
    if args.cycles is None and args.duration is None:
        args.cycles = 20
    start_warm_up(base)
    if not args.sim and on_raspberry_pi():
        from hll.hardware import ConfigError, HardwareError

        platform: Platform
        try:
            platform, robot = _open_hardware(args.config)
        except ConfigError as exc:
            print(f"hll.run: {exc}", file=sys.stderr)
            return 2
        except HardwareError as exc:
            print(f"hll.run: {exc}\n(run with --sim to use the simulator)", file=sys.stderr)
            return 2
        base = robot_follow(base, robot)
        if args.paper:
            base = paper_loop(base)  # the sweep's span is the TOML's [sweep] (default 180°)
        print(
            "hll.run: hardware — Raspberry Pi robot" + (", the paper's loop" if args.paper else "")
        )
    else:
        from hll.sim import Simulator

        why = "--sim" if args.sim else "no Raspberry Pi here"
        if args.config:
            from hll.hardware.robot_config import ConfigError, load_robot_config

            try:
                load_robot_config(args.config)
            except ConfigError as exc:
                print(f"hll.run: {exc}", file=sys.stderr)
                return 2
            print(
                f"hll.run: --config {args.config} is valid, but not used in simulation "
                f"({why}): the simulator has its own sonar and servo (hll.config.sim)"
            )
        try:
            base = with_sweep(
                base,
                step_deg=args.step_deg,
                half_deg=args.sector_deg,
                ping_s=args.ping_s,
            )
            base = with_motion_error(base, args.motion_error)
        except ValueError as exc:
            print(f"hll.run: --step-deg/--sector-deg/--ping-ms/--motion-error: {exc}",
                  file=sys.stderr)  # fmt: skip
            return 2
        if args.paper:
            base = paper_loop(base)
        try:
            sim = Simulator(_world_source(args.env), seed=args.seed, config=base)
        except ValueError as exc:
            print(f"hll.run: {exc}", file=sys.stderr)
            return 2
        platform = SimPlatform(sim)
        print(
            f"hll.run: simulator ({why}) — environment {sim.world.name}, seed {args.seed}, "
            f"method {args.method}" + (", the paper's loop" if args.paper else "")
        )
    from hll.recording import RecordingError

    try:
        viz = viz_cli.start(args, platform.now) if viz_cli.requested(args) else None
    except (OSError, RuntimeError) as exc:
        platform.close()
        print(f"hll.run: --view/--mcap: {exc}", file=sys.stderr)
        return 2
    line = StatusLine(total=args.cycles)
    try:
        result = run_loop(
            platform,
            cycles=args.cycles,
            duration=args.duration,
            method=args.method,
            seed=args.seed,
            config=base,
            record=args.record,
            log=line.log if viz is None else _tee(line.log, viz.log),
            status=line.show if viz is None else _tee(line.show, viz.status),
            observer=viz,
        )
    except RecordingError as exc:  # the motors are stopped (or never ran)
        platform.close()  # idempotent: a Recorder that failed to start left it open
        line.clear()
        print(f"hll.run: --record: {exc}", file=sys.stderr)
        return 2
    finally:
        line.clear()
        if viz is not None:
            viz.close()
            print(f"hll.run: view: {viz.summary()}")
    summary = summarize(result)
    print_summary(summary)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(summary, fh, indent=2)
    if args.plot:
        from hll.mapplot import plot_run

        plot_run(result, args.plot, platform=platform)
        print(f"map written to {args.plot}")
    # losing the person is a normal end (the robot stopped); a signal is not
    return {"interrupted": 130, "terminated": 143}.get(result.reason, 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
