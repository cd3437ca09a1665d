"""How good must the fixes be?  The follow loop fed the simulator's truth.

The robot loop (:func:`hll.loop.run_loop`) runs as usual, sweeps, extraction
and matching included, but the tracker's fixes come from the simulator's
true person position instead of the sonar (:func:`oracle_fixes`): one per
sweep in which the beam passes the person within the sonar's range (80 cm,
±90°), at the time it does, with Gaussian noise of a given standard
deviation per axis.  Everything downstream (Kalman tracker, follower,
drive, the sonar's blind spots) is the loop's own.  Comparing noise levels
with the loop's real fixes (3-10 cm off, and sometimes on the wrong object)
separates what the follower can do from what the fixes let it do.
:func:`truth_choice` keeps the loop's own fixes and replaces only the
choice among them (``hll experiment table3 --association truth``),
:func:`truth_placed` also their placement (``truth-placed``,
``truth-placed-one-leg``), and ``--association oracle`` runs
:func:`oracle_fixes` on every scenario of Table III.

Run ``python -m hll.experiments.follow_oracle --help``.
"""

from __future__ import annotations

import itertools
import sys
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from hll.cli import add_settings
from hll.config import DEFAULT, Config, with_settings
from hll.experiments import command
from hll.experiments.campaign import execute
from hll.experiments.command import ENVS


def oracle_fixes(
    sim: Any, noise_m: float, rng: Optional[np.random.Generator] = None, max_range: float = 0.8
):
    """A ``fix_source`` for :func:`hll.loop.run_loop` that reads the simulator's truth.

    Parameters
    ----------
    sim : hll.sim.Simulator
        The simulator the loop runs on (its scans carry the truth).
    noise_m : float
        Standard deviation (m) of the Gaussian noise on each axis of a fix.
    rng : numpy.random.Generator, optional
        The noise's draws (needed with ``noise_m`` > 0).
    max_range : float
        The sonar's range (m): beyond it, or behind the sweep, no fix.
    """
    if noise_m > 0 and rng is None:
        raise ValueError("oracle_fixes: noise needs an rng")

    def fixes(tracker, pose, exs, config) -> List[tuple]:
        out = []
        for ex in exs:
            scan = ex.scan
            legs = np.asarray(scan.truth["legs_robot_per_reading"]).mean(axis=1)
            bearing = np.arctan2(legs[:, 1], legs[:, 0])
            k = int(np.argmin(np.abs(np.angle(np.exp(1j * (bearing - scan.bearings))))))
            if np.hypot(*legs[k]) < max_range and abs(bearing[k]) < np.pi / 2:
                t = float(scan.times[k])
                p = sim.legs_world(t).mean(axis=0)
                if rng is not None and noise_m > 0:
                    p = p + rng.normal(0.0, noise_m, 2)
                tracker.update(t, p)
                out.append((t, p, "oracle"))
        return out

    return fixes


def truth_choice(max_error: float = 0.35):
    """A ``choose`` for :func:`hll.tracking.track_scans`: the candidate nearest the truth.

    Among the loop's own candidate fixes of a scan
    (:func:`hll.tracking.fix_candidates`), the one whose position lies
    nearest the simulator's true leg-pair centre at its readings, and none
    when no candidate is within ``max_error`` (m) of it: a perfect referee
    between the person and every decoy, with the loop's own detections and
    placements.  What any data association (per-leg tracks, multiple
    hypotheses, track scores) could at best make of these fixes.
    """

    def choose(ex, candidates):
        per = ex.scan.truth.get("legs_robot_per_reading") if ex.scan.truth else None
        if per is None or not candidates:
            return None
        legs = np.asarray(per)
        err = [float(np.linalg.norm(c[1] - true_centre(legs, c[2]))) for c in candidates]
        k = int(np.argmin(err))
        return candidates[k] if err[k] <= max_error else None

    return choose


def true_centre(legs: np.ndarray, idx) -> np.ndarray:
    """The true leg-pair centre (robot frame) at readings ``idx``.

    ``legs``: a simulated scan's ``truth["legs_robot_per_reading"]`` as an array.
    """
    return legs[idx].mean(axis=(0, 1))


