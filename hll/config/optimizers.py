"""Parameters of the optimizers of ``hll.optimize`` and their convergence test."""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = [
    "CoBiDEConfig",
    "ConvergenceConfig",
    "DFSABCConfig",
    "DNLGSAConfig",
    "EPSOConfig",
    "GWOConfig",
    "IRDPSOConfig",
    "OptimizerConfig",
]


@dataclass(frozen=True)
class ConvergenceConfig:
    """The one convergence criterion of every optimizer (``converged_fev``).

    With h the best-so-far objective after each FE (``OptimizeResult.history``),
    f* = h[-1] the final best, x* its point and tol = max(ftol_abs, ftol_rel * |f*|):

    * ``converged_fev`` = the first FE k (1-based) from which the best-so-far
      stays within tolerance of what the run finally returned: h[k] <= f* +
      tol, *or* its point within ``xtol_rel`` times the search box's width of
      x* in every coordinate, whichever comes first (the paper's "speed of
      convergence", Table II);
    * the run *converged* (``success``) when after that FE it ran at least
      ``window`` more FEs (or a deterministic method such as Newton stopped
      on its own test).  When it did not, ``converged_fev`` is None.
      Newton, whose box only bounds its steps, has the objective test only.

    The point test is the one that matters for a population method on sNDT:
    it keeps bettering SF by ~1e-5 relative until the budget ends while the
    estimate no longer moves (docs/tuning.md#convergenceconfig).  The
    optimizer validation on benchmark functions (known f*) uses the
    objective test only.  The paper defines no criterion; all values are ours.

    Attributes
    ----------
    ftol_abs : float
        Absolute tolerance on the objective.  1e-8 is far below the sNDT
        score's resolution (a score is a sum of O(10-100) likelihoods in
        [0, 4]) and far above float noise.
    ftol_rel : float
        Relative tolerance on the objective.
    xtol_rel : float
        Tolerance on the estimate, a fraction of the search box's width per
        coordinate (0 disables the test; unbounded coordinates are not
        tested).  3e-3 is 1.5 mm and 4.7 mrad in the paper's ±0.25 m, ±45°
        box, well under SF's own error and the success thresholds.  See
        docs/tuning.md#convergenceconfig-xtol_rel.
    window : int
        FEs within tolerance that confirm convergence: two DNLGSA
        generations (P = 50), a tenth of the paper's 1000-FE budget.
    """

    ftol_abs: float = 1e-8
    ftol_rel: float = 1e-6
    xtol_rel: float = 3e-3
    window: int = 100


@dataclass(frozen=True)
class DNLGSAConfig:
    """DNLGSA / CEDNLGSA (paper §V-B/C, Eqs. 10-23; Zhang et al. 2018).

    The paper fixes P, Q and the a1/a2 schedules; G0, gamma, C_TH, nu, phi
    and varrho are not given there (nor found in Zhang et al.'s full text),
    so they are ours, tuned on benchmark functions
    (docs/tuning.md#dnlgsaconfig).  G0 and nu are *relative* to the mean
    width w of the search box, because GSA's step does not shrink with the
    problem: in Eq. 10 the term (z_l - z_k) / D_kl is a unit vector, so a
    particle's pull is about G * M, in the units of z.  Rashedi's G0 = 100
    suits boxes of width ~200 (his test functions); on the paper's
    ±0.25 m / ±45° box it throws every particle out.

    Attributes
    ----------
    pop_size : int
        P.  Source: the paper (50).
    n_groups : int
        Q, the number of local neighbourhoods of S = P / Q.  Source: the
        paper (5).
    g0 : float
        G0 / w: initial gravitational constant relative to the box width.
        Source: ours (tuned).  See docs/tuning.md#dnlgsaconfig-g0-gamma.
    gamma : float
        Attenuation gamma of G(tau) = G0 exp(-gamma tau / T_MAX) (Eq. 11).
        Source: ours (tuned); a slow decay keeps the local search alive.
        See docs/tuning.md#dnlgsaconfig-g0-gamma.
    c_th : int
        C_TH: generations without a better gb before neighbourhoods are
        re-formed and gb is mutated.  Source: ours (insensitive).  See
        docs/tuning.md#dnlgsaconfig-c_th-nu-phi.
    nu : float
        nu / w: population-diversity threshold between evolutionary states
        1 (PDV > nu, Eq. 22) and 2 (Eq. 23), relative to the box width.
        Source: ours (insensitive; mid-grid).  See
        docs/tuning.md#dnlgsaconfig-c_th-nu-phi.
    phi : float
        Mutation scale varphi in (0, 1) of state 2 (Eq. 23).  Source: ours
        (insensitive; mid-grid).  See docs/tuning.md#dnlgsaconfig-c_th-nu-phi.
    eps : float
        varrho of Eq. 10, which avoids division by zero for coincident
        particles.  Source: ours.
    """

    pop_size: int = 50
    n_groups: int = 5
    g0: float = 1.0
    gamma: float = 5.0
    c_th: int = 5
    nu: float = 0.05
    phi: float = 0.1
    eps: float = 1e-12


