"""Leg extraction and matching on simulated sweeps: the evidence of issue 5.

For each built-in environment (walking person, the world's distractors),
``--pairs`` scan pairs are taken while an oracle follower keeps the person
in range:

* *walking pairs*: two successive sweeps; the true z is the motion of the
  person's body pose between them (see :func:`body_motion`);
* *static triples*: the paper's §VI-A protocol — two sweeps of one frozen
  posture (true z = 0) and a third after the person moved on, for SCE.

Leg detection is scored per reading against the simulator's labels
(precision and recall of the target's leg points; a scan counts as
*detected* when a target was found whose points are mostly leg readings).
Matching success uses the paper's thresholds (|dx|, |dy| < 0.075 m,
|phi| < 0.075 rad); errors are reported per axis.

``python -m hll.experiments.extraction --pairs 200`` (the README's figures);
``--step-deg 2`` runs the simulated servo at 2° steps instead of the
default 3° (``docs/extraction.md`` has both).
"""

from __future__ import annotations

import time
from typing import Any, Callable, Dict, List, Optional, Sequence

import numpy as np

from hll.config import DEFAULT, Config, with_sweep
from hll.experiments import command
from hll.experiments.campaign import progress
from hll.experiments.command import ENVS
from hll.match import match_points
from hll.pipeline import extract_legs

THRESH = np.array([0.075, 0.075, 0.075])


def body_motion(ref_truth, cur_truth) -> np.ndarray:
    """z = (dx, dy, phi) of the person's body between two sweeps, in the robot frame.

    A walking leg pair is not a rigid body (one leg stands, the other
    swings), so the truth is the motion of the body pose (position between
    the legs, walking heading) that maps its current pose onto the
    reference one: ref = R(phi) cur + t.
    """
    out = []
    for tr in (ref_truth, cur_truth):
        x, y, th = tr["person_pose"]
        rx, ry, rth = tr.get("sensor_pose", tr["robot_pose"])
        c, s = np.cos(rth), np.sin(rth)
        out.append(
            (np.array([c * (x - rx) + s * (y - ry), -s * (x - rx) + c * (y - ry)]), th - rth)
        )
    (pr, tr_), (pc, tc) = out
    phi = (tr_ - tc + np.pi) % (2 * np.pi) - np.pi
    c, s = np.cos(phi), np.sin(phi)
    t = pr - np.array([[c, -s], [s, c]]) @ pc
    return np.array([t[0], t[1], phi])


def _error(loc, z_true) -> np.ndarray:
    """|z - z_true| of an estimate, inf without one.

    As in the paper's robustness test, a trial counts by its error whatever
    the optimizer's convergence flag: ``not_converged`` (budget spent while
    still improving) still carries the best z found.
    """
    if not np.all(np.isfinite(loc.z)):
        return np.full(3, np.inf)
    e = np.abs(loc.z - z_true)
    e[2] = abs((loc.z[2] - z_true[2] + np.pi) % (2 * np.pi) - np.pi)
    return e


def _score_scan(scan, ex, acc: Dict[str, int]) -> None:
    lab = np.array(scan.truth["labels"], dtype=object)
    is_leg = (lab == "leg0") | (lab == "leg1")
    sel = np.zeros(len(scan), dtype=bool)
    if ex.target is not None:
        sel[ex.target.indices] = True
    tp = int((sel & is_leg).sum())
    acc["tp"] += tp
    acc["fp"] += int((sel & ~is_leg).sum())
    acc["fn"] += int((~sel & is_leg).sum())
    acc["scans"] += 1
    acc["with_legs"] += bool(is_leg.sum() >= 3)
    acc["detected"] += bool(ex.target is not None and tp > 0.5 * sel.sum())
    acc["found"] += ex.target is not None


