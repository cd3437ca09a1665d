"""Leg-extraction parameters: DBSCAN and SCE (paper §III-A), EFBLR (§III-B)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

__all__ = ["ClusterConfig", "LegConfig"]


@dataclass(frozen=True)
class ClusterConfig:
    """DBSCAN and static cluster elimination (paper §III-A).

    The paper names epsilon, MinPts and rd_th but gives no values; all
    values here are ours.

    Attributes
    ----------
    eps : float
        DBSCAN neighbourhood radius (m).  Neighbouring readings of one object
        are 1.7 cm apart at 50 cm and 2.8 cm at 80 cm with a 2° servo step;
        5 cm joins them and still separates objects a hand apart.  Raised
        for coarser steps by ``bridge_range``.
    bridge_range : float
        DBSCAN's radius is raised to ``2 bridge_range sin(step)``
        (:func:`hll.clustering.dbscan_eps`, ``step`` the sweep's servo step)
        when that exceeds ``eps``: the gap left by one lost or stray reading
        on an object at this range (m); 0 disables it.  Our addition: a
        single lost reading otherwise splits a far leg into two clusters.
        **Off by default (0)**: in the follow loop it cost the corridor runs
        their track, whatever it gains per scan.  See
        docs/tuning.md#clusterconfig-bridge_range.
    min_samples : int
        DBSCAN density threshold MinPts (core points need this many
        neighbours, themselves included).
    rd_th : float
        Radius threshold rd_th of Eq. 1 (m): a reference and a current
        centroid closer than this are a static centroid doublet.  Sonar
        centroids of a static object jitter by about a centimetre between
        sweeps; a walking leg moves several centimetres per sweep.
    stance_radius : float
        A static cluster whose centroid is within this distance (m) of a
        moving cluster's centroid in the same scan is a *stance candidate*:
        the standing leg of a walker does not move between two sweeps, so
        Eq. 1 removes it while the swinging leg stays.  A candidate is
        given back to EFBLR only as the second leg of a two-leg pattern
        whose other leg moved (:func:`hll.legs.find_stance_patterns`).  Our
        addition to the paper's SCE; 0 disables it.  Two legs' centroids are
        at most about stp(F) + wid = 0.6 m apart.
    split_radius : float
        Per-reading SCE for moving clusters that gave EFBLR no pattern.  A
        walker beside a wall or a box, with no range jump between them, is
        one cluster, which moved (its centroid shifted), and EFBLR sees one
        segment too wide for any pattern.  A reading with a point of the
        other sweep within this radius (m) is still
        (:func:`hll.clustering.still_readings`); the cluster's still
        readings are dropped and EFBLR searched again on the rest
        (``hll.pipeline``), whose new patterns join the others.  Our
        addition; 0 disables it.  0.03 m: above a sonar's jitter of about
        1 cm.  See docs/tuning.md#clusterconfig-split_radius.
    sce_common_span : bool
        SCE compares each cluster's centroid over the bearings both sweeps
        of the pair covered (:func:`hll.clustering.common_span`).  Our
        addition: the loop centres each sweep's sector on its own
        prediction, so a static post or wall end at a sector's edge is cut
        differently in the two sweeps, its centroid shifts, and Eq. 1
        calls it moving: a leg-sized decoy.  A no-op when both sweeps cover
        the same bearings (the paper's whole sweeps); False gives the
        paper's Eq. 1 on whole clusters.  See
        docs/tuning.md#clusterconfig-sce_common_span.
    """

    eps: float = 0.05
    bridge_range: float = 0.0
    min_samples: int = 3
    rd_th: float = 0.03
    stance_radius: float = 0.5
    split_radius: float = 0.03
    sce_common_span: bool = True


@dataclass(frozen=True)
class LegConfig:
    """EFBLR, edge-feature leg recognition (paper §III-B), lengths in metres.

    Attributes
    ----------
    s_max : float
        Range given to readings without echo, and to readings beyond it.
        Source: ours (the paper uses 70 cm).  The paper's HC-SR04 "reads, in
        practice, from 2 to 80 cm", and with 70 cm every leg beyond about
        65 cm loses its edges (no 5 cm jump to the background); 85 cm keeps
        the whole valid range.  See docs/tuning.md#legconfig-s_max.
    despike : bool
        Median-of-three on the range array before edge detection.  Source:
        ours: one dropout inside a leg's arc would otherwise split the leg.
    edge_threshold : float
        A vertical edge is a range jump larger than this between
        neighbouring readings.  Source: ours (laser implementations of the
        leg patterns use 0.1 m).
    wid : tuple
        Single leg width [10, 20] cm.  Source: the paper.
    sin : tuple
        Gap between two legs apart (TLA) [7, 17] cm.  Source: the paper.
    stp_j : tuple
        Step of a short jump (SJM) [10, 20] cm: the legs' range difference.
        Source: the paper.
    stp_f : tuple
        Step of a forward straddle (FWS) (20, 40] cm.  Source: the paper.
    tog : tuple
        Width of two legs together (TLT) [10, 40] cm.  Source: the paper.
    beam_half_angle : float
        Effective half aperture (rad) over which a leg-sized target is seen:
        every object is smeared sideways by it, and widths and gaps are
        measured after removing it (``beam_aware``).  Source: ours, 0.2094
        rad, 12° rounded to four decimals.  Less than the nominal 15°
        because echoes from a cylinder fade as the incidence grazes towards
        the cone's edge; 12° maximised leg detection on the simulator.  On a
        real robot, calibrate it with a 12 cm pipe at 40 cm.  See
        docs/tuning.md#legconfig-beam_half_angle.
    beam_aware : bool
        Measure widths with the cone smear removed.  Source: ours.  The
        paper's limits are for leg sizes; a 30° cone adds 2 r tan 15° (27 cm
        at 50 cm) to every object's apparent width, so raw chords never
        satisfy wid.
    sweep_blur : float
        Slack (m) added to the upper limit of ``tog`` in scans of moving
        objects only (SCE's refined scan, ``find_leg_patterns(moving=True)``).
        Source: ours, a deviation from the paper, whose legs are measured
        still.  A sweep takes 5.5 s (2° steps) and the swinging leg moves at
        about 2.5 times the walking pace, so the legs move up to 0.3 m while
        the beam passes over them and a legs-together blob comes out wider
        than it is.  A still scan keeps the paper's limit: an 80 cm drum at
        75 cm measures 0.50 m, inside the slack, and a moving one would
        pass.  See docs/tuning.md#legconfig-sweep_blur.
    swing_narrow : float
        Slack (m) taken off the lower limit of ``wid`` for the *near* leg of
        a two-leg pattern (TLA, SJM, FWS, both forms), in scans of moving
        objects only.  Source: ours, a deviation from the paper.  The
        swinging leg crosses the beam against the sweep at up to 1 m/s, so
        its bearing moves back 6–24° while the beam passes over it
        (simulator truth, 3° steps) and its arc comes out short: 0.06–0.09 m
        for a 12 cm leg, under the paper's 10 cm.  A pattern that holds only
        with this slack ranks after all others in
        :func:`hll.legs.select_target` (static objects that survived SCE
        otherwise won over the legs by priority, in the room).  A lone
        segment (TLT) keeps the paper's limit, so the cat, whose segments
        measure under 10 cm, is still no leg.  See
        docs/tuning.md#legconfig-swing_narrow.
    stance_narrow : float
        As ``swing_narrow`` (the larger of the two applies), for the moving
        near leg of a stance pattern only (a moving leg paired with a
        restored standing leg, :func:`hll.legs.find_stance_patterns`).
        Source: ours, a deviation from the paper.  The swinging leg beside a
        standing one often shows an arc shorter than the beam smear (3-8
        readings at 3°), whose width measures 0; the standing leg beside it,
        a leg-sized static cluster next to a moving one, is evidence enough.
        0.10 accepts any width.  Such a pattern is ``slack`` and ranks last.
        See docs/tuning.md#legconfig-stance_narrow.
    fws_separate : bool
        Also accept a forward straddle (FWS) in its separate form, the
        quadruplet F R F R of two legs apart (range difference ``stp_f``),
        besides the paper's triplets F F R / F R R.  Source: ours, a
        deviation from the paper, which defines FWS as a triplet only (under
        a 30° cone the near leg usually hides the far leg's inner edge, but
        not always: a far leg beside the near one shows both its edges).
        ``hll.config.PAPER``: False.  See
        docs/extraction.md#fws-as-a-quadruplet-and-the-slacks-on-still-sweeps.
    still_slack : bool
        Apply the moving-leg slacks (``sweep_blur``, ``swing_narrow``,
        ``stance_narrow``) also to scans of still legs: the reference and
        current sweeps of the paper's static protocol (those given a third,
        ``motion`` sweep for SCE, :func:`hll.pipeline.extract_legs`), where
        the legs did not move while the beam passed.  Scans without a
        motion sweep (the robot loop's) always get the slacks.  Source:
        ours; True keeps the static protocol's extraction as measured in
        docs/extraction.md; False is the paper's limits where its still-leg
        assumption holds (``hll.config.PAPER``).  See
        docs/extraction.md#fws-as-a-quadruplet-and-the-slacks-on-still-sweeps.
    """

    s_max: float = 0.85
    despike: bool = True
    edge_threshold: float = 0.05
    wid: Tuple[float, float] = (0.10, 0.20)
    sin: Tuple[float, float] = (0.07, 0.17)
    stp_j: Tuple[float, float] = (0.10, 0.20)
    stp_f: Tuple[float, float] = (0.20, 0.40)
    tog: Tuple[float, float] = (0.10, 0.40)
    beam_half_angle: float = 0.2094
    beam_aware: bool = True
    sweep_blur: float = 0.15
    swing_narrow: float = 0.04
    stance_narrow: float = 0.10
    fws_separate: bool = True
    still_slack: bool = True
