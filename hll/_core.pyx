# cython: language_level=3
"""Compiled hot paths of hll (twin: ``hll._core_py``, same names and signatures).

``LikelihoodField``
    The sNDT likelihood field of a reference leg cloud over four overlapping
    grids, and the score SF(z) = -sum_i sum_sigma L_sigma(z (+) m_i) (paper
    Eq. 5) for one pose, a population of poses, and with the analytic
    gradient and Hessian for Newton's method.
``gsa_velocity``
    One DNLGSA / CEDNLGSA move of a whole population (paper Eqs. 10, 16-18).
``ransac_cell``, ``ransac_cells``
    RANSAC/GD of one grid cell, and of all the cells of a grid build in one
    call (``hll.ndt``).

Compiler directives (bounds checks off, C division, ...) are set once, in
``setup.py``.  Inputs are validated by the Python layer (``hll.ndt``);
kernels assume C-contiguous float64 arrays of the documented shapes.
"""

from libc.math cimport atan2, cos, exp, log, sin, sqrt

import numpy as np


# ===========================================================================
# sNDT likelihood field and score SF(z) (paper Eqs. 2-5)
# ===========================================================================

#: Largest direct table (slots, 4 per cell of the box): 64 Ki int32, 256 KiB.
_DENSE_SLOTS = 1 << 16


def _cell_keys(cells, Py_ssize_t nx, Py_ssize_t ny, Py_ssize_t ncells):
    """Validated hash keys ``(iy * nx + ix) * 4 + g`` of the cells (K, 3) (twin in _core_py)."""
    c = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
    if c.shape[0] != ncells:
        raise ValueError(f"cells: {c.shape[0]} rows for {ncells} means")
    if nx < 1 or ny < 1 or nx > (2**61) // ny:
        raise ValueError(f"grid of {nx} x {ny} cells: 4 nx ny must fit in 63 bits")
    if c.size and not ((c[:, 0] >= 0).all() and (c[:, 0] < 4).all()
                       and (c[:, 1] >= 0).all() and (c[:, 1] < nx).all()
                       and (c[:, 2] >= 0).all() and (c[:, 2] < ny).all()):
        raise ValueError("cells: every (g, ix, iy) needs 0 <= g < 4, 0 <= ix < nx, 0 <= iy < ny")
    return np.ascontiguousarray((c[:, 2] * nx + c[:, 1]) * 4 + c[:, 0], dtype=np.int64)


