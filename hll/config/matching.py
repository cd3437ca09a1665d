"""Scan-matching parameters: the sNDT grids, Newton's method and the matcher."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Tuple

__all__ = ["MatchConfig", "NDTConfig", "NewtonConfig"]


@dataclass(frozen=True)
class NDTConfig:
    """sNDT grid (paper §IV-A/B), RANSAC/GD and RANSAC/GF.

    Attributes
    ----------
    cell_size : float
        Cell edge (m) of each of the four grids.  Source: ours (laser NDT
        uses 1 m).  A sonar leg cloud within 80 cm (legs 10–20 cm wide,
        smeared into arcs by the cone) needs far smaller cells.  See
        docs/tuning.md#ndtconfig-cell_size.
    narrowness : float
        Narrowness factor k of sNDT: the smaller eigenvalue of each cell
        covariance is raised to at least k times the larger.  Source: the
        paper's Fig. 5c (0.5 for sonar; Biber's floor for laser is 0.001).
        Sonar arcs are thin; the floor makes their distributions rounder.
    min_std : float
        Absolute floor (m) on each principal standard deviation.  Source:
        ours, about the HC-SR04's 0.3 cm resolution plus range noise, so
        that duplicate or collinear points never give a singular cell.
    min_points : int
        Points (and RANSAC inliers) a cell needs to carry a distribution.
        Source: the paper (three).
    ransac_exhaustive_max : int
        RANSAC/GD tries every 3-point subset of a cell when there are at most
        this many subsets, else ``ransac_hypotheses`` random ones.  Source:
        ours (the paper gives no RANSAC parameters).
    ransac_hypotheses : int
        Random 3-point hypotheses per cell when not exhaustive.  Source: ours.
    ransac_chi2 : float
        Inlier gate on the squared Mahalanobis distance.  Source: ours, the
        95 % quantile of chi-squared with 2 degrees of freedom.
    ransac_refits : int
        Refit / re-gate rounds after the best hypothesis, at most.  Source:
        ours.
    ransac_seed : int
        Seed of RANSAC's sampling.  Source: ours, so that one cloud always
        gives one grid.
    filter_current : bool
        Apply RANSAC/GF to the current points before matching.  Source: the
        paper, §IV-C.
    """

    cell_size: float = 0.10
    narrowness: float = 0.5
    min_std: float = 0.005
    min_points: int = 3
    ransac_exhaustive_max: int = 100
    ransac_hypotheses: int = 35
    ransac_chi2: float = 5.991
    ransac_refits: int = 5
    ransac_seed: int = 0
    filter_current: bool = True


@dataclass(frozen=True)
class NewtonConfig:
    """Newton's method on SF (the paper's HLL-sNDT baseline).

    The paper gives none of these values; all are ours.

    Attributes
    ----------
    max_iter : int
        Newton iterations at most (each costs one FE for SF, gradient and
        Hessian, plus one FE per line-search trial).
    xtol : float
        Converged when the accepted step is below this (m and rad).
    gtol : float
        Converged when the gradient's infinity norm is below this.
    line_search : int
        Backtracking halvings at most (Armijo condition, c1 = 1e-4).
    min_curvature : float
        Smallest eigenvalue the Hessian is lifted to (relative to its
        largest), so that the Newton step is a descent direction.
    max_step : tuple of float
        Largest step in (dx [m], dy [m], phi [rad]); a longer Newton step
        is shortened.  About one cell: beyond it the local quadratic model
        of SF says nothing.
    """

    max_iter: int = 100
    xtol: float = 1e-7
    gtol: float = 1e-10
    line_search: int = 12
    min_curvature: float = 1e-6
    max_step: Tuple[float, float, float] = (0.05, 0.05, 0.15)


@dataclass(frozen=True)
class MatchConfig:
    """Scan matching as a whole.

    Attributes
    ----------
    max_fev : int
        Function-evaluation budget of every method.  Source: the paper,
        §VI-B (1000).
    min_current : int
        Fewer current points than this (after RANSAC/GF) is
        ``too_few_points``.  Source: ours.
    search_half_width : tuple of float
        Default search box of the population methods: the initial guess
        ± (dx [m], dy [m], phi [rad]).  Source: the paper's largest initial
        errors, ±0.25 m and ±45° (§VI-A, Experiment 5).
    point_placement : str
        Where a leg reading's point is put (``hll.pipeline.leg_points``).
        ``"axis"``: on the beam axis at the measured range, as the HC-SR04
        reports it (each leg becomes an arc as wide as the cone).
        ``"compress"``: beam-aware; each leg's readings keep their ranges
        but their bearings are drawn towards the leg's bearing (the middle
        of its run) by alpha / (h + alpha), alpha being the angular radius of
        a leg of radius mean(``LegConfig.wid``) / 2 and h
        ``LegConfig.beam_half_angle``: the arc shrinks to the leg's size.
        ``"circle"``: as ``compress``, and the point is put on the leg
        circle (centre at the run's nearest range plus the radius).
        Source: ``"axis"`` is the paper's; the others are ours.  See
        docs/tuning.md#matchconfig-point_placement.
    symmetric : bool
        Population methods minimise SF_rf(z) + SF_cr(z⁻¹): the current
        points on the reference's field plus the reference's RANSAC/GD
        inliers on a field built from the current points (both scans'
        structure).  Newton ignores it.  Source: ours; off is the paper's.
        See docs/tuning.md#matchconfig-point_placement.
    centres : str
        Use the two leg centres (``hll.pipeline.leg_centres``, occlusion
        aware) when both scans give exactly two.  ``"off"``: the paper's
        sNDT matching alone.  ``"closed"``: z from the 2-point rigid
        registration of the centres (``hll.match.register_centres``; of the
        two leg correspondences the one with |phi| <= 90°).  ``"seed"``:
        that z is the initial guess (and the box centre) of the method
        unless ``x0`` is given.  ``"best"``: the method as usual, then the
        centres' z instead when its SF is lower.  ``"fit"``: the method as
        usual, then the centres' z instead when the method's fit is poor
        (``centres_fit``).  ``"symfit"``: as ``"fit"``, judged on both
        scans' fields (``hll.match.symmetric_fit`` below
        ``centres_symfit``).  Source: ours; ``"symfit"`` measured best
        (docs/matching.md: 87 / 84 / 69 % right at the three boxes against
        sNDT's 76 / 43 / 20 %, static 98.9 % against 99.5 %) and is the
        default; ``"off"`` is the paper's (``hll.config.PAPER``).  See
        docs/tuning.md#matchconfig-point_placement.
    occlusion_margin : float
        A leg arc's end is hidden when the reading just beyond it is nearer
        than the arc by more than this (m): the nearer leg masks it there.
        Source: ours.
    narrow_arc : float
        An arc narrower than a whole leg's, 2 (h + alpha), by more than this
        many bearing steps, with another leg nearer, has the end facing that
        leg taken as hidden even when no nearer reading borders it.  Source:
        ours.
    tlt_split : float or None
        A single leg segment (TLT) whose arc is wider than one leg's
        2 (h + alpha) by more than this many bearing steps, both ends free,
        gives two leg centres side by side, one from each free end (both
        legs merged in one arc; ``hll.pipeline.leg_centres``).  None: never
        split.  Acts only where the centres are used (``centres`` not
        ``"off"``).  Source: ours; 3 lies in the middle of the gap between
        one-leg and two-leg arcs on the simulator.  See
        docs/tuning.md#matchconfig-tlt_split.
    centres_tol : float
        The centres are used only when the two scans' leg separations
        |n2 - n1| and |m2 - m1| agree within this (m): a rigid motion keeps
        it, a misplaced centre does not (then the method alone answers).
        Source: ours.
    centres_fit : float
        ``centres = "fit"``: the method's answer stands when its SF per
        current point reaches this fraction of the reference points' own SF
        per point at z = 0 (a perfect fit); below, the arcs did not match
        alike (occlusion changed them) and the centres' z is taken.  Source:
        ours; the highest value that costs the static protocol nothing.  See
        docs/tuning.md#matchconfig-centres_fit.
    centres_symfit : float
        ``centres = "symfit"``: the method's answer stands when the mean of
        its forward and backward fit ratios (``hll.match.symmetric_fit``:
        current points on the reference field at z, reference points on a
        field of the current ones at z⁻¹, each per point over the field's
        own points at z = 0) reaches this; below, the centres' z is taken.
        Source: ours; the middle of three screened values, trading the
        static protocol against moving pairs.  See
        docs/tuning.md#matchconfig-centres_symfit.
    status : str
        What makes an estimate ``"ok"`` (``hll.match.Localization.status``).
        ``"evidence"``: the evidence that predicts correctness
        (``hll.match.trusted``: whether both scans gave leg centres, their
        separations, sNDT's agreement with them, the rotation's spread, the
        fit of each scan at z); otherwise
        ``"uncertain"``.  ``"converged"``: the optimizer's convergence
        criterion alone, otherwise ``"not_converged"`` (the paper's
        positives, Table II; ``hll.config.PAPER``).  Either way
        ``Localization.converged`` holds the optimizer's answer.  Source:
        ours; measured as a classifier in docs/matching.md.
    trust_gap, trust_agree, trust_sd_phi : float
        ``status = "evidence"``, both scans with two usable leg centres: the
        two leg separations must agree within ``trust_gap`` (m), sNDT's
        rotation, where its answer was kept, must agree with the centres'
        within ``trust_agree`` (rad), and the rotation's standard deviation
        from ``cov`` (rad) must be at most ``trust_sd_phi``.  Source: ours,
        the best of a grid on the matching experiment (200 pairs per
        environment and box, seed 1, CEDNLGSA; held out: seed 2;
        docs/matching.md).
    trust_fit : float
        ``status = "evidence"`` without leg centres: the lower of the
        forward and backward fit ratios at z (``hll.match.symmetric_fit``'s
        two halves) must reach this.  Source: ours, as ``trust_sd_phi``.
    trust_sd_alone : float
        ``status = "evidence"`` without leg centres: the rotation's standard
        deviation (rad) must be at most this.  Source: ours, as
        ``trust_sd_phi``.
    """

    #: The values each string field takes (checked where it is used, and by
    #: :func:`hll.config.with_settings`).
    CHOICES = {
        "point_placement": ("axis", "compress", "circle"),
        "centres": ("off", "closed", "seed", "best", "fit", "symfit"),
        "status": ("evidence", "converged"),
    }

    max_fev: int = 1000
    min_current: int = 3
    search_half_width: Tuple[float, float, float] = (0.25, 0.25, math.radians(45))
    point_placement: str = "axis"
    symmetric: bool = False
    centres: str = "symfit"
    occlusion_margin: float = 0.02
    narrow_arc: float = 2.0
    tlt_split: Optional[float] = 3.0
    centres_tol: float = 0.03
    centres_fit: float = 0.90
    centres_symfit: float = 0.93
    status: str = "evidence"
    trust_gap: float = 0.025
    trust_agree: float = 0.10
    trust_sd_phi: float = 0.20
    trust_fit: float = 0.90
    trust_sd_alone: float = 0.04
