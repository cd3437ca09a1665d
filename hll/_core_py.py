"""Pure-NumPy twin of ``hll._core`` (same names, same signatures, same results).

Selected with ``HLL_PURE=1``; the tests compare it with the compiled module.
Sections as there: the sNDT likelihood field (``LikelihoodField``), the GSA
velocity update (``gsa_velocity``) and RANSAC/GD of one cell (``ransac_cell``)
or of a whole grid build's cells (``ransac_cells``).
"""

from __future__ import annotations

import numpy as np

# ===========================================================================
# sNDT likelihood field and score SF(z) (paper Eqs. 2-5)
# ===========================================================================


def _cell_keys(cells, nx, ny, ncells):
    """Validated keys ``(iy * nx + ix) * 4 + g`` of the cells (K, 3) (twin of hll._core's)."""
    c = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
    if c.shape[0] != ncells:
        raise ValueError(f"cells: {c.shape[0]} rows for {ncells} means")
    if nx < 1 or ny < 1 or nx > (2**61) // ny:
        raise ValueError(f"grid of {nx} x {ny} cells: 4 nx ny must fit in 63 bits")
    if c.size and not ((c[:, 0] >= 0).all() and (c[:, 0] < 4).all()
                       and (c[:, 1] >= 0).all() and (c[:, 1] < nx).all()
                       and (c[:, 2] >= 0).all() and (c[:, 2] < ny).all()):  # fmt: skip
        raise ValueError("cells: every (g, ix, iy) needs 0 <= g < 4, 0 <= ix < nx, 0 <= iy < ny")
    return np.ascontiguousarray((c[:, 2] * nx + c[:, 1]) * 4 + c[:, 0], dtype=np.int64)


