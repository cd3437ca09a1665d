"""Raw scan pair → target leg points → Localization (paper §II–IV)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

from hll._median import median
from hll._rng import resolve_rng
from hll.clustering import (
    Clusters,
    cluster_scan,
    common_span,
    moving_readings,
    stance_candidates,
    static_cluster_elimination,
    still_readings,
)
from hll.config import DEFAULT, Config, LegConfig, MatchConfig
from hll.legs import (
    LegPattern,
    find_leg_patterns,
    find_stance_patterns,
    merge_patterns,
    select_target,
)
from hll.match import Localization, check_match_options, match_points
from hll.scan import Scan, bearing_step


@dataclass
class LegExtraction:
    """What extraction found in one scan.

    Attributes
    ----------
    scan : Scan
        The raw scan.
    clusters : Clusters
        DBSCAN clusters (per reading labels, centroids).
    moving : (K,) bool ndarray
        Which clusters SCE kept as moving (C_mov).
    refined : Scan
        The scan with only moving clusters' readings (the rest NaN).
    patterns : list of LegPattern
        Every leg pattern EFBLR found in the refined scan.
    target : LegPattern or None
        The pattern taken as the target's legs.
    points : (M, 2) ndarray
        The target's leg points (robot frame, m); empty without a target.
    stance : (K,) bool ndarray
        Static clusters offered back to EFBLR as a possible standing leg
        (:func:`hll.clustering.stance_candidates`); their readings are not
        in ``refined``.
    split : (N,) bool ndarray
        Still readings of moving clusters that gave no pattern, dropped by
        the per-reading SCE before EFBLR's second search
        (``ClusterConfig.split_radius``); all False without it.
    """

    scan: Scan
    clusters: Clusters
    moving: np.ndarray
    refined: Scan
    patterns: List[LegPattern] = field(default_factory=list)
    target: Optional[LegPattern] = None
    points: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    config_legs: LegConfig = field(default_factory=LegConfig, repr=False)
    stance: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    split: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))

    @property
    def pattern(self) -> Optional[str]:
        """The target's pattern name (TLA, SJM, FWS, TLT) or None."""
        return None if self.target is None else self.target.kind


#: Longest sweep :func:`extract_legs` accepts (readings).  A real sweep has 61-91;
#: far beyond that a scan is not a sweep, and refusing it keeps time and memory bounded.
MAX_READINGS = 10_000


def _check_scan(name: str, scan: Any) -> None:
    """TypeError for a non-Scan, ValueError for a scan longer than :data:`MAX_READINGS`."""
    if not isinstance(scan, Scan):
        raise TypeError(f"{name} must be an hll.Scan, got {type(scan).__name__}")
    if len(scan) > MAX_READINGS:
        raise ValueError(
            f"{name} has {len(scan)} readings, more than MAX_READINGS = {MAX_READINGS} "
            "(a sonar sweep has 61-91): not a sweep"
        )


#: Values of ``MatchConfig.point_placement``.
PLACEMENTS = MatchConfig.CHOICES["point_placement"]


def leg_points(scan: Scan, segments, config: Optional[Config] = None) -> np.ndarray:
    """The points (M, 2) of a scan's leg readings, placed by ``config.match.point_placement``.

    Parameters
    ----------
    scan : Scan
        The raw scan.
    segments : sequence of (int, int)
        Reading index ranges (inclusive) of each leg (one range may hold two
        legs together); readings without echo are skipped.
    config : Config, optional

    Returns
    -------
    (M, 2) ndarray
        Robot frame, metres; in the order of the segments.

    Raises
    ------
    ValueError
        For an unknown ``point_placement``.
    """
    cfg = config or DEFAULT
    mode = cfg.match.point_placement
    if mode not in PLACEMENTS:
        raise ValueError(f"unknown point_placement {mode!r}; one of {', '.join(PLACEMENTS)}")
    rho = 0.25 * (cfg.legs.wid[0] + cfg.legs.wid[1])
    h = cfg.legs.beam_half_angle
    out = []
    for a, z in segments:
        idx = np.arange(a, z + 1)
        idx = idx[scan.valid[idx]]
        if not idx.size:
            continue
        r, b = scan.ranges[idx], scan.bearings[idx]
        if mode != "axis":
            d = float(r.min()) + rho  # the leg centre's range
            beta = 0.5 * (b.min() + b.max())  # and bearing: the middle of its arc
            alpha = math.asin(min(rho / d, 1.0))
            b = beta + (b - beta) * alpha / (h + alpha)
            if mode == "circle":
                # the ray at bearing b meets the leg circle (centre d, beta) at range
                # d cos(b - beta) - sqrt(rho^2 - d^2 sin^2(b - beta))
                off = b - beta
                disc = np.maximum(rho**2 - (d * np.sin(off)) ** 2, 0.0)
                r = d * np.cos(off) - np.sqrt(disc)
        out.append(np.column_stack((r * np.cos(b), r * np.sin(b))))
    return np.concatenate(out) if out else np.empty((0, 2))


