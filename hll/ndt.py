"""Sonar NDT (paper §IV): four overlapping grids, RANSAC/GD, RANSAC/GF, SF(z).

The reference leg points are binned into four grids of square cells, the
second, third and fourth shifted by half a cell in x, in y and in both
(Biber & Straßer 2003).  A cell with at least three points gets a normal
distribution fitted by RANSAC/GD to its inliers, with its covariance
widened by the narrowness factor (sNDT).  The likelihood field of a point is
the sum over the four grids of its cell's unnormalised Gaussian (Eqs. 2–4),
and the score of a roto-translation z = (dx, dy, phi) applied to the current
points is SF(z) = -sum_i L(z (+) m_i) (Eq. 5): lower is better, 0 is no
overlap.  The score kernels live in ``hll._core`` (Cython) and
``hll._core_py`` (its pure twin).
"""

from __future__ import annotations

from functools import cache, cached_property
from itertools import combinations
from math import comb
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike

from hll._backend import core
from hll.config import NDTConfig

#: A pose z = (dx, dy, phi), indexable.
Pose = Union[Sequence[float], np.ndarray]
#: Largest coordinate, in cells, that a grid accepts: cell keys stay exact in 63 bits.
MAX_CELLS = 2**28

#: Offsets of the four grids, in cells: base, half a cell in x, in y, in both.
GRID_SHIFTS = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5], [0.5, 0.5]])


def as_points(points: ArrayLike, name: str = "points") -> np.ndarray:
    """Validate an (N, 2) point array; rows with NaN (no echo) are dropped.

    Raises
    ------
    ValueError
        If the array is not (N, 2) (an empty array of any shape is allowed)
        or holds an infinite coordinate.
    """
    try:
        p = np.array(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: not a numeric array: {exc}") from None
    if p.size == 0:
        return np.empty((0, 2))
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"{name}: expected shape (N, 2), got {p.shape}")
    if np.isfinite(p).all():  # the usual case: nothing to drop (p is already a copy)
        return np.ascontiguousarray(p)
    if np.any(np.isinf(p)):
        raise ValueError(f"{name}: infinite coordinates")
    return np.ascontiguousarray(p[~np.isnan(p).any(axis=1)])


def _inverse2(cov: np.ndarray) -> np.ndarray:
    """Inverses of (..., 2, 2) SPD matrices in closed form."""
    p, q, r = cov[..., 0, 0], cov[..., 0, 1], cov[..., 1, 1]
    det = p * r - q * q
    inv = np.empty(cov.shape)
    inv[..., 0, 0] = r / det
    inv[..., 0, 1] = inv[..., 1, 0] = -q / det
    inv[..., 1, 1] = p / det
    return inv


@cache
def _gate_consistency(chi2: float) -> float:
    """Factor that makes the covariance of gated 2-D Gaussian samples unbiased.

    Points kept by ``d^2 <= chi2`` have a covariance smaller than the
    Gaussian's by P(chi2_4 <= chi2) / P(chi2_2 <= chi2) (Croux & Haesbroeck
    1999); 1.187 at the 95 % gate.  Without it, refitting and re-gating
    shrinks the distribution step by step.
    """
    h = 0.5 * chi2
    return float((1.0 - np.exp(-h)) / (1.0 - np.exp(-h) * (1.0 + h)))


def ransac_gaussian(
    pts: np.ndarray, config: NDTConfig, rng: np.random.Generator
) -> Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """RANSAC/GD: the normal distribution best supported by a cell's points.

    Every 3-point subset is a hypothesis when there are at most
    ``ransac_exhaustive_max`` of them, else ``ransac_hypotheses`` random
    ones; a hypothesis is the mean and floored covariance C_h of its three
    points.  Hypotheses are ranked by a robust negative log-likelihood of
    all the cell's points (MLESAC, Torr & Zisserman 2000): a point costs
    ``d_h^2 + ln det C_h`` as an inlier, or the constant
    ``chi2 + ln det C_all`` as an outlier, where ``C_all`` is the covariance
    of the whole cell; it takes the cheaper.  A bare inlier count would
    prefer the hypothesis whose covariance an outlier has widened enough to
    swallow everything; this cost prefers the tightest hypothesis that still
    explains the majority.  The winner's inliers are then refitted and
    re-gated under the refit (``d^2 <= chi2``, consistency-corrected) until
    the inlier set is stable, at most ``ransac_refits`` times.

    Returns
    -------
    (mean, cov, inliers) or None
        ``None`` when fewer than ``min_points`` points are inliers.
    """
    n = len(pts)
    if n < config.min_points:
        return None
    idx = _hypotheses(n, config, rng)
    if not len(idx):
        idx = _all_triples(n)
    mean, cov, mask = np.empty(2), np.empty((2, 2)), np.empty(n, dtype=np.uint8)
    count = core.ransac_cell(
        np.ascontiguousarray(pts, dtype=np.float64),
        np.ascontiguousarray(idx, dtype=np.int_),
        config.narrowness,
        config.min_std**2,
        config.ransac_chi2,
        _gate_consistency(config.ransac_chi2),
        config.ransac_refits,
        config.min_points,
        mean,
        cov,
        mask,
    )
    return None if count == 0 else (mean, cov, mask.astype(bool))


