"""One interface to the eight optimizers of the paper's comparison.

>>> import numpy as np
>>> from hll.optimize import minimize
>>> res = minimize(lambda x: float(x @ x), [[-5, 5]] * 3, method="gwo", rng=1)
>>> res.nfev <= 1000
True

Every method runs through :func:`minimize`, which wraps the objective in
the one FE-budget wrapper (:class:`hll.optimize._common.Objective`) and
applies the one convergence criterion
(:class:`hll.config.ConvergenceConfig`).  Population methods run until the
budget is spent; Newton stops on its own test.

Random numbers (``rng``): ``None`` -> fresh MT19937 (not reproducible);
``int`` -> ``numpy.random.Generator(MT19937(seed))`` (for ``cednlgsa``:
``hll.chaos.FOChSRandom(seed=seed)``); a ``Generator`` or a chaotic source
(``random(size, *, stream)``, ``uniform(low, high, size, *, stream)``) is
used as passed.  The same seed gives the same run, bit for bit, on one
backend; the Cython and pure kernels agree to rounding (~1e-15 relative),
which chaotic search can amplify over a run.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any, Callable, NoReturn

import numpy as np

from hll.config import DEFAULT, OptimizerConfig
from hll.optimize import cobide, dfsabc_elite, dnlgsa, epso, gwo, irdpso
from hll.optimize._common import (
    MAX_WIDTH,
    BudgetExhausted,
    Objective,
    RandomSource,
    StopByCallback,
    check_bounds,
    convergence,
    make_random_source,
)
from hll.optimize.newton import minimize_newton
from hll.optimize.result import MESSAGES, OptimizeResult, Status

METHODS = OptimizerConfig.METHODS
"""Registry names, in the paper's Table II order (Newton = HLL-sNDT)."""

#: A population method's runner: minimises until the Objective raises.
Runner = Callable[
    [Objective, np.ndarray, np.ndarray, RandomSource, "np.ndarray | None", Any], NoReturn
]

# method -> (runner, name of its config in OptimizerConfig)
_POPULATION: dict[str, tuple[Runner, str]] = {
    "dnlgsa": (functools.partial(dnlgsa.run, chaotic_streams=False), "dnlgsa"),
    "cednlgsa": (functools.partial(dnlgsa.run, chaotic_streams=True), "dnlgsa"),
    "gwo": (gwo.run, "gwo"),
    "cobide": (cobide.run, "cobide"),
    "dfsabc_elite": (dfsabc_elite.run, "dfsabc"),
    "irdpso": (irdpso.run, "irdpso"),
    "epso": (epso.run, "epso"),
}

__all__ = [
    "MAX_WIDTH",
    "MESSAGES",
    "METHODS",
    "OptimizeResult",
    "Status",
    "minimize",
    "minimize_newton",
]