def evaluate_env(
    env: str,
    pairs: int,
    seed: int,
    methods: Sequence[str],
    config: Config,
    tick: Optional[Callable[[], Any]] = None,
) -> Dict[str, Any]:
    """Detection and matching figures of one environment (``tick()`` after each pair)."""
    from hll.sim import Simulator

    sim = Simulator(env, seed=seed, config=config)
    det = dict(tp=0, fp=0, fn=0, scans=0, with_legs=0, detected=0, found=0)
    errs: Dict[str, Dict[str, List[np.ndarray]]] = {
        proto: {m: [] for m in methods} for proto in ("walking", "static")
    }
    for k in range(pairs):
        a, b = sim.sweep(), sim.sweep()
        assert a.truth is not None and b.truth is not None  # a Simulator's sweeps
        ea, eb = extract_legs(a, b, config=config)
        _score_scan(a, ea, det)
        _score_scan(b, eb, det)
        z_true = None
        if "person_pose" in a.truth and "person_pose" in b.truth:
            z_true = body_motion(a.truth, b.truth)
        for m in methods:
            if ea.target is None or eb.target is None or z_true is None:
                errs["walking"][m].append(np.full(3, np.inf))
                continue
            loc = match_points(ea.points, eb.points, method=m, seed=seed + k, config=config)
            errs["walking"][m].append(_error(loc, z_true))
        sim.follow_person()
        s1, s2, s3 = sim.sweep(hold=True), sim.sweep(hold=True), sim.sweep()
        e1, e2 = extract_legs(s1, s2, motion=s3, config=config)
        for m in methods:
            if e1.target is None or e2.target is None:
                errs["static"][m].append(np.full(3, np.inf))
                continue
            loc = match_points(e1.points, e2.points, method=m, seed=seed + k, config=config)
            errs["static"][m].append(_error(loc, np.zeros(3)))
        sim.follow_person()
        if tick is not None:
            tick()
    out: Dict[str, Any] = {
        "env": env,
        "precision": det["tp"] / max(det["tp"] + det["fp"], 1),
        "recall": det["tp"] / max(det["tp"] + det["fn"], 1),
        "detected": det["detected"] / max(det["with_legs"], 1),
        "scans": det["scans"],
        "with_legs": det["with_legs"],
    }
    for proto, by_m in errs.items():
        for m, e in by_m.items():
            e = np.array(e)  # type: ignore[assignment]
            ok = np.all(e < THRESH, axis=1)
            fin = np.all(np.isfinite(e), axis=1)
            out[f"{proto}/{m}/success"] = float(ok.mean())
            out[f"{proto}/{m}/success_given_legs"] = float(ok[fin].mean()) if fin.any() else 0.0
            med = np.median(e[fin], axis=0) if fin.any() else np.full(3, np.nan)
            out[f"{proto}/{m}/median_err"] = med.tolist()
            out[f"{proto}/{m}/rot_ok"] = float((e[fin][:, 2] < 0.075).mean()) if fin.any() else 0.0
            out[f"{proto}/{m}/trans_ok"] = (
                float(np.all(e[fin][:, :2] < 0.075, axis=1).mean()) if fin.any() else 0.0
            )
    return out


def format_report(rows: List[Dict[str, Any]], methods: Sequence[str]) -> str:
    """Markdown tables of detection and matching."""
    lines = [
        "| environment | scans with legs | detected | point precision | point recall |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['env']} | {r['with_legs']}/{r['scans']} | {100 * r['detected']:.1f} % | "
            f"{100 * r['precision']:.1f} % | {100 * r['recall']:.1f} % |"
        )
    for proto in ("walking", "static"):
        lines += [
            "",
            f"**{proto} pairs** — success (all pairs / pairs where both scans gave legs); "
            "translation-only and rotation-only success; median |error| dx, dy (mm), phi (mrad)",
            "",
            "| environment | method | success | given legs | translation ok | rotation ok "
            "| median error |",
            "|---|---|---|---|---|---|---|",
        ]
        for r in rows:
            for m in methods:
                p = f"{proto}/{m}/"
                med = r[p + "median_err"]
                lines.append(
                    f"| {r['env']} | {m} | {100 * r[p + 'success']:.1f} % | "
                    f"{100 * r[p + 'success_given_legs']:.1f} % | "
                    f"{100 * r[p + 'trans_ok']:.1f} % | {100 * r[p + 'rot_ok']:.1f} % | "
                    f"{1000 * med[0]:.0f}, {1000 * med[1]:.0f}, {1000 * med[2]:.0f} |"
                )
    return "\n".join(lines)


def main(argv: Optional[List[str]] = None) -> int:
    """``hll experiment extraction``: print the Markdown report."""
    inv = command.Invocation.of("python -m hll.experiments.extraction", argv)
    ap = command.parser(__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=200, help="walking pairs (and static triples)")
    command.add_seed(ap, 1)
    command.add_envs(ap, choices=ENVS)
    ap.add_argument("--methods", nargs="+", default=["newton", "cednlgsa"])
    ap.add_argument(
        "--step-deg", type=float, default=None, help="simulated servo step (default: config's, 3°)"
    )
    command.add_report_file(ap)
    command.add_no_progress(ap)
    args = ap.parse_args(inv.argv)
    t0 = time.perf_counter()
    cfg = with_sweep(DEFAULT, step_deg=args.step_deg)
    total = args.pairs * len(args.envs)
    with progress(
        total=total, label="extraction", unit="pair", enabled=not args.no_progress
    ) as bar:
        rows = [
            evaluate_env(e, args.pairs, args.seed, args.methods, cfg, tick=bar.update)
            for e in args.envs
        ]
    rep = format_report(rows, args.methods)
    cmd = inv.line(without=("--out",))
    rep = f"`{cmd.strip()}` ({time.perf_counter() - t0:.0f} s)\n\n" + rep
    command.print_report(rep, args.out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