def _end_hidden(scan: Scan, i: int, step: int, r_min: float, margin: float) -> bool:
    """Whether the arc end at reading ``i`` is cut by something nearer beyond it.

    Looks at the first valid reading past ``i`` (direction ``step``, within two
    readings): nearer than ``r_min - margin`` (the nearer leg, or any closer
    object, whose first return masks this one) or the end of the sweep
    means the end is not where the cone leaves the leg.
    """
    for k in (1, 2):
        j = i + step * k
        if j < 0 or j >= len(scan.ranges):
            return True  # the sweep ends there: the leg may go on
        if scan.valid[j]:
            return bool(scan.ranges[j] < r_min - margin)
    return False  # dropouts beyond the end: the echo faded, the end is free


def leg_centres(scan: Scan, segments, config: Optional[Config] = None) -> np.ndarray:
    """Occlusion-aware centre (K, 2) of each leg segment (``MatchConfig.centres``).

    A leg of radius rho (mean(``LegConfig.wid``) / 2) whose centre is at
    range d and bearing beta is seen over bearings beta ± (h + alpha),
    h = ``LegConfig.beam_half_angle`` and alpha = asin(rho / d), and every
    reading reports its nearest surface, d - rho.  So per segment
    d = min(range) + rho (the median of the three nearest readings, so that
    one stray echo is not taken for the leg), and beta is the middle of the arc when both of
    its ends are free; when one end is hidden (the next reading beyond it
    is nearer by more than ``MatchConfig.occlusion_margin``: the nearer leg
    masks this one there; or the sweep ends there) beta is taken from the
    free end, end bearing ± (h + alpha), with half a bearing step for the
    reading grid.  A segment narrower than a whole leg's 2 (h + alpha) by
    more than ``MatchConfig.narrow_arc`` steps, with another segment nearer
    and neither end flagged, has the end facing that segment taken as
    hidden.  With both ends hidden the middle is kept.

    A single segment (a TLT target) whose arc is wider than a whole leg's
    2 (h + alpha) by more than ``MatchConfig.tlt_split`` bearing steps, with
    both ends free, holds both legs side by side (:func:`_split_tlt`): it
    gives two centres, one per free end.

    Parameters
    ----------
    scan : Scan
        The raw scan (its ranges beyond the segments decide which end is hidden).
    segments : sequence of (int, int)
        Reading index ranges (inclusive), one per leg.
    config : Config, optional

    Returns
    -------
    (K, 2) ndarray
        Robot frame, metres; one row per segment with a valid reading.
    """
    cfg = config or DEFAULT
    rho = 0.25 * (cfg.legs.wid[0] + cfg.legs.wid[1])
    h = cfg.legs.beam_half_angle
    margin = cfg.match.occlusion_margin
    step = bearing_step(scan.bearings)
    arcs = []  # (r_min, first, last reading) of each segment with a valid reading
    for a, z in segments:
        idx = np.arange(a, z + 1)
        idx = idx[scan.valid[idx]]
        if idx.size:  # nearest range: the median of the three nearest (one spike is no leg)
            r_min = median(np.sort(scan.ranges[idx])[:3])
            arcs.append((r_min, int(idx[0]), int(idx[-1])))
    if len(arcs) == 1 and cfg.match.tlt_split is not None:
        pair = _split_tlt(scan, *arcs[0], step, rho, cfg)
        if pair is not None:
            return pair
    out = []
    for r_min, i0, i1 in arcs:
        d = r_min + rho
        alpha = math.asin(min(rho / d, 1.0))
        b_lo, b_hi = float(scan.bearings[i0]), float(scan.bearings[i1])
        lo_hidden = _end_hidden(scan, i0, -1, r_min, margin)
        hi_hidden = _end_hidden(scan, i1, +1, r_min, margin)
        nearer = [j for j, o in enumerate(arcs) if o[0] < r_min - margin]
        short = (b_hi - b_lo + step) < 2 * (h + alpha) - cfg.match.narrow_arc * step
        if short and nearer and not (lo_hidden or hi_hidden):
            # narrower than a whole leg and another leg is nearer: the end facing
            # it is masked even though no nearer return borders it (faded echoes)
            o = arcs[min(nearer, key=lambda j: arcs[j][0])]
            if scan.bearings[o[1]] + scan.bearings[o[2]] < b_lo + b_hi:
                lo_hidden = True
            else:
                hi_hidden = True
        if lo_hidden and not hi_hidden:
            beta = b_hi + 0.5 * step - (h + alpha)
        elif hi_hidden and not lo_hidden:
            beta = b_lo - 0.5 * step + (h + alpha)
        else:
            beta = 0.5 * (b_lo + b_hi)
        out.append((d * math.cos(beta), d * math.sin(beta)))
    return np.array(out, dtype=np.float64).reshape(-1, 2)