class LikelihoodField:
    """Four overlapping NDT grids, cells found by key (see ``hll._core``).

    Where the compiled twin hashes, this one binary-searches the sorted cell
    keys (``numpy.searchsorted``): the same cells, so the same results.
    """

    def __init__(self, cell_size, origins, nx, ny, cells, means, icov):
        self.cell_size = float(cell_size)
        self.inv_cell = 1.0 / self.cell_size
        self.nx = int(nx)
        self.ny = int(ny)
        self._origins = np.ascontiguousarray(origins, dtype=np.float64)
        self._means = np.ascontiguousarray(means, dtype=np.float64).reshape(-1, 2)
        self._icov = np.ascontiguousarray(icov, dtype=np.float64).reshape(-1, 3)
        self.ncells = self._means.shape[0]
        keys = _cell_keys(cells, self.nx, self.ny, self.ncells)
        order = np.argsort(keys, kind="stable")
        self._skeys = keys[order]
        if np.any(self._skeys[1:] == self._skeys[:-1]):
            raise ValueError("cells: a cell is given twice")
        self._sids = order.astype(np.intp)

    def _cells(self, px, py):
        """Cell ids, shape ``px.shape + (4,)``, -1 where a point has no cell."""
        fx = (px[..., None] - self._origins[:, 0]) * self.inv_cell
        fy = (py[..., None] - self._origins[:, 1]) * self.inv_cell
        with np.errstate(invalid="ignore"):
            inside = (fx >= 0.0) & (fx < self.nx) & (fy >= 0.0) & (fy < self.ny)
        if not self.ncells:
            return np.full(fx.shape, -1, dtype=np.intp)
        grid = np.broadcast_to(np.arange(4), fx.shape)
        key = np.full(fx.shape, -1, dtype=np.int64)
        key[inside] = (
            fy[inside].astype(np.int64) * self.nx + fx[inside].astype(np.int64)
        ) * 4 + grid[inside]
        pos = np.minimum(np.searchsorted(self._skeys, key), self.ncells - 1)
        return np.where(inside & (self._skeys[pos] == key), self._sids[pos], -1)

    def _likelihoods(self, px, py):
        """Per point and grid: q = p - mean, inv(C) q, e, and the hit mask."""
        k = self._cells(px, py)
        hit = k >= 0
        kk = np.where(hit, k, 0)
        qx = px[..., None] - self._means[kk, 0]
        qy = py[..., None] - self._means[kk, 1]
        a, b, c = self._icov[kk, 0], self._icov[kk, 1], self._icov[kk, 2]
        return qx, qy, a, b, c, hit

    def _transform(self, pts, dx, dy, phi):
        c, s = np.cos(phi), np.sin(phi)
        x, y = pts[:, 0], pts[:, 1]
        return c * x - s * y + dx, s * x + c * y + dy

    def score(self, pts, dx, dy, phi):
        """SF at z = (dx, dy, phi) for current points ``pts`` (N, 2)."""
        pts = np.asarray(pts, dtype=np.float64)
        px, py = self._transform(pts, dx, dy, phi)
        qx, qy, a, b, c, hit = self._likelihoods(px, py)
        d = a * qx * qx + 2.0 * b * qx * qy + c * qy * qy
        return -float(np.sum(np.exp(-0.5 * d), where=hit))

    def score_batch(self, pts, z, out):
        """SF for every row of ``z`` (P, 3) into ``out`` (P,)."""
        pts = np.asarray(pts, dtype=np.float64)
        z = np.asarray(z, dtype=np.float64)
        c = np.cos(z[:, 2])[:, None]
        s = np.sin(z[:, 2])[:, None]
        x, y = pts[:, 0][None, :], pts[:, 1][None, :]
        px = c * x - s * y + z[:, 0][:, None]
        py = s * x + c * y + z[:, 1][:, None]
        qx, qy, a, b, cc, hit = self._likelihoods(px, py)
        d = a * qx * qx + 2.0 * b * qx * qy + cc * qy * qy
        e = np.where(hit, np.exp(-0.5 * d), 0.0)
        out[:] = -e.sum(axis=(1, 2))

    def derivatives(self, pts, dx, dy, phi, grad, hess):
        """SF at z with its gradient (3,) and Hessian (3, 3) written in place."""
        pts = np.asarray(pts, dtype=np.float64)
        c, s = np.cos(phi), np.sin(phi)
        x, y = pts[:, 0][:, None], pts[:, 1][:, None]
        px, py = self._transform(pts, dx, dy, phi)
        qx, qy, a, b, cc, hit = self._likelihoods(px, py)
        j2x, j2y = -x * s - y * c, x * c - y * s
        h2x, h2y = -x * c + y * s, -x * s - y * c
        w0 = a * qx + b * qy
        w1 = b * qx + cc * qy
        e = np.where(hit, np.exp(-0.5 * (qx * w0 + qy * w1)), 0.0)
        g2 = w0 * j2x + w1 * j2y
        aj0 = a * j2x + b * j2y
        aj1 = b * j2x + cc * j2y
        grad[:] = [np.sum(e * w0), np.sum(e * w1), np.sum(e * g2)]
        h00 = np.sum(e * (a - w0 * w0))
        h01 = np.sum(e * (b - w0 * w1))
        h11 = np.sum(e * (cc - w1 * w1))
        h02 = np.sum(e * (aj0 - w0 * g2))
        h12 = np.sum(e * (aj1 - w1 * g2))
        h22 = np.sum(e * (j2x * aj0 + j2y * aj1 - g2 * g2 + w0 * h2x + w1 * h2y))
        hess[:, :] = [[h00, h01, h02], [h01, h11, h12], [h02, h12, h22]]
        return -float(np.sum(e))


# ===========================================================================
# GSA velocity update (DNLGSA / CEDNLGSA, paper Eqs. 10, 16-18)
# ===========================================================================


def gsa_velocity(z, v, mass, groups, gb, G, a1, a2, eps, y1, y2, y3, v_out, z_out):
    """One DNLGSA move of the whole population (see ``hll._core.gsa_velocity``).

    Vectorised over neighbourhoods; same arguments, same outputs.
    """
    Q, S = groups.shape
    zg = z[groups]  # (Q, S, D)
    diff = zg[:, None, :, :] - zg[:, :, None, :]  # [q, a, b] = z_l - z_k
    dist = np.sqrt(np.einsum("qabd,qabd->qab", diff, diff))
    coef = G * mass[groups][:, None, :] / (dist + eps)
    coef[:, np.arange(S), np.arange(S)] = 0.0  # no self-attraction
    y1g = y1[groups]  # (Q, S, S, D): [q, a, b]
    lv = np.einsum("qab,qabd->qad", coef, y1g * diff).reshape(Q * S, -1)
    k = groups.reshape(-1)
    zk = z[k]
    vk = y3[k] * v[k] + a1 * lv + a2 * y2[k] * (gb - zk)
    v_out[k] = vk
    z_out[k] = zk + vk


# ===========================================================================
# RANSAC/GD on one cell (the grid build's hot loop, hll.ndt.ransac_gaussian)
# ===========================================================================


