"""Person tracking and the follower controller (``hll.follow``, ``hll.loop``)."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Optional, Tuple

__all__ = ["FollowConfig"]


@dataclass(frozen=True)
class FollowConfig:
    """Person tracking and the follower controller.

    The paper describes the follower but gives none of these values; all are
    ours.

    Attributes
    ----------
    distance : float
        Distance (m) from the sonar to the leg pair's centre that the robot
        aims at for the middle of the next reference sweep.  The legs are
        seen to 80 cm, and a slow walker (0.05 m/s, the paper's) walks
        0.4 m during the two 4 s sweeps of a cycle, so the robot closes in
        after every move.  0.3 m rather than 0.4 m: over 20 seeds of every
        scenario the person was kept to the end in 132 of 200 runs against
        121, about the binomial noise: the best measured, not a proven gain
        (docs/tuning.md#followconfig-distance); ``min_gap`` and the
        avoidance keep the robot off them.
    k_v, k_omega : float
        Proportional gains (1/s): forward speed per metre of distance error
        and turn rate per radian of bearing.  1/3 s⁻¹ makes the robot reach
        the set distance and face the legs at the end of one 3 s move;
        0.5 measured no better (docs/tuning.md, "Session of 2026-12-24").
    max_v, max_omega : float
        Speed limits (m/s, rad/s) of the follower's commands.
    sigma_position : float
        Standard deviation (m) of one position fix: about the errors of
        :func:`hll.loop.leg_position` in the simulator.  See
        docs/tuning.md#followconfig-sigma_position.
    sigma_velocity : float
        Standard deviation (m/s) of a leg velocity derived from z.
    accel_noise : float
        Square root of the white-acceleration spectral density
        (m/s^1.5) of the person model: over an 11 s cycle their walking
        velocity drifts by about accel_noise·√11 ≈ 0.03 m/s.  Small: with
        fixes 4 s apart and several centimetres off, a nimbler model turns
        fix noise into velocity noise that the 6 s look-ahead of the
        controller multiplies.  See docs/tuning.md#followconfig-accel_noise.
    max_speed : float
        A leg velocity measurement faster than this (m/s) is discarded as
        an outlier (people walk at up to about 1.5 m/s).
    lost_cycles : int
        Fewest cycles without the person before the track may be declared
        lost (with ``search_s``): one turning to the predicted bearing, one
        whole sweep.
    search_s : float
        Search time (s, platform clock; source: ours): the track is lost,
        and the motors stop, only after this long without a fix.  A person
        who leaves the view is searched for, not dropped.
    search_gate : float
        Largest gate radius (m; ours) while searching: the gate widens with
        the track's uncertainty to this, for leg patterns only (clusters
        keep ``gate[1]``), so a person who walked on is taken back; a value
        not above ``gate[1]`` switches the widening off (the paper's loop).
    standing_fixes : bool
        Once the track is a person (``walk_m``), a static leg-sized cluster
        in its gate whose place the static memory does not know as static is
        a fix (ours): SCE deletes a person who stops, the memory tells them
        from furniture.
    standing_pattern : bool
        A standing fix must be a leg pattern (EFBLR, still limits) among
        those clusters (ours): a box or wall end first seen beside the
        track is not taken for a person who stopped.
    standing_close : float
        Nearer than this (m, the clusters' median range) the standing fix
        need not be a leg pattern: there the two legs fill the 30° cone as
        one blob that EFBLR does not take for legs.  The robot came there
        following the person, and the memory never learns static things
        where the track is; only for a track a leg pattern fixed last (one
        a bare cluster fix moved may sit on a wall end).  Source: ours; 0
        switches it off.  See
        docs/tuning.md#followconfig-standing_close.
    walk_m : float
        Distance (m; ours) the track must have moved from where it started
        before it is a person that may stand (leg_tracker's rule): a chair
        taken once is not then held as "standing".
    static_cell, static_cycles, static_tolerance, static_exclude : float, int, float, float
        Static-world memory (:class:`hll.static_map.StaticMap`; ours): cell
        size (m, 5 cm: a chair leg's width); cycles a place must have been
        seen static to be known static (2: one pair's SCE can keep a
        reading that merely failed to repeat); look-up radius (m, pose
        drift and a small object's centre spread between viewpoints); and
        the radius (m) around the track, and its last fix, where static
        returns are never learnt (the person's place; the gate if larger).
    far_range, sigma_far : float
        A fix whose readings' median range exceeds ``far_range`` (m) is
        trusted only to ``sigma_far`` (m): near the 80 cm limit the far
        side of the legs is cut off and the fix falls short.  See
        docs/tuning.md#followconfig-far_range-sigma_far.
    avoid : bool
        Check each move against the pair's readings and the static memory
        and steer around what it would hit (:func:`hll.avoid.safe_command`;
        ours: the paper gives no obstacle handling).  See
        docs/tuning.md#followconfig-avoid.
    avoid_turn : float or None
        The avoidance's move instead of a blocked command ends facing at
        most this many degrees off the command's final heading (which faces
        the person), so the person stays within the sonar's 180°; waiting
        is then one of its moves.  None: any heading (a detour round a
        second person could turn the robot's back on the first).  Source:
        ours; docs/tuning.md#followconfig-avoid.
    avoid_desmear : bool
        The avoidance takes each object's readings without the cone's smear
        (:func:`hll.avoid.desmeared`): a run of readings of one range loses
        ``legs.beam_half_angle`` at both ends (a thin chair leg keeps its
        middle), except where it meets the sweep's edge.  False (the
        default): every reading on its beam's axis, each object widened by
        the cone.  On, the robot passes between chair legs but touches
        more furniture, for a gain within the noise: source ours,
        docs/tuning.md#followconfig-avoid_desmear.
    robot_radius, clearance : float
        The footprint radius (m) the avoidance keeps clear (0.12 m: the
        simulated DD-WMR's, ``SimConfig.robot.radius``; set your robot's)
        and the margin (m) beyond it.
    sonar_mount : (float, float)
        Where the sonar's axis (the servo's turning axis) stands on the
        robot (m): ahead of the rotation centre (the midpoint of the
        wheels) and to the left.  The scans are taken from there, and
        ``distance`` and ``far_range`` are kept from there; the pose, the
        bearing the robot turns to, ``min_gap``, the footprint and the moves
        are the rotation centre's.  (0, 0): the sonar turns on the rotation
        centre.  Set your robot's (``[drive] sonar_x_m``, ``sonar_y_m`` of
        its config, via :func:`hll.run.robot_follow`); the simulated robot's is
        ``SimConfig.robot.sonar_mount``.  Source: ours (the paper does not
        say); docs/tuning.md#followconfig-sonar_mount.
    person_clear : float
        The person's shadow for the avoidance (:func:`hll.avoid.person_shadow`):
        readings no nearer than this (m) before where the track puts the
        person, within the cone's half-angle plus the angle it subtends
        there, are not obstacles (``min_gap`` keeps the robot off the
        person).
    confirm : float
        A reading is an obstacle to the avoidance only if the pair's other
        sweep has one within this distance (m): a false echo (the simulator's
        artifacts, a real sonar's cross-talk) does not stop the robot.
    search_range : float
        After a cycle without the person, the robot drives as if they were
        at least this far (m) from the sonar along the predicted bearing
        (:func:`hll.loop.search_aim`): beyond the sonar's 80 cm, since
        they were not seen within it.
    min_gap : float
        Closest (m) the robot may drive to where the person is when a
        move starts (robot radius 0.12 m + a leg and a hip: 0.3 m).
    track_sector : float or None
        While the person is tracked, sweep only ± this many degrees around
        the bearing where the track predicts them (:func:`hll.loop.scan_sector`;
        shifted inwards at the sweep's ends); ``None`` sweeps the whole span
        every time, as the paper.  Beyond the paper: at ±60° a sweep takes
        2.5 s instead of 3.7 s, so the person walks less between fixes, and
        the furniture to the sides is not swept.  See
        docs/tuning.md#followconfig-track_sector.
    pair_sector : bool
        With ``track_sector`` set, compute the sector once per scan pair, at
        the first sweep, and sweep the second over the same bearings (source:
        ours).  Reason: SCE removes only what both sweeps of the pair see, so
        readings at the edge of a sector the second sweep shifted are seen
        once and walls there pass as moving (issue #13, the corridor's
        U-turn).  Off by default: over 10 seeds it kept the person to the end
        in 41 of 70 runs (four maps and standing/turn90/uturn), as without
        it; see docs/tuning.md#followconfig-pair_sector.  ``False`` centres
        each sweep on its own prediction.  Inert with ``track_sector = None``
        (the paper's loop).
    stance_clusters : bool
        Let a static cluster next to a moving one (a stance leg) be a
        cluster fix too, not only moving clusters.
    stance_alone : bool
        Let such a stance cluster be a cluster fix by itself.  Off (ours):
        only as the other leg of a moving cluster in the fix, since a chair
        leg beside the person's swinging leg is also next to a moving one
        (:func:`hll.tracking.cluster_fix`).  See
        docs/tuning.md#followconfig-stance_alone.
    cluster_margin : float
        Handicap (m) of a cluster fix against a leg pattern when the loop
        picks the fix nearest to the track (:func:`hll.loop.track_scans`).
    hypotheses : int
        Association hypotheses kept, the followed track included
        (:class:`hll.hypotheses.Hypotheses`, ours; issue #13 item 4): the
        track the robot follows takes each scan's nearest candidate fix, as
        with 1, but alternatives ("that fix was not the person", another
        candidate) are kept with a track score, and one that took a fix and
        scores ``switch_margin`` better takes over.  1: the nearest candidate only,
        no hypotheses (the paper's loop).  Over 400 runs (every scenario,
        seeds 0–39) 3 kept the person in 287 against 270, 25 runs won and 8
        lost; docs/tuning.md#data-association-what-a-better-choice-could-gain.
    switch_margin : float
        Track-score lead (log-likelihood ratio) an alternative needs to take
        over from the track the robot follows.
    p_detect : (float, float)
        Probability that the person gives a fix in a scan where the track
        puts them within ``far_range`` and the swept bearings, and elsewhere.
    clutter : (float, float, float)
        Density (per m²) of look-alikes of the person among ``"legs"``,
        ``"cluster"`` and ``"standing"`` fixes: a fix of a kind that often
        comes from something else adds less to a track's score.
    hypothesis_merge : float
        Two hypotheses whose tracks lie within this (m) are one.
    gate : (float, float)
        Smallest and largest radius (m) of the tracker's gate: legs further
        than this from where the track predicts them are someone else's.
    move_s : float
        How long (s) the robot drives between two scan pairs; it stands
        still while it sweeps.  The command aims at where the tracker
        predicts the person at the end of the move.
    """

    distance: float = 0.3
    k_v: float = 1.0 / 3.0
    k_omega: float = 1.0 / 3.0
    max_v: float = 0.35
    max_omega: float = 1.0
    sigma_position: float = 0.08
    sigma_velocity: float = 0.05
    accel_noise: float = 0.01
    max_speed: float = 1.5
    lost_cycles: int = 2
    search_s: float = 20.0
    search_gate: float = 1.5
    standing_fixes: bool = True
    standing_pattern: bool = True
    standing_close: float = 0.35
    walk_m: float = 0.3
    static_cell: float = 0.05
    static_cycles: int = 2
    static_tolerance: float = 0.1
    static_exclude: float = 0.4
    move_s: float = 3.0
    gate: Tuple[float, float] = (0.3, 1.0)
    cluster_margin: float = 0.1
    hypotheses: int = 3
    switch_margin: float = 1.5
    p_detect: Tuple[float, float] = (0.9, 0.2)
    clutter: Tuple[float, float, float] = (0.5, 2.0, 2.0)
    hypothesis_merge: float = 0.15
    stance_clusters: bool = True
    stance_alone: bool = False
    min_gap: float = 0.3
    avoid: bool = True
    avoid_turn: Optional[float] = 75.0
    avoid_desmear: bool = False
    robot_radius: float = 0.12
    clearance: float = 0.05
    sonar_mount: Tuple[float, float] = (0.0, 0.0)
    person_clear: float = 0.25
    confirm: float = 0.1
    search_range: float = 1.2
    far_range: float = 0.65
    sigma_far: float = 0.25
    track_sector: Optional[float] = 60.0
    pair_sector: bool = False

    def __post_init__(self) -> None:
        t = self.track_sector
        if t is not None and not (isinstance(t, (int, float)) and 0 < t <= 90):
            raise ValueError(f"track_sector must be None or in (0, 90] degrees, got {t!r}")
        a = self.avoid_turn
        if a is not None and not (_reals((a,), 1) and 0 < a <= 180):
            raise ValueError(f"avoid_turn must be None or in (0, 180] degrees, got {a!r}")
        m = self.sonar_mount
        if not sonar_mount_ok(m):
            raise ValueError(f"sonar_mount must be two offsets (m) under 1 m, got {m!r}")
        h = self.hypotheses
        if isinstance(h, bool) or not isinstance(h, numbers.Integral) or h < 1:
            raise ValueError(f"hypotheses must be an integer >= 1, got {h!r}")
        if not _reals(self.p_detect, 2) or not all(0 < p < 1 for p in self.p_detect):
            raise ValueError(f"p_detect must be two probabilities in (0, 1), got {self.p_detect!r}")
        if not _reals(self.clutter, 3) or not all(c > 0 for c in self.clutter):
            raise ValueError(f"clutter must be three densities > 0, got {self.clutter!r}")
        for name in ("switch_margin", "hypothesis_merge"):
            v = getattr(self, name)
            if not _reals((v,), 1) or not 0 <= v < math.inf:
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")


def sonar_mount_ok(mount) -> bool:
    """Whether ``mount`` is a sonar mount: two real offsets (m), each under 1 m.

    The one check of ``FollowConfig.sonar_mount``, ``RobotSimConfig.sonar_mount``
    and a recording's ``meta.json``.
    """
    return _reals(mount, 2) and all(abs(q) < 1.0 for q in mount)


def _reals(values, n: int) -> bool:
    """Whether ``values`` is a sequence of ``n`` real numbers (not bools)."""
    try:
        items = list(values)
    except TypeError:
        return False
    return len(items) == n and all(
        isinstance(v, numbers.Real) and not isinstance(v, bool) and v == v for v in items
    )
