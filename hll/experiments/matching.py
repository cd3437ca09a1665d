"""Matching legs that really moved: rigid, known displacements re-sensed by the sonar.

Protocol (issue 5, the matching half).  In each built-in environment the
oracle follower keeps the walking person in range; then, per pair:

1. the person is frozen (``Simulator.sweep(hold=True)``) and swept: the
   *reference* scan;
2. a true z = (dx, dy, phi) is drawn uniformly from a box (the paper's
   initial-error boxes of §VI-A: Experiment 1 is ±0.05 m / ±9°, Experiment 5
   ±0.25 m / ±45°) and the frozen leg pair is moved rigidly by the inverse
   of z about the sensor (``Simulator.displace_person``), so that z maps the
   *current* leg points onto the reference ones (Eq. 5) exactly;
3. the displaced person is swept again: the *current* scan.  The legs are
   re-sensed in the new place, so the cone's arcs, dropouts, occlusion by
   the other leg and the distractors act as on the robot.

Draws that would put a leg centre outside 0.20-0.65 m of the sensor, outside
±70° of the robot's heading or into a static object are redrawn (so the
boxes are sampled conditionally on the legs staying in the sonar's view).

Both scans are then extracted as the robot loop does (DBSCAN, SCE between
the pair, EFBLR: column ``efblr``) and, to isolate matching from detection,
also by the simulator's truth labels (every reading whose first return is a
target leg: column ``oracle``).  Newton starts at z0 = 0 and the
metaheuristics search the box z0 ± ``MatchConfig.search_half_width`` (the
paper's ±0.25 m / ±45°) around z0 = 0, as in the loop.

A pair is a *success* when |dx|, |dy| < 0.075 m and |phi| < 0.075 rad (the
paper's thresholds); ``given legs`` is the success rate over the pairs where
extraction found legs in both scans, *translation ok* and *rotation ok* the
rate of each half of the test on those pairs, and the median errors are over
those pairs too.  ``legs`` is the fraction of pairs with legs in both scans.

*Static protocol* (``--protocols static``, on by default): the static
triples of :mod:`hll.experiments.extraction` (two sweeps of one frozen
posture, true z = 0, and a third after the person moved on, for SCE; same
simulator stream and seed) are matched with each variant too, the leg
centres included (:func:`static_triples`, :func:`evaluate_static`): a mode
that helps moving pairs must not break what the paper's sNDT gets right.

``python -m hll.experiments.matching --pairs 100 --out docs/matching.md``;
``--variants`` adds rows for the variants of :data:`VARIANTS` (grid, RANSAC,
point placement, symmetric matching, the leg centres'
closed-form registration of ``MatchConfig.centres``).
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, replace
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from hll.cli import add_settings
from hll.config import DEFAULT, Config, with_settings
from hll.experiments import command
from hll.experiments import extraction as _extraction
from hll.experiments.campaign import progress
from hll.experiments.command import ENVS
from hll.match import match_points
from hll.pipeline import LegExtraction, extract_legs, leg_centres, leg_points
from hll.scan import Scan

THRESH = np.array([0.075, 0.075, 0.075])
#: Boxes of the true z: (half width of dx and dy [m], of phi [deg]); the
#: paper's Experiments 1, 2 and 5 (§VI-A).
BOXES = ((0.05, 9.0), (0.10, 18.0), (0.25, 45.0))
EXTRACTIONS = ("efblr", "oracle")
#: ``--protocols``: the displaced pairs (:func:`make_pairs`) and the static
#: triples of the extraction experiment (:func:`static_triples`).
PROTOCOLS = ("moving", "static")
#: The key of the static protocol's results in place of a box (:func:`run`).
STATIC = "static"
#: The peer matcher ``--methods ... icp``: point-to-point ICP (:mod:`hll.icp`, ``hll[icp]``).
ICP = "icp"
#: Where a displaced leg centre may be: range (m) from the sensor, bearing (rad).
LEG_RANGE = (0.20, 0.65)
LEG_BEARING = math.radians(70.0)


@dataclass
class Pair:
    """One reference/current scan pair with its true z."""

    env: str
    box: Tuple[float, float]
    ref: Scan
    cur: Scan
    z: np.ndarray
    legs_moved: float  # mean displacement (m) of the two leg centres


def _truth(scan: Scan) -> Dict[str, Any]:
    """The simulator's ground truth of ``scan``; a ValueError for a scan without one."""
    if scan.truth is None:
        raise ValueError("needs a simulated scan: this one has no ground truth (Scan.truth)")
    return scan.truth