def _floor_cov(p, q, r, k, mv):
    half = 0.5 * (p + r)
    disc = np.sqrt(0.25 * (p - r) * (p - r) + q * q)
    big = np.maximum(half + disc, mv)
    small = np.maximum(np.maximum(half - disc, k * big), mv)
    th = 0.5 * np.arctan2(2.0 * q, p - r)
    c, s = np.cos(th), np.sin(th)
    return big * c * c + small * s * s, (big - small) * c * s, big * s * s + small * c * c


def _fit(pts, scale, k, mv):
    mean = pts.mean(axis=0)
    d = pts - mean
    n = len(pts)
    cov = _floor_cov(
        scale * (d[:, 0] @ d[:, 0]) / n, scale * (d[:, 0] @ d[:, 1]) / n,
        scale * (d[:, 1] @ d[:, 1]) / n, k, mv,
    )  # fmt: skip
    return mean, cov


def _d2(pts, m, c):
    det = c[0] * c[2] - c[1] * c[1]
    dx, dy = pts[..., 0] - m[..., 0:1], pts[..., 1] - m[..., 1:2]
    return (c[2][..., None] * dx * dx - 2.0 * c[1][..., None] * dx * dy
            + c[0][..., None] * dy * dy) / det[..., None]  # fmt: skip


def ransac_cell(
    pts,
    idx,
    narrowness,
    min_var,
    chi2,
    consistency,
    refits,
    min_points,
    mean_out,
    cov_out,
    mask_out,
):
    """RANSAC/GD of one cell (see ``hll.ndt.ransac_gaussian``), in place; inlier count or 0."""
    pts = np.asarray(pts, dtype=np.float64)
    n = len(pts)
    if n < min_points:
        return 0
    _, wc = _fit(pts, 1.0, narrowness, min_var)
    outlier_cost = chi2 + np.log(wc[0] * wc[2] - wc[1] * wc[1])
    sample = pts[np.asarray(idx)]
    hm = sample.mean(axis=1)
    dev = sample - hm[:, None, :]
    hc = _floor_cov(
        (dev[:, :, 0] ** 2).sum(1) / 3.0, (dev[:, :, 0] * dev[:, :, 1]).sum(1) / 3.0,
        (dev[:, :, 1] ** 2).sum(1) / 3.0, narrowness, min_var,
    )  # fmt: skip
    logdet = np.log(hc[0] * hc[2] - hc[1] * hc[1])
    pc = _d2(pts[None, :, :], hm, np.array(hc)) + logdet[:, None]
    best = int(np.argmin(np.minimum(pc, outlier_cost).sum(axis=1)))
    mask = pc[best] <= outlier_cost
    cnt = int(mask.sum())
    m, c = hm[best], tuple(x[best] for x in hc)
    for it in range(refits):
        if cnt < min_points:
            return 0
        m, c = _fit(pts[mask], consistency, narrowness, min_var)
        again = _d2(pts, m[None, :], np.array(c)[:, None])[0] <= chi2
        if np.array_equal(again, mask) or again.sum() < min_points or it == refits - 1:
            break
        mask = again
        cnt = int(mask.sum())
    if cnt < min_points:
        return 0
    mean_out[:] = m
    cov_out[:, :] = [[c[0], c[1]], [c[1], c[2]]]
    mask_out[:] = mask
    return cnt


def ransac_cells(
    pts,
    starts,
    hyp,
    hyp_starts,
    narrowness,
    min_var,
    chi2,
    consistency,
    refits,
    min_points,
    means_out,
    covs_out,
    counts_out,
    mask_out,
):
    """RANSAC/GD of many cells in one call (twin of hll._core's), in place.

    Cell k is ``pts[starts[k]:starts[k + 1]]`` with the hypotheses
    ``hyp[hyp_starts[k]:hyp_starts[k + 1]]`` (empty: every 3-subset in
    lexicographic order).
    """
    for k in range(len(starts) - 1):
        a, b = int(starts[k]), int(starts[k + 1])
        n = b - a
        cnt = 0
        if n >= min_points and n > 0:
            h0, h1 = int(hyp_starts[k]), int(hyp_starts[k + 1])
            idx = hyp[h0:h1] if h1 > h0 else _triples(n)
            if len(idx):
                cnt = ransac_cell(
                    pts[a:b], idx, narrowness, min_var, chi2, consistency, refits, min_points,
                    means_out[k], covs_out[k], mask_out[a:b],
                )  # fmt: skip
        counts_out[k] = cnt
        if cnt == 0:
            mask_out[a:b] = 0


def _triples(n):
    """Every 3-subset of range(n), (C(n, 3), 3), in lexicographic order (cached, read-only)."""
    from hll.ndt import _all_triples  # here, not at the top: hll.ndt imports the backends

    return _all_triples(n)
