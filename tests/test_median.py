"""hll._median gives np.median's float, bit for bit, on finite input."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from hll._median import median, median3

_finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None)
@given(arrays(np.float64, st.integers(1, 40), elements=_finite))
def test_median_is_numpys(x):
    assert median(x) == float(np.median(x))
    assert median(x.round(2)) == float(np.median(x.round(2)))  # ties, as on a reading grid


@settings(max_examples=300, deadline=None)
@given(
    st.integers(1, 30).flatmap(lambda n: st.tuples(*[arrays(np.float64, n, elements=_finite)] * 3))
)
def test_median3_is_numpys(abc):
    a, b, c = abc
    np.testing.assert_array_equal(median3(a, b, c), np.median(np.stack((a, b, c)), axis=0))
    np.testing.assert_array_equal(median3(a, a, c), np.median(np.stack((a, a, c)), axis=0))


def test_median_of_nothing_or_of_a_nan_is_nan():
    assert np.isnan(median(np.empty(0)))
    assert np.isnan(median([0.1, np.nan, 0.3])) and np.isnan(np.median([0.1, np.nan, 0.3]))
