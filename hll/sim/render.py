"""Draw a simulated world, the robot, the people and one sweep to a PNG.

Needs matplotlib (the ``plot`` extra), imported only when called::

    python -m hll.sim.render --env room --seed 1 --out /tmp/room.png
"""

from __future__ import annotations

import argparse
import math
import os
from typing import List, Optional, Union

import numpy as np

from hll.scan import Scan

PathLike = Union[str, "os.PathLike[str]"]

MATERIAL_COLOURS = {
    "concrete": "#7f7f7f",
    "glass": "#17becf",
    "steel": "#1f3b73",
    "plaster": "#bcbd22",
    "wood": "#8c564b",
    "cardboard": "#d2a45a",
    "stone": "#4d4d4d",
}
LABEL_COLOURS = {
    "leg0": "#d62728",
    "leg1": "#ff7f0e",
    "cat": "#9467bd",
    "person2": "#e377c2",
    "static": "#2ca02c",
    "artifact": "#000000",
    "crosstalk": "#7f7f7f",
}


def render(sim, scan: Optional[Scan], path: PathLike, *, title: Optional[str] = None) -> None:
    """Write a three-panel PNG: the world, a close-up of one sweep, its range array.

    Parameters
    ----------
    sim : hll.sim.Simulator
        Gives the world, robot pose and actors (drawn at the sweep's mid time).
    scan : Scan, optional
        A sweep from ``sim`` (with ``truth``); None draws the world only.
    path : path
        Output PNG.
    title : str, optional
        Figure title (default: environment name and time).
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.patches import Circle, Polygon
    except ImportError as exc:  # pragma: no cover - optional extra
        raise ImportError("rendering needs matplotlib: pip install 'hll[plot]'") from exc

    world = sim.world
    truth = (scan.truth or {}) if scan is not None else {}
    t = truth.get("actor_time", sim.time - sim._held)  # the actors' clock (held sweeps)
    pose = np.asarray(truth.get("robot_pose", sim.robot_pose), dtype=float)
    sonar = np.asarray(truth.get("sensor_pose", sim.sensor_pose), dtype=float)
    fig = plt.figure(figsize=(15, 5.2))
    axes = [fig.add_subplot(1, 3, i + 1) for i in range(3)]

    def draw_static(ax):
        for s, m in zip(world.segments, world.segment_materials):
            ax.plot([s[0], s[2]], [s[1], s[3]], "-", color=MATERIAL_COLOURS.get(m, "k"), lw=2.2)
        for c, m in zip(world.circles, world.circle_materials):
            ax.add_patch(Circle(c[:2], c[2], color=MATERIAL_COLOURS.get(m, "k")))

    def draw_actors(ax, trail: bool):
        if sim.person is not None:
            if trail:
                p = sim.person.path.points
                ax.plot(p[:, 0], p[:, 1], ":", color="#d62728", lw=0.8)
            for i, leg in enumerate(sim.person.legs(t)):
                ax.add_patch(
                    Circle(leg, sim.person.leg_radius, fc="none", ec=LABEL_COLOURS[f"leg{i}"])
                )
        if sim.cat is not None:
            ax.add_patch(Circle(sim.cat.position(t), sim.cat.radius, fc="none", ec="#9467bd"))
        if sim.person2 is not None:
            for leg in sim.person2.legs(t):
                ax.add_patch(Circle(leg, sim.person2.leg_radius, fc="none", ec="#e377c2"))

    def draw_robot(ax):
        x, y, th = pose
        r = sim.config.robot.radius
        tri = np.array([[r, 0], [-0.7 * r, 0.6 * r], [-0.7 * r, -0.6 * r]])
        c, s = math.cos(th), math.sin(th)
        tri = tri @ np.array([[c, s], [-s, c]]) + [x, y]
        ax.add_patch(Polygon(tri, color="#1f77b4", alpha=0.8))
        ax.add_patch(
            Circle(
                (sonar[0], sonar[1]),
                sim.config.sonar.max_range,
                fc="none",
                ec="#1f77b4",
                ls="--",
                lw=0.6,
            )
        )

    ax = axes[0]
    draw_static(ax)
    draw_actors(ax, trail=True)
    draw_robot(ax)
    ax.set_aspect("equal")
    x0, y0, x1, y1 = world.bounds()
    ax.set_xlim(x0 - 0.3, x1 + 0.3)
    ax.set_ylim(y0 - 0.3, y1 + 0.3)
    ax.set_title(f"{world.name}: materials, path (dotted), robot, 80 cm range")
    handles = [
        plt.Line2D([], [], color=MATERIAL_COLOURS.get(m, "k"), lw=2.2, label=m)
        for m in sorted(set(world.segment_materials) | set(world.circle_materials))
    ]
    ax.legend(handles=handles, fontsize=7, loc="best")

    ax = axes[1]
    draw_static(ax)
    draw_actors(ax, trail=False)
    draw_robot(ax)
    if scan is not None:
        labels: List[Optional[str]] = truth.get("labels", [None] * len(scan))
        c, s = math.cos(sonar[2]), math.sin(sonar[2])
        ok = scan.valid
        xr = scan.ranges * np.cos(scan.bearings)
        yr = scan.ranges * np.sin(scan.bearings)
        xw, yw = sonar[0] + c * xr - s * yr, sonar[1] + s * xr + c * yr
        for lab, col in LABEL_COLOURS.items():
            m = ok & np.array([q == lab for q in labels])
            if m.any():
                ax.plot(xw[m], yw[m], ".", color=col, ms=5, label=f"{lab} ({m.sum()})")
        # one beam cone, on the reading nearest the person (or straight ahead)
        k = len(scan) // 2
        if "legs_robot" in truth:
            mid = np.mean(truth["legs_robot"], axis=0)
            k = int(
                np.argmin(np.abs(np.angle(np.exp(1j * (scan.bearings - math.atan2(*mid[::-1]))))))
            )
        h = math.radians(sim.config.sonar.half_angle_deg)
        rr = sim.config.sonar.max_range
        for e in (-h, h):
            a = sonar[2] + scan.bearings[k] + e
            sx, sy = sonar[0], sonar[1]
            ax.plot([sx, sx + rr * math.cos(a)], [sy, sy + rr * math.sin(a)],
                    "-", color="#1f77b4", lw=0.5)  # fmt: skip
        ax.legend(fontsize=7, loc="upper left")
    ax.set_aspect("equal")
    ax.set_xlim(pose[0] - 1.0, pose[0] + 1.0)
    ax.set_ylim(pose[1] - 1.0, pose[1] + 1.0)
    pose_lab = truth.get("pose", "-")
    tm = truth.get("mid_time", sim.time)
    ax.set_title(f"sweep at t = {tm:.1f} s (legs at mid-sweep), pose {pose_lab}")

    ax = axes[2]
    if scan is not None:
        deg = np.degrees(scan.bearings)
        rg = np.where(scan.valid, scan.ranges, 0.70) * 100  # the paper's S_max for NaN
        ax.plot(deg, rg, "-", color="#aaaaaa", lw=0.8)
        labels = truth.get("labels", [None] * len(scan))
        for lab, col in LABEL_COLOURS.items():
            m = np.array([q == lab for q in labels])
            if m.any():
                ax.plot(deg[m], rg[m], "o", color=col, ms=3.5, label=lab)
        m = ~scan.valid
        ax.plot(deg[m], rg[m], "x", color="#aaaaaa", ms=3, label="no echo (70 cm)")
        ax.legend(fontsize=7)
    ax.set_xlabel("bearing (deg, counter-clockwise)")
    ax.set_ylabel("range (cm)")
    ax.set_ylim(0, 85)
    ax.set_title("range array (NaN drawn at S_max = 70 cm)")
    fig.suptitle(title or f"{world.name}, t = {truth.get('mid_time', sim.time):.1f} s")
    fig.tight_layout()
    fig.savefig(os.fspath(path), dpi=90)
    plt.close(fig)


def main(argv: Optional[List[str]] = None) -> int:
    """``python -m hll.sim.render --env NAME [--seed S] [--pairs K] --out FILE.png``."""
    from hll.sim.simulator import Simulator

    ap = argparse.ArgumentParser(prog="python -m hll.sim.render", description=__doc__)
    ap.add_argument("--env", default="room")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pairs", type=int, default=3, help="follow the person for K scan pairs first")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    sim = Simulator(a.env, rng=a.seed)
    scan = None
    for _ in range(max(a.pairs, 1)):
        sim.sweep()
        scan = sim.sweep()
        sim.follow_person()
    render(sim, scan, a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