cdef class LikelihoodField:
    """Four overlapping NDT grids with O(1) cell lookup.

    Parameters
    ----------
    cell_size : float
        Cell edge length (m), the same for the four grids.
    origins : (4, 2) float64
        Lower-left corner of each grid (m).
    nx, ny : int
        Number of cells along x and y (the same for the four grids); a point
        outside them has no cell.  ``4 * nx * ny`` must fit in 63 bits.
    cells : (K, 3) int64
        Grid g, column ix, row iy of each distribution (row k of ``means``,
        ``icov``); 0 <= g < 4, 0 <= ix < nx, 0 <= iy < ny, no cell twice.
    means : (K, 2) float64
        Cell means.
    icov : (K, 3) float64
        Inverse covariances as (a, b, c) with inv(C) = [[a, b], [b, c]].

    Notes
    -----
    A cell's key is ``(iy * nx + ix) * 4 + g``.  A box of at most
    ``_DENSE_SLOTS / 4`` cells (a leg pair: ~30) is a direct (4, nx * ny)
    table, as fast as it gets; a larger one is an open-addressing hash
    table of at least 4 K slots (Fibonacci hashing, linear probing), so
    memory and build time grow with K, not with the area ``nx * ny`` the
    cells span: two clusters 5 km apart cost what two side by side cost.
    """

    cdef readonly double cell_size
    cdef readonly Py_ssize_t nx, ny, ncells
    cdef double inv_cell
    cdef double[:, ::1] _origins
    cdef double[:, ::1] _means
    cdef double[:, ::1] _icov
    cdef int[:, ::1] _table
    cdef long long[::1] _keys
    cdef int[::1] _ids
    cdef int _shift
    cdef Py_ssize_t _mask
    cdef bint _dense

    def __init__(self, double cell_size, origins, Py_ssize_t nx, Py_ssize_t ny,
                 cells, means, icov):
        self.cell_size = cell_size
        self.inv_cell = 1.0 / cell_size
        self.nx = nx
        self.ny = ny
        self._origins = np.ascontiguousarray(origins, dtype=np.float64)
        self._means = np.ascontiguousarray(means, dtype=np.float64).reshape(-1, 2)
        self._icov = np.ascontiguousarray(icov, dtype=np.float64).reshape(-1, 3)
        self.ncells = self._means.shape[0]
        keys = _cell_keys(cells, nx, ny, self.ncells)
        self._dense = 4 * int(nx) * int(ny) <= _DENSE_SLOTS  # Python ints: no overflow
        if self._dense:  # a small box: a direct table, no hashing, no probing
            table = np.full((4, nx * ny), -1, dtype=np.int32)
            table[keys % 4, keys // 4] = np.arange(self.ncells, dtype=np.int32)
            if np.count_nonzero(table >= 0) != self.ncells:
                raise ValueError("cells: a cell is given twice")
            self._table = table
            bits = 2
        else:
            bits = max(2, (4 * self.ncells - 1).bit_length())  # >= 4 K slots: load <= 1/4
            self._table = np.full((4, 1), -1, dtype=np.int32)
        self._shift = 64 - bits
        self._mask = (1 << bits) - 1
        self._keys = np.full(1 << bits, -1, dtype=np.int64)
        self._ids = np.full(1 << bits, -1, dtype=np.int32)
        if not self._dense:
            self._insert(keys)

    cdef void _insert(self, const long long[::1] keys) except *:
        cdef Py_ssize_t k, i
        for k in range(keys.shape[0]):
            i = self._slot(keys[k])
            while self._ids[i] >= 0:
                if self._keys[i] == keys[k]:
                    raise ValueError("cells: a cell is given twice")
                i = (i + 1) & self._mask
            self._keys[i] = keys[k]
            self._ids[i] = <int>k

    cdef inline Py_ssize_t _slot(self, long long key) noexcept nogil:
        return <Py_ssize_t>((<unsigned long long>key * 11400714819323198485ULL) >> self._shift)

    cdef inline Py_ssize_t _cell(self, Py_ssize_t g, double px, double py,
                                 bint dense) noexcept nogil:
        """Cell id of point (px, py) in grid g, or -1 (``dense``: ``self._dense``, passed
        as a constant so that the compiler makes one loop per kind of table)."""
        cdef double fx = (px - self._origins[g, 0]) * self.inv_cell
        cdef double fy = (py - self._origins[g, 1]) * self.inv_cell
        # written so that NaN and far-away points fall out before the cast
        if not (fx >= 0.0 and fx < self.nx and fy >= 0.0 and fy < self.ny):
            return -1
        if dense:
            return self._table[g, <Py_ssize_t>fy * self.nx + <Py_ssize_t>fx]
        return self._probe((<long long>fy * self.nx + <long long>fx) * 4 + g)

    cdef inline Py_ssize_t _probe(self, long long key) noexcept nogil:
        """Cell id of ``key`` in the hash table, or -1."""
        cdef Py_ssize_t i = self._slot(key)
        while self._ids[i] >= 0:  # the table always has an empty slot
            if self._keys[i] == key:
                return self._ids[i]
            i = (i + 1) & self._mask
        return -1

    cdef double _score(self, const double[:, ::1] pts, double dx, double dy,
                       double phi) noexcept nogil:
        if self._dense:
            return self._score_k(pts, dx, dy, phi, True)
        return self._score_k(pts, dx, dy, phi, False)

    cdef inline double _score_k(self, const double[:, ::1] pts, double dx, double dy,
                                double phi, bint dense) noexcept nogil:
        cdef double c = cos(phi), s = sin(phi)
        cdef double px, py, qx, qy, d, total = 0.0
        cdef Py_ssize_t i, g, k
        for i in range(pts.shape[0]):
            px = c * pts[i, 0] - s * pts[i, 1] + dx
            py = s * pts[i, 0] + c * pts[i, 1] + dy
            for g in range(4):
                k = self._cell(g, px, py, dense)
                if k >= 0:
                    qx = px - self._means[k, 0]
                    qy = py - self._means[k, 1]
                    d = (self._icov[k, 0] * qx * qx + 2.0 * self._icov[k, 1] * qx * qy
                         + self._icov[k, 2] * qy * qy)
                    total += exp(-0.5 * d)
        return -total

    def score(self, const double[:, ::1] pts, double dx, double dy, double phi):
        """SF at z = (dx, dy, phi) for current points ``pts`` (N, 2)."""
        return self._score(pts, dx, dy, phi)

    def score_batch(self, const double[:, ::1] pts, const double[:, ::1] z,
                    double[::1] out):
        """SF for every row of ``z`` (P, 3) into ``out`` (P,)."""
        cdef Py_ssize_t j
        with nogil:
            for j in range(z.shape[0]):
                out[j] = self._score(pts, z[j, 0], z[j, 1], z[j, 2])

    def derivatives(self, const double[:, ::1] pts, double dx, double dy, double phi,
                    double[::1] grad, double[:, ::1] hess):
        """SF at z with its gradient (3,) and Hessian (3, 3) written in place.

        Derivatives are taken with respect to z through the *source* points
        (the untransformed current points), Biber & Strasser's Eqs.; returns SF.
        """
        cdef double c = cos(phi), s = sin(phi)
        cdef double x, y, px, py, qx, qy, a, b, cc, e, w0, w1, g2
        cdef double j2x, j2y, h2x, h2y, aj0, aj1, total = 0.0
        cdef double G0 = 0, G1 = 0, G2 = 0
        cdef double H00 = 0, H01 = 0, H02 = 0, H11 = 0, H12 = 0, H22 = 0
        cdef Py_ssize_t i, g, k
        cdef bint dense = self._dense
        with nogil:
            for i in range(pts.shape[0]):
                x = pts[i, 0]
                y = pts[i, 1]
                px = c * x - s * y + dx
                py = s * x + c * y + dy
                j2x = -x * s - y * c       # dq/dphi
                j2y = x * c - y * s
                h2x = -x * c + y * s       # d2q/dphi2
                h2y = -x * s - y * c
                for g in range(4):
                    k = self._cell(g, px, py, dense)
                    if k < 0:
                        continue
                    qx = px - self._means[k, 0]
                    qy = py - self._means[k, 1]
                    a = self._icov[k, 0]
                    b = self._icov[k, 1]
                    cc = self._icov[k, 2]
                    w0 = a * qx + b * qy   # inv(C) q
                    w1 = b * qx + cc * qy
                    e = exp(-0.5 * (qx * w0 + qy * w1))
                    total += e
                    g2 = w0 * j2x + w1 * j2y
                    G0 += e * w0
                    G1 += e * w1
                    G2 += e * g2
                    aj0 = a * j2x + b * j2y     # inv(C) J2
                    aj1 = b * j2x + cc * j2y
                    H00 += e * (a - w0 * w0)
                    H01 += e * (b - w0 * w1)
                    H11 += e * (cc - w1 * w1)
                    H02 += e * (aj0 - w0 * g2)
                    H12 += e * (aj1 - w1 * g2)
                    H22 += e * (j2x * aj0 + j2y * aj1 - g2 * g2 + w0 * h2x + w1 * h2y)
        grad[0] = G0
        grad[1] = G1
        grad[2] = G2
        hess[0, 0] = H00
        hess[0, 1] = H01
        hess[0, 2] = H02
        hess[1, 0] = H01
        hess[1, 1] = H11
        hess[1, 2] = H12
        hess[2, 0] = H02
        hess[2, 1] = H12
        hess[2, 2] = H22
        return -total


# ===========================================================================
# GSA velocity update (DNLGSA / CEDNLGSA, paper Eqs. 10, 16-18)
# ===========================================================================


def gsa_velocity(const double[:, ::1] z, const double[:, ::1] v, const double[::1] mass,
                 const Py_ssize_t[:, ::1] groups, const double[::1] gb,
                 double G, double a1, double a2, double eps,
                 const double[:, :, ::1] y1, const double[:, ::1] y2,
                 const double[:, ::1] y3, double[:, ::1] v_out, double[:, ::1] z_out):
    """One DNLGSA move of the whole population, written into ``v_out``, ``z_out``.

    For particle k in local neighbourhood LN_q (row q of ``groups``)::

        Lv_k = sum_{l in LN_q, l != k} y1[k, b, :] * G * M_l / (D_kl + eps) * (z_l - z_k)
        Gv_k = y2[k, :] * (gb - z_k)                                   (Eq. 16)
        v_k' = y3[k, :] * v_k + a1 * Lv_k + a2 * Gv_k                  (Eq. 17)
        z_k' = z_k + v_k'                                              (Eq. 18)

    where b is l's column in ``groups[q]`` and D_kl = ||z_k - z_l||_2 (Eq. 10).

    Parameters
    ----------
    z, v : (P, D) float64
        Positions and current velocities.
    mass : (P,) float64
        Normalised masses M (Eqs. 12-15).
    groups : (Q, S) intp
        Neighbourhood assignment; every particle index appears exactly once.
    gb : (D,) float64
        Global best position.
    G, a1, a2, eps : float
        Gravitational constant G(tau), acceleration coefficients, and the
        small constant varrho of Eq. 10.
    y1 : (P, S, D) float64
        Y1 draws: ``y1[k, b, d]`` weighs the pull of the b-th member of k's
        neighbourhood in dimension d (the self slot is unused).
    y2, y3 : (P, D) float64
        Y2 and Y3 draws.
    v_out, z_out : (P, D) float64
        Outputs (must not alias ``z`` or ``v``).
    """
    cdef Py_ssize_t Q = groups.shape[0], S = groups.shape[1], D = z.shape[1]
    cdef Py_ssize_t q, a, b, k, l, d
    cdef double dist, diff, coef
    with nogil:
        for q in range(Q):
            for a in range(S):
                k = groups[q, a]
                for d in range(D):
                    v_out[k, d] = 0.0
                for b in range(S):
                    l = groups[q, b]
                    if l == k:
                        continue
                    dist = 0.0
                    for d in range(D):
                        diff = z[l, d] - z[k, d]
                        dist += diff * diff
                    coef = G * mass[l] / (sqrt(dist) + eps)
                    for d in range(D):
                        v_out[k, d] += y1[k, b, d] * coef * (z[l, d] - z[k, d])
                for d in range(D):
                    v_out[k, d] = (y3[k, d] * v[k, d] + a1 * v_out[k, d]
                                   + a2 * y2[k, d] * (gb[d] - z[k, d]))
                    z_out[k, d] = z[k, d] + v_out[k, d]


# ===========================================================================
# RANSAC/GD on one cell (the grid build's hot loop, hll.ndt.ransac_gaussian)
# ===========================================================================


cdef inline void _floor_cov(double p, double q, double r, double k, double mv,
                            double* o) noexcept nogil:
    """Eigenvalue floor of a 2x2 covariance into o = (c00, c01, c11)."""
    cdef double half = 0.5 * (p + r)
    cdef double disc = sqrt(0.25 * (p - r) * (p - r) + q * q)
    cdef double big = half + disc
    cdef double small = half - disc
    cdef double th, c, s
    if big < mv:
        big = mv
    if small < k * big:
        small = k * big
    if small < mv:
        small = mv
    th = 0.5 * atan2(2.0 * q, p - r)
    c = cos(th)
    s = sin(th)
    o[0] = big * c * c + small * s * s
    o[1] = (big - small) * c * s
    o[2] = big * s * s + small * c * c


cdef inline void _fit(const double[:, ::1] pts, const unsigned char* use, double scale,
                      double k, double mv, double* mean, double* cov) noexcept nogil:
    """Mean and floored ML covariance (times ``scale``) of the used points."""
    cdef Py_ssize_t i, n = 0
    cdef double mx = 0.0, my = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0, dx, dy
    for i in range(pts.shape[0]):
        if use == NULL or use[i]:
            mx += pts[i, 0]
            my += pts[i, 1]
            n += 1
    mx /= n
    my /= n
    for i in range(pts.shape[0]):
        if use == NULL or use[i]:
            dx = pts[i, 0] - mx
            dy = pts[i, 1] - my
            sxx += dx * dx
            sxy += dx * dy
            syy += dy * dy
    mean[0] = mx
    mean[1] = my
    _floor_cov(scale * sxx / n, scale * sxy / n, scale * syy / n, k, mv, cov)


cdef inline double _d2(double x, double y, const double* m, const double* c) noexcept nogil:
    cdef double det = c[0] * c[2] - c[1] * c[1]
    cdef double dx = x - m[0], dy = y - m[1]
    return (c[2] * dx * dx - 2.0 * c[1] * dx * dy + c[0] * dy * dy) / det


cdef Py_ssize_t _ransac(const double[:, ::1] pts, const long[:, ::1] idx, double narrowness,
                        double min_var, double chi2, double consistency, int refits,
                        Py_ssize_t min_points, double* m, double* c, unsigned char* mask,
                        unsigned char* again) noexcept nogil:
    """RANSAC/GD of one cell into m (2,), c = (c00, c01, c11) and mask (n,); inliers or 0."""
    cdef Py_ssize_t n = pts.shape[0], h, i, j, it, cnt, cnt2
    cdef double whole_m[2]
    cdef double whole_c[3]
    cdef double hx, hy, sxx, sxy, syy, dx, dy, logdet, cost, best_cost = 0.0
    cdef double outlier_cost, pc
    cdef double bm[2]
    cdef double bc[3]
    cdef bint same
    if n < min_points:
        return 0
    _fit(pts, NULL, 1.0, narrowness, min_var, whole_m, whole_c)
    outlier_cost = chi2 + log(whole_c[0] * whole_c[2] - whole_c[1] * whole_c[1])
    for h in range(idx.shape[0]):
        hx = (pts[idx[h, 0], 0] + pts[idx[h, 1], 0] + pts[idx[h, 2], 0]) / 3.0
        hy = (pts[idx[h, 0], 1] + pts[idx[h, 1], 1] + pts[idx[h, 2], 1]) / 3.0
        sxx = 0.0
        sxy = 0.0
        syy = 0.0
        for j in range(3):
            dx = pts[idx[h, j], 0] - hx
            dy = pts[idx[h, j], 1] - hy
            sxx += dx * dx
            sxy += dx * dy
            syy += dy * dy
        _floor_cov(sxx / 3.0, sxy / 3.0, syy / 3.0, narrowness, min_var, c)
        m[0] = hx
        m[1] = hy
        logdet = log(c[0] * c[2] - c[1] * c[1])
        cost = 0.0
        for i in range(n):
            pc = _d2(pts[i, 0], pts[i, 1], m, c) + logdet
            cost += pc if pc < outlier_cost else outlier_cost
        if h == 0 or cost < best_cost:
            best_cost = cost
            bm[0] = hx
            bm[1] = hy
            bc[0] = c[0]
            bc[1] = c[1]
            bc[2] = c[2]
    logdet = log(bc[0] * bc[2] - bc[1] * bc[1])
    m[0] = bm[0]
    m[1] = bm[1]
    c[0] = bc[0]
    c[1] = bc[1]
    c[2] = bc[2]
    cnt = 0
    for i in range(n):
        mask[i] = _d2(pts[i, 0], pts[i, 1], bm, bc) + logdet <= outlier_cost
        cnt += mask[i]
    for it in range(refits):
        if cnt < min_points:
            break
        _fit(pts, mask, consistency, narrowness, min_var, m, c)
        cnt2 = 0
        same = True
        for i in range(n):
            again[i] = _d2(pts[i, 0], pts[i, 1], m, c) <= chi2
            cnt2 += again[i]
            if again[i] != mask[i]:
                same = False
        if same or cnt2 < min_points or it == refits - 1:
            break
        for i in range(n):
            mask[i] = again[i]
        cnt = cnt2
    return cnt if cnt >= min_points else 0


def ransac_cell(const double[:, ::1] pts, const long[:, ::1] idx, double narrowness,
                double min_var, double chi2, double consistency, int refits, int min_points,
                double[::1] mean_out, double[:, ::1] cov_out, unsigned char[::1] mask_out):
    """RANSAC/GD of one cell (see ``hll.ndt.ransac_gaussian``), in place.

    ``idx`` (H, 3) are the hypotheses' point indices.  Writes the mean (2,),
    covariance (2, 2) and inlier mask (n,); returns the number of inliers,
    or 0 when the cell has no valid distribution.
    """
    cdef Py_ssize_t n = pts.shape[0], cnt
    cdef double m[2]
    cdef double c[3]
    if n < min_points:
        return 0
    cdef unsigned char[::1] again = np.empty(n, dtype=np.uint8)
    with nogil:
        cnt = _ransac(pts, idx, narrowness, min_var, chi2, consistency, refits, min_points,
                      m, c, &mask_out[0], &again[0])
    if cnt == 0:
        return 0
    mean_out[0] = m[0]
    mean_out[1] = m[1]
    cov_out[0, 0] = c[0]
    cov_out[0, 1] = c[1]
    cov_out[1, 0] = c[1]
    cov_out[1, 1] = c[2]
    return cnt


def ransac_cells(const double[:, ::1] pts, const Py_ssize_t[::1] starts,
                 const long[:, ::1] hyp, const Py_ssize_t[::1] hyp_starts, double narrowness,
                 double min_var, double chi2, double consistency, int refits, int min_points,
                 double[:, ::1] means_out, double[:, :, ::1] covs_out,
                 Py_ssize_t[::1] counts_out, unsigned char[::1] mask_out):
    """RANSAC/GD of many cells in one call (the grid build, ``hll.ndt.NDTGrid``), in place.

    Cell k holds the points ``pts[starts[k]:starts[k + 1]]`` and is fitted as
    :func:`ransac_cell` with the hypotheses ``hyp[hyp_starts[k]:hyp_starts[k + 1]]``;
    an empty range means every 3-point subset in lexicographic order.
    Writes each cell's mean, covariance and inlier count (0: no valid
    distribution, its mask all 0) and the points' inlier mask.
    """
    cdef Py_ssize_t K = starts.shape[0] - 1, k, a, b, n, i, j, l, h, most = 0, cnt
    cdef double m[2]
    cdef double c[3]
    for k in range(K):
        n = starts[k + 1] - starts[k]
        if hyp_starts[k + 1] == hyp_starts[k] and n >= 3:
            most = max(most, n * (n - 1) * (n - 2) // 6)
    cdef long[:, ::1] every = np.empty((max(most, 1), 3), dtype=np.int_)
    cdef unsigned char[::1] again = np.empty(max(pts.shape[0], 1), dtype=np.uint8)
    with nogil:
        for k in range(K):
            a = starts[k]
            b = starts[k + 1]
            n = b - a
            cnt = 0
            if n >= min_points and n > 0:
                if hyp_starts[k + 1] > hyp_starts[k]:
                    cnt = _ransac(pts[a:b], hyp[hyp_starts[k]:hyp_starts[k + 1]], narrowness,
                                  min_var, chi2, consistency, refits, min_points, m, c,
                                  &mask_out[a], &again[a])
                elif n >= 3:
                    h = 0
                    for i in range(n):
                        for j in range(i + 1, n):
                            for l in range(j + 1, n):
                                every[h, 0] = i
                                every[h, 1] = j
                                every[h, 2] = l
                                h += 1
                    cnt = _ransac(pts[a:b], every[:h], narrowness, min_var, chi2, consistency,
                                  refits, min_points, m, c, &mask_out[a], &again[a])
            counts_out[k] = cnt
            if cnt == 0:
                for i in range(a, b):
                    mask_out[i] = 0
            else:
                means_out[k, 0] = m[0]
                means_out[k, 1] = m[1]
                covs_out[k, 0, 0] = c[0]
                covs_out[k, 0, 1] = c[1]
                covs_out[k, 1, 0] = c[1]
                covs_out[k, 1, 1] = c[2]