def _hypotheses(n: int, config: NDTConfig, rng: np.random.Generator) -> np.ndarray:
    """RANSAC/GD's random 3-point hypotheses of an n-point cell, (H, 3); (0, 3) when
    every subset is tried (``ransac_exhaustive_max``)."""
    if comb(n, 3) <= config.ransac_exhaustive_max:
        return np.empty((0, 3), dtype=np.int_)
    return np.argsort(rng.random((config.ransac_hypotheses, n)), axis=1)[:, :3]


def _random_hypotheses(sizes: np.ndarray, config: NDTConfig) -> Tuple[np.ndarray, np.ndarray]:
    """The random hypotheses of cells of these sizes, drawn in cell order from a new
    ``ransac_seed`` generator, concatenated, and where each cell's start (K + 1,)."""
    starts = np.zeros(len(sizes) + 1, dtype=np.intp)
    big = [comb(n, 3) > config.ransac_exhaustive_max for n in sizes.tolist()]
    if not any(big):  # the usual case: a generator costs more than the cells' RANSAC
        return np.empty((0, 3), dtype=np.int_), starts
    rng = np.random.default_rng(config.ransac_seed)
    hyps = [_hypotheses(int(n), config, rng) for n in sizes]
    np.cumsum([len(h) for h in hyps], out=starts[1:])
    return np.ascontiguousarray(np.concatenate(hyps), dtype=np.int_), starts


@cache
def _all_triples(n: int) -> np.ndarray:
    """Every 3-point subset of n points, (C(n, 3), 3), in lexicographic order."""
    out = np.array(list(combinations(range(n), 3)), dtype=np.int_).reshape(-1, 3)
    out.setflags(write=False)
    return out