@dataclass(frozen=True)
class GWOConfig:
    """Grey wolf optimizer (Mirjalili, Mirjalili & Lewis 2014).

    Attributes
    ----------
    pop_size : int
        Search agents.  Source: the seminal paper (30); the paper runs every
        competitor with its seminal paper's values (§VI).
    """

    pop_size: int = 30


@dataclass(frozen=True)
class CoBiDEConfig:
    """CoBiDE (Wang, Li, Huang & Li 2014, and the authors' code).

    All values: the seminal paper and the authors' code.

    Attributes
    ----------
    pop_size : int
        NP (60).
    pb : float
        Probability, per generation, of crossover in the eigen-basis (0.4).
    ps : float
        Fraction of the best individuals whose covariance gives that basis
        (0.5).
    """

    pop_size: int = 60
    pb: float = 0.4
    ps: float = 0.5


@dataclass(frozen=True)
class DFSABCConfig:
    """DFSABC_elite (Cui et al. 2016); settings reconstructed, see module docs.

    Attributes
    ----------
    pop_size : int
        SN, the number of food sources (= employed = onlooker bees).
    elite_ratio : float
        p: the best ceil(p * SN) sources are the elite.
    limit_factor : float
        A source is abandoned after limit = limit_factor * SN * D failures.
    """

    pop_size: int = 50
    elite_ratio: float = 0.1
    limit_factor: float = 1.0


@dataclass(frozen=True)
class IRDPSOConfig:
    """IRDPSO: random drift PSO (Sun et al.) with self-adaptive drift (reconstructed).

    Attributes
    ----------
    pop_size : int
        Particles.
    alpha_start, alpha_end : float
        Thermal coefficient alpha of RDPSO, decreased linearly.  Source:
        RDPSO (0.9 -> 0.3).
    beta : float
        Drift coefficient beta.  Source: RDPSO (1.45).
    adapt_prob : float
        Probability that a particle redraws its own alpha (self-adaptation).
        Source: ours (reconstruction).
    """

    pop_size: int = 40
    alpha_start: float = 0.9
    alpha_end: float = 0.3
    beta: float = 1.45
    adapt_prob: float = 0.1


@dataclass(frozen=True)
class EPSOConfig:
    """Ensemble PSO (Lynn & Suganthan 2017).

    Attributes
    ----------
    pop_size : int
        Particles in all.  Source: the seminal paper (40).
    explore_size : int
        Size of the CLPSO exploration sub-population.  Source: the seminal
        paper (15).
    learning_period : int
        Generations between updates of the strategies' selection
        probabilities.
    ensemble_after : float
        Budget fraction after which all particles join the ensemble.
        Source: the seminal paper (0.9).
    """

    pop_size: int = 40
    explore_size: int = 15
    learning_period: int = 50
    ensemble_after: float = 0.9


@dataclass(frozen=True)
class OptimizerConfig:
    """Parameters of every optimizer of ``hll.optimize``."""

    #: The optimizers' registry names (``hll.optimize.METHODS``), in the
    #: paper's Table II order (Newton = HLL-sNDT).
    METHODS = ("newton", "dnlgsa", "cednlgsa", "gwo", "cobide", "dfsabc_elite", "irdpso", "epso")

    convergence: ConvergenceConfig = field(default_factory=ConvergenceConfig)
    dnlgsa: DNLGSAConfig = field(default_factory=DNLGSAConfig)
    gwo: GWOConfig = field(default_factory=GWOConfig)
    cobide: CoBiDEConfig = field(default_factory=CoBiDEConfig)
    dfsabc: DFSABCConfig = field(default_factory=DFSABCConfig)
    irdpso: IRDPSOConfig = field(default_factory=IRDPSOConfig)
    epso: EPSOConfig = field(default_factory=EPSOConfig)
