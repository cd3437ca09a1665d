"""The ICP peer (hll.icp, the optional .[icp] extra) and its row in the matching experiment."""

import numpy as np
import pytest

pytest.importorskip("small_gicp")

from hll.experiments.matching import ICP, evaluate, make_pairs  # noqa: E402
from hll.icp import icp_match  # noqa: E402


def _cloud():
    # scattered points: ICP's nearest-neighbour pairs converge from z = 0 (evenly sampled
    # lines let it slide into a local minimum, which is ICP's, not the wrapper's)
    return np.random.default_rng(0).uniform((0.2, -0.3), (0.8, 0.3), size=(60, 2))


def test_icp_recovers_a_known_roto_translation():
    ref = _cloud()
    z = np.array([0.03, -0.02, 0.08])
    c, s = np.cos(z[2]), np.sin(z[2])
    cur = (ref - z[:2]) @ np.array([[c, -s], [s, c]])  # so that ref = R cur + t
    est, converged = icp_match(ref, cur)
    assert converged
    np.testing.assert_allclose(est, z, atol=1e-3)
    est, _ = icp_match(ref, ref)  # a scan matched to itself
    np.testing.assert_allclose(est, 0.0, atol=1e-6)


def test_icp_without_enough_points_gives_no_estimate():
    z, converged = icp_match(np.zeros((2, 2)), _cloud())
    assert np.all(np.isnan(z)) and not converged
    z, converged = icp_match(np.full((5, 2), np.nan), _cloud())
    assert np.all(np.isnan(z)) and not converged


def test_icp_is_a_row_of_the_matching_experiment():
    pairs = make_pairs("corridor", 3, (0.05, 9.0), seed=1)
    res = evaluate(pairs, ["newton", ICP], extractions=("oracle",))
    rows = res[("oracle", ICP)]
    assert rows.shape == (3, 4)
    ok = np.all(np.isfinite(rows[:, :3]), axis=1)
    assert ok.any() and set(np.unique(rows[ok, 3])) <= {0.0, 1.0}
