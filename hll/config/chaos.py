"""FOVIS and the FOChS pseudo-random generator (``hll.chaos``)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ChaosConfig"]


@dataclass(frozen=True)
class ChaosConfig:
    """FOVIS (paper §V-A, Eqs. 6–9) and the FOChS pseudo-random generator.

    Attributes
    ----------
    params : tuple of float
        System parameters ``(a, b, c)`` of Eq. 6.  Source: the paper
        (5, 85, 0.5).
    orders : tuple of float
        Fractional orders ``(beta1, beta2, beta3)``.  Source: the paper
        (0.89, 1.10, 0.91).
    y0 : tuple of float
        Initial state.  Source: ours, not the paper's: the paper leaves the
        initial conditions arbitrary ("we can arbitrarily select the
        initial conditions", §V-A after Eq. 9).  (8, 2, 1) is the start
        this package's FOVIS code was first written and checked with (no
        published source for it was found); it
        is kept because Table I, the Lyapunov check and the transient of
        docs/tuning.md#chaosconfig-transient were measured from it.
    h : float
        G-L step size.  Source: ours (the paper gives none; Petráš uses
        5e-4).  1e-3 reaches the same limit cycle as 5e-4 at half the cost;
        larger steps give step-induced orbits or diverge.  See
        docs/tuning.md#chaosconfig-h.
    scheme : str
        ``"explicit"``: paper Eq. 7, every right-hand side at ``t_{j-1}``;
        ``"sequential"``: Petráš's code, later equations use the states
        already updated this step.
    eta : int
        Decimal shift of Eq. 9, one of the paper's {1, 2, 3}.  Source: ours
        (3): with 1, Y2 fails the successive-value Spearman test; 2 and 3
        pass Table I like MT19937.  See docs/tuning.md#chaosconfig-eta.
    transient : int
        Steps discarded after the initial state before any number is drawn.
        Source: ours: 20000 steps = 20 s at h = 1e-3, past the quiet start
        and the growth to the final amplitude.  See
        docs/tuning.md#chaosconfig-transient.
    y0_spread : float
        A seed moves each initial coordinate by a uniform offset in
        ``[-y0_spread, y0_spread]`` around ``y0`` (drawn from the seed with
        numpy's SeedSequence), so that seeds give different trajectories.
        Source: ours.
    first_chunk : int
        Steps of the generator's first refill (after the transient); later
        refills double up to ``chunk``.  Source: ours: 2^15 serves a whole
        1000-FE CEDNLGSA run (P S D T = 50 * 10 * 3 * 19 = 28500 numbers of
        Y1, ~3300 of Y2, Y3) from the one solve of ``transient +
        first_chunk`` steps.  See docs/tuning.md#chaosconfig-first_chunk.
    chunk : int
        Largest number of steps computed per refill of the generator (3
        numbers per step).  Source: ours: 2^15 = ``window``, so the solve of
        ``window + chunk`` rows fills a power-of-two tree exactly; the
        cheapest amortised cost per step (the O(N log^2 N) solve costs more
        per step the longer it is).  See docs/tuning.md#chaosconfig-chunk.
    window : int
        Restart policy of the generator: at each refill only the last
        ``window`` steps are kept as history, older memory is forgotten
        (the short-memory principle), so memory stays bounded by
        ``(window + chunk) * 3`` doubles after the first refill.  Source:
        ours.
    backlog : int
        Largest number of undrawn values kept per stream; a stream that is
        not drawn from loses its oldest values beyond this, so it never
        makes memory grow.  Source: ours.
    limit : float
        A state of magnitude ``>= limit`` (or not finite) is divergence,
        reported by ``FOVISDivergenceError``; far below overflow so that
        products of states stay finite.  Source: ours.
    leaf : int
        Fast solver: near-history triangles of this many steps are summed
        directly.  Source: ours (timed).  See
        docs/tuning.md#chaosconfig-leaf-fft_min.
    fft_min : int
        Fast solver: far-history blocks of at least this many steps use the
        FFT, smaller ones a direct typed loop.  Source: ours (timed).  See
        docs/tuning.md#chaosconfig-leaf-fft_min.
    fft_cache : int
        Fast solver: the transforms of the coefficient kernel (they depend on
        the orders only) for far-history blocks of up to this many steps are
        kept process-wide and reused by every later solve -- exactly the
        arrays a new transform would give.  Source: ours: 2^15 covers every
        block of the generator's solves (<= 2^16 rows).  See
        docs/tuning.md#chaosconfig-fft_cache.
    memo : int
        How many first refills (transient + ``first_chunk`` steps, the
        expensive part of a new generator) ``FOChSRandom`` keeps in a
        process-wide LRU memo, keyed by everything they depend on (initial
        state, system, solver, backend); 0 disables it.  A memo hit gives
        bit-for-bit the numbers the solve would give; seedless generators
        (``seed=None``) are never memoised.  Source: ours.  See
        docs/tuning.md#chaosconfig-memo.
    """

    #: The values each string field takes (see :class:`MatchConfig`).
    CHOICES = {"scheme": ("explicit", "sequential")}

    params: tuple = (5.0, 85.0, 0.5)
    orders: tuple = (0.89, 1.10, 0.91)
    y0: tuple = (8.0, 2.0, 1.0)
    h: float = 1e-3
    scheme: str = "explicit"
    eta: int = 3
    transient: int = 20000
    y0_spread: float = 0.5
    first_chunk: int = 2**15
    chunk: int = 2**15
    window: int = 2**15
    backlog: int = 2**20
    limit: float = 1e100
    leaf: int = 64
    fft_min: int = 256
    fft_cache: int = 2**15
    memo: int = 8