class NDTGrid:
    """The sNDT likelihood field of a reference point cloud.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Reference points (m) in the leg reading frame.
    config : NDTConfig
        Cell size, narrowness factor, RANSAC settings.

    Attributes
    ----------
    cell_size : float
    origins : (4, 2) ndarray
        Lower-left corner of each grid.
    nx, ny : int
        Cells per grid along x and y (the bounding box; only the valid cells
        are stored, so memory follows the number of points, not this area).
    cells : (K, 3) int64 ndarray
        Grid, column and row (g, ix, iy) of each valid cell.
    means, covs : (K, 2) and (K, 2, 2) ndarray
        Distributions of the K valid cells, all four grids together.
    grid_index : (K,) ndarray
        Which of the four grids each cell belongs to.
    inliers : (N,) bool ndarray
        Points that are a RANSAC/GD inlier of at least one valid cell.

    Raises
    ------
    ValueError
        For a cell size that is not finite and > 0, or a coordinate beyond
        :data:`MAX_CELLS` cells from the origin (2.7e7 m at 0.1 m cells):
        further out a cell index is no longer exact.
    """

    def __init__(self, points: ArrayLike, config: NDTConfig = NDTConfig()) -> None:
        if not 0 < config.cell_size < np.inf:
            raise ValueError(f"cell_size must be finite and > 0, got {config.cell_size!r}")
        if config.min_points < 3 or config.ransac_hypotheses < 1:
            raise ValueError(
                "a cell's normal distribution needs min_points >= 3 and ransac_hypotheses >= 1, "
                f"got {config.min_points} and {config.ransac_hypotheses}"
            )
        pts = as_points(points, "reference points")
        if len(pts) and np.abs(pts).max() > MAX_CELLS * config.cell_size:
            raise ValueError(
                f"points: coordinate {np.abs(pts).max():.3g} m is beyond 2^28 cells of "
                f"{config.cell_size:g} m from the origin (a sonar sees a few metres)"
            )
        self.config = config
        self.points = pts
        self.cell_size = s = float(config.cell_size)
        self.inliers = np.zeros(len(pts), dtype=bool)
        if len(pts):
            base = np.floor(pts.min(axis=0) / s) * s - s
            extent = pts.max(axis=0) - base
        else:
            base, extent = np.zeros(2), np.zeros(2)
        self.origins = base - GRID_SHIFTS * s
        self.nx, self.ny = (int(v) for v in np.floor(extent / s + 0.5) + 2)
        # the cells of the four grids with at least min_points points, grid by
        # grid and by key, each cell's points in index order (one stable sort
        # of the four grids' keys); RANSAC/GD of them all in one kernel call
        nxy = self.nx * self.ny
        ij = ((pts[None, :, :] - self.origins[:, None, :]) * (1.0 / s)).astype(np.int64)
        key = (ij[:, :, 1] * self.nx + ij[:, :, 0] + np.arange(4)[:, None] * nxy).ravel()
        order = np.argsort(key, kind="stable")
        ks = key[order]
        edges = np.concatenate(([0], np.flatnonzero(ks[1:] != ks[:-1]) + 1, [len(ks)]))
        lengths = np.diff(edges)
        kept = lengths >= config.min_points  # ransac_gaussian would refuse the rest undrawn
        members = order[np.repeat(kept, lengths)] % max(len(pts), 1)
        sizes = lengths[kept]
        keys = ks[edges[:-1][kept]]
        k = len(sizes)
        starts = np.zeros(k + 1, dtype=np.intp)
        np.cumsum(sizes, out=starts[1:])
        hyp, hyp_starts = _random_hypotheses(sizes, config)
        means, covs = np.empty((k, 2)), np.empty((k, 2, 2))
        counts, mask = np.empty(k, dtype=np.intp), np.empty(len(members), dtype=np.uint8)
        core.ransac_cells(
            np.ascontiguousarray(pts[members]), starts, hyp,
            hyp_starts, config.narrowness, config.min_std**2, config.ransac_chi2,
            _gate_consistency(config.ransac_chi2), config.ransac_refits, config.min_points,
            means, covs, counts, mask,
        )  # fmt: skip
        ok = counts > 0
        g, cell = np.divmod(keys[ok], nxy)
        self.cells = np.column_stack((g, cell % self.nx, cell // self.nx)).reshape(-1, 3)
        self.means = means[ok]
        self.covs = covs[ok]
        self.grid_index = g.astype(np.intp)
        self.inliers[members[mask.astype(bool)]] = True

    @cached_property
    def field(self) -> Any:
        """The compiled (or pure) likelihood field of the cells, built on first use:
        RANSAC/GF needs only the inliers."""
        inv = _inverse2(self.covs)
        icov = np.column_stack((inv[:, 0, 0], inv[:, 0, 1], inv[:, 1, 1]))
        return core.LikelihoodField(
            self.cell_size, self.origins, self.nx, self.ny, self.cells, self.means, icov
        )

    @property
    def n_cells(self) -> int:
        """Number of cells carrying a distribution (all four grids)."""
        return len(self.means)

    def objective(self, points: ArrayLike) -> SNDTObjective:
        """SF(z) of ``points`` against this field, ready for an optimizer."""
        return SNDTObjective(self, points)

    def likelihood(self, xy: ArrayLike) -> np.ndarray:
        """L(x) (Eq. 4) at each point of ``xy`` (M, 2): the summed field value."""
        pts = np.ascontiguousarray(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
        return np.array([-self.field.score(pts[i : i + 1], 0.0, 0.0, 0.0) for i in range(len(pts))])


class SNDTObjective:
    """SF(z) of fixed current points against an :class:`NDTGrid`.

    ``fun(z)`` is one evaluation, ``batch(Z)`` a population (P, 3) → (P,),
    ``derivs(z)`` returns (SF, gradient, Hessian).
    """

    def __init__(self, grid: NDTGrid, points: ArrayLike) -> None:
        self.grid = grid
        self.points = as_points(points, "current points")
        self._field = grid.field

    def fun(self, z: Pose) -> float:
        """SF at z = (dx, dy, phi)."""
        return float(self._field.score(self.points, float(z[0]), float(z[1]), float(z[2])))

    __call__ = fun

    def batch(self, zs: ArrayLike) -> np.ndarray:
        """SF for each row of ``zs`` (P, 3)."""
        zs = np.ascontiguousarray(zs, dtype=np.float64).reshape(-1, 3)
        out = np.empty(len(zs))
        self._field.score_batch(self.points, zs, out)
        return out

    def derivs(self, z: Pose) -> Tuple[float, np.ndarray, np.ndarray]:
        """SF, its gradient (3,) and Hessian (3, 3) at z."""
        g = np.empty(3)
        h = np.empty((3, 3))
        f = self._field.derivatives(self.points, float(z[0]), float(z[1]), float(z[2]), g, h)
        return float(f), g, h


def ransac_gf(points: ArrayLike, config: NDTConfig = NDTConfig()) -> np.ndarray:
    """RANSAC/GF: mask of the current readings adopted for matching.

    A reading is adopted when it is a RANSAC/GD inlier of a valid cell in at
    least one of the four grids built from its own scan, i.e. it belongs to
    a locally consistent normal structure that the reference's field can
    have generated (sNDT's generative-process assumption); the rest are
    rejected (isolated echoes, sparse artifacts).
    """
    return NDTGrid(points, config).inliers