def one_leg(ex, idx) -> bool:
    """Whether readings ``idx`` of a simulated scan hit one of the person's legs, not both."""
    labels = {ex.scan.truth["labels"][i] for i in np.asarray(idx)}
    return ("leg0" in labels) != ("leg1" in labels)


def truth_placed(max_error: float = 0.35, only_one_leg: bool = False):
    """:func:`truth_choice`, and the chosen fix placed at the truth.

    The candidate the truth chooses is moved to the true leg-pair centre at
    its readings (``only_one_leg``: only a candidate whose readings hit one
    of the legs and not the other, :func:`one_leg`; the others keep the
    loop's placement).  Against :func:`truth_choice` it measures what the
    placement of the fixes costs the follower, with detection and choice
    perfect.
    """
    referee = truth_choice(max_error)

    def choose(ex, candidates):
        got = referee(ex, candidates)
        if got is None or (only_one_leg and not one_leg(ex, got[2])):
            return got
        legs = np.asarray(ex.scan.truth["legs_robot_per_reading"])
        return (got[0], true_centre(legs, got[2]), got[2], got[3])

    return choose


def run_one(
    env: str, seed: int, cycles: int, noise_m: Optional[float], config: Config
) -> Dict[str, Any]:
    """One run; ``noise_m`` None is the loop's own fixes."""
    from hll.loop import run_loop, summarize
    from hll.platform import SimPlatform
    from hll.sim import Simulator

    sim = Simulator(env, seed=seed, config=config)
    source = None
    if noise_m is not None:
        source = oracle_fixes(sim, noise_m, np.random.default_rng([seed, 7]))
    res = run_loop(
        SimPlatform(sim),
        cycles=cycles,
        method="newton",
        seed=seed,
        config=config,
        log=lambda line: None,
        fix_source=source,
    )
    s = summarize(res)
    return dict(
        env=env,
        seed=seed,
        noise=noise_m,
        cycles=s["cycles"],
        completed=s["reason"] == "cycles",
        on_person=s.get("track_ok_fraction", 0.0),
    )


def report(rows: Sequence[Dict[str, Any]], cycles: int) -> str:
    """A Markdown table: per fix source, runs that lasted all cycles, mean cycles, on person."""
    lines = [
        f"| fixes | runs | lasted {cycles} cycles | mean cycles | track on the person |",
        "|---|---|---|---|---|",
    ]
    for noise in dict.fromkeys(r["noise"] for r in rows):
        rs = [r for r in rows if r["noise"] == noise]
        name = "the loop's own" if noise is None else f"truth + {100 * noise:.0f} cm noise"
        lines.append(
            f"| {name} | {len(rs)} | {sum(r['completed'] for r in rs)} | "
            f"{np.mean([r['cycles'] for r in rs]):.1f} | "
            f"{100 * np.mean([r['on_person'] for r in rs]):.0f} % |"
        )
    return "\n".join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m hll.experiments.follow_oracle``; 0 on success, 2 on bad arguments."""
    inv = command.Invocation.of("python -m hll.experiments.follow_oracle", argv)
    ap = command.parser(__doc__.splitlines()[0])
    ap.add_argument("--noise", type=float, nargs="+", default=[0.05, 0.10], help="m")
    ap.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1 per map")
    ap.add_argument("--cycles", type=int, default=60)
    command.add_envs(ap, choices=ENVS)
    command.add_jobs(ap)
    add_settings(ap, "the loop and the simulator of every run")
    a = ap.parse_args(inv.argv)
    if a.seeds < 1 or a.cycles < 1 or any(n < 0 for n in a.noise):
        return inv.fail("--seeds, --cycles >= 1 and --noise >= 0", "follow_oracle")
    try:
        cfg = with_settings(DEFAULT, a.settings)
    except ValueError as exc:
        return inv.fail(exc)
    runs = list(itertools.product([None, *a.noise], a.envs, range(a.seeds)))

    def one(run):
        noise, env, seed = run
        return run_one(env, seed, a.cycles, noise, cfg)

    rows = list(execute(one, runs, jobs=a.jobs))
    print(report(rows, a.cycles))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
