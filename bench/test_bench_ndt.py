"""sNDT score and Newton match: Cython vs pure in one run.

pytest bench/test_bench_ndt.py --benchmark-only
"""

import importlib

import numpy as np
import pytest

from hll.sim import leg_pair_scan

BACKENDS = ["cython", "pure"]


def field_for(backend, cloud):
    from hll.ndt import NDTGrid

    g = NDTGrid(cloud)
    mod = importlib.import_module("hll._core" if backend == "cython" else "hll._core_py")
    inv = np.linalg.inv(g.covs)
    icov = np.column_stack((inv[:, 0, 0], inv[:, 0, 1], inv[:, 1, 1]))
    return mod.LikelihoodField(g.cell_size, g.origins, g.nx, g.ny, g.cells, g.means, icov)


@pytest.fixture(scope="module")
def cloud():
    pts = leg_pair_scan([(0.45, 0.09), (0.5, -0.08)], rng=np.random.default_rng(7)).points()
    assert 20 <= len(pts) <= 40
    return np.ascontiguousarray(pts)


@pytest.mark.parametrize("backend", BACKENDS)
def test_score_single(benchmark, backend, cloud):
    benchmark.group = "SF one evaluation (~30 points)"
    f = field_for(backend, cloud)
    cur = np.ascontiguousarray(cloud + 0.005)
    benchmark(f.score, cur, 0.01, -0.01, 0.02)


@pytest.mark.parametrize("backend", BACKENDS)
def test_score_population(benchmark, backend, cloud):
    benchmark.group = "SF population of 50"
    f = field_for(backend, cloud)
    zs = np.random.default_rng(0).uniform(-0.1, 0.1, (50, 3))
    out = np.empty(50)
    benchmark(f.score_batch, cloud, zs, out)


@pytest.mark.parametrize("backend", BACKENDS)
def test_derivatives(benchmark, backend, cloud):
    benchmark.group = "SF + gradient + Hessian"
    f = field_for(backend, cloud)
    g, h = np.empty(3), np.empty((3, 3))
    benchmark(f.derivatives, cloud, 0.01, -0.01, 0.02, g, h)


def test_newton_match(benchmark, cloud):
    """A whole match (grid, GF, Newton) on the live backend."""
    from hll.match import match_points

    benchmark.group = "whole Newton match"
    cur = cloud + [0.02, -0.01]
    loc = benchmark(match_points, cloud, cur, x0=[0.0, 0.0, 0.0])
    assert loc.ok


@pytest.mark.parametrize("backend", BACKENDS)
def test_grid_build(benchmark, backend, cloud, monkeypatch):
    """NDTGrid from a leg cloud: four grids binned, RANSAC/GD of every cell in one
    kernel call (``ransac_cells``), the likelihood field built."""
    from hll import ndt

    benchmark.group = "NDTGrid build (~30 points)"
    mod = importlib.import_module("hll._core" if backend == "cython" else "hll._core_py")
    monkeypatch.setattr(ndt, "core", mod)
    grid = benchmark(lambda: ndt.NDTGrid(cloud).field)
    assert grid is not None
