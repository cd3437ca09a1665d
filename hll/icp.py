"""A peer beside sNDT: plain point-to-point ICP (small_gicp), for comparison only.

Users ask why not just ICP.  :func:`icp_match` registers the same leg
points the matchers get (current onto reference, from z = 0) with
`small_gicp <https://github.com/koide3/small_gicp>`_'s point-to-point ICP,
on the points lifted to the plane z = 0, and returns the same z as
:func:`hll.match.match_points`.  ``hll experiment matching --methods ...
icp`` reports it as a row.  It is an optional extra: ``pip install
"hll[icp]"``.
"""

from __future__ import annotations

from typing import Tuple

import numpy as np

INSTALL = 'pip install "hll[icp]"'


def icp_match(
    ref_points,
    cur_points,
    *,
    max_correspondence: float = 0.3,
    max_iterations: int = 50,
) -> Tuple[np.ndarray, bool]:
    """``(z, converged)``: point-to-point ICP of ``cur_points`` onto ``ref_points`` from z = 0.

    Parameters
    ----------
    ref_points, cur_points : array_like (n, 2)
        Leg points (m) of the reference and current scans, robot frame.
    max_correspondence : float
        Pairs further apart than this (m) are not matched (the largest leg
        motion of ``hll experiment matching``'s widest box, 0.25 m, fits).
    max_iterations : int
        ICP iterations at most.

    Returns
    -------
    z : ndarray (3,)
        (dx, dy, phi) mapping current points onto reference ones, as
        :attr:`hll.match.Localization.z`; NaN with fewer than 3 points in
        either scan.
    converged : bool
        small_gicp's own convergence test (rotation and translation steps
        below 0.1° and 1 mm).

    Raises
    ------
    ImportError
        Without small_gicp, naming the extra to install.
    """
    try:
        import small_gicp
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError(f"ICP needs small_gicp: {INSTALL}") from exc
    r = np.asarray(ref_points, dtype=np.float64).reshape(-1, 2)
    c = np.asarray(cur_points, dtype=np.float64).reshape(-1, 2)
    r, c = r[np.all(np.isfinite(r), axis=1)], c[np.all(np.isfinite(c), axis=1)]
    if len(r) < 3 or len(c) < 3:
        return np.full(3, np.nan), False
    lift = lambda p: np.column_stack((p, np.zeros(len(p))))  # noqa: E731
    res = small_gicp.align(
        lift(r),
        lift(c),
        registration_type="ICP",
        downsampling_resolution=1e-4,  # keep every reading: a sweep has a few dozen
        max_correspondence_distance=max_correspondence,
        max_iterations=max_iterations,
        num_threads=1,
    )
    t = np.asarray(res.T_target_source)
    z = np.array([t[0, 3], t[1, 3], np.arctan2(t[1, 0], t[0, 0])])
    return z, bool(res.converged)
