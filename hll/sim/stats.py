"""Figures of the simulated sensor per environment (``python -m hll.sim.stats``).

For each built-in environment, ``--pairs`` scan pairs taken as ``hll
simulate`` takes them (two sweeps at one robot pose, then the oracle
follower), and the same run with ideal sensing (every reflector echoes,
no noise; the robot's path is the same, since the follower steers on the
truth) to tell real dropouts from empty space:

- ``ms/sweep``: wall-clock time of one simulated sweep;
- ``echo``: readings with an echo; ``legs``, ``static``, ``artifact``:
  readings by label (share of all readings; ``crosstalk``, the late echoes
  of fast pings, is in the returned dict only);
- ``dropout``: share of the readings that see a static reflector within
  range under ideal sensing but give no echo, an artifact or crosstalk;
- ``both legs``: scans with at least 3 readings on each leg;
- ``far >80``: scans whose farther leg's surface is beyond 80 cm at
  mid-sweep;
- ``moved``: median displacement of the legs' midpoint between the two
  scans of a pair (mid-sweep to mid-sweep), and of the faster leg within
  one sweep;
- the leg poses (truth at mid-sweep).
"""

from __future__ import annotations

import argparse
import collections
import time
from dataclasses import replace
from typing import Any, Dict, List, Optional

import numpy as np

from hll._rng import resolve_rng
from hll.config import DEFAULT, SimConfig
from hll.sim.environments import BUILTIN
from hll.sim.simulator import Simulator


def ideal_config(cfg: SimConfig) -> SimConfig:
    """Every reflector echoes at any incidence; no noise, artifacts or spurious readings."""
    sonar = replace(cfg.sonar, noise_std=0.0, noise_rel=0.0, p_spurious=0.0, resolution=0.0)
    mats = tuple(
        replace(m, specular=False, max_incidence_deg=90.0, p_detect=1.0, p_multipath=0.0)
        for m in cfg.materials
    )
    return replace(cfg, sonar=sonar, materials=mats)


def environment_stats(
    name: str, pairs: int, rng: Any = None, cfg: Optional[SimConfig] = None, *, seed: Any = None
) -> Dict:
    """The figures above for one environment (``rng``, or its alias ``seed``, seeds both runs)."""
    rng = resolve_rng(rng, seed)
    cfg = cfg or DEFAULT.sim
    sim = Simulator(name, rng=rng, config=cfg)
    ideal = Simulator(name, rng=rng, config=ideal_config(cfg))
    n_read = 0
    counts: collections.Counter = collections.Counter()
    dropouts = static_ideal = 0
    both = far = 0
    poses: collections.Counter = collections.Counter()
    moved, within = [], []
    wall = []
    for _ in range(pairs):
        mids = []
        for _ in range(2):
            t0 = time.perf_counter()
            scan = sim.sweep()
            wall.append(time.perf_counter() - t0)
            ref = ideal.sweep()
            assert scan.truth is not None and ref.truth is not None  # a Simulator's sweeps
            lab = np.array(scan.truth["labels"], dtype=object)
            ilab = np.array(ref.truth["labels"], dtype=object)
            n_read += len(lab)
            counts.update("none" if q is None else q for q in lab)
            stat = ilab == "static"
            static_ideal += int(stat.sum())
            false = (lab == "artifact") | (lab == "crosstalk")
            dropouts += int((stat & ((lab == None) | false)).sum())  # noqa: E711
            both += int((lab == "leg0").sum() >= 3 and (lab == "leg1").sum() >= 3)
            lr = np.asarray(scan.truth["legs_robot"])
            far += int(np.hypot(*lr.T).max() - scan.truth["leg_radius"] > 0.80)
            poses[scan.truth["pose"]] += 1
            mids.append(np.asarray(scan.truth["legs_world"]).mean(axis=0))
            per = np.asarray(scan.truth["legs_robot_per_reading"])
            within.append(float(np.hypot(*(per[-1] - per[0]).T).max()))
        moved.append(float(np.hypot(*(mids[1] - mids[0]))))
        sim.follow_person()
        ideal.follow_person()
    n_scans = 2 * pairs
    legs = counts["leg0"] + counts["leg1"]
    return {
        "env": name,
        "ms_per_sweep": 1e3 * float(np.median(wall)),
        "echo": 1 - counts["none"] / n_read,
        "legs": legs / n_read,
        "static": counts["static"] / n_read,
        "artifact": counts["artifact"] / n_read,
        "crosstalk": counts["crosstalk"] / n_read,
        "distractor": (counts["cat"] + counts["person2"]) / n_read,
        "dropout": dropouts / max(static_ideal, 1),
        "both_legs": both / n_scans,
        "far_leg_out": far / n_scans,
        "moved_pair_m": float(np.median(moved)),
        "moved_sweep_m": float(np.median(within)),
        "poses": {p: poses[p] / n_scans for p in ("TLA", "SJM", "FWS", "TLT", "other")},
    }


def main(argv: Optional[List[str]] = None) -> int:
    """Print the table for all built-in environments."""
    ap = argparse.ArgumentParser(prog="python -m hll.sim.stats", description=__doc__)
    ap.add_argument("--pairs", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--step-deg", type=float, default=None, help="servo step (default 2)")
    ap.add_argument("--speed", type=float, default=None, help="walking speed (default 0.05)")
    a = ap.parse_args(argv)
    cfg = DEFAULT.sim
    if a.step_deg is not None:
        cfg = replace(cfg, servo=replace(cfg.servo, step_deg=a.step_deg))
    if a.speed is not None:
        cfg = replace(cfg, gait=replace(cfg.gait, speed=a.speed))
    head = (
        f"{'env':14s} {'ms/sweep':>8s} {'echo':>5s} {'legs':>5s} {'static':>6s} {'artif':>5s} "
        f"{'distr':>5s} {'dropout':>7s} {'both legs':>9s} {'far>80':>6s} {'moved pair':>10s} "
        f"{'in sweep':>8s}  poses TLA/SJM/FWS/TLT/other"
    )
    print(head)
    for name in BUILTIN:
        s = environment_stats(name, a.pairs, a.seed, cfg)
        p = "/".join(f"{100 * v:.0f}" for v in s["poses"].values())
        print(
            f"{name:14s} {s['ms_per_sweep']:8.2f} {100 * s['echo']:4.0f}% {100 * s['legs']:4.0f}% "
            f"{100 * s['static']:5.0f}% {100 * s['artifact']:4.1f}% {100 * s['distractor']:4.1f}% "
            f"{100 * s['dropout']:6.0f}% {100 * s['both_legs']:8.0f}% "
            f"{100 * s['far_leg_out']:5.0f}% "
            f"{s['moved_pair_m']:9.2f}m {s['moved_sweep_m']:7.2f}m  {p} %"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
