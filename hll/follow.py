"""Following the person: what the robot does about the track.

A P controller drives towards where the track (:class:`hll.tracking.PersonTracker`)
predicts the person (:func:`follow_track`, :func:`follow_command`); after a
cycle without the person it searches beyond the sonar's range
(:func:`search_aim`); while tracking, the sweep covers only a sector around
them (:func:`scan_sector`), while searching the whole span.  A standing
person's track stands still, so the robot waits at its distance; a search
ends in "lost" (:attr:`PersonTracker.lost`) after ``follow.search_s``.

The tracker and frame helpers are re-exported from :mod:`hll.tracking`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable, Optional, Tuple

import numpy as np

from hll.config import Config, FollowConfig
from hll.tracking import PersonTracker, leg_velocity, sensor_pose, to_robot, to_world

if TYPE_CHECKING:
    from hll.platform import Platform

__all__ = [
    "PersonTracker",
    "follow_command",
    "follow_track",
    "leg_velocity",
    "scan_sector",
    "search_aim",
    "to_robot",
    "to_world",
]


def follow_command(
    target_robot, config: FollowConfig = FollowConfig(), person_now=None
) -> Tuple[float, float]:
    """(v, omega) that keeps ``config.distance`` to a target (robot frame) and faces it.

    Forward speed is proportional to the distance error and scaled down
    while the target is off to the side (turn first); both are clipped to
    the limits.  Never drives backwards faster than ``max_v / 2``.  With
    ``person_now`` (where the person is at the start of the move, robot
    frame), a move of ``move_s`` never brings the robot nearer to that
    spot than ``min_gap``: a person who stops (at a door, a corner) is not
    run into.  ``distance`` is kept from the sonar (``sonar_mount``), where
    the legs are seen from; the bearing and ``min_gap`` are the robot's.
    """
    tx, ty = float(target_robot[0]), float(target_robot[1])
    c = config
    mx, my = c.sonar_mount
    rho, bearing = np.hypot(tx - mx, ty - my), np.arctan2(ty, tx)
    v = c.k_v * (rho - c.distance) * max(0.0, np.cos(bearing))
    if person_now is not None:
        room = float(np.hypot(*np.asarray(person_now, dtype=np.float64)[:2])) - c.min_gap
        v = min(v, max(0.0, room) / c.move_s)
    w = c.k_omega * bearing
    return (
        float(np.clip(v, -0.5 * c.max_v, c.max_v)),
        float(np.clip(w, -c.max_omega, c.max_omega)),
    )


def follow_track(
    tracker: PersonTracker,
    pose,
    clock: Callable[[], float],
    lead: float,
    found: bool,
    config: FollowConfig,
) -> Tuple[float, float]:
    """(v, omega) of the next move, towards the tracked person; (0, 0) without a track or lost.

    The robot aims where the track puts the person ``config.move_s + lead``
    seconds after ``clock()`` (the loop's ``lead`` is half a sweep period:
    the middle of the next reference sweep, so they stay in range through
    the pair), and keeps :attr:`~FollowConfig.min_gap` to where they are
    now (``clock()`` again).  After a cycle without a fix (``found`` False)
    the aim is pushed out by :func:`search_aim`, and so is where they are
    now unless the track puts them nearer than ``config.far_range`` to the
    sonar: a person the sonar should see well there and did not recognise (too
    close, legs merged into one blob) has not walked out of range, and the
    robot must not drive into them.
    """
    if tracker.lost or tracker.position is None:
        return 0.0, 0.0
    t_aim = clock() + config.move_s + lead
    now_robot = to_robot(pose, tracker.at(clock()))
    aim = to_robot(pose, tracker.at(t_aim))
    if not found:
        mount = config.sonar_mount
        aim = search_aim(aim, config.search_range, mount)
        if np.hypot(*(now_robot - np.asarray(mount))) >= config.far_range:
            now_robot = search_aim(now_robot, config.search_range, mount)
    return follow_command(aim, config, person_now=now_robot)


def search_aim(target, search_range: float, origin=(0.0, 0.0)) -> np.ndarray:
    """``target`` (robot frame) pushed out from ``origin`` to ``search_range`` at least.

    After a pair of sweeps without the person, the track still predicts
    them, but they cannot be where the sonar would have seen them: a
    person who was not found in range has walked out of it (the paper's
    follower has no other sensor).  The robot then follows the predicted
    bearing beyond the sonar's range, to find them again next cycle.
    ``origin`` is where the range is counted from: the sonar
    (``follow.sonar_mount``, robot frame).
    """
    o = np.asarray(origin, dtype=np.float64)
    t = np.asarray(target, dtype=np.float64) - o
    rho = float(np.hypot(*t))
    if rho >= search_range:
        return t + o
    if rho < 1e-9:
        return np.array([search_range, 0.0]) + o
    return t * (search_range / rho) + o


def scan_sector(
    tracker: PersonTracker, platform: Platform, config: Config
) -> Optional[Tuple[float, float]]:
    """The sector of the next sweep: ``(centre_deg, half_deg)``, or None for all of it.

    With ``config.follow.track_sector`` set and a person tracked, the
    sector is centred on the bearing (the sonar's frame,
    ``follow.sonar_mount``) where the track predicts them now.  While the
    person is unseen (searching) the whole span is swept: they may have
    turned away from the predicted bearing.
    """
    half = config.follow.track_sector
    if half is None or tracker.position is None or tracker.misses:
        return None
    sonar = sensor_pose(platform.pose(), config.follow.sonar_mount)
    p = to_robot(sonar, tracker.at(platform.now()))
    return (float(np.degrees(np.arctan2(p[1], p[0]))), float(half))
