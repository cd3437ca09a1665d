"""The ``hll`` command line."""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING, List, Optional, Tuple

import numpy as np

from hll._backend import backend
from hll.optimize import METHODS
from hll.scan import ScanFileError, load_scan

if TYPE_CHECKING:
    from hll.config import Config
    from hll.match import Localization

#: ``--centres`` choices: the values of ``MatchConfig.centres`` (``hll.match.CENTRE_MODES``).
CENTRES = ("off", "symfit", "fit", "closed", "best", "seed")

EXAMPLE = ("example_ref.csv", "example_cur.csv")

#: Exit codes of ``hll match`` and ``hll plot``.
EXIT_OK, EXIT_NOT_OK, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3
MATCH_EXITS = (
    "Exit 0 when the status is ok, 1 when it is not (the scans were read and matched, "
    "no fix), 2 for bad input or usage (a file that cannot be read, a bad option), "
    "3 for an unexpected internal error (a bug: please report it)."
)


def example_paths() -> List[str]:
    """Paths of the example scan pair shipped with the package."""
    from importlib.resources import files

    return [str(files("hll") / "data" / name) for name in EXAMPLE]


def _config(args: argparse.Namespace) -> Config:
    """The config of ``--paper`` / ``--centres`` (the package defaults otherwise)."""
    from dataclasses import replace

    from hll.config import DEFAULT, PAPER

    cfg = PAPER if args.paper else DEFAULT
    if args.centres is not None:
        cfg = replace(cfg, match=replace(cfg.match, centres=args.centres))
    return cfg


def milliseconds(text: str) -> float:
    """A command-line duration in milliseconds, as seconds (argparse names it in errors)."""
    return float(text) / 1e3


def add_ping_ms(ap: argparse.ArgumentParser) -> None:
    """``--ping-ms`` of ``python -m hll.run`` and ``hll experiment table3``: the
    simulated sonar's ping cycle, parsed into ``ping_s`` (seconds; None when not
    given).  The range check is :func:`hll.config.with_sweep`'s."""
    from hll.config import DEFAULT

    ap.add_argument(
        "--ping-ms",
        dest="ping_s",
        type=milliseconds,
        default=None,
        metavar="MS",
        help="least time between two pings of the simulated sonar (default "
        f"{DEFAULT.sim.servo.ping_cycle_s * 1e3:g}; both loops; on the robot: [sonar] cycle_s)",
    )


def add_motion_error(ap: argparse.ArgumentParser) -> None:
    """``--motion-error`` of ``python -m hll.run`` and ``hll experiment table3``: the
    simulated drive's relative error (``RobotSimConfig.motion_error``; None when not
    given).  The range check is :func:`hll.config.with_motion_error`'s."""
    from hll.config import DEFAULT

    ap.add_argument(
        "--motion-error",
        type=float,
        default=None,
        metavar="SD",
        help="relative error (standard deviation, drawn per move) of the simulated drive's "
        "speed and turn rate; the loop then dead-reckons its pose from its commands, as on "
        f"the robot (default {DEFAULT.sim.robot.motion_error:g}: the drive does what it is "
        "told and the loop sees the true pose)",
    )


def add_settings(ap: argparse.ArgumentParser, loops: str) -> None:
    """``--set SECTION.FIELD=VALUE ...`` of ``python -m hll.run``, ``hll experiment
    table3`` and ``hll experiment matching``: any field of :class:`hll.config.Config`, applied by
    :func:`hll.config.with_settings` (the list is ``settings``; empty when not
    given).  ``loops`` says in the help which loops they reach."""
    ap.add_argument(
        "--set",
        dest="settings",
        nargs="+",
        action="extend",
        default=[],
        metavar="SECTION.FIELD=VALUE",
        help="set any parameter of hll.config, e.g. follow.accel_noise=0.005 "
        "sim.gait.speed=0.08 match.centres=off (a Python literal, or a word as a string; "
        f"checked against the field's type; {loops})",
    )


def _matching_arguments(p: argparse.ArgumentParser) -> None:
    """``--centres`` and ``--paper`` of ``hll match`` and ``hll plot``."""
    from hll.config import DEFAULT

    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--centres",
        choices=CENTRES,
        default=None,
        help="how the two leg centres are used (MatchConfig.centres; default "
        f"{DEFAULT.match.centres}: sNDT, or the centres' z when sNDT's fit of both scans is "
        "poor; off: sNDT alone)",
    )
    g.add_argument(
        "--paper",
        action="store_true",
        help="the paper's method exactly (hll.config.PAPER): sNDT alone, ok = the optimizer "
        "converged, FWS a triplet, no moving-leg slack on --motion's still sweeps",
    )