def minimize(
    fun: Callable[[np.ndarray], float],
    bounds: Any,
    *,
    method: str,
    max_fev: int = 1000,
    rng: Any = None,
    x0: Any | None = None,
    batch: Callable[[np.ndarray], np.ndarray] | None = None,
    callback: Callable[[np.ndarray, float, int], Any] | None = None,
    config: OptimizerConfig | None = None,
    **options: Any,
) -> OptimizeResult:
    """Minimise ``fun`` over the box ``bounds`` within ``max_fev`` evaluations.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> float``, ``x`` of shape (D,).
    bounds : array_like, shape (D, 2)
        Lower and upper bound of each variable (low < high, finite).
    method : str
        One of :data:`METHODS`.
    max_fev : int
        FE budget (>= 1); ``nfev <= max_fev`` always.
    rng : None, int, numpy.random.Generator or chaotic source
        See the module docstring.
    x0 : array_like, shape (D,), optional
        Start point: required by ``newton``; population methods put it
        (clipped) in the initial population as one member.
    batch : callable, optional
        ``batch(X) -> (P,)`` vectorised objective used by population methods.
    callback : callable, optional
        ``callback(x_best, f_best, nfev)`` after each iteration of a
        population method; a truthy return stops the run (not for newton).
    config : OptimizerConfig, optional
        Parameters (default: ``hll.config.DEFAULT.optimize``).
    **options
        Overrides of fields of the method's config dataclass (e.g.
        ``pop_size=20``); for ``newton``, ``derivs`` (required: callable
        ``derivs(x) -> (f, grad, hess)``, one FE per call), ``max_step``
        (see :func:`minimize_newton`) and fields of ``NewtonConfig``.  Newton
        projects its steps onto the box.

    Returns
    -------
    OptimizeResult
        ``x``, ``fun`` = the best point evaluated and its value;
        ``history`` the best-so-far after each FE; ``success`` and
        ``converged_fev`` from the convergence criterion; ``status`` why
        it stopped (:class:`Status`), ``message`` its text (:data:`MESSAGES`).

    Raises
    ------
    ValueError
        On an unknown method, bad bounds, budget, ``x0``, ``rng`` or option.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose one of {METHODS}")
    lo, hi = check_bounds(bounds)
    D = lo.shape[0]
    if isinstance(max_fev, bool) or not isinstance(max_fev, (int, np.integer)) or max_fev < 1:
        raise ValueError(f"max_fev must be an int >= 1, got {max_fev!r}")
    if x0 is not None:
        x0 = np.asarray(x0, dtype=np.float64)
        if x0.shape != (D,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"x0 must be finite with shape ({D},), got {x0.shape}")
    if not callable(fun):
        raise ValueError("fun must be callable")
    cfg_all = DEFAULT.optimize if config is None else config
    obj = Objective(fun, D, int(max_fev), batch=batch, callback=callback)

    stopped_converged = False
    if method == "newton":
        if x0 is None:
            raise ValueError("method='newton' needs x0")
        derivs = options.pop("derivs", None)
        if not callable(derivs):
            raise ValueError("method='newton' needs derivs=callable(x) -> (f, grad, hess)")
        if callback is not None:
            raise ValueError("method='newton' takes no callback (minimize_newton has no hook)")
        max_step = options.pop("max_step", None)
        try:
            ncfg = dataclasses.replace(DEFAULT.newton, **options)
        except TypeError as exc:
            raise ValueError(f"bad option for 'newton': {exc}") from exc
        try:
            # every call of fun or derivs goes through the budget wrapper; Newton's own
            # count is then identical and it never asks for more than max_fev
            res = minimize_newton(
                obj,
                lambda x: obj.evaluate_derivs(derivs, x),
                x0,
                bounds=np.c_[lo, hi],
                max_fev=int(max_fev),
                max_step=max_step,
                config=ncfg,
            )
            status, stopped_converged = res.status, res.success
            obj.nit = res.nit
        except BudgetExhausted:
            status = Status.BUDGET
    else:
        runner, cfg_name = _POPULATION[method]
        cfg = getattr(cfg_all, cfg_name)
        try:
            cfg = dataclasses.replace(cfg, **options)
        except TypeError as exc:
            raise ValueError(f"bad option for {method!r}: {exc}") from exc
        _validate(method, cfg)
        rs = make_random_source(rng, chaotic_required=(method == "cednlgsa"))
        try:
            runner(obj, lo, hi, rs, x0, cfg)  # runs until one of these is raised
        except BudgetExhausted:
            status = Status.BUDGET
        except StopByCallback:
            status = Status.CALLBACK

    history = obj.history[: obj.nfev].copy()
    # the estimate test is relative to the searched box; Newton's box only bounds
    # its steps and it stops on its own step test, so it keeps the objective test
    moves = None if method == "newton" else obj.moves
    converged, cfev = convergence(history, cfg_all.convergence, stopped_converged, moves, hi - lo)
    return OptimizeResult(
        x=obj.best_x.copy(),
        fun=float(obj.best_f),
        nfev=obj.nfev,
        nit=obj.nit,
        success=bool(converged),
        status=status,
        converged_fev=cfev,
        history=history,
        method=method,
    )


def _validate(method: str, cfg: Any) -> None:
    """Reject parameter values the methods cannot run with."""
    for f in dataclasses.fields(cfg):
        val = getattr(cfg, f.name)
        if isinstance(val, bool) or not isinstance(val, (int, float, np.integer, np.floating)):
            raise ValueError(f"{method}: option {f.name} must be a number, got {val!r}")
        if not np.isfinite(val) or val < 0:
            raise ValueError(f"{method}: option {f.name} must be finite and >= 0, got {val!r}")
    if cfg.pop_size < 4 or int(cfg.pop_size) != cfg.pop_size:
        raise ValueError(f"{method}: pop_size must be an int >= 4, got {cfg.pop_size!r}")
    if method in ("dnlgsa", "cednlgsa"):
        if cfg.n_groups < 1 or cfg.pop_size % cfg.n_groups or cfg.pop_size // cfg.n_groups < 2:
            raise ValueError("dnlgsa: pop_size must be a multiple of n_groups with S >= 2")
        if not 0.0 < cfg.phi < 1.0:
            raise ValueError("dnlgsa: phi must lie in (0, 1)")
    if method == "epso" and not 1 <= cfg.explore_size < cfg.pop_size - 2:
        raise ValueError("epso: need 1 <= explore_size < pop_size - 2")
