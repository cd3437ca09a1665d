"""Medians of a few values, as ``np.median`` computes them, without its per-call cost.

``np.median`` spends ~15 µs per call on dispatch and checks; leg extraction
and the leg centres take medians of 2-30 values a few dozen times per scan
pair.  These give the same float, bit for bit (NaN in, NaN out).
"""

from __future__ import annotations

import numpy as np


def median(x) -> float:
    """``float(np.median(x))`` of a 1-D array (NaN when empty or holding a NaN)."""
    s = np.sort(np.asarray(x, dtype=np.float64), axis=None)
    n = s.size
    if n == 0 or s[n - 1] != s[n - 1]:  # a NaN sorts last
        return float("nan")
    m = n // 2
    if n % 2:
        return float(s[m])
    return float((s[m - 1] + s[m]) / 2.0)  # np.mean of the two middle values


def median3(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Elementwise median of three equal-shape arrays of finite values
    (``np.median(np.stack((a, b, c)), axis=0)``: the middle value itself;
    ``range_array`` has no NaN left when it asks)."""
    return np.maximum(np.minimum(a, b), np.minimum(np.maximum(a, b), c))