def _rot(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def _legs_fit(sim, legs_robot: np.ndarray) -> bool:
    """Whether leg centres (2, 2) in the robot frame are in view and in free space."""
    d = np.hypot(legs_robot[:, 0], legs_robot[:, 1])
    b = np.arctan2(legs_robot[:, 1], legs_robot[:, 0])
    if np.any(d < LEG_RANGE[0]) or np.any(d > LEG_RANGE[1]) or np.any(np.abs(b) > LEG_BEARING):
        return False
    x, y, th = sim.sensor_pose
    w = legs_robot @ _rot(th).T + (x, y)
    rad = float(sim.person.leg_radius)
    return all(sim.world.clearance(float(p[0]), float(p[1])) > rad + 0.01 for p in w)


def make_pairs(
    env: str,
    n: int,
    box: Tuple[float, float],
    seed: int,
    config: Config = DEFAULT,
    max_tries: int = 200,
) -> List[Pair]:
    """``n`` held, rigidly displaced, re-sensed pairs in ``env`` with z drawn from ``box``.

    Parameters
    ----------
    env : str
        A built-in environment (with its distractors).
    n : int
        Pairs wanted.
    box : (float, float)
        Half widths of the uniform draw of z: (dx and dy [m], phi [deg]).
    seed : int
        Seeds the simulator and the draws of z: one seed, one set of pairs.
    config : Config
        Parameters (the simulator's ``config.sim``).
    max_tries : int
        Draws of z per pair before the person walks on for another posture.

    Returns
    -------
    list of Pair
    """
    from hll.sim import Simulator

    sim = Simulator(env, seed=seed, config=config)
    rng = np.random.default_rng([seed, int(round(1000 * box[0])), int(round(10 * box[1]))])
    half = np.array([box[0], box[0], math.radians(box[1])])
    pairs: List[Pair] = []
    while len(pairs) < n:
        sim.follow_person(distance=float(rng.uniform(0.15, 0.35)))
        legs = sim.legs_world()
        if legs is None:
            raise ValueError(f"make_pairs: world {sim.world.name!r} has no person to displace")
        at = sim.sensor_pose
        ref_legs = (legs - at[:2]) @ _rot(at[2])
        if not _legs_fit(sim, ref_legs):
            sim.follow_person()
            continue
        for _ in range(max_tries):
            z = rng.uniform(-half, half)
            cur_legs = (ref_legs - z[:2]) @ _rot(z[2])  # m = R(phi)^T (n - t)
            if _legs_fit(sim, cur_legs):
                break
        else:
            continue
        a = sim.sweep(hold=True)
        # the legs' motion: rotation by -phi about the sensor, then -R(-phi) t
        d = -_rot(-z[2]) @ z[:2]
        z_sim = sim.displace_person(d[0], d[1], -z[2], centre=(0.0, 0.0))
        b = sim.sweep(hold=True)
        sim.reset_person_displacement()
        moved = float(np.mean(np.hypot(*(np.array(_truth(b)["legs_robot"]) - ref_legs).T)))
        pairs.append(Pair(env, box, a, b, z_sim, moved))
    return pairs


def oracle_segments(scan: Scan) -> List[Tuple[int, int]]:
    """Runs (first, last index) of consecutive readings labelled with one target leg."""
    lab = _truth(scan)["labels"]
    segs: List[Tuple[int, int]] = []
    start = None
    for i in range(len(lab) + 1):
        cur = lab[i] if i < len(lab) else None
        prev = lab[i - 1] if i > 0 else None
        if start is not None and cur != prev:
            segs.append((start, i - 1))
            start = None
        if start is None and cur in ("leg0", "leg1"):
            start = i
    return segs


def oracle_leg_segments(scan: Scan) -> List[Tuple[int, int]]:
    """The longest run (first, last index) of each target leg label: one segment per leg.

    A leg's readings can be broken by the other leg's nearer ones, by a
    stray echo, or show up as a lone far return inside the nearer leg's
    arc; its longest run is the arc as EFBLR would cut it.  Legs not seen
    are left out; sorted by first index.
    """
    best: Dict[str, Tuple[int, int]] = {}
    lab = _truth(scan)["labels"]
    for a, z in oracle_segments(scan):
        if lab[a] not in best or z - a > best[lab[a]][1] - best[lab[a]][0]:
            best[lab[a]] = (a, z)
    return sorted(best.values())


def _error(z_est: np.ndarray, z_true: np.ndarray) -> np.ndarray:
    if not np.all(np.isfinite(z_est)):
        return np.full(3, np.inf)
    e = np.abs(z_est - z_true)
    e[2] = abs(math.remainder(z_est[2] - z_true[2], 2 * math.pi))
    return e


def evaluate(
    pairs: Sequence[Pair],
    methods: Sequence[str],
    config: Config = DEFAULT,
    seed: int = 0,
    extractions: Sequence[str] = EXTRACTIONS,
) -> Dict[Tuple[str, str], np.ndarray]:
    """Errors per (extraction, method): rows (|dx|, |dy|, |phi| error, status ok 1/0).

    Rows of NaN where extraction found no legs in a scan; errors inf where
    the match gave no estimate.
    """
    out: Dict[Tuple[str, str], np.ndarray] = {}
    pts: Dict[str, List[Optional[Tuple[np.ndarray, ...]]]] = {}
    for ex in extractions:
        rows: List[Optional[Tuple[np.ndarray, ...]]] = []
        for p in pairs:
            if ex == "efblr":
                er, ec = extract_legs(p.ref, p.cur, config=config)
                if er.target is None or ec.target is None:
                    rows.append(None)
                    continue
                cr = leg_centres(p.ref, er.target.segments, config)
                cc = leg_centres(p.cur, ec.target.segments, config)
                rows.append((er.points, ec.points, cr, cc))
            else:
                pr = leg_points(p.ref, oracle_segments(p.ref), config)
                pc = leg_points(p.cur, oracle_segments(p.cur), config)
                cr = leg_centres(p.ref, oracle_leg_segments(p.ref), config)
                cc = leg_centres(p.cur, oracle_leg_segments(p.cur), config)
                rows.append((pr, pc, cr, cc) if min(len(pr), len(pc)) >= 3 else None)
        pts[ex] = rows
    for ex in extractions:
        for m in methods:
            errs = []
            for k, (p, rc) in enumerate(zip(pairs, pts[ex])):
                if rc is None:
                    errs.append(np.full(4, np.nan))  # extraction failure
                    continue
                z, ok = _register(m, rc[0], rc[1], rc[2], rc[3], seed + k, config)
                errs.append(np.append(_error(z, p.z), float(ok)))
            out[(ex, m)] = np.array(errs).reshape(-1, 4)
    return out


def _register(m: str, ref, cur, ref_centres, cur_centres, seed: int, config: Config):
    """``(z, ok)`` of matcher ``m``: an optimizer of :mod:`hll.optimize`, or ``"icp"``.

    ICP (:func:`hll.icp.icp_match`, the peer) gets the same leg points; its
    ``ok`` is its own convergence (it has no evidence status).
    """
    if m == ICP:
        from hll.icp import icp_match

        return icp_match(ref, cur)
    loc = match_points(ref, cur, method=m, seed=seed, config=config,
                       ref_centres=ref_centres, cur_centres=cur_centres)  # fmt: skip
    return loc.z, loc.ok


@dataclass
class StaticTriple:
    """One static triple of :mod:`hll.experiments.extraction` (true z = 0), extracted."""

    env: str
    ref: Scan
    cur: Scan
    ref_legs: LegExtraction  # of ref (SCE against cur, motion scan)
    cur_legs: LegExtraction


@contextlib.contextmanager
def _recording_extract_legs(calls: list):
    """Record every ``extract_legs`` call :mod:`hll.experiments.extraction` makes."""
    real = _extraction.extract_legs

    def recording(a, b, *args, **kwargs):
        res = real(a, b, *args, **kwargs)
        calls.append((a, b, kwargs.get("motion"), res))
        return res

    _extraction.extract_legs = recording  # type: ignore[assignment]
    try:
        yield calls
    finally:
        _extraction.extract_legs = real


def static_triples(env: str, n: int, seed: int, config: Config = DEFAULT) -> List[StaticTriple]:
    """The ``n`` static triples of ``python -m hll.experiments.extraction`` in ``env``.

    The extraction experiment interleaves a walking pair and a static triple
    per step on one simulator stream; rather than copying its loop, its
    :func:`hll.experiments.extraction.evaluate_env` is run with no methods
    while its ``extract_legs`` calls are recorded, and the static ones (those
    given the third, ``motion`` sweep) are kept: the same sweeps and the same
    extractions as there, for the same ``seed`` and ``config``.

    Parameters
    ----------
    env : str
        A built-in environment.
    n : int
        Triples (the extraction experiment's ``--pairs``).
    seed : int
        The extraction experiment's ``--seed``.
    config : Config
        Parameters (simulator and extraction).

    Returns
    -------
    list of StaticTriple
    """
    with _recording_extract_legs([]) as calls:
        _extraction.evaluate_env(env, n, seed, (), config)
    return [StaticTriple(env, a, b, ra, rb)
            for a, b, motion, (ra, rb) in calls if motion is not None]  # fmt: skip


def evaluate_static(
    triples: Sequence[StaticTriple],
    methods: Sequence[str],
    config: Config = DEFAULT,
    seed: int = 0,
) -> Dict[Tuple[str, str], np.ndarray]:
    """Rows (errors from z = 0, status ok) per ("efblr", method), as :func:`evaluate`.

    Matched as the extraction experiment does (its per-triple seed,
    ``seed + k``), with the targets' leg centres passed on, so that
    ``config.match.centres`` acts.
    """
    out: Dict[Tuple[str, str], np.ndarray] = {}
    for m in methods:
        errs = []
        for k, t in enumerate(triples):
            er, ec = t.ref_legs, t.cur_legs
            if er.target is None or ec.target is None:
                errs.append(np.full(4, np.nan))
                continue
            cr = leg_centres(t.ref, er.target.segments, config)
            cc = leg_centres(t.cur, ec.target.segments, config)
            z, ok = _register(m, er.points, ec.points, cr, cc, seed + k, config)
            errs.append(np.append(_error(z, np.zeros(3)), float(ok)))
        out[("efblr", m)] = np.array(errs).reshape(-1, 4)
    return out


def summarise(e: np.ndarray) -> Dict[str, float]:
    """Success figures of rows of :func:`evaluate` (NaN rows: no legs; inf: no estimate).

    With a fourth column (status ``ok``), also the status as a classifier of
    success, given legs: ``ok_rate`` (share declared ok), ``precision``
    (correct among ok) and ``recall`` (ok among correct).
    """
    flags = e[:, 3] if e.shape[1] > 3 else None
    e = e[:, :3]
    legs = ~np.any(np.isnan(e), axis=1)
    g = e[legs]
    ok = np.all(g < THRESH, axis=1)
    fin = np.all(np.isfinite(g), axis=1)
    med = np.median(g[fin], axis=0) if fin.any() else np.full(3, np.nan)
    p90 = np.percentile(g[fin][:, 2], 90) if fin.any() else np.nan
    n_g = max(len(g), 1)
    return {
        "n": len(e),
        "legs": legs.mean() if len(e) else 0.0,
        "success": ok.sum() / max(len(e), 1),
        "given_legs": ok.sum() / n_g,
        "trans_ok": np.all(g[:, :2] < 0.075, axis=1).sum() / n_g,
        "rot_ok": (g[:, 2] < 0.075).sum() / n_g,
        "med_dx": med[0],
        "med_dy": med[1],
        "med_phi": med[2],
        "p90_phi": p90,
        **_classifier(ok, None if flags is None else flags[legs] > 0.5),
    }


def _classifier(correct: np.ndarray, declared: Optional[np.ndarray]) -> Dict[str, float]:
    """The status as a classifier of correctness (NaN without statuses or cases)."""
    if declared is None:
        return {"ok_rate": np.nan, "precision": np.nan, "recall": np.nan}
    tp = float((correct & declared).sum())
    return {
        "ok_rate": float(declared.mean()) if len(declared) else np.nan,
        "precision": tp / declared.sum() if declared.any() else np.nan,
        "recall": tp / correct.sum() if correct.any() else np.nan,
    }


def _pct(v: float, digits: int = 0) -> str:
    return f"{100 * v:.{digits}f} %"


def _med(s: Dict[str, float]) -> str:
    return f"{1000 * s['med_dx']:.0f}, {1000 * s['med_dy']:.0f}, {1000 * s['med_phi']:.0f}"


def _box_name(box) -> str:
    if box == STATIC:
        return "static (z = 0)"
    return f"±{box[0]:.2f} m / ±{box[1]:g}°"


HEADER = (
    "| environment | box | extraction | method | legs | given legs | translation ok "
    "| rotation ok | all pairs | median dx, dy, phi | p90 phi |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|"
)


def table_rows(env: str, box, res: Dict[Tuple[str, str], np.ndarray]) -> List[str]:
    """Markdown rows of one (environment, box); static rows with one decimal."""
    d = 1 if box == STATIC else 0
    lines = []
    for (ex, m), e in res.items():
        s = summarise(e)
        lines.append(
            f"| {env} | {_box_name(box)} | {ex} | {m} | {_pct(s['legs'], d)} | "
            f"**{_pct(s['given_legs'], d)}** | {_pct(s['trans_ok'], d)} | "
            f"{_pct(s['rot_ok'], d)} | {_pct(s['success'], d)} | {_med(s)} | "
            f"{1000 * s['p90_phi']:.0f} |"
        )
    return lines


# -- variants -------------------------------------------------------------------------


def _ndt(**kw) -> Callable[[Config], Config]:
    return lambda c: replace(c, ndt=replace(c.ndt, **kw))


def _match(**kw) -> Callable[[Config], Config]:
    return lambda c: replace(c, match=replace(c.match, **kw))


#: Variant name → (what it changes, config transform).
VARIANTS: Dict[str, Tuple[str, Callable[[Config], Config]]] = {
    "default": ("the defaults of hll.config", lambda c: c),
    "cell0.05": ("NDT cell 5 cm", _ndt(cell_size=0.05)),
    "cell0.15": ("NDT cell 15 cm", _ndt(cell_size=0.15)),
    "cell0.20": ("NDT cell 20 cm", _ndt(cell_size=0.20)),
    "cell0.30": ("NDT cell 30 cm", _ndt(cell_size=0.30)),
    "k0.1": ("narrowness 0.1", _ndt(narrowness=0.1)),
    "k1.0": ("narrowness 1.0 (isotropic cells)", _ndt(narrowness=1.0)),
    "chi2_9.2": ("RANSAC gate chi2 99 % (9.21)", _ndt(ransac_chi2=9.21)),
    "chi2_3.2": ("RANSAC gate chi2 80 % (3.22)", _ndt(ransac_chi2=3.22)),
    "no_gf": ("no RANSAC/GF on the current points", _ndt(filter_current=False)),
    "minpts5": ("cells need 5 points", _ndt(min_points=5)),
    "compress": ("beam-aware: arcs shrunk to leg size", _match(point_placement="compress")),
    "circle": ("beam-aware: points on a leg-circle model", _match(point_placement="circle")),
    "symmetric": ("both scans' fields: SF_rf(z) + SF_cr(z^-1)", _match(symmetric=True)),
    "centres": (
        "closed-form 2-point registration of occlusion-aware leg centres",
        _match(centres="closed"),
    ),
    "centres_any": (
        "centres, without the leg-separation check",
        _match(centres="closed", centres_tol=float("inf")),
    ),
    "centres_seed": ("the method started at the centres' z", _match(centres="seed")),
    "centres_best": ("the method, or the centres' z if its SF is lower", _match(centres="best")),
    "centres_fit": (
        "the method, or the centres' z if its fit is poor (centres_fit 0.90)",
        _match(centres="fit"),
    ),
    "centres_fit0.95": (
        "centres_fit with centres_fit = 0.95",
        _match(centres="fit", centres_fit=0.95),
    ),
    "centres_fit0.98": (
        "centres_fit with centres_fit = 0.98",
        _match(centres="fit", centres_fit=0.98),
    ),
    "centres_symfit": (
        "the method, or the centres' z if its fit of both scans is poor (centres_symfit 0.93, "
        "tlt_split 3)",
        _match(centres="symfit"),
    ),
    "centres_symfit0.90": (
        "centres_symfit with centres_symfit = 0.90",
        _match(centres="symfit", centres_symfit=0.90),
    ),
    "centres_symfit0.96": (
        "centres_symfit with centres_symfit = 0.96",
        _match(centres="symfit", centres_symfit=0.96),
    ),
    "centres_symfit_tol0.02": (
        "centres_symfit with centres_tol = 0.02",
        _match(centres="symfit", centres_tol=0.02),
    ),
    "centres_symfit_tlt": (
        "centres_symfit, a TLT arc wider than one leg by 3 steps split in two (tlt_split 3)",
        _match(centres="symfit", tlt_split=3.0),
    ),
    "centres_symfit_notlt": (
        "centres_symfit with no TLT split (tlt_split None; symfit before the split)",
        _match(centres="symfit", tlt_split=None),
    ),
    "centres_symfit_tlt2": (
        "centres_symfit_tlt with tlt_split = 2",
        _match(centres="symfit", tlt_split=2.0),
    ),
    "centres_symfit_tlt5": (
        "centres_symfit_tlt with tlt_split = 5",
        _match(centres="symfit", tlt_split=5.0),
    ),
    "centres_notlt": (
        "centres (closed) with no TLT split (tlt_split None)",
        _match(centres="closed", tlt_split=None),
    ),
    "circle+symmetric": (
        "leg-circle points and both fields",
        _match(point_placement="circle", symmetric=True),
    ),
}


def run(
    envs: Sequence[str],
    boxes: Sequence[Tuple[float, float]],
    pairs: int,
    seed: int,
    methods: Sequence[str],
    variants: Sequence[str],
    extractions: Sequence[str] = EXTRACTIONS,
    config: Config = DEFAULT,
    protocols: Sequence[str] = ("moving",),
    triples: Optional[int] = None,
    show_progress: bool = False,
) -> Dict[str, Dict[Tuple[str, object], Dict[Tuple[str, str], np.ndarray]]]:
    """Errors by variant, (environment, box), (extraction, method).

    With ``"static"`` in ``protocols``, each variant also has the key
    (environment, :data:`STATIC`): ``triples`` (default ``pairs``) static
    triples per environment (:func:`static_triples`, the extraction
    experiment's stream for ``seed``), EFBLR extraction only.
    ``show_progress``: a bar on stderr (a terminal only) counting the sets
    of pairs simulated, then evaluated.
    """
    keys = [(e, b) for e in envs for b in boxes] if "moving" in protocols else []
    static_envs = list(envs) if STATIC in protocols else []
    total = (1 + len(variants)) * (len(keys) + len(static_envs))
    out: Dict[str, Dict] = {}
    with progress(total=total, label="matching", unit="set", enabled=show_progress) as bar:
        data = {}
        for e, b in keys:
            data[(e, b)] = make_pairs(e, pairs, b, seed, config)
            bar.update()
        static = {}
        n_static = pairs if triples is None else triples
        for e in static_envs:
            static[e] = static_triples(e, n_static, seed, config)
            bar.update()
        for v in variants:
            cfg = VARIANTS[v][1](config)
            out[v] = {}
            for k, p in data.items():
                out[v][k] = evaluate(p, methods, cfg, seed, extractions)
                bar.update()
            for e, t in static.items():
                out[v][(e, STATIC)] = evaluate_static(t, methods, cfg, seed)
                bar.update()
    return out


def _run_env(job: Tuple) -> Dict:
    env, args, kwargs = job
    return run([env], *args, **kwargs)


def run_jobs(jobs: int, envs: Sequence[str], *args, **kwargs) -> Dict:
    """:func:`run`, one environment per worker process when ``jobs`` > 1 (same results).

    Every environment's pairs, triples and matches depend only on the
    seed and the environment, so running them apart and merging gives
    what one process gives.
    """
    if jobs <= 1 or len(envs) <= 1:
        return run(envs, *args, **kwargs)
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=min(jobs, len(envs))) as pool:
        parts = list(pool.map(_run_env, [(e, args, kwargs) for e in envs]))
    out: Dict[str, Dict] = {}
    for part in parts:
        for v, res in part.items():
            out.setdefault(v, {}).update(res)
    return {v: {k: out[v][k] for k in _order(out[v], envs)} for v in out}