def _print_localization(
    loc: Localization, patterns: Tuple[Optional[str], Optional[str]], as_json: bool
) -> None:
    """Print ``loc`` and the leg patterns (reference, current) it came from."""
    if as_json:
        out = loc.to_dict()
        out.update(pattern_reference=patterns[0], pattern_current=patterns[1], backend=backend())
        print(json.dumps(out, indent=2))
        return
    print(f"status   {loc.status}  ({loc.message})")
    if patterns[0] or patterns[1]:
        print(f"legs     reference {patterns[0]}, current {patterns[1]}")
    if np.all(np.isfinite(loc.z)):
        sd = np.sqrt(np.diag(loc.cov))
        print(f"dx       {loc.z[0] * 100:+8.2f} cm   (±{sd[0] * 100:.2f})")
        print(f"dy       {loc.z[1] * 100:+8.2f} cm   (±{sd[1] * 100:.2f})")
        print(f"phi      {np.degrees(loc.z[2]):+8.2f} deg  (±{np.degrees(sd[2]):.2f})")
    conv = f"converged at FE {loc.converged_fev}" if loc.converged else "not converged"
    reg = f", {loc.registration}" if loc.registration else ""
    fit = f", fit {loc.fit:.2f}" if np.isfinite(loc.fit) else ""
    print(
        f"method   {loc.method}{reg}, {loc.nfev} FEs ({conv}){fit}, {loc.n_reference} "
        f"reference / {loc.n_current} current points, {loc.n_cells} cells, {backend()} kernels"
    )


