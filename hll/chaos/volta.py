"""The fractional-order Volta system (FOVIS, paper Eqs. 6-7) and its G-L solver.

A state that exceeds ``ChaosConfig.limit`` or is not finite raises
:class:`FOVISDivergenceError` (a too-large ``h`` makes the explicit scheme
blow up); no NaN array is ever returned.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence, Tuple

import numpy as np

from hll import _backend
from hll.chaos._checks import (
    _check_choice,
    _check_h,
    _check_int,
    _check_memory,
    _check_orders,
    _check_triple,
)
from hll.chaos.gl import _METHODS, _coef_table, _recurse, _Toeplitz, _tree_size
from hll.config import DEFAULT, ChaosConfig

_SCHEMES = ChaosConfig.CHOICES["scheme"]

#: ``hook(hi, y, s)``: called after each leaf of the fast solver has stepped rows ``.. hi-1``.
Hook = Callable[[int, np.ndarray, np.ndarray], None]


class FOVISDivergenceError(FloatingPointError):
    """The G-L recursion left the finite range (``|y| >= limit`` or NaN).

    Attributes
    ----------
    step : int
        First step ``j`` whose state is bad.
    time : float
        ``j * h``.
    state : ndarray
        The bad state (as computed) at that step.
    """

    def __init__(self, step: int, h: float, state: np.ndarray, limit: float) -> None:
        self.step = int(step)
        self.time = float(step * h)
        self.state = np.array(state, dtype=np.float64)
        super().__init__(
            f"FOVIS diverged at step {self.step} (t = {self.time:.6g}): state "
            f"{np.array2string(self.state, precision=3)} is not finite or has "
            f"|y| >= {limit:g}; use a smaller step h (now {h:g}) or other "
            "parameters / initial conditions"
        )


@dataclass(frozen=True)
class _Setup:
    """Validated solver inputs; ``hpow[i] = h ** orders[i]``."""

    hpow: Tuple[float, ...]
    params: Tuple[float, float, float]
    orders: Tuple[float, float, float]
    sequential: bool
    memory: int
    h: float
    limit: float


def _solve(
    y: np.ndarray,
    start: int,
    st: _Setup,
    method: str,
    config: ChaosConfig,
    hook: Hook | None = None,
) -> np.ndarray:
    """Fill rows ``start ..`` of ``y`` (n, 3M) in place; return the sums."""
    n = y.shape[0]
    h1, h2, h3 = st.hpow
    a, b, c = st.params
    s = np.zeros_like(y)
    if method == "direct":
        coef = _coef_table(st.orders, n, st.memory)
        bad = _backend.fovis.fovis_direct(
            y, s, coef, h1, h2, h3, a, b, c, st.sequential, st.memory, start, st.limit
        )
        if bad < n:
            raise FOVISDivergenceError(bad, st.h, y[bad, :3], st.limit)
        return s
    leaf = config.leaf
    p = _tree_size(n, leaf)
    coef = _coef_table(st.orders, p, st.memory)
    tk = _Toeplitz(coef, y.shape[1], (st.orders, st.memory), config.fft_cache)
    fov = _backend.fovis

    def leaf_fn(lo: int, hi: int) -> None:
        bad = fov.fovis_leaf(
            y, s, coef, lo, hi, start, h1, h2, h3, a, b, c, st.sequential, st.limit
        )
        if bad < hi:
            raise FOVISDivergenceError(bad, st.h, y[bad, :3], st.limit)
        if hook is not None:
            hook(hi, y, s)

    _recurse(y, s, tk, 0, p, n, start, leaf, config.fft_min, leaf_fn)
    return s


def _setup(
    h: float | None,
    params: Sequence[float] | None,
    orders: Sequence[float] | None,
    scheme: str | None,
    memory: int | None,
    config: ChaosConfig,
) -> _Setup:
    """Validate the solver inputs (``None``: the value in ``config``)."""
    hf = _check_h(config.h if h is None else h)
    pr = _check_triple("params", config.params if params is None else params)
    od = _check_orders(config.orders if orders is None else orders)
    sc = _check_choice("scheme", config.scheme if scheme is None else scheme, _SCHEMES)
    mem = _check_memory(memory)
    hp = tuple(hf**b for b in od)
    return _Setup(hp, pr, od, sc == "sequential", mem, hf, float(config.limit))


def fovis(
    n_steps: int,
    *,
    h: float | None = None,
    y0: Sequence[float] | None = None,
    params: Sequence[float] | None = None,
    orders: Sequence[float] | None = None,
    scheme: str | None = None,
    method: str = "fast",
    memory: int | None = None,
    config: ChaosConfig = DEFAULT.chaos,
) -> np.ndarray:
    """Integrate the fractional-order Volta system (paper Eqs. 6–8).

    Parameters
    ----------
    n_steps : int
        Number of G-L steps ``W`` (the result has ``W + 1`` rows).
    h : float, optional
        Step size (default ``config.h``).
    y0 : three floats, optional
        Initial state (default ``config.y0``, (8, 2, 1): ours, the paper leaves the
        initial conditions arbitrary; see ``ChaosConfig.y0``).
    params : three floats, optional
        ``(a, b, c)`` (default the paper's (5, 85, 0.5)).
    orders : three floats, optional
        ``(beta1, beta2, beta3)`` in (0, 2] (default (0.89, 1.10, 0.91)).
    scheme : {"explicit", "sequential"}, optional
        ``"explicit"`` is paper Eq. 7 (every ``Phi_i`` at ``t_{j-1}``);
        ``"sequential"`` is Petráš's (``Phi_2`` uses the new ``y1``,
        ``Phi_3`` the new ``y1, y2``).  Default ``config.scheme``.
    method : {"fast", "direct"}
        Full-memory sums in O(N log^2 N) (Hairer–Lubich–Schlichte) or the
        O(N^2) direct loop; equal up to round-off.
    memory : int, optional
        Short memory: keep only the last ``memory`` steps in the sum.  An
        APPROXIMATION of the full-memory scheme (Podlubny's short-memory
        principle); ``None`` (default) is full memory.
    config : ChaosConfig
        Defaults and solver tuning.

    Returns
    -------
    ndarray, shape (n_steps + 1, 3)
        ``y[j] = (y1, y2, y3)(t_j)``, ``t_j = j h``.

    Raises
    ------
    FOVISDivergenceError
        A state became non-finite or reached ``config.limit``.
    ValueError
        Bad arguments.
    """
    n_steps = _check_int("n_steps", n_steps, 0)
    _check_choice("method", method, _METHODS)
    st = _setup(h, params, orders, scheme, memory, config)
    y = np.empty((n_steps + 1, 3), dtype=np.float64)
    y[0] = _check_triple("y0", config.y0 if y0 is None else y0)
    if n_steps:
        _solve(y, 1, st, method, config)
    return y
