"""DBSCAN per scan and static cluster elimination (SCE, paper §III-A)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Tuple

import numpy as np

from hll import _lazy
from hll.config import ClusterConfig
from hll.scan import Scan, bearing_step


@dataclass
class Clusters:
    """DBSCAN clusters of one scan.

    Attributes
    ----------
    labels : (N,) int ndarray
        Cluster of each *reading* of the scan (-1: noise or no echo).
    centroids : (K, 2) ndarray
        Centroid of each cluster (robot frame, m).
    """

    labels: np.ndarray
    centroids: np.ndarray

    @property
    def n_clusters(self) -> int:
        return len(self.centroids)


def _fast_sklearn():
    """scikit-learn without its per-call input checks (ours are validated: finite
    (M, 2) float64), which cost half of DBSCAN's time on a 90-point sweep."""
    sklearn = _lazy.load("sklearn")

    try:
        return sklearn.config_context(assume_finite=True, skip_parameter_validation=True)
    except TypeError:  # scikit-learn < 1.3 has no skip_parameter_validation
        return sklearn.config_context(assume_finite=True)


def dbscan_eps(bearings: np.ndarray, config: ClusterConfig = ClusterConfig()) -> float:
    """DBSCAN's radius for a sweep: ``eps``, raised to bridge one lost reading.

    Parameters
    ----------
    bearings : ndarray
        The sweep's bearings (rad); their median step is the servo step.
    config : ClusterConfig

    Returns
    -------
    float
        ``max(eps, 2 bridge_range sin(step))``: the distance between the two
        readings either side of a lost one on an object at ``bridge_range``.
    """
    step = bearing_step(bearings)
    return max(config.eps, 2.0 * config.bridge_range * np.sin(step))


def cluster_scan(scan: Scan, config: ClusterConfig = ClusterConfig()) -> Clusters:
    """DBSCAN (scikit-learn) on a scan's echo points: significant clusters, noise dropped.

    The radius is :func:`dbscan_eps` of the scan's bearings.
    """
    DBSCAN = _lazy.load("sklearn.cluster").DBSCAN  # deferred: a second to import on a Pi

    labels = np.full(len(scan), -1, dtype=np.intp)
    valid = np.flatnonzero(scan.valid)
    pts = scan.points()
    if len(pts) < config.min_samples:
        return Clusters(labels, np.empty((0, 2)))
    with _fast_sklearn():
        eps = dbscan_eps(scan.bearings, config)
        lab = DBSCAN(eps=eps, min_samples=config.min_samples).fit_predict(pts)
    labels[valid] = lab
    k = int(lab.max()) + 1
    centroids = np.array([pts[lab == j].mean(axis=0) for j in range(k)]).reshape(-1, 2)
    return Clusters(labels, centroids)


def static_cluster_elimination(
    ref: Clusters, cur: Clusters, rd_th: float
) -> Tuple[np.ndarray, np.ndarray, List[Tuple[int, int]]]:
    """SCE (Eq. 1): which clusters of each scan moved.

    A reference centroid and a current centroid within ``rd_th`` of each
    other form a *static centroid doublet* (C_stat) and both clusters are
    static; every other centroid is moving (C_mov).

    Returns
    -------
    moving_ref, moving_cur : bool ndarrays (K_ref,), (K_cur,)
        Which clusters are in C_mov.
    doublets : list of (i, j)
        The static centroid doublets.
    """
    moving_ref = np.ones(ref.n_clusters, dtype=bool)
    moving_cur = np.ones(cur.n_clusters, dtype=bool)
    doublets = []
    if ref.n_clusters and cur.n_clusters:
        d = np.linalg.norm(ref.centroids[:, None, :] - cur.centroids[None, :, :], axis=2)
        for i, j in zip(*np.nonzero(d <= rd_th)):
            doublets.append((int(i), int(j)))
            moving_ref[i] = moving_cur[j] = False
    return moving_ref, moving_cur, doublets


def common_span(scan: Scan, clusters: Clusters, other: Scan) -> Clusters:
    """``clusters`` of ``scan`` with centroids over the bearings ``other`` covered too.

    For SCE (Eq. 1) on a pair whose sweeps cover different sectors: a
    cluster reaching beyond the other sweep's first or last bearing has its
    centroid taken from its readings within them, so that a static object
    cut by one sweep's edge is compared with what the other sweep saw of
    it.  A cluster with no reading within them keeps its centroid.  The
    labels are unchanged.

    Parameters
    ----------
    scan : Scan
        The sweep ``clusters`` come from (:func:`cluster_scan`).
    clusters : Clusters
    other : Scan
        The pair's other sweep.

    Returns
    -------
    Clusters
        ``clusters`` itself when ``other`` has no bearings or nothing changes.
    """
    if clusters.n_clusters == 0 or len(other) == 0:
        return clusters
    lo, hi = float(np.min(other.bearings)), float(np.max(other.bearings))
    ok = scan.valid
    b = scan.bearings[ok]
    inside = (b >= lo - 1e-9) & (b <= hi + 1e-9)
    if inside.all():
        return clusters
    pts, lab = scan.points(), clusters.labels[ok]
    centroids = clusters.centroids.copy()
    for k in np.unique(lab[(lab >= 0) & ~inside]):
        m = (lab == k) & inside
        if m.any():
            centroids[k] = pts[m].mean(axis=0)
    return Clusters(clusters.labels, centroids)


