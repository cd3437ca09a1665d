"""Scan matching of two leg point sets: ``match_points`` → ``Localization``."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Callable, Dict, Optional, Tuple

import numpy as np
import numpy.typing as npt

from hll._rng import resolve_rng
from hll.config import DEFAULT, Config, MatchConfig
from hll.ndt import NDTGrid, SNDTObjective, as_points, ransac_gf
from hll.optimize import MAX_WIDTH, METHODS, minimize
from hll.optimize.newton import positive_definite

#: Every status a :class:`Localization` can carry, and what it means: the one list
#: (README's Python API and docs/reliability.md refer here).  ``ok`` marks the
#: estimate to use; ``ok``, ``uncertain`` and ``not_converged`` always carry a finite
#: ``z`` and ``cov``.
STATUS_MEANINGS: Dict[str, str] = {
    "ok": "the estimate can be used: the evidence backs it (MatchConfig.status = 'evidence'), "
    "or the optimizer converged (the paper's reading, 'converged'); z and cov are finite",
    "too_few_points": "fewer reference or adopted current points than matching needs",
    "no_overlap": "no current point falls in a reference cell at the estimate (SF = 0)",
    "not_converged": "the budget ran out before the convergence criterion was met "
    "(MatchConfig.status = 'converged', the paper's reading)",
    "uncertain": "an estimate the evidence does not back (MatchConfig.status = 'evidence')",
    "singular": "the estimate or its covariance is not finite (float64 overflowed)",
    "no_legs_reference": "EFBLR found no leg pattern in the reference scan",
    "no_legs_current": "EFBLR found no leg pattern in the current scan",
}

#: Every status a :class:`Localization` can carry (see :data:`STATUS_MEANINGS`).
STATUSES = tuple(STATUS_MEANINGS)

#: Values of ``MatchConfig.status``.
STATUS_RULES = MatchConfig.CHOICES["status"]

#: Newton's box when none is given: far beyond any leg motion between two sweeps.
_UNBOUNDED = np.array([[-10.0, 10.0], [-10.0, 10.0], [-4 * np.pi, 4 * np.pi]])

#: Methods ``match_points`` accepts: Newton (HLL-sNDT) and the seven metaheuristics.
MATCH_METHODS = METHODS


@dataclass(frozen=True)
class Localization:
    """The estimated roto-translation of the legs between two scans.

    Attributes
    ----------
    status : str
        One of :data:`STATUSES`; only ``"ok"`` carries a trustworthy ``z``.
        Whether an estimate is ``"ok"`` is decided by
        ``config.match.status``: by the evidence that predicts correctness
        (``"evidence"``, the default: see :func:`trusted`) or by the
        optimizer's convergence alone (``"converged"``, the paper's).
    z : (3,) ndarray
        (dx [m], dy [m], phi [rad]) mapping current leg points onto the
        reference ones: n ≈ R(phi) m + (dx, dy).  NaN when there is no estimate.
    cov : (3, 3) ndarray
        Inverse Hessian of SF at ``z`` (an uncertainty indicator, see
        :func:`estimate_covariance`); NaN when there is no estimate.
    fun : float
        SF at ``z`` (minus the summed likelihood; 0 = no overlap).
    nfev : int
        Function evaluations the optimizer used.
    converged_fev : int or None
        FE at which the optimizer met its convergence criterion.
    converged : bool
        The optimizer met its convergence criterion (the paper's
        definition, :class:`hll.config.ConvergenceConfig`; Newton's step or
        gradient test), whatever ``status`` says; Table II's positives.
    registration : str
        Where ``z`` came from: ``"sndt"`` (the method's minimum of SF) or
        ``"centres"`` (the closed-form registration of the two leg centres,
        ``MatchConfig.centres``); empty without an estimate.
    fit : float
        :func:`symmetric_fit` at ``z``: 1 is a perfect fit of both scans;
        NaN without an estimate.
    evidence : dict
        What :func:`trusted` judged (``fit``, ``fit_forward``,
        ``fit_backward``, ``centres`` (1.0 when both scans gave two leg
        centres whose separations agree), ``agree_xy`` [m] and
        ``agree_phi`` [rad] between the method's and the centres' z (NaN
        without centres), ``gap_diff`` [m] between the two scans' leg
        separations (NaN without centres), ``centres_taken`` (1.0 when z
        is the centres'), ``sd_phi`` [rad] from ``cov``); empty without
        an estimate.
    method : str
    message : str
        Human-readable detail of the status.
    n_reference, n_current, n_cells : int
        Reference points, adopted current points, valid NDT cells.

    See :class:`hll.pipeline.PipelineResult` for the leg patterns and points
    that raw scans gave.
    """

    status: str
    z: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    cov: np.ndarray = field(default_factory=lambda: np.full((3, 3), np.nan))
    fun: float = float("nan")
    nfev: int = 0
    converged_fev: Optional[int] = None
    converged: bool = False
    registration: str = ""
    fit: float = float("nan")
    evidence: Dict[str, float] = field(default_factory=dict)
    method: str = ""
    message: str = ""
    n_reference: int = 0
    n_current: int = 0
    n_cells: int = 0

    @property
    def ok(self) -> bool:
        """True when the status is ``"ok"``."""
        return self.status == "ok"

    def to_dict(self) -> Dict[str, Any]:
        """JSON-ready summary (SI units)."""

        def num(v: float) -> Optional[float]:
            return None if not np.isfinite(v) else float(v)

        return {
            "status": self.status,
            "dx_m": num(self.z[0]),
            "dy_m": num(self.z[1]),
            "phi_rad": num(self.z[2]),
            "cov": [[num(v) for v in row] for row in self.cov],
            "fun": num(self.fun),
            "nfev": int(self.nfev),
            "converged_fev": self.converged_fev,
            "converged": bool(self.converged),
            "registration": self.registration,
            "fit": num(self.fit),
            "evidence": {k: num(v) for k, v in self.evidence.items()},
            "method": self.method,
            "message": self.message,
            "n_reference": self.n_reference,
            "n_current": self.n_current,
            "n_cells": self.n_cells,
        }


def estimate_covariance(
    objective: SNDTObjective, z: np.ndarray, min_curvature: float
) -> np.ndarray:
    """Covariance indicator of an estimate: the inverse Hessian of SF at ``z``.

    SF is a sum of unnormalised Gaussians, not a log-likelihood, so H⁻¹ is
    right only up to scale: it is small along well-constrained directions
    and large along poorly constrained ones (typically rotation for a 30°
    cone), and comparable between matches of similar point counts.  A
    Hessian that is not positive definite at ``z`` (a saddle, or a cell
    edge) is lifted first, so the result is always SPD.
    """
    _, _, h = objective.derivs(z)
    if not np.all(np.isfinite(h)):  # overflow: no covariance (match_points: "singular")
        return np.full((3, 3), np.nan)
    cov: np.ndarray = np.linalg.inv(positive_definite(h, min_curvature))
    return cov


def inverse_z(zs: npt.ArrayLike) -> np.ndarray:
    """The inverse roto-translation of each row (..., 3): m = R(-phi) (n - t)."""
    zs = np.asarray(zs, dtype=np.float64)
    c, s = np.cos(zs[..., 2]), np.sin(zs[..., 2])
    tx, ty = zs[..., 0], zs[..., 1]
    out: np.ndarray = np.stack((-(c * tx + s * ty), s * tx - c * ty, -zs[..., 2]), axis=-1)
    return out


def _symmetric(
    forward: SNDTObjective, back_grid: NDTGrid, ref_points: np.ndarray
) -> Tuple[Callable[[np.ndarray], float], Callable[[np.ndarray], np.ndarray]]:
    """fun and batch of SF_rf(z) + SF_cr(z⁻¹) (``MatchConfig.symmetric``)."""
    back = back_grid.objective(ref_points)

    def fun(z: np.ndarray) -> float:
        return forward.fun(z) + back.fun(inverse_z(z))

    def batch(zs: np.ndarray) -> np.ndarray:
        zs = np.ascontiguousarray(zs, dtype=np.float64).reshape(-1, 3)
        out: np.ndarray = forward.batch(zs) + back.batch(np.ascontiguousarray(inverse_z(zs)))
        return out

    return fun, batch


#: Values of ``MatchConfig.centres``.
CENTRE_MODES = MatchConfig.CHOICES["centres"]


def _own_fit(grid: NDTGrid, points: np.ndarray) -> float:
    """SF per point of a grid's own RANSAC/GD inliers at z = 0: a perfect fit (< 0)."""
    inl = points[grid.inliers]
    return grid.objective(inl).fun(np.zeros(3)) / max(len(inl), 1)


def symmetric_fit(
    grid: NDTGrid,
    ref: np.ndarray,
    cur: np.ndarray,
    z: npt.ArrayLike,
    config: Config,
    back_grid: Optional[NDTGrid] = None,
) -> float:
    """How well z fits both scans: the mean of the forward and backward fit ratios.

    Forward: SF of the (adopted) current points on the reference field at
    z, per point, over the reference inliers' own SF per point at z = 0.
    Backward: the same with the scans' roles swapped, the reference
    inliers on a field of the current points at z⁻¹.  1 is a perfect fit
    both ways (two sweeps of a frozen posture come close); a rigid motion
    that changed what the cone sees of the legs falls short in at least
    one direction, even where sNDT found a good one-way fit by sliding the
    arcs along themselves.  Without a backward field (no current cell) the
    forward ratio alone.

    Parameters
    ----------
    grid : NDTGrid
        The reference field (built from ``ref``).
    ref, cur : (N, 2), (M, 2) ndarray
        Reference points, adopted current points.
    z : (3,) array_like
        The estimate to score.
    config : Config
    back_grid : NDTGrid, optional
        The field of ``cur`` (built here when not given).

    Returns
    -------
    float
    """
    fwd, back = _fit_ratios(grid, back_grid or NDTGrid(cur, config.ndt), ref, cur, z)
    return float(fwd if not np.isfinite(back) else 0.5 * (fwd + back))


def _fit_ratios(
    grid: NDTGrid, back_grid: NDTGrid, ref: np.ndarray, cur: np.ndarray, z: npt.ArrayLike
) -> Tuple[float, float]:
    """Forward and backward fit ratios of :func:`symmetric_fit` (backward NaN: no field)."""
    z = np.asarray(z, dtype=np.float64)
    fwd = (grid.objective(cur).fun(z) / max(len(cur), 1)) / _own_fit(grid, ref)
    if back_grid.n_cells == 0:
        return float(fwd), float("nan")
    inl = ref[grid.inliers]
    back = back_grid.objective(inl).fun(inverse_z(z)) / max(len(inl), 1)
    return float(fwd), float(back / _own_fit(back_grid, cur))


def trusted(evidence: Dict[str, float], config: Config) -> Tuple[bool, str]:
    """Whether an estimate can be used, from its evidence (``MatchConfig.status = "evidence"``).

    With two usable leg centres in both scans (``evidence["centres"]``),
    the estimate (sNDT's or the centres', ``MatchConfig.centres``) is
    trusted when the two scans' leg separations agree within ``trust_gap``
    (a rigid motion keeps the separation; a centre misplaced by occlusion
    does not), when sNDT's answer, if it was kept, turns the legs as the
    centres do (``agree_phi`` at most ``trust_agree``), and when the
    rotation is constrained (``sd_phi`` at most ``trust_sd_phi``).
    Without them sNDT stands alone, and on the matching experiment it is
    then right on under a third of the pairs: it is trusted only when it
    fits both scans (the lower fit ratio at least ``trust_fit``) and the
    rotation is tight (``sd_phi`` at most ``trust_sd_alone``).  Measured as
    a classifier in docs/matching.md (the fit ratios did not separate
    right from wrong where the centres exist).

    Parameters
    ----------
    evidence : dict
        :attr:`Localization.evidence`.
    config : Config
        ``config.match.trust_*`` hold the limits.

    Returns
    -------
    ok : bool
    reason : str
        Why not (empty when ``ok``).
    """
    m = config.match
    sd = evidence["sd_phi"]
    if evidence["centres"]:
        gap = evidence["gap_diff"]
        if not gap <= m.trust_gap:
            return False, f"the leg separations differ by {gap:.3f} m (> {m.trust_gap:g})"
        agree = evidence["agree_phi"]
        if not evidence["centres_taken"] and not agree <= m.trust_agree:
            return False, (
                f"sNDT and the leg centres turn the legs differently ({agree:.3f} rad > "
                f"{m.trust_agree:g})"
            )
        if not sd <= m.trust_sd_phi:
            return False, f"rotation poorly constrained (sd {sd:.3f} rad > {m.trust_sd_phi:g})"
        return True, ""
    fwd, back = evidence["fit_forward"], evidence["fit_backward"]
    low = min(fwd, back) if np.isfinite(back) else fwd
    if not low >= m.trust_fit:
        return False, f"no leg centres and a poor fit of one scan ({low:.2f} < {m.trust_fit:g})"
    if not sd <= m.trust_sd_alone:
        return False, (
            f"no leg centres and the rotation loose (sd {sd:.3f} rad > {m.trust_sd_alone:g})"
        )
    return True, ""


def register_centres(ref_centres: npt.ArrayLike, cur_centres: npt.ArrayLike) -> np.ndarray:
    """Closed-form z of two leg centres: n ≈ R(phi) m + (dx, dy) (Eq. 5's convention).

    The least-squares rigid registration of two points: phi turns the
    current pair's vector (m2 - m1) onto the reference's (n2 - n1), and the
    translation maps the current midpoint onto the reference one.  Which
    current leg is which reference leg is not known (either may lead); of
    the two correspondences the one with |phi| <= 90° is kept (the other
    is the same fit turned by 180°: legs do not turn round between sweeps).

    Parameters
    ----------
    ref_centres, cur_centres : array_like, shape (2, 2)
        Leg centres (robot frame, m) in the reference and current scan.

    Returns
    -------
    (3,) ndarray
        (dx, dy, phi); NaN if a pair's two centres coincide.
    """
    n = np.asarray(ref_centres, dtype=np.float64).reshape(2, 2)
    m = np.asarray(cur_centres, dtype=np.float64).reshape(2, 2)
    vn, vm = n[1] - n[0], m[1] - m[0]
    if not (np.hypot(*vn) > 0 and np.hypot(*vm) > 0):
        return np.full(3, np.nan)
    phi = np.arctan2(vm[0] * vn[1] - vm[1] * vn[0], vm[0] * vn[0] + vm[1] * vn[1])
    if abs(phi) > np.pi / 2:  # the swapped correspondence
        phi = phi - np.copysign(np.pi, phi)
    c, s = np.cos(phi), np.sin(phi)
    t = n.mean(axis=0) - np.array([[c, -s], [s, c]]) @ m.mean(axis=0)
    return np.array([t[0], t[1], phi])


def check_match_options(
    method: str,
    x0: Optional[npt.ArrayLike] = None,
    bounds: Optional[npt.ArrayLike] = None,
    max_fev: Optional[int] = None,
    config: Optional[Config] = None,
) -> Tuple[int, np.ndarray, Optional[np.ndarray]]:
    """Check :func:`match_points`' options before any work; (budget, start, box).

    ``localize`` calls it first too, so that a bad option is an error even
    when the scans give no legs to match.

    Returns
    -------
    budget : int
        The FE budget.
    start : (3,) ndarray
        ``x0``, zeros by default.
    box : (3, 2) ndarray or None
        ``bounds`` as an array.

    Raises
    ------
    ValueError
        An unknown method; a ``max_fev`` < 1; an ``x0`` that is not three
        finite numbers, or so large that the default search box around it
        (±``search_half_width``, Newton's ±10 m) has no width in float64;
        ``bounds`` that are not (3, 2) finite rows with low < high and a
        width of at most :data:`hll.optimize.MAX_WIDTH`.
    """
    cfg = config or DEFAULT
    if not isinstance(method, str) or method not in MATCH_METHODS:
        raise ValueError(f"unknown method {method!r}; available: {', '.join(MATCH_METHODS)}")
    try:
        budget = cfg.match.max_fev if max_fev is None else int(max_fev)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"max_fev must be an int >= 1, got {max_fev!r}") from None
    if budget < 1:
        raise ValueError(f"max_fev must be an int >= 1, got {max_fev!r}")
    try:
        start = np.zeros(3) if x0 is None else np.array(x0, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"x0 must be 3 finite numbers (dx, dy, phi), got {x0!r}") from None
    if start.shape != (3,) or not np.all(np.isfinite(start)):
        raise ValueError(f"x0 must be 3 finite numbers (dx, dy, phi), got {x0!r}")
    if bounds is None:
        half = _UNBOUNDED[:, 1] if method == "newton" else np.asarray(cfg.match.search_half_width)
        if np.any(start - half >= start + half):
            raise ValueError(
                f"x0 {x0!r} is too large: the search box x0 ± {half.tolist()} has no width "
                "in float64; give bounds, or an x0 near the legs (metres, radians)"
            )
        return budget, start, None
    try:
        box = np.array(bounds, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"bounds must be (3, 2) finite [low, high] rows, got {bounds!r}") from None
    if box.shape != (3, 2) or not np.all(np.isfinite(box)) or np.any(box[:, 0] >= box[:, 1]):
        raise ValueError(
            f"bounds must be (3, 2) finite [low, high] rows with low < high, got {bounds!r}"
        )
    if np.any(box[:, 1] - box[:, 0] > MAX_WIDTH):
        raise ValueError(f"bounds: a width beyond {MAX_WIDTH:g} overflows float64, got {bounds!r}")
    return budget, start, box


def match_points(
    ref_points: npt.ArrayLike,
    cur_points: npt.ArrayLike,
    *,
    method: str = "newton",
    x0: Optional[npt.ArrayLike] = None,
    bounds: Optional[npt.ArrayLike] = None,
    max_fev: Optional[int] = None,
    rng: Any = None,
    config: Optional[Config] = None,
    ref_centres: Optional[npt.ArrayLike] = None,
    cur_centres: Optional[npt.ArrayLike] = None,
    seed: Any = None,
) -> Localization:
    """Estimate the roto-translation z that maps current leg points onto reference ones.

    The reference points build the sNDT grid (RANSAC/GD), the current points
    are filtered by RANSAC/GF, and ``method`` minimises SF(z) (Eq. 5).
    With ``config.match.centres`` other than ``"off"`` and two leg centres
    per scan, the closed-form :func:`register_centres` z is used as well:
    as the answer (``"closed"``), as the initial guess (``"seed"``), or
    kept instead of the method's answer when its SF is lower (``"best"``),
    or when the method's fit is poor (``"fit"``: per current point, SF at
    its answer below ``centres_fit`` times the reference's own per-point
    SF at z = 0), or when its fit of both scans is poor (``"symfit"``:
    :func:`symmetric_fit` below ``centres_symfit``); only when the two leg
    separations agree within ``centres_tol``.

    Parameters
    ----------
    ref_points, cur_points : array_like, shape (N, 2)
        Leg points (m); rows with NaN are dropped.
    method : str
        One of :data:`MATCH_METHODS`.
    x0 : array_like (3,), optional
        Initial guess (dx, dy, phi); zeros by default.  Newton starts
        there; the population methods centre their default box on it.
    bounds : array_like (3, 2), optional
        Search box.  Newton projects its steps onto it (no box by default);
        the population methods search it (default: ``x0`` ±
        ``config.match.search_half_width``, the paper's ±0.25 m, ±45°).
    max_fev : int, optional
        FE budget (default ``config.match.max_fev``, the paper's 1000).
    rng : int, None, numpy Generator or FOChSRandom, optional
        Random source of the stochastic methods (unused by Newton).  An int
        seeds MT19937, or for ``cednlgsa`` the FOVIS initial conditions
        (``hll.chaos.FOChSRandom(seed=rng, config=config.chaos)``); None is
        not reproducible.  A generator is drawn from as passed: keeping one
        across matches saves ``cednlgsa`` the chaotic system's transient
        every time.
    config : Config, optional
        Parameters (default :data:`hll.config.DEFAULT`).
    ref_centres, cur_centres : array_like (2, 2), optional
        Leg centres of each scan (``hll.pipeline.leg_centres``), used only
        by ``config.match.centres``; anything but two per scan, or leg
        separations differing by more than ``config.match.centres_tol``,
        falls back to the method alone.
    seed : optional
        Alias of ``rng`` (give one of them).

    Returns
    -------
    Localization
        Never raises for data that is merely poor: too few points, no
        overlap and non-convergence are statuses.

    Raises
    ------
    ValueError
        For malformed input: wrong shapes, infinite values, unknown method,
        a bad ``x0``, ``bounds`` or ``max_fev``.
    TypeError
        When both ``rng`` and ``seed`` are given.
    """
    rng = resolve_rng(rng, seed)
    cfg = config or DEFAULT
    budget, start, box = check_match_options(method, x0, bounds, max_fev, cfg)
    ref = as_points(ref_points, "reference points")
    cur = as_points(cur_points, "current points")
    out = Localization(status="too_few_points", method=method)
    if len(ref) < cfg.ndt.min_points:
        return replace(out, message=f"{len(ref)} reference points, need {cfg.ndt.min_points}")
    grid = NDTGrid(ref, cfg.ndt)
    out = replace(out, n_reference=int(grid.inliers.sum()), n_cells=grid.n_cells)
    if grid.n_cells == 0:
        return replace(out, message="no reference cell has enough RANSAC/GD inliers")
    if cfg.ndt.filter_current and len(cur):
        cur = cur[ransac_gf(cur, cfg.ndt)]
    out = replace(out, n_current=len(cur))
    if len(cur) < cfg.match.min_current:
        return replace(
            out, message=f"{len(cur)} adopted current points, need {cfg.match.min_current}"
        )
    objective = grid.objective(cur)
    mode = cfg.match.centres
    if mode not in CENTRE_MODES:
        raise ValueError(f"unknown centres mode {mode!r}; one of {', '.join(CENTRE_MODES)}")
    if cfg.match.status not in STATUS_RULES:
        raise ValueError(
            f"unknown status rule {cfg.match.status!r}; one of {', '.join(STATUS_RULES)}"
        )
    zc, gap_diff = None, float("nan")
    if mode != "off" and ref_centres is not None and cur_centres is not None:
        rc, cc = np.asarray(ref_centres, dtype=float), np.asarray(cur_centres, dtype=float)

        def gap(c: np.ndarray) -> float:
            return float(np.hypot(*(c[1] - c[0])))

        usable = (rc.shape == (2, 2) and cc.shape == (2, 2) and np.all(np.isfinite(rc))
                  and np.all(np.isfinite(cc)))  # fmt: skip
        diff = abs(gap(rc) - gap(cc)) if usable else float("nan")
        if diff <= cfg.match.centres_tol:
            z_c = register_centres(rc, cc)
            if np.all(np.isfinite(z_c)):
                zc, gap_diff = z_c, diff
    back_grid = NDTGrid(cur, cfg.ndt)  # the current scan's field: the fits both ways
    if zc is not None and mode == "closed":
        closed = "closed-form registration of the leg centres"
        out = replace(out, fun=objective.fun(zc), nfev=1, converged_fev=1, converged=True)
        if out.fun == 0.0:
            message = closed + "; no current point falls in a reference cell there"
            return replace(out, status="no_overlap", message=message)
        return _judged(out, objective, grid, back_grid, ref, cur, zc, zc, zc, True, closed, cfg,
                       gap_diff)  # fmt: skip
    if zc is not None and mode == "seed" and x0 is None:
        start = zc
    if method == "newton":
        newton_options = {k: v for k, v in asdict(cfg.newton).items() if k != "max_step"}
        res = minimize(
            objective.fun,
            _UNBOUNDED + start[:, None] if box is None else box,
            method="newton",
            x0=start,
            derivs=objective.derivs,
            max_fev=budget,
            max_step=cfg.newton.max_step,
            **newton_options,
        )
    else:
        if box is None:
            half = np.asarray(cfg.match.search_half_width)
            box = np.column_stack((start - half, start + half))
        fun: Callable[[np.ndarray], float] = objective.fun
        batch: Callable[[np.ndarray], np.ndarray] = objective.batch
        if cfg.match.symmetric:
            fun, batch = _symmetric(objective, back_grid, ref[grid.inliers])
        if method == "cednlgsa" and not hasattr(rng, "random"):  # a seed, not a source
            from hll.chaos import FOChSRandom  # deferred, as in hll.optimize

            rng = FOChSRandom(seed=rng, config=cfg.chaos)  # the config's chaotic system
        res = minimize(
            fun,
            box,
            method=method,
            x0=start,
            batch=batch,
            max_fev=budget,
            rng=rng,
            config=cfg.optimize,
        )
    converged = bool(res.success)
    out = replace(out, nfev=res.nfev, converged_fev=res.converged_fev, converged=converged)
    z, f, message, success = res.x, res.fun, res.message, res.success
    if method != "newton" and cfg.match.symmetric:
        f = objective.fun(res.x)  # SF of the current points alone, as documented
    z_method = z
    if zc is not None and mode == "best":
        fc = objective.fun(zc)
        if fc < f:
            z, f = zc, fc
            message = "closed-form registration of the leg centres (lower SF)"
            success = True
    if zc is not None and mode == "fit" and f != 0.0:
        own = _own_fit(grid, ref)  # a perfect fit, per point
        if own < 0 and (f / len(cur)) / own < cfg.match.centres_fit:
            z, f = zc, objective.fun(zc)
            message = "closed-form registration of the leg centres (the method's fit is poor)"
            success = True
    if zc is not None and mode == "symfit" and f != 0.0 and np.all(np.isfinite(z)):
        if symmetric_fit(grid, ref, cur, z, cfg, back_grid) < cfg.match.centres_symfit:
            z, f = zc, objective.fun(zc)
            message = "closed-form registration of the leg centres (poor fit both ways)"
            success = True
    if f == 0.0:
        message = "no current point falls in a reference cell at the estimate"
        return replace(out, status="no_overlap", fun=f, message=message)
    out = replace(out, fun=f)
    return _judged(out, objective, grid, back_grid, ref, cur, z, z_method, zc, success, message,
                   cfg, gap_diff)  # fmt: skip


def _judged(
    out: Localization,
    objective: SNDTObjective,
    grid: NDTGrid,
    back_grid: NDTGrid,
    ref: np.ndarray,
    cur: np.ndarray,
    z: np.ndarray,
    z_method: np.ndarray,
    zc: Optional[np.ndarray],
    success: bool,
    message: str,
    cfg: Config,
    gap_diff: float,
) -> Localization:
    """``out`` with the estimate z, its covariance, its evidence and its status.

    ``singular`` instead when z, SF or cov is not finite.
    """
    with np.errstate(all="ignore"):  # overflow shows as a non-finite result, handled here
        cov = estimate_covariance(objective, z, cfg.newton.min_curvature)
    if not (np.all(np.isfinite(z)) and np.isfinite(out.fun) and np.all(np.isfinite(cov))):
        message = (
            f"{message}; the estimate or its covariance is not finite (float64 overflowed: "
            "are the coordinates metres near the sonar?)"
        )
        z = np.asarray(z, dtype=np.float64)
        return replace(out, status="singular", z=z, message=message)
    fwd, back = _fit_ratios(grid, back_grid, ref, cur, z)
    fit = float(fwd if not np.isfinite(back) else 0.5 * (fwd + back))
    evidence = {
        "fit": fit,
        "fit_forward": fwd,
        "fit_backward": back,
        "centres": 0.0 if zc is None else 1.0,
        "agree_xy": float("nan"),
        "agree_phi": float("nan"),
        "sd_phi": float(np.sqrt(cov[2, 2])),
        "gap_diff": float(gap_diff),
        "centres_taken": 0.0,
    }
    if zc is not None and z_method is not zc:  # "closed" ran no method to compare with
        evidence["agree_xy"] = float(np.hypot(*(z_method[:2] - zc[:2])))
        evidence["agree_phi"] = abs(math.remainder(float(z_method[2] - zc[2]), 2 * math.pi))
    taken = zc is not None and z is zc
    evidence["centres_taken"] = 1.0 if taken else 0.0
    out = replace(
        out, z=z, cov=cov, fit=fit, evidence=evidence, registration="centres" if taken else "sndt"
    )
    if cfg.match.status == "converged":  # the paper's: the optimizer's criterion
        return replace(out, status="ok" if success else "not_converged", message=message)
    ok, why = trusted(evidence, cfg)
    if ok:
        return replace(out, status="ok", message=message)
    return replace(out, status="uncertain", message=f"{message}; {why}")