def _split_tlt(
    scan: Scan, r_min: float, i0: int, i1: int, step: float, rho: float, cfg: Config
) -> Optional[np.ndarray]:
    """Two leg centres (2, 2) from one arc holding both legs, or None.

    A cone of half-angle h sees a leg at range d, bearing beta from
    beta - (h + alpha) to beta + (h + alpha), alpha = asin(rho / d), so a
    single segment whose arc (first to last valid reading, plus one step)
    is wider than 2 (h + alpha) at its nearest range ``r_min`` by more than
    ``MatchConfig.tlt_split`` steps holds two legs whose arcs merged (no
    range jump between them).  Each free end is then one leg's outer flank:
    its bearing is the end's ± (h + alpha), with half a step for the
    reading grid, as for a free end in :func:`leg_centres`; its range d is
    the nearest reading within h + alpha of that end (between the flank and
    the leg's centre bearing, where the cone sees the other leg only when
    the two overlap; never nearer than the segment's robust ``r_min``) plus
    rho, alpha recomputed from that d once.  Not split when either end is
    hidden (:func:`_end_hidden`: the arc may go on).
    ``hll.match.match_points`` uses the pair only when its separation
    agrees with the other scan's within ``MatchConfig.centres_tol``.

    Parameters
    ----------
    scan : Scan
        The raw scan.
    r_min : float
        The segment's nearest range (median of its three nearest readings).
    i0, i1 : int
        Its first and last valid reading.
    step : float
        The bearing step (rad).
    rho : float
        The leg radius assumed (m).
    cfg : Config

    Returns
    -------
    (2, 2) ndarray or None
        The low-bearing leg's centre, then the high-bearing one's (robot
        frame, m); None when the arc is not wide enough or an end is hidden
        (or ``tlt_split`` is None).
    """
    h, margin = cfg.legs.beam_half_angle, cfg.match.occlusion_margin
    alpha0 = math.asin(min(rho / (r_min + rho), 1.0))
    b_lo, b_hi = float(scan.bearings[i0]), float(scan.bearings[i1])
    split = cfg.match.tlt_split
    if split is None or b_hi - b_lo + step <= 2 * (h + alpha0) + split * step:
        return None
    if _end_hidden(scan, i0, -1, r_min, margin) or _end_hidden(scan, i1, +1, r_min, margin):
        return None
    idx = np.arange(i0, i1 + 1)
    idx = idx[scan.valid[idx]]
    b, r = scan.bearings[idx], scan.ranges[idx]
    out = []
    for sign, end in ((+1.0, b_lo), (-1.0, b_hi)):
        alpha = alpha0
        for _ in range(2):  # the window and alpha from the range they give
            near = np.abs(b - end) <= h + alpha + 1e-9
            d = max(float(r[near].min()), r_min) + rho
            alpha = math.asin(min(rho / d, 1.0))
        beta = end + sign * (h + alpha - 0.5 * step)
        out.append((d * math.cos(beta), d * math.sin(beta)))
    return np.array(out, dtype=np.float64)


