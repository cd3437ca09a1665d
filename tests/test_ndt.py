"""sNDT grid construction, RANSAC/GD and GF, and the analytic derivatives."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from hll import ndt
from hll._backend import PURE
from hll.config import NDTConfig
from hll.ndt import GRID_SHIFTS, NDTGrid, ransac_gaussian, ransac_gf

# three points at 120 degrees about the origin whose ML covariance is the identity
_UNIT_TRIANGLE = np.sqrt(2.0) * np.array(
    [[np.cos(t), np.sin(t)] for t in (0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0)]
)


def _floor_in_use(a, k, min_var):
    """The covariance floor NDTGrid applies, that of the backend's ``ransac_cell``:
    three points whose ML covariance is ``a a^T`` (one hypothesis, every point an
    inlier, no refit) come back with that covariance floored."""
    pts = np.ascontiguousarray(_UNIT_TRIANGLE @ a.T)
    mean, cov, mask = np.empty(2), np.empty((2, 2)), np.empty(3, dtype=np.uint8)
    idx = np.array([[0, 1, 2]], dtype=np.int_)
    count = ndt.core.ransac_cell(pts, idx, k, min_var, np.inf, 1.0, 0, 3, mean, cov, mask)
    assert count == 3
    return cov


@settings(max_examples=200, deadline=None)
@given(
    arrays(np.float64, (2, 2), elements=st.floats(-1, 1)),
    st.floats(0.0, 1.0),
    st.floats(1e-8, 1e-2),
)
def test_floor_covariance_spectrum(a, k, min_var):
    cov = a @ a.T
    out = _floor_in_use(a, k, min_var)
    w = np.linalg.eigvalsh(out)
    np.testing.assert_allclose(out, out.T)
    assert w[0] >= min_var * (1 - 1e-9) - 1e-14 * w[1]
    assert w[0] >= k * w[1] * (1 - 1e-9) - 1e-14 * w[1]
    # nothing changes when the floor is inactive
    w0 = np.linalg.eigvalsh(cov)
    if w0[0] > max(k * w0[1], min_var) * 1.01:
        np.testing.assert_allclose(out, cov, rtol=1e-6, atol=1e-12)


def test_ransac_rejects_outliers_and_keeps_the_core():
    rng = np.random.default_rng(3)
    core = rng.normal([0.5, 0.1], 0.01, (30, 2))
    pts = np.vstack([core, [[0.58, 0.18], [0.44, 0.16]]])
    mean, cov, mask = ransac_gaussian(pts, NDTConfig(narrowness=0.001), rng)
    assert mask[:30].mean() >= 0.75 and not mask[30:].any()
    np.testing.assert_allclose(mean, [0.5, 0.1], atol=0.005)
    np.testing.assert_allclose(np.sqrt(np.linalg.eigvalsh(cov)), 0.01, rtol=0.5)


def test_ransac_needs_three_points_and_survives_duplicates():
    cfg = NDTConfig()
    rng = np.random.default_rng(0)
    assert ransac_gaussian(np.zeros((2, 2)), cfg, rng) is None
    mean, cov, mask = ransac_gaussian(np.full((5, 2), 0.3), cfg, rng)
    assert mask.all() and np.all(np.linalg.eigvalsh(cov) >= cfg.min_std**2 * (1 - 1e-12))


def test_four_shifted_grids_and_inliers(leg_cloud):
    g = NDTGrid(leg_cloud)
    s = g.cell_size
    np.testing.assert_allclose(g.origins - g.origins[0], -GRID_SHIFTS * s)
    assert set(g.grid_index.tolist()) == {0, 1, 2, 3}
    assert g.n_cells == len(g.covs) and g.inliers.sum() >= 0.8 * len(leg_cloud)
    assert np.all(np.linalg.eigvalsh(g.covs)[:, 0] > 0)
    # every cell's mean lies inside its own cell
    for k, (m, gi) in enumerate(zip(g.means, g.grid_index)):
        ij = np.floor((m - g.origins[gi]) / s).astype(int)
        assert tuple(g.cells[k]) == (gi, ij[0], ij[1]) or np.any(
            np.abs(m - g.origins[gi]) % s < 1e-3
        )


def test_grid_is_deterministic(leg_cloud):
    a, b = NDTGrid(leg_cloud), NDTGrid(leg_cloud)
    np.testing.assert_array_equal(a.means, b.means)
    np.testing.assert_array_equal(a.covs, b.covs)


def test_narrowness_widens_the_field(leg_cloud):
    narrow = NDTGrid(leg_cloud, NDTConfig(narrowness=0.001, min_std=1e-4))
    wide = NDTGrid(leg_cloud, NDTConfig(narrowness=0.5))
    ratio = lambda g: np.linalg.eigvalsh(g.covs)[:, 0] / np.linalg.eigvalsh(g.covs)[:, 1]  # noqa: E731
    assert ratio(wide).min() >= 0.5 - 1e-9
    assert ratio(narrow).min() < 0.5


def test_gradient_and_hessian_match_finite_differences(leg_cloud):
    g = NDTGrid(leg_cloud)
    rng = np.random.default_rng(11)
    cur = leg_cloud + rng.normal(0, 0.004, leg_cloud.shape)
    obj = g.objective(cur)
    eps = 1e-6
    checked = 0
    for _ in range(20):
        z = rng.uniform([-0.02, -0.02, -0.05], [0.02, 0.02, 0.05])
        f, grad, hess = obj.derivs(z)
        fd = np.array([(obj(z + eps * e) - obj(z - eps * e)) / (2 * eps) for e in np.eye(3)])
        fdh = np.array(
            [
                (obj.derivs(z + eps * e)[1] - obj.derivs(z - eps * e)[1]) / (2 * eps)
                for e in np.eye(3)
            ]
        )
        # a cell edge between z - eps and z + eps makes the difference meaningless: skip those
        if not np.allclose(fd, grad, rtol=1e-4, atol=1e-3 * (1 + np.abs(grad).max())):
            continue
        np.testing.assert_allclose(fdh, hess, rtol=1e-4, atol=1e-3 * (1 + np.abs(hess).max()))
        assert f == pytest.approx(obj(z))
        checked += 1
    assert checked >= 15


def test_gf_rejects_isolated_readings(leg_cloud):
    noisy = np.vstack([leg_cloud, [[0.2, 0.6], [0.7, -0.5]]])
    mask = ransac_gf(noisy)
    assert not mask[-2:].any()
    assert mask[:-2].mean() > 0.8


def test_likelihood_is_highest_near_the_points(leg_cloud):
    g = NDTGrid(leg_cloud)
    on = g.likelihood(g.means)
    off = g.likelihood(g.means + [0.3, 0.3])
    assert np.all(on > 0.5) and np.all(off < on)


def test_empty_and_bad_reference():
    assert NDTGrid(np.empty((0, 2))).n_cells == 0
    with pytest.raises(ValueError, match="shape"):
        NDTGrid(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="infinite"):
        NDTGrid([[0.0, np.inf], [0, 0], [1, 1]])
    with pytest.raises(ValueError, match="cell_size"):
        NDTGrid(np.zeros((3, 2)), NDTConfig(cell_size=0.0))


@pytest.mark.skipif(PURE, reason="compiled twin not selected (HLL_PURE=1)")
@pytest.mark.parametrize("seed", range(8))
def test_ransac_cells_twins_agree(seed):
    """The batched kernel: cells of 1-24 points (exhaustive and random hypotheses,
    some refused), both backends, the same counts, masks and distributions."""
    from hll import _core, _core_py
    from hll.ndt import _gate_consistency

    rng = np.random.default_rng(seed)
    sizes = rng.integers(1, 25, 9)
    pts = np.concatenate([rng.normal(rng.uniform(-1, 1, 2), 0.01, (n, 2)) for n in sizes])
    pts[rng.random(len(pts)) < 0.15] += rng.uniform(-0.05, 0.05, 2)  # outliers
    starts = np.concatenate(([0], np.cumsum(sizes))).astype(np.intp)
    hyps = [np.argsort(rng.random((35, n)), axis=1)[:, :3] if n > 9 else np.empty((0, 3))
            for n in sizes]  # fmt: skip
    hyp = np.ascontiguousarray(np.concatenate(hyps), dtype=np.int_)
    hyp_starts = np.concatenate(([0], np.cumsum([len(h) for h in hyps]))).astype(np.intp)
    outs = []
    for mod in (_core, _core_py):
        k = len(sizes)
        m, c = np.full((k, 2), np.nan), np.full((k, 2, 2), np.nan)
        cnt, mask = np.empty(k, dtype=np.intp), np.empty(len(pts), dtype=np.uint8)
        args = (pts, starts, hyp, hyp_starts, 0.5, 2.5e-5, 5.991, _gate_consistency(5.991), 5, 3)
        mod.ransac_cells(*args, m, c, cnt, mask)
        outs.append((cnt, m, c, mask))
    (ca, ma, cva, ka), (cb, mb, cvb, kb) = outs
    np.testing.assert_array_equal(ca, cb)
    np.testing.assert_array_equal(ka, kb)
    assert (ca[sizes < 3] == 0).all() and (ca > 0).sum() >= 5
    for j in range(len(pts)):  # a refused cell's points are no one's inliers
        cell = np.searchsorted(starts, j, side="right") - 1
        assert ka[j] == 0 or ca[cell] > 0
    ok = ca > 0
    np.testing.assert_allclose(ma[ok], mb[ok], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(cva[ok], cvb[ok], rtol=1e-10, atol=1e-16)


@pytest.mark.parametrize("seed", range(4))
def test_grid_build_is_the_cell_by_cell_construction(seed):
    """NDTGrid's one-call build equals RANSAC/GD run on each cell of each grid in
    turn (grid by grid, cells by key, one generator), cells big enough for random
    hypotheses included."""
    rng = np.random.default_rng(seed)
    pts = np.concatenate([rng.normal([0.4, 0.1], 0.02, (30, 2)), rng.uniform(-0.3, 0.3, (25, 2))])
    cfg = NDTConfig()
    grid = NDTGrid(pts, cfg)
    draw = np.random.default_rng(cfg.ransac_seed)
    cells, means, inliers = [], [], np.zeros(len(pts), dtype=bool)
    for g in range(4):
        ij = np.floor((pts - grid.origins[g]) / cfg.cell_size).astype(int)
        key = ij[:, 1] * grid.nx + ij[:, 0]
        for k in np.unique(key):
            members = np.flatnonzero(key == k)
            fit = ransac_gaussian(pts[members], cfg, draw) if len(members) >= 3 else None
            if fit is not None:
                cells.append((g, k % grid.nx, k // grid.nx))
                means.append(fit[0])
                inliers[members[fit[2]]] = True
    assert any(c[0] == 0 for c in cells) and max(np.bincount(key)) > 9  # random ones ran
    np.testing.assert_array_equal(grid.cells, np.array(cells))
    np.testing.assert_array_equal(grid.means, np.array(means))
    np.testing.assert_array_equal(grid.inliers, inliers)


def test_grid_config_needs_three_points_and_a_hypothesis():
    with pytest.raises(ValueError, match="min_points >= 3"):
        NDTGrid(np.zeros((3, 2)), NDTConfig(min_points=2))
    with pytest.raises(ValueError, match="ransac_hypotheses >= 1"):
        NDTGrid(np.zeros((3, 2)), NDTConfig(ransac_hypotheses=0))


@pytest.mark.skipif(PURE, reason="compiled twin not selected (HLL_PURE=1)")
@pytest.mark.parametrize("seed", range(12))
def test_ransac_cell_twins_agree(seed):
    from hll import _core, _core_py
    from hll.ndt import _all_triples, _gate_consistency

    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 25))
    pts = rng.normal([0.5, 0.1], rng.uniform(0.003, 0.03, 2), (n, 2))
    pts[: max(1, n // 6)] += rng.uniform(-0.06, 0.06, (max(1, n // 6), 2))  # outliers
    idx = _all_triples(n) if n <= 9 else np.argsort(rng.random((35, n)), axis=1)[:, :3]
    outs = []
    for mod in (_core, _core_py):
        m, c, k = np.empty(2), np.empty((2, 2)), np.empty(n, dtype=np.uint8)
        cnt = mod.ransac_cell(
            pts,
            np.ascontiguousarray(idx, dtype=np.int_),
            0.5,
            2.5e-5,
            5.991,
            _gate_consistency(5.991),
            5,
            3,
            m,
            c,
            k,
        )
        outs.append((cnt, m, c, k.copy()))
    (ca, ma, cva, ka), (cb, mb, cvb, kb) = outs
    assert ca == cb
    if ca:
        np.testing.assert_array_equal(ka, kb)
        np.testing.assert_allclose(ma, mb, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(cva, cvb, rtol=1e-10, atol=1e-16)