def _cmd_match(args: argparse.Namespace) -> int:
    from hll.match import match_points
    from hll.pipeline import localize_scans

    if args.example:
        args.ref, args.cur = example_paths()
    elif not (args.ref and args.cur):
        print("hll match: give REF.csv and CUR.csv, or --example", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        ref, cur = load_scan(args.ref), load_scan(args.cur)
        motion = load_scan(args.motion) if args.motion else None
    except ScanFileError as exc:
        print(f"hll match: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    x0 = None
    if args.x0 is not None:
        x0 = [args.x0[0] / 100.0, args.x0[1] / 100.0, np.radians(args.x0[2])]
    patterns: Tuple[Optional[str], Optional[str]] = (None, None)
    cfg = _config(args)
    if args.no_extract:
        loc = match_points(
            ref.points(), cur.points(), method=args.method, x0=x0, rng=args.seed, config=cfg
        )
    else:
        res = localize_scans(
            ref, cur, method=args.method, x0=x0, rng=args.seed, motion=motion, config=cfg
        )
        loc, patterns = res.localization, (res.pattern_reference, res.pattern_current)
    _print_localization(loc, patterns, args.json)
    return EXIT_OK if loc.ok else EXIT_NOT_OK


def _check_output(path: str) -> Optional[str]:
    """Why a figure cannot be written to ``path`` (None when it can), checked before the work."""
    import os

    folder = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        return f"{path}: is a directory"
    if not os.path.isdir(folder):
        return f"{path}: no directory {folder}"
    if not os.access(folder, os.W_OK | os.X_OK):
        return f"{path}: directory {folder} is not writable"
    if os.path.exists(path) and not os.access(path, os.W_OK):
        return f"{path}: not writable"
    ext = os.path.splitext(path)[1].lower().lstrip(".")
    try:
        from matplotlib.figure import Figure
    except ImportError:  # plot_pair says what to install
        return None
    kinds = Figure().canvas.get_supported_filetypes()
    if ext not in kinds:
        return f"{path}: unknown figure format {ext!r}; one of {', '.join(sorted(kinds))}"
    return None


def _cmd_plot(args: argparse.Namespace) -> int:
    from hll.pipeline import localize_scans
    from hll.plot import plot_pair

    why = _check_output(args.output)
    if why:
        print(f"hll plot: -o {why}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        ref, cur = load_scan(args.ref), load_scan(args.cur)
        motion = load_scan(args.motion) if args.motion else None
    except ScanFileError as exc:
        print(f"hll plot: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    res = localize_scans(
        ref, cur, method=args.method, rng=args.seed, motion=motion, config=_config(args)
    )
    plot_pair(res, args.output, title=f"{args.ref} → {args.cur}")
    loc = res.localization
    print(f"hll plot: {loc.status} ({loc.registration or 'no estimate'}); "
          f"figure written to {args.output}")  # fmt: skip
    return EXIT_OK


#: ``hll experiment NAME`` → module whose ``main(argv)`` runs it.
EXPERIMENTS = {
    "table1": "hll.experiments.table1",
    "lyapunov": "hll.experiments.lyapunov",
    "optimizers": "hll.experiments.validate_optimizers",
    "ndt-tuning": "hll.experiments.ndt_tuning",
    "extraction": "hll.experiments.extraction",
    "matching": "hll.experiments.matching",
    "follow-oracle": "hll.experiments.follow_oracle",
    "table2": "hll.experiments.table2",
    "table3": "hll.experiments.table3",
    "compare": "hll.experiments.compare",
    "all": "hll.experiments.report",
}


def _cmd_experiment(args: argparse.Namespace) -> int:
    import importlib

    return int(importlib.import_module(EXPERIMENTS[args.name]).main(args.args) or 0)


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from hll.hardware.calibrate import run

    return run(args)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``hll``."""
    parser = argparse.ArgumentParser(
        prog="hll", description="Sonar-based human leg localization (HLL-CMHS-sNDT)."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    m = sub.add_parser(
        "match",
        help="match two scans: the roto-translation mapping CUR's legs onto REF's",
        description="Match two scans (CSV or NPZ). " + MATCH_EXITS,
    )
    m.add_argument("ref", nargs="?", help="reference scan (CSV angle_deg,range_cm or .npz)")
    m.add_argument("cur", nargs="?", help="current scan")
    m.add_argument("--example", action="store_true", help="use the example pair shipped with hll")
    m.add_argument("--method", default="newton", choices=METHODS, help="optimizer (default newton)")
    m.add_argument("--seed", type=int, default=None, help="seed of stochastic methods")
    m.add_argument(
        "--x0", type=float, nargs=3, metavar=("DX_CM", "DY_CM", "PHI_DEG"), help="initial guess"
    )
    m.add_argument("--json", action="store_true", help="print the result as JSON")
    m.add_argument(
        "--no-extract",
        action="store_true",
        help="match all echo points as given (skip DBSCAN, SCE and EFBLR)",
    )
    m.add_argument(
        "--motion",
        metavar="SCAN",
        help="third sweep with the legs in another pose, for SCE (the paper's static protocol)",
    )
    _matching_arguments(m)
    m.set_defaults(func=_cmd_match)
    pl = sub.add_parser(
        "plot",
        help="figure of the pipeline on a scan pair (clusters, leg patterns, matched legs)",
        description="Figure of the pipeline on a scan pair. Exit 0 when the figure was "
        "written (whatever the status), 2 for bad input or usage (a scan that cannot be "
        "read, an output path that cannot be written: checked first), 3 for an unexpected "
        "internal error.",
    )
    pl.add_argument("ref")
    pl.add_argument("cur")
    pl.add_argument("-o", "--output", default="hll_pair.png", help="PNG to write")
    pl.add_argument("--method", default="newton", choices=METHODS)
    pl.add_argument("--seed", type=int, default=None)
    pl.add_argument("--motion", metavar="SCAN", help="third sweep for SCE")
    _matching_arguments(pl)
    pl.set_defaults(func=_cmd_plot)
    from hll.sim.cli import add_arguments as sim_arguments
    from hll.sim.cli import run as sim_run

    sm = sub.add_parser(
        "simulate",
        help="write simulated sweeps (CSV) and their ground truth (truth.json)",
        description="Simulated HC-SR04 sweeps of a walking person in a built-in or JSON world.",
    )
    sim_arguments(sm)
    sm.set_defaults(func=sim_run)
    from hll.hardware.doctor import add_arguments as doctor_arguments
    from hll.hardware.doctor import run as doctor_run

    dr = sub.add_parser(
        "doctor",
        help="bring-up checks on the robot: board, pin libraries, daemon, sonar, servo, motors",
        description="Run this first on the robot. Exit 0 when every check passed, 1 when one "
        "failed, 2 for an invalid config, 3 off a Raspberry Pi.",
    )
    doctor_arguments(dr)
    dr.set_defaults(func=doctor_run)
    e = sub.add_parser(
        "experiment",
        help="reproduce a table or check of the paper (pass --help after the name)",
        description="Run an experiment; arguments after NAME go to it.",
    )
    e.add_argument("name", choices=sorted(EXPERIMENTS))
    e.add_argument("args", nargs=argparse.REMAINDER, help="the experiment's own arguments")
    e.set_defaults(func=_cmd_experiment)
    c = sub.add_parser(
        "calibrate",
        help="find the servo's end points and bearings on the robot (prints [servo] keys)",
        description="Interactive: step the servo's pulse, say where the horn stops and "
        "where the sonar points; prints the calibrated [servo] keys as TOML.",
    )
    c.add_argument("device", choices=["servo"], help="what to calibrate")
    c.add_argument("--config", help="robot TOML config (pin, backend, pigpio daemon)")
    c.add_argument(
        "--step-us", type=int, default=10, help="pulse step of + and - (µs; default 10, ~1°)"
    )
    c.set_defaults(func=_cmd_calibrate)
    from hll.viz.cli import add_arguments as export_mcap_arguments
    from hll.viz.cli import run as export_mcap_run

    xm = sub.add_parser(
        "export-mcap",
        help="convert a --record folder to an MCAP file for Foxglove or Lichtblick (.[viz])",
        description="Write a recording's scans, clusters, legs, track, poses, commands and "
        "cycle lines as an MCAP file. Exit 0 when written, 2 without the viz extra or for "
        "a folder that is not a recording.",
    )
    export_mcap_arguments(xm)
    xm.set_defaults(func=export_mcap_run)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point of the ``hll`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:
        print(f"hll {args.command}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:  # noqa: BLE001 - one line and its own code, not exit 1
        if args.command not in ("match", "plot"):
            raise
        import os

        if os.environ.get("HLL_DEBUG"):
            raise
        print(
            f"hll {args.command}: internal error {type(exc).__name__}: {exc} "
            "(a bug: please report it; HLL_DEBUG=1 shows the traceback)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