def _split_patterns(
    refined: Scan,
    cl: Clusters,
    moving: np.ndarray,
    still: np.ndarray,
    patterns,
    config: Config,
    slack: bool = True,
) -> Tuple[List[LegPattern], np.ndarray]:
    """EFBLR on the moved readings of moving clusters that gave no pattern.

    A walker beside a wall or a box, with no range jump between them, is
    one DBSCAN cluster, which moved (SCE keeps it), and EFBLR sees one
    segment too wide for any leg pattern.  Such a cluster (no reading in
    ``patterns``, at least ``min_samples`` still and moved readings each)
    is split by the per-reading SCE (``still``,
    :func:`hll.clustering.still_readings`): its still readings are dropped
    from the refined scan and EFBLR searched again.

    Returns
    -------
    patterns : list of LegPattern
        The new patterns on the split clusters' moved readings.
    split : (N,) bool ndarray
        The still readings dropped.
    """
    n = config.cluster.min_samples
    used = np.zeros(len(refined), dtype=bool)
    for p in patterns:
        used[p.indices] = True
    drop = np.zeros(len(refined), dtype=bool)
    for k in np.flatnonzero(moving):
        member = cl.labels == k
        if used[member].any():
            continue
        st = member & still
        if st.sum() >= n and (member & ~still).sum() >= n:
            drop |= st
    if not drop.any():
        return [], drop
    moved = Scan(refined.bearings, np.where(drop, np.nan, refined.ranges), refined.timestamp)
    found = find_leg_patterns(moved, config.legs, moving=slack)
    keep = np.isin(cl.labels, np.flatnonzero(moving)) & ~used & ~drop
    return [p for p in found if keep[p.indices].all()], drop


def _finish(
    scan: Scan,
    cl: Clusters,
    moving: np.ndarray,
    config: Config,
    near,
    gate: float = 0.5,
    still: Optional[np.ndarray] = None,
    slack: bool = True,
) -> LegExtraction:
    """EFBLR on the refined scan; ``slack``: the moving-leg slacks apply (LegConfig)."""
    refined = moving_readings(scan, cl, moving)
    patterns = find_leg_patterns(refined, config.legs, moving=slack)
    stance = stance_candidates(cl, moving, config.cluster.stance_radius)
    if stance.any():
        both = moving_readings(scan, cl, moving | stance)
        restored = both.valid & ~refined.valid
        extra = find_stance_patterns(both, restored, config.legs, moving=slack)
        patterns = merge_patterns(patterns, extra)
    split = np.zeros(len(scan), dtype=bool)
    if still is not None:
        extra, split = _split_patterns(refined, cl, moving, still, patterns, config, slack)
        patterns = merge_patterns(patterns, extra)
    target = select_target(patterns, near, gate)
    out = LegExtraction(
        scan, cl, moving, refined, patterns, target, config_legs=config.legs, stance=stance,
        split=split,
    )  # fmt: skip
    if target is not None:
        if config.match.point_placement == "axis":
            r, b = scan.ranges[target.indices], scan.bearings[target.indices]
            out.points = np.column_stack((r * np.cos(b), r * np.sin(b)))
        else:
            out.points = leg_points(scan, target.segments, config)
    return out