def still_readings(scan: Scan, other: Scan, radius: float) -> np.ndarray:
    """Per-reading SCE: which readings of ``scan`` did not move since ``other``.

    A valid reading is *still* when ``other`` has an echo point within
    ``radius`` of it: the same surface seen again at nearly the same place.
    Every other reading moved, or was hidden in ``other`` behind something
    nearer (a leg that has since moved on); both count as not still, so
    that a walker who stepped in front of a wall keeps all of their
    readings.

    Parameters
    ----------
    scan, other : Scan
        The two sweeps, from one robot pose.
    radius : float
        Largest distance (m) to a point of ``other`` for a still reading.

    Returns
    -------
    (N,) bool ndarray
        True for still readings; False for the others and for readings
        without echo.
    """
    out = np.zeros(len(scan), dtype=bool)
    pts, opts = scan.points(), other.points()
    if len(pts) and len(opts):
        out[scan.valid] = _within(pts, opts, radius)
    return out


#: Largest N * M that :func:`_within` answers by brute force (a sweep pair: ~8000).
_BRUTE_PAIRS = 1 << 16


def _within(pts: np.ndarray, opts: np.ndarray, radius: float) -> np.ndarray:
    """For each row of ``pts`` (N, 2): is a row of ``opts`` (M, 2) within ``radius``?

    Small inputs by brute force; larger ones by a KD-tree (O((N + M) log M)
    time, O(N + M) memory instead of an (N, M, 2) array), with the cases the
    tree puts within 1e-9 of ``radius`` settled by the brute-force distance
    itself, so that both give the same answer bit for bit.
    """
    if len(pts) * len(opts) <= _BRUTE_PAIRS:
        with np.errstate(over="ignore"):  # absurd ranges (1e300 m): an infinite distance
            d = np.linalg.norm(pts[:, None, :] - opts[None, :, :], axis=2).min(axis=1)
        out: np.ndarray = d <= radius
        return out
    from scipy.spatial import cKDTree  # type: ignore[import-untyped]  # deferred

    tree = cKDTree(opts)
    d, _ = tree.query(pts, k=1)
    out = d <= radius
    tol = 1e-9 * radius + 1e-12
    for i in np.flatnonzero(np.abs(d - radius) <= tol):
        js = tree.query_ball_point(pts[i], radius + 2 * tol)
        out[i] = bool(js) and np.linalg.norm(pts[i] - opts[js], axis=1).min() <= radius
    return out


def moving_readings(scan: Scan, clusters: Clusters, moving: np.ndarray) -> Scan:
    """The *refined* scan: readings of moving clusters kept, all others NaN."""
    keep = np.isin(clusters.labels, np.flatnonzero(moving))
    return Scan(scan.bearings, np.where(keep, scan.ranges, np.nan), scan.timestamp, scan.truth)


def stance_candidates(clusters: Clusters, moving: np.ndarray, radius: float) -> np.ndarray:
    """Static clusters near a moving one: which may be a walker's standing leg.

    A walker's stance leg stands still while the other leg swings, so its
    centroids in the two sweeps form a static doublet (Eq. 1) and SCE
    removes it, leaving one leg.  Such a cluster is only a *candidate*:
    EFBLR gives it back solely as the second leg of a two-leg pattern
    with a moving leg (:func:`hll.legs.find_stance_patterns`), so a static
    wall or table near a walker stays eliminated.

    Parameters
    ----------
    clusters : Clusters
    moving : (K,) bool ndarray
        SCE's C_mov membership of each cluster.
    radius : float
        Largest centroid distance (m) from a moving cluster.

    Returns
    -------
    (K,) bool ndarray
        The static clusters within ``radius`` of a moving cluster.
    """
    moving = np.asarray(moving, dtype=bool)
    out = np.zeros(clusters.n_clusters, dtype=bool)
    if radius <= 0 or not moving.any() or moving.all():
        return out
    c = clusters.centroids
    d = np.linalg.norm(c[:, None, :] - c[None, moving, :], axis=2).min(axis=1)
    return ~moving & (d <= radius)