def _order(res: Dict, envs: Sequence[str]) -> List:
    """Keys of ``res`` in :func:`run`'s order: moving (env, box) first, then static."""
    moving = [k for e in envs for k in res if k[0] == e and k[1] != STATIC]
    return moving + [k for e in envs for k in res if k[0] == e and k[1] == STATIC]


def pooled(res: Dict[Tuple[str, Tuple[float, float]], Dict[Tuple[str, str], np.ndarray]], box,
           ex: str, m: str) -> Dict[str, float]:  # fmt: skip
    """Summary over all environments of one box, extraction and method."""
    e = np.concatenate([r[(ex, m)] for (env, b), r in res.items() if b == box])
    return summarise(e)


def report(results, envs, boxes, methods, extractions, header: str, base: str = "Defaults") -> str:
    """The Markdown report: per-environment tables of ``default``, then the variants.

    Static-protocol results (key :data:`STATIC`) get their own tables: per
    environment for ``default``, pooled for every variant.  ``base`` names
    the ``default`` variant's config in the headings (``--set`` changes it).
    """
    lines = [header, ""]
    first: Dict = next(iter(results.values()), {})
    moving = any(b != STATIC for _, b in first)
    static = any(b == STATIC for _, b in first)
    if "default" in results and moving:
        lines += [f"### {base}, per environment", "", HEADER]
        for env in envs:
            for box in boxes:
                lines += table_rows(env, box, results["default"][(env, box)])
        lines.append("")
    cols = (
        "| variant | what | box | extraction | method | given legs | translation ok "
        "| rotation ok | median dx, dy, phi | p90 phi |",
        "|---|---|---|---|---|---|---|---|---|---|",
    )
    if moving:
        lines += [
            "### Variants, all environments pooled (given legs; translation ok; rotation ok; "
            "median phi error [mrad])",
            "",
            *cols,
        ]
        for v, res in results.items():
            for box in boxes:
                lines += _pooled_rows(v, res, box, extractions, methods)
        lines.append("")
    if static:
        if "default" in results:
            lines += [
                f"### Static protocol (z = 0), {base[:1].lower() + base[1:]}, per environment",
                "",
                HEADER,
            ]
            for env in envs:
                lines += table_rows(env, STATIC, results["default"][(env, STATIC)])
            lines.append("")
        lines += ["### Static protocol (z = 0), all environments pooled", "", *cols]
        for v, res in results.items():
            lines += _pooled_rows(v, res, STATIC, ("efblr",), methods)
        lines.append("")
    lines += classifier_table(results, boxes, methods, extractions, static)
    return "\n".join(lines).rstrip("\n")