def extract_legs(
    ref: Scan,
    cur: Scan,
    *,
    motion: Optional[Scan] = None,
    near=None,
    gate: float = 0.5,
    config: Optional[Config] = None,
) -> Tuple[LegExtraction, LegExtraction]:
    """DBSCAN, SCE and EFBLR on a scan pair: the target's leg points in each.

    Parameters
    ----------
    ref, cur : Scan
        Two successive sweeps from one robot pose.
    motion : Scan, optional
        A third sweep with the legs in another pose, used for SCE instead of
        the pair itself.  That is the paper's static protocol (§VI-A: Υ1 and
        Υ2 of one leg pose are extracted "with the help of RΥ3"), where SCE
        between ``ref`` and ``cur`` would find nothing moving.  The legs
        are then taken as still during ``ref`` and ``cur``: the moving-leg
        slacks of EFBLR apply only with ``config.legs.still_slack``.
    near : array_like (2,), optional
        Last known target position (robot frame) to choose among patterns.
    gate : float
        With ``near``: only a pattern within this distance (m) of it is the
        target (:func:`hll.legs.select_target`).
    config : Config, optional

    Raises
    ------
    TypeError
        When ``ref``, ``cur`` or ``motion`` is not a :class:`~hll.scan.Scan`.
    ValueError
        For a scan longer than :data:`MAX_READINGS`.
    """
    _check_scan("ref", ref)
    _check_scan("cur", cur)
    if motion is not None:
        _check_scan("motion", motion)
    cfg = config or DEFAULT
    cc = cfg.cluster
    c_ref, c_cur = cluster_scan(ref, cc), cluster_scan(cur, cc)
    if motion is None:
        a, b = c_ref, c_cur
        if cc.sce_common_span:
            a, b = common_span(ref, c_ref, cur), common_span(cur, c_cur, ref)
        m_ref, m_cur, _ = static_cluster_elimination(a, b, cc.rd_th)
    else:
        c_mot = cluster_scan(motion, cc)
        m_ref, _, _ = static_cluster_elimination(c_ref, c_mot, cc.rd_th)
        m_cur, _, _ = static_cluster_elimination(c_cur, c_mot, cc.rd_th)
    s_ref = s_cur = None
    if cc.split_radius > 0:  # per-reading SCE, against the same sweep as SCE's
        o_ref, o_cur = (cur, ref) if motion is None else (motion, motion)
        s_ref = still_readings(ref, o_ref, cc.split_radius)
        s_cur = still_readings(cur, o_cur, cc.split_radius)
    slack = motion is None or cfg.legs.still_slack  # legs moved during the sweeps
    return (
        _finish(ref, c_ref, m_ref, cfg, near, gate, s_ref, slack),
        _finish(cur, c_cur, m_cur, cfg, near, gate, s_cur, slack),
    )


@dataclass(frozen=True)
class PipelineResult:
    """A Localization together with the extraction that fed it.

    Attributes
    ----------
    localization : Localization
        The match of the two scans' target leg points.
    reference, current : LegExtraction
        What extraction found in each scan.
    centres : (ndarray (2, 2), ndarray (2, 2)) or None
        The two leg centres of the reference and of the current target
        (:func:`target_centres`) that went to matching; None when the
        centres were not used (``MatchConfig.centres = "off"``) or a scan
        did not give two.  ``localization.registration`` says whether z
        came from them.
    """

    localization: Localization
    reference: LegExtraction
    current: LegExtraction
    centres: Optional[Tuple[np.ndarray, np.ndarray]] = None

    @property
    def pattern_reference(self) -> Optional[str]:
        """Leg pattern (TLA, SJM, FWS, TLT) found in the reference scan, or None."""
        return self.reference.pattern

    @property
    def pattern_current(self) -> Optional[str]:
        """Leg pattern found in the current scan, or None."""
        return self.current.pattern

    @property
    def reference_points(self) -> np.ndarray:
        """The reference leg points that were matched (M, 2); empty without legs."""
        return self.reference.points

    @property
    def current_points(self) -> np.ndarray:
        """The current leg points that were matched (M, 2); empty without legs."""
        return self.current.points

    def to_dict(self) -> Dict[str, Any]:
        """``localization.to_dict()`` with both leg patterns (JSON-ready)."""
        out = self.localization.to_dict()
        out.update(pattern_reference=self.pattern_reference, pattern_current=self.pattern_current)
        return out