def classifier_table(results, boxes, methods, extractions, static: bool) -> List[str]:
    """Markdown: the status as a classifier of success, given legs, pooled over environments.

    Per variant, extraction, method and box (static EFBLR only), then all
    moving boxes together and everything together: correct %, ``ok`` %,
    precision (correct among ``ok``) and recall (``ok`` among correct).
    """
    lines = [
        "### Status as a classifier of success (given legs, all environments pooled)",
        "",
        "| variant | extraction | method | box | pairs | correct | ok | correct among ok "
        "| ok among correct |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for v, res in results.items():
        for ex in extractions:
            for m in methods:
                groups = [(b, [b]) for b in boxes]
                if static and ex == "efblr":
                    groups.append((STATIC, [STATIC]))
                groups.append(("all moving boxes", list(boxes)))
                if static and ex == "efblr":
                    groups.append(("all, static included", [*boxes, STATIC]))
                for name, keys in groups:
                    rows = [r[(ex, m)] for (env, b), r in res.items() if b in keys and (ex, m) in r]
                    if not rows:
                        continue
                    e = np.concatenate(rows)
                    s = summarise(e)
                    n = int((~np.any(np.isnan(e[:, :3]), axis=1)).sum())
                    label = _box_name(name) if name in (STATIC, *boxes) else name
                    lines.append(
                        f"| {v} | {ex} | {m} | {label} | {n} | {_pct(s['given_legs'], 1)} | "
                        f"{_pct(s['ok_rate'], 1)} | **{_pct(s['precision'], 1)}** | "
                        f"**{_pct(s['recall'], 1)}** |"
                    )
    lines.append("")
    return lines


def _pooled_rows(v, res, box, extractions, methods) -> List[str]:
    d = 1 if box == STATIC else 0
    rows = []
    for ex in extractions:
        for m in methods:
            s = pooled(res, box, ex, m)
            rows.append(
                f"| {v} | {VARIANTS[v][0]} | {_box_name(box)} | {ex} | {m} | "
                f"**{_pct(s['given_legs'], d)}** | {_pct(s['trans_ok'], d)} | "
                f"{_pct(s['rot_ok'], d)} | {_med(s)} | {1000 * s['p90_phi']:.0f} |"
            )
    return rows


def _parse_box(text: str) -> Tuple[float, float]:
    m, d = text.split(":")
    return float(m), float(d)


def main(argv: Optional[List[str]] = None) -> int:
    """``python -m hll.experiments.matching``: print (and write) the Markdown report."""
    inv = command.Invocation.of("python -m hll.experiments.matching", argv)
    ap = command.parser(__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=100, help="pairs per environment and box")
    command.add_seed(ap, 1)
    command.add_envs(ap, choices=ENVS)
    ap.add_argument("--boxes", nargs="+", type=_parse_box, default=list(BOXES),
                    help="boxes of z as METRES:DEGREES, e.g. 0.25:45")  # fmt: skip
    ap.add_argument("--methods", nargs="+", default=["newton", "cednlgsa"])
    ap.add_argument("--extractions", nargs="+", default=list(EXTRACTIONS), choices=EXTRACTIONS)
    ap.add_argument("--variants", nargs="+", default=["default"], choices=sorted(VARIANTS))
    ap.add_argument("--protocols", nargs="+", default=list(PROTOCOLS), choices=PROTOCOLS,
                    help="moving pairs and/or the extraction experiment's static triples "
                    "(--triples of them per environment)")  # fmt: skip
    ap.add_argument("--triples", type=int, default=None,
                    help="static triples per environment (default: --pairs)")  # fmt: skip
    ap.add_argument("--jobs", type=int, default=1,
                    help="worker processes, one environment each (default 1)")  # fmt: skip
    add_settings(ap, "the base of every --variants and of the simulated pairs")
    command.add_report_file(ap)
    command.add_no_progress(ap)
    args = ap.parse_args(inv.argv)
    if args.jobs < 1:
        ap.error(f"--jobs must be >= 1, got {args.jobs}")
    try:
        cfg = with_settings(DEFAULT, args.settings)
    except ValueError as exc:
        return inv.fail(exc)
    t0 = time.perf_counter()
    res = run_jobs(args.jobs, args.envs, args.boxes, args.pairs, args.seed, args.methods,
                   args.variants, args.extractions, config=cfg, protocols=args.protocols,
                   triples=args.triples, show_progress=not args.no_progress)  # fmt: skip
    head = f"`{inv.line().strip()}` ({time.perf_counter() - t0:.0f} s)"
    base = "Defaults" if not args.settings else "Defaults with " + ", ".join(args.settings)
    rep = report(res, args.envs, args.boxes, args.methods, args.extractions, head, base)
    command.print_report(rep, args.out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