def localize_scans(
    ref: Scan,
    cur: Scan,
    *,
    method: str = "newton",
    rng: Any = None,
    x0: Optional[npt.ArrayLike] = None,
    bounds: Optional[npt.ArrayLike] = None,
    motion: Optional[Scan] = None,
    near: Optional[npt.ArrayLike] = None,
    config: Optional[Config] = None,
    seed: Any = None,
) -> PipelineResult:
    """Estimate the motion of the target's legs between two raw sweeps.

    DBSCAN and SCE keep the moving clusters, EFBLR finds the target's leg
    pattern in each scan, and sNDT matching estimates z, which maps the
    current leg points onto the reference ones (Eq. 5).

    Parameters
    ----------
    ref, cur : Scan
        Raw reference and current sweeps from one robot pose.
    method : str
        Optimizer (see ``hll.match.MATCH_METHODS``).
    rng : int, None, numpy Generator or FOChSRandom, optional
        Random source of stochastic optimizers (see
        :func:`hll.match.match_points`).
    x0, bounds : optional
        Initial guess and search box of z.
    motion : Scan, optional
        Third sweep for SCE (the paper's static protocol).
    near : array_like (2,), optional
        Last known target position, to choose among leg patterns.
    config : Config, optional
    seed : optional
        Alias of ``rng`` (give one of them).

    Returns
    -------
    PipelineResult
        The Localization (status ``no_legs_reference`` / ``no_legs_current``
        when EFBLR found no target in a scan) and both extractions.

    Raises
    ------
    ValueError
        For a bad option (:func:`hll.match.check_match_options`, checked
        before any work) or a scan longer than :data:`MAX_READINGS`.
    TypeError
        For a scan that is not a :class:`~hll.scan.Scan`, or both ``rng`` and ``seed``.
    """
    rng = resolve_rng(rng, seed)
    cfg = config or DEFAULT
    check_match_options(method, x0, bounds, None, cfg)
    er, ec = extract_legs(ref, cur, motion=motion, near=near, config=cfg)
    loc = match_legs(er, ec, method=method, rng=rng, x0=x0, bounds=bounds, config=cfg)
    cr, cc = target_centres(er, ec, cfg)
    return PipelineResult(loc, er, ec, None if cr is None or cc is None else (cr, cc))


def target_centres(
    er: LegExtraction, ec: LegExtraction, config: Optional[Config] = None
) -> Tuple[Optional[np.ndarray], Optional[np.ndarray]]:
    """The two targets' leg centres (2, 2) each, as matching gets them, or (None, None).

    Both scans' occlusion-aware centres (:func:`leg_centres`) when
    ``config.match.centres`` is not ``"off"`` and each target gives two.
    """
    cfg = config or DEFAULT
    if cfg.match.centres == "off" or er.target is None or ec.target is None:
        return None, None
    cr = leg_centres(er.scan, er.target.segments, cfg)
    cc = leg_centres(ec.scan, ec.target.segments, cfg)
    if len(cr) != 2 or len(cc) != 2:
        return None, None
    return cr, cc


def match_legs(
    er: LegExtraction,
    ec: LegExtraction,
    *,
    method: str = "newton",
    rng: Any = None,
    x0: Optional[npt.ArrayLike] = None,
    bounds: Optional[npt.ArrayLike] = None,
    config: Optional[Config] = None,
    seed: Any = None,
) -> Localization:
    """Match the target legs of two extractions (``no_legs_*`` if one has none).

    With ``config.match.centres`` other than ``"off"``, the targets' leg
    centres (:func:`leg_centres`) go to :func:`hll.match.match_points` when
    both patterns have two legs.  ``rng`` (or its alias ``seed``) as for
    :func:`hll.match.match_points`.
    """
    rng = resolve_rng(rng, seed)
    check_match_options(method, x0, bounds, None, config)
    if er.target is None or ec.target is None:
        which = "reference" if er.target is None else "current"
        message = f"EFBLR found no leg pattern in the {which} scan"
        return Localization(status=f"no_legs_{which}", method=method, message=message)
    cr, cc = target_centres(er, ec, config)  # both legs' centres, when each has two
    return match_points(
        er.points, ec.points, method=method, x0=x0, bounds=bounds, rng=rng, config=config,
        ref_centres=cr, cur_centres=cc,
    )  # fmt: skip


def localize(ref: Scan, cur: Scan, **options: Any) -> Localization:
    """The Localization of :func:`localize_scans`, whose parameters it takes.

    ``localize(ref, cur, **options)`` is
    ``localize_scans(ref, cur, **options).localization``: the estimated
    motion of the target's legs between two raw sweeps.
    """
    return localize_scans(ref, cur, **options).localization
