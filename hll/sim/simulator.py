"""The simulator: a robot with an HC-SR04 on a servo in a world with walking people.

Range model of one reading (everything in the sensor frame at the
reading's own time):

1. *Geometry.*  For every reflector (wall and box faces, posts, legs, the
   cat) the nearest point inside the beam cone and the incidence angle
   there (:func:`hll.sim.sonar.cone_hits_segments`,
   :func:`hll.sim.sonar.cone_hits_circles`).
2. *Occlusion.*  A candidate point hidden behind a wall segment (the
   straight path to it crosses the segment) gives no echo: glass blocks
   sound even where it reflects it away.
3. *Material.*  A candidate echoes if its incidence is within its
   material's ``max_incidence_deg`` and a draw passes its ``p_detect``
   (for diffuse surfaces faded to 0 over the last ``incidence_soft_deg``
   before that limit: missed echoes gather at grazing incidence).  A
   specular surface hit too obliquely echoes nothing, or with
   ``p_multipath`` a multipath artifact: a false, longer range.
4. *First return.*  The nearest echo wins; outside 2-80 cm it is no echo
   (NaN).  Gaussian noise (``noise_std + noise_rel * r``), 0.3 cm
   quantisation, and with ``p_spurious`` a spurious reading anywhere in
   the valid span.

Timing: the servo steps ``step_deg`` from ``start_deg`` to ``stop_deg``;
each reading is taken at its own time, so people and the cat move during a
sweep; after a sweep the servo flies back (unless ``alternate``).  A
reading takes ``max(ping_cycle_s, pulse + move + settle_s)``: the echo
pulse lasts until the first echo from within ``echo_range`` (4 m), or
``echo_timeout_s`` (38 ms) when none comes, as the pigpio driver waits for
it.  Pings faster than the farthest echoes can hear the previous ping's
late echo as a false short range (``"crosstalk"``,
``Simulator._echo_timing``).  The robot stands still
during a sweep (the paper takes both scans of a pair at one robot pose)
and moves with :meth:`Simulator.move_robot` between sweeps.
"""

from __future__ import annotations

import math
import os
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

from hll._rng import resolve_rng
from hll.config import DEFAULT, Config, SimConfig
from hll.config.follow import sonar_mount_ok
from hll.scan import Scan, sector_bearings
from hll.sim.actors import Mover, Walker, leg_pose, leg_poses
from hll.sim.environments import environment
from hll.sim.sonar import cone_hits_circles, cone_hits_segments
from hll.sim.world import World
from hll.tracking import sensor_pose

PathLike = Union[str, "os.PathLike[str]"]

#: Per-reading labels of what produced a reading.
LABELS = ("static", "leg0", "leg1", "cat", "person2", "artifact", "crosstalk")
_STATIC, _LEG0, _LEG1, _CAT, _PERSON2, _ARTIFACT, _CROSSTALK = range(7)


def _check_config(cfg: SimConfig) -> None:
    s, v = cfg.sonar, cfg.servo
    if not 0 < s.half_angle_deg < 90:
        raise ValueError(f"sonar.half_angle_deg must be in (0, 90), got {s.half_angle_deg!r}")
    if not 0 <= s.min_range < s.max_range:
        raise ValueError("sonar: need 0 <= min_range < max_range")
    if s.resolution < 0 or s.noise_std < 0 or s.noise_rel < 0 or not 0 <= s.p_spurious <= 1:
        raise ValueError("sonar: resolution, noise must be >= 0 and p_spurious in [0, 1]")
    if s.incidence_soft_deg < 0:
        raise ValueError("sonar.incidence_soft_deg must be >= 0")
    if not (s.echo_range >= 0 and s.echo_timeout_s > 0 and s.speed_of_sound > 0):
        raise ValueError("sonar: need echo_range >= 0, echo_timeout_s > 0, speed_of_sound > 0")
    f0, f1 = s.multipath_factor
    if not 1 <= f0 <= f1:
        raise ValueError("sonar.multipath_factor must be (low, high) with 1 <= low <= high")
    if not v.step_deg > 0 or not v.stop_deg > v.start_deg:
        raise ValueError("servo: need step_deg > 0 and stop_deg > start_deg")
    if v.sec_per_60deg < 0 or v.settle_s < 0 or v.ping_cycle_s <= 0:
        raise ValueError("servo: times must be >= 0 (ping_cycle_s > 0)")
    if cfg.robot.radius <= 0 or cfg.robot.substep_s <= 0:
        raise ValueError("robot: radius and substep_s must be > 0")
    m = cfg.robot.sonar_mount
    if not sonar_mount_ok(m):
        raise ValueError(f"robot: sonar_mount must be two offsets (m) under 1 m, got {m!r}")
    if not 0 <= cfg.robot.motion_error < 1:
        raise ValueError(f"robot: motion_error must be in [0, 1), got {cfg.robot.motion_error!r}")


def _rot_into(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """World points (..., 2) into the frame of ``pose`` (x, y, heading)."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    d = points - pose[:2]
    return np.stack((c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]), axis=-1)


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


class Simulator:
    """A simulated robot with a swept HC-SR04 in a world with a walking person.

    Parameters
    ----------
    env : str, World or path
        A built-in environment's name (``corridor``, ``room``,
        ``concrete_wood``, ``stone_glass`` or 1-4), a :class:`World`, or a
        world file (``.json``).
    rng : int, optional
        Seeds every random draw (noise, detection, artifacts, the actors' pace
        jitter) through ``numpy.random.SeedSequence``: one seed, one run, bit
        for bit; None is not reproducible.
    config : Config or SimConfig, optional
        Parameters (default ``hll.config.DEFAULT.sim``).
    person : bool
        Put the world's target person in (if it has one).
    cat, person2 : bool, optional
        Distractors; ``None`` takes them if the world defines them.
    seed : int, optional
        Alias of ``rng`` (give one of them); the value used is kept as
        ``self.seed``.

    Raises
    ------
    ValueError
        Unknown environment, bad world file (:class:`WorldFileError`), bad
        config, or a distractor asked for that the world does not define.
    """

    def __init__(
        self,
        env: Union[str, World, PathLike] = "room",
        *,
        rng: Any = None,
        config: Optional[Union[Config, SimConfig]] = None,
        person: bool = True,
        cat: Optional[bool] = None,
        person2: Optional[bool] = None,
        seed: Any = None,
    ) -> None:
        seed = resolve_rng(rng, seed)
        cfg = config.sim if isinstance(config, Config) else (config or DEFAULT.sim)
        _check_config(cfg)
        self.config: SimConfig = cfg
        if isinstance(env, World):
            world = env
        elif str(env).endswith(".json") or os.path.isfile(os.fspath(env)):
            world = World.from_json(env, config=cfg)
        else:
            world = environment(str(env))
        self.world = world
        self.seed = seed
        # independent streams: the sensor's draws, and each actor's pace jitter
        streams = np.random.SeedSequence(seed).spawn(5)
        self._rng = np.random.default_rng(streams[0])
        actor_rng = {
            k: np.random.default_rng(q) for k, q in zip(("person", "cat", "person2"), streams[1:4])
        }
        # the far echoes' draws (echo timing, late echoes): their own stream, so
        # that the readings' draws do not depend on them
        self._far_rng = np.random.default_rng(streams[4])
        self.time = 0.0
        self._held = 0.0  # time the actors stood frozen (``sweep(hold=True)``)
        self._pose = np.array(world.robot_pose, dtype=float)
        self._sweeps = 0
        self.collided = False
        # moves that were blocked, by what blocked them: a wall or an obstacle
        # ("static"), the target's legs ("person"), the cat or a second person
        self.collisions = {"static": 0, "person": 0, "other": 0}
        # rigid displacement of the target person (world frame): legs -> R(a) legs + t
        self._disp = np.zeros(3)

        self.person: Optional[Walker] = None
        if person and world.person is not None:
            self.person = Walker.from_spec(world.person, cfg.gait, actor_rng["person"])
        self.cat: Optional[Mover] = None
        self.person2: Optional[Walker] = None
        for key, want in (("cat", cat), ("person2", person2)):
            spec = getattr(world, key)
            if want and spec is None:
                raise ValueError(f"world {world.name!r} defines no {key} path")
            if spec is not None and want is not False:
                rng = actor_rng[key]
                actor: Union[Mover, Walker]
                if key == "cat":
                    actor = Mover.from_spec(spec, cfg.gait.pace_jitter, rng)
                else:
                    actor = Walker.from_spec(spec, cfg.gait, rng)
                setattr(self, key, actor)

        # static reflectors and their material properties
        table = world.material_table(cfg)
        mats = list(world.segment_materials) + list(world.circle_materials)
        missing = sorted({m for m in mats if m not in table})
        if missing:
            raise ValueError(f"world {world.name!r} uses unknown materials {missing}")
        self._seg = np.asarray(world.segments, dtype=float).reshape(-1, 4)
        self._circ = np.asarray(world.circles, dtype=float).reshape(-1, 3)
        self._mat_static = [table[m] for m in mats]
        dyn = ["cloth", "cloth"] if self.person else []
        dyn += ["fur"] if self.cat else []
        dyn += ["cloth", "cloth"] if self.person2 else []
        self._mat_dyn = [table[m] for m in dyn]
        self._label_dyn = np.array(
            ([_LEG0, _LEG1] if self.person else [])
            + ([_CAT] if self.cat else [])
            + ([_PERSON2, _PERSON2] if self.person2 else []),
            dtype=int,
        )

        v = cfg.servo
        n = int(math.floor((v.stop_deg - v.start_deg) / v.step_deg + 1e-9)) + 1
        self._bearings_deg = v.start_deg + v.step_deg * np.arange(n)
        self._step_move_s = v.step_deg / 60.0 * v.sec_per_60deg  # the servo's one step
        self.reading_period = max(v.ping_cycle_s, self._step_move_s + v.settle_s)
        self.flyback_s = (v.stop_deg - v.start_deg) / 60.0 * v.sec_per_60deg + v.settle_s

    # -- robot -------------------------------------------------------------------

    @property
    def robot_pose(self) -> Tuple[float, float, float]:
        """Robot pose (x [m], y [m], heading [rad]) in the world frame."""
        return (float(self._pose[0]), float(self._pose[1]), float(self._pose[2]))

    @property
    def sensor_pose(self) -> Tuple[float, float, float]:
        """The sonar's pose (world): :attr:`robot_pose` moved by ``robot.sonar_mount``.

        The sweeps' readings and their truth's robot-frame positions are
        in this frame.
        """
        return tuple(float(q) for q in self._sensor())  # type: ignore[return-value]

    def _sensor(self) -> np.ndarray:
        m = self.config.robot.sonar_mount
        return np.asarray(sensor_pose(self._pose, m), dtype=float)

    def set_robot_pose(self, x: float, y: float, heading: float) -> None:
        """Put the robot at (x, y) facing ``heading`` (rad); see :meth:`collides`."""
        p = np.array([x, y, heading], dtype=float)
        if not np.all(np.isfinite(p)):
            raise ValueError("robot pose must be finite")
        p[2] = float(_wrap(p[2]))
        self._pose = p

    def collides(self, pose: Optional[Sequence[float]] = None, t: Optional[float] = None) -> bool:
        """Whether the robot's footprint at ``pose`` (default: now) overlaps anything.

        Static reflectors, and the people's legs and the cat at time ``t``
        (default: now).
        """
        p = self._pose if pose is None else np.asarray(pose, dtype=float)
        return self._hits_static(p) or (
            self._hits_dynamic(p, self.time if t is None else t) is not None
        )

    def _hits_static(self, p: np.ndarray) -> bool:
        return self.world.clearance(float(p[0]), float(p[1])) < self.config.robot.radius

    def _hits_dynamic(self, p: np.ndarray, t: float) -> Optional[str]:
        """What moving thing the robot at ``p`` overlaps at ``t``: "person" (the
        target's legs), "other" (the cat, a second person) or None."""
        c = self._dynamic_circles(np.array([t - self._held]))[0]
        hit = np.hypot(c[:, 0] - p[0], c[:, 1] - p[1]) - c[:, 2] < self.config.robot.radius
        if not hit.any():
            return None
        return "person" if self.person and hit[:2].any() else "other"

    def move_robot(self, v: float, omega: float, dt: float) -> bool:
        """Drive with forward speed ``v`` (m/s) and turn rate ``omega`` (rad/s) for ``dt`` s.

        Unicycle kinematics, integrated exactly per sub-step; time advances
        by ``dt`` (people keep walking).  A sub-step that would overlap an
        obstacle or a person is not taken: the robot stays blocked for the
        rest of ``dt``.  (A person or cat that walked into the standing
        robot does not block it: it may drive away.)

        Returns
        -------
        bool
            True if the whole motion was collision-free; otherwise
            ``collided`` is set and ``collisions`` counts the move under
            what blocked it ("static", "person" or "other").
        """
        if not all(math.isfinite(q) for q in (v, omega, dt)) or dt < 0:
            raise ValueError("move_robot needs finite v, omega and dt >= 0")
        nsub = max(1, int(math.ceil(dt / self.config.robot.substep_s)))
        h = dt / nsub
        ok = True
        for _ in range(nsub):
            self.time += h
            if not ok:
                continue  # blocked: the robot stays put for the rest of dt
            x, y, th = self._pose
            if abs(omega) > 1e-12:
                nx = x + v / omega * (math.sin(th + omega * h) - math.sin(th))
                ny = y - v / omega * (math.cos(th + omega * h) - math.cos(th))
            else:
                nx, ny = x + v * h * math.cos(th), y + v * h * math.sin(th)
            new = np.array([nx, ny, float(_wrap(th + omega * h))])
            blocked: Optional[str] = "static" if self._hits_static(new) else None
            if blocked is None and self._hits_dynamic(self._pose, self.time) is None:
                blocked = self._hits_dynamic(new, self.time)
            if blocked is None:
                self._pose = new
            else:
                ok = False
                self.collided = True
                self.collisions[blocked] += 1
        return ok

    def follow_person(
        self,
        max_duration: float = 6.0,
        distance: float = 0.18,
        v_max: float = 0.3,
        w_max: float = 1.5,
        tol: float = 0.03,
    ) -> bool:
        """Drive until the nearer leg is ``distance`` m ahead (for at most ``max_duration`` s).

        An *oracle* follower (it steers on the true leg positions, in
        0.1 s steps) for making data sets in which the robot keeps the
        person in sonar range; it is not the paper's controller.  It aims
        at the legs' midpoint and stops once the nearer leg's surface is
        within ``tol`` of ``distance`` and the bearing error under 3°.
        Returns ``move_robot``'s flag (False after a collision).
        """
        if self.person is None:
            self.time += max_duration
            return True
        ok = True
        assert self.person.leg_radius is not None  # Walker.__post_init__ resolves it
        r = float(self.person.leg_radius)
        for _ in range(max(1, int(round(max_duration / 0.1)))):
            legs = self._person_legs(self.time - self._held)
            at = self._sensor()
            d = legs.mean(axis=0) - at[:2]
            err = float(_wrap(math.atan2(d[1], d[0]) - at[2]))
            near = float(np.hypot(*(legs - at[:2]).T).min()) - r
            if abs(near - distance) < tol and abs(err) < math.radians(3.0):
                break
            v = float(np.clip(1.5 * (near - distance) * max(math.cos(err), 0.0), -v_max, v_max))
            w = float(np.clip(2.5 * err, -w_max, w_max))
            if not self.move_robot(v, w, 0.1):
                ok = False
                break
        return ok

    @property
    def person_pose(self) -> Optional[Tuple[float, float, float]]:
        """The target person's body pose (x, y, heading) in the world now, or None."""
        if self.person is None:
            return None
        pose = self._person_pose(self.time - self._held)
        return tuple(float(q) for q in pose)  # type: ignore[return-value]

    def legs_world(self, t: Optional[float] = None) -> Optional[np.ndarray]:
        """The target person's leg centres (2, 2) in the world at time ``t`` (default now)."""
        if self.person is None:
            return None
        return self._person_legs((self.time if t is None else t) - self._held)

    # -- rigid displacement of the target person ----------------------------------

    def _person_legs(self, t) -> np.ndarray:
        """The target's leg centres (..., 2, 2) at actor time(s) ``t``, displaced."""
        legs = self.person.legs(t)  # type: ignore[union-attr]
        if not np.any(self._disp):
            return legs
        c, s = math.cos(self._disp[2]), math.sin(self._disp[2])
        x, y = legs[..., 0], legs[..., 1]
        return np.stack((c * x - s * y, s * x + c * y), axis=-1) + self._disp[:2]

    def _person_pose(self, t) -> np.ndarray:
        """The target's body pose(s) (..., 3) at actor time(s) ``t``, displaced."""
        pose = self.person.pose(t)  # type: ignore[union-attr]
        if not np.any(self._disp):
            return pose
        c, s = math.cos(self._disp[2]), math.sin(self._disp[2])
        x, y = pose[..., 0], pose[..., 1]
        return np.stack(
            (
                c * x - s * y + self._disp[0],
                s * x + c * y + self._disp[1],
                _wrap(pose[..., 2] + self._disp[2]),
            ),
            axis=-1,
        )

    @property
    def person_displacement(self) -> Tuple[float, float, float]:
        """The rigid displacement (tx, ty, a) now applied to the target (world frame).

        Every leg centre c of the walker's gait is drawn at R(a) c + (tx, ty);
        (0, 0, 0) unless :meth:`displace_person` was called.
        """
        return (float(self._disp[0]), float(self._disp[1]), float(self._disp[2]))

    def displace_person(
        self,
        dx: float,
        dy: float,
        dphi: float,
        centre: Optional[Sequence[float]] = None,
    ) -> np.ndarray:
        """Move the target person rigidly by a known motion, in the robot frame.

        The whole leg pair is rotated by ``dphi`` (rad) about ``centre`` and
        then translated by (``dx``, ``dy``) (m), all in the robot's frame
        now.  The displacement composes with any earlier one and stays until
        :meth:`reset_person_displacement`; the gait goes on underneath it.
        Between two ``sweep(hold=True)`` it gives a pair whose true z is
        known exactly while the legs are sensed anew in their new place (arcs,
        cone, occlusion act as on the robot).  Nothing checks that the new
        place is free: see :meth:`collides` and :meth:`World.clearance`.

        Parameters
        ----------
        dx, dy : float
            Translation (m) of the legs, robot frame.
        dphi : float
            Rotation (rad, counter-clockwise) of the legs about ``centre``.
        centre : (2,) array_like, optional
            Centre of the rotation (robot frame, m); default the midpoint of
            the two legs now.

        Returns
        -------
        (3,) ndarray
            The true z = (dx, dy, phi) of a (reference, current) pair taken
            before and after the displacement: the roto-translation mapping
            current leg points m onto reference ones n (Eq. 5, as in
            :class:`hll.match.Localization`), n = R(phi) m + (dx, dy), in
            the robot frame.

        Raises
        ------
        ValueError
            Without a target person, or for non-finite arguments.
        """
        if self.person is None:
            raise ValueError("no target person to displace")
        q = np.array([dx, dy, dphi], dtype=float)
        if centre is None:
            legs = _rot_into(self._person_legs(self.time - self._held), self._sensor())
            p = legs.mean(axis=0)
        else:
            p = np.asarray(centre, dtype=float).reshape(2)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(p))):
            raise ValueError("displace_person needs finite dx, dy, dphi and centre")
        # robot frame: x' = R(dphi) (x - p) + p + d  ->  world frame via the robot pose
        ca, sa = math.cos(dphi), math.sin(dphi)
        r_a = np.array([[ca, -sa], [sa, ca]])
        t_robot = p + q[:2] - r_a @ p
        sensor = self._sensor()
        ch, sh = math.cos(sensor[2]), math.sin(sensor[2])
        r_h = np.array([[ch, -sh], [sh, ch]])
        # world: w' = Rh (R_a Rh^T (w - P) + t_robot) + P  =  R_a w + (P + Rh t_robot - R_a P)
        pos = sensor[:2]
        t_world = pos + r_h @ t_robot - r_a @ pos
        # compose with the displacement already applied: w -> R_a (R_old w + t_old) + t_world
        self._disp = np.array(
            [*(r_a @ self._disp[:2] + t_world), float(_wrap(self._disp[2] + dphi))]
        )
        # z maps current (displaced) onto reference: n = R(-dphi) (m - t_robot)
        phi = -dphi
        cp, sp = math.cos(phi), math.sin(phi)
        t = -np.array([[cp, -sp], [sp, cp]]) @ t_robot
        return np.array([t[0], t[1], phi])

    def reset_person_displacement(self) -> None:
        """Put the target back on its own path (undo :meth:`displace_person`)."""
        self._disp = np.zeros(3)

    # -- sensing -----------------------------------------------------------------

    def _dynamic_circles(self, times: np.ndarray) -> np.ndarray:
        """Moving circles (N, Kd, 3) in the world frame at actor ``times``."""
        parts = []
        n = len(times)
        if self.person:
            r = self.person.leg_radius
            parts.append(np.concatenate((self._person_legs(times), np.full((n, 2, 1), r)), -1))
        if self.cat:
            pos = self.cat.position(times)
            parts.append(np.concatenate((pos, np.full((n, 1), self.cat.radius)), -1)[:, None])
        if self.person2:
            r = self.person2.leg_radius
            parts.append(np.concatenate((self.person2.legs(times), np.full((n, 2, 1), r)), -1))
        return np.concatenate(parts, axis=1) if parts else np.zeros((n, 0, 3))

    def _candidates(self, bearings: np.ndarray, times: np.ndarray, reach: float) -> Dict[str, Any]:
        """Every reflector's nearest cone point within ``reach`` (m), per reading.

        Returns the geometry and material arrays (N, M) the range model draws
        on: ``r``, ``inc``, ``visible`` (in reach, not occluded), the
        materials' ``spec``, ``max_inc``, ``p_det``, ``p_mp`` (M,) and the
        reflectors' label codes (M,).  M is 0 when nothing is in reach.
        """
        n = len(bearings)
        h = math.radians(self.config.sonar.half_angle_deg)
        pose = self._sensor()
        # static reflectors near enough to matter, in the sensor frame
        seg = self._seg
        if len(seg):
            a = _rot_into(seg[:, :2], pose)
            b = _rot_into(seg[:, 2:], pose)
            d = b - a
            len2 = (d * d).sum(1)
            t = np.clip(-(a * d).sum(1) / np.where(len2 > 0, len2, 1.0), 0.0, 1.0)
            near_s = np.hypot(a[:, 0] + t * d[:, 0], a[:, 1] + t * d[:, 1]) <= reach
            seg_s = np.hstack((a, b))[near_s]
        else:
            near_s = np.zeros(0, dtype=bool)
            seg_s = np.zeros((0, 4))
        circ = self._circ
        if len(circ):
            cc = _rot_into(circ[:, :2], pose)
            near_c = np.hypot(cc[:, 0], cc[:, 1]) - circ[:, 2] <= reach
            circ_s = np.column_stack((cc, circ[:, 2]))[near_c]
        else:
            near_c = np.zeros(0, dtype=bool)
            circ_s = np.zeros((0, 3))
        dyn = self._dynamic_circles(times)
        dyn_s = np.concatenate((_rot_into(dyn[..., :2], pose), dyn[..., 2:]), -1)

        mats = [m for m, k in zip(self._mat_static[: len(seg)], near_s) if k]
        mats += [m for m, k in zip(self._mat_static[len(seg) :], near_c) if k]
        mats += self._mat_dyn
        labels = np.concatenate(
            (np.full(len(seg_s) + len(circ_s), _STATIC), self._label_dyn)
        ).astype(int)
        out: Dict[str, Any] = {"m": len(mats), "labels": labels}
        if not mats:
            return out
        rs, inc_s, dir_s = cone_hits_segments(bearings, seg_s, h)
        rc, inc_c, dir_c = cone_hits_circles(bearings, circ_s, h)
        rd, inc_d, dir_d = cone_hits_circles(bearings, dyn_s, h)
        r = np.concatenate((rs, rc.reshape(n, -1), rd.reshape(n, -1)), axis=1)
        inc = np.concatenate((inc_s, inc_c.reshape(n, -1), inc_d.reshape(n, -1)), axis=1)
        dirn = np.concatenate((dir_s, dir_c.reshape(n, -1), dir_d.reshape(n, -1)), axis=1)
        reach_ok = np.isfinite(r) & (r <= reach)
        out.update(
            r=r,
            inc=inc,
            visible=reach_ok & ~self._occluded(r, dirn, seg_s, reach_ok),
            spec=np.array([m.specular for m in mats]),
            max_inc=np.radians([m.max_incidence_deg for m in mats]),
            p_det=np.array([m.p_detect for m in mats]),
            p_mp=np.array([m.p_multipath for m in mats]),
        )
        return out

    def _echoes(
        self, c: Dict[str, Any], n: int, rng: np.random.Generator
    ) -> Tuple[np.ndarray, np.ndarray]:
        """The echoes of :meth:`_candidates` ``c``: (N, 2M) ranges (inf: none) and label codes.

        Columns ``:M`` are direct echoes, ``M:`` multipath artifacts of
        specular surfaces hit too obliquely.
        """
        cfg = self.config.sonar
        m_total = c["m"]
        r, inc, spec, max_inc = c["r"], c["inc"], c["spec"], c["max_inc"]
        inc_ok = inc <= max_inc
        u = rng.random((2, n, m_total))
        # diffuse backscatter weakens towards grazing incidence
        soft = math.radians(max(cfg.incidence_soft_deg, 1e-9))
        fade = np.where(spec, 1.0, np.clip((max_inc - inc) / soft, 0.0, 1.0))
        echo = c["visible"] & inc_ok & (u[0] < c["p_det"] * fade)
        ghost = c["visible"] & spec & ~inc_ok & (u[1] < c["p_mp"])
        f0, f1 = cfg.multipath_factor
        factor = rng.uniform(f0, f1, (n, m_total))
        cand = np.concatenate(
            (np.where(echo, r, np.inf), np.where(ghost, r * factor, np.inf)), axis=1
        )
        codes = np.concatenate((c["labels"], np.full(m_total, _ARTIFACT)))
        return cand, codes

    def _readings(
        self, bearings: np.ndarray, times: np.ndarray, late: Optional[np.ndarray] = None
    ) -> Tuple[np.ndarray, np.ndarray]:
        """Ranges (N,) and label codes (N,; -1 = no echo) at the robot's pose, actor ``times``.

        ``late`` (N,), if given, are the apparent ranges of the previous
        ping's late echoes (inf: none, :meth:`_echo_timing`); one that comes
        before a reading's own first echo is the reading (``"crosstalk"``).
        """
        cfg = self.config.sonar
        rng = self._rng
        n = len(bearings)
        c = self._candidates(bearings, times, cfg.max_range)
        if c["m"] == 0:
            ranges = np.full(n, np.inf)
            codes = np.full(n, -1)
        else:
            cand, cand_codes = self._echoes(c, n, rng)
            k = np.argmin(cand, axis=1)
            ranges = cand[np.arange(n), k]
            codes = cand_codes[k]
        if late is not None:
            first = late < ranges
            ranges = np.where(first, late, ranges)
            codes = np.where(first, _CROSSTALK, codes)
        # noise, quantisation, validity, spurious readings
        return self._finish(ranges, codes, rng)

    def _finish(
        self, ranges: np.ndarray, codes: np.ndarray, rng: np.random.Generator
    ) -> Tuple[np.ndarray, np.ndarray]:
        """Noise, quantisation, spurious readings and the valid span, on first returns."""
        cfg = self.config.sonar
        n = len(ranges)
        finite = np.isfinite(ranges)
        noise = rng.normal(0.0, 1.0, n) * (
            cfg.noise_std + cfg.noise_rel * np.where(finite, ranges, 0)
        )
        ranges = np.where(finite, ranges + noise, np.inf)
        if cfg.resolution > 0:
            ranges = np.where(finite, np.round(ranges / cfg.resolution) * cfg.resolution, ranges)
        spur = rng.random(n) < cfg.p_spurious
        fake = rng.uniform(cfg.min_range, cfg.max_range, n)
        if cfg.resolution > 0:
            fake = np.round(fake / cfg.resolution) * cfg.resolution
        ranges = np.where(spur, fake, ranges)
        codes = np.where(spur, _ARTIFACT, codes)
        ok = (ranges >= cfg.min_range - 1e-12) & (ranges <= cfg.max_range + 1e-12)
        ranges = np.where(ok, np.clip(ranges, cfg.min_range, cfg.max_range), np.nan)
        codes = np.where(ok, codes, -1)
        return ranges, codes

    def _echo_timing(
        self, bearings: np.ndarray, times: np.ndarray
    ) -> Tuple[np.ndarray, Optional[np.ndarray]]:
        """Each reading's period (N,) and the late echoes reaching it (N,; None: none can).

        The HC-SR04 holds ECHO high until the first echo it hears, from
        anywhere within ``echo_range`` (the 80 cm cut-off is the reader's,
        not the module's), or for ``echo_timeout_s`` when none comes; the
        servo then steps and settles, and the next trigger waits for
        ``ping_cycle_s`` since the last.  Sound of that ping keeps coming
        back from farther surfaces: an echo of range R arrives ``2 R / c``
        after its trigger, and if the next trigger came first, that reading
        hears it as a range ``R - c P / 2`` (P: the time between the two
        triggers).  Echoes die out beyond ``echo_range``, so only the
        previous ping can reach a reading whenever ``P > echo_range / c``.

        The echoes are drawn at the nominal reading times (``reading_period``
        apart): the people move a few mm in the difference.
        """
        s, v = self.config.sonar, self.config.servo
        n = len(bearings)
        c = self._candidates(bearings, times, s.echo_range)
        if c["m"]:
            cand, _ = self._echoes(c, n, self._far_rng)
        else:
            cand = np.full((n, 1), np.inf)
        first = cand.min(axis=1)
        pulse = np.minimum(2.0 * first / s.speed_of_sound, s.echo_timeout_s)
        period = np.maximum(v.ping_cycle_s, pulse + self._step_move_s + v.settle_s)
        late: Optional[np.ndarray] = None
        if n > 1 and float(period[:-1].min()) * s.speed_of_sound / 2.0 < s.echo_range:
            apparent = cand[:-1] - s.speed_of_sound * period[:-1, None] / 2.0
            # one inside the dead zone (< min_range) comes while the module still transmits
            heard = np.where(apparent >= s.min_range, apparent, np.inf)
            late = np.concatenate(([np.inf], heard.min(axis=1)))
        return period, late

    @staticmethod
    def _occluded(r: np.ndarray, dirn: np.ndarray, seg: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """Candidates (N, M) whose straight path from the sensor crosses a segment first."""
        occ = np.zeros(r.shape, dtype=bool)
        ns = len(seg)
        if ns == 0 or not mask.any():
            return occ
        ii, jj = np.nonzero(mask)
        qx = r[ii, jj] * np.cos(dirn[ii, jj])
        qy = r[ii, jj] * np.sin(dirn[ii, jj])
        ax, ay = seg[:, 0], seg[:, 1]
        dx, dy = seg[:, 2] - ax, seg[:, 3] - ay
        den = qx[:, None] * dy - qy[:, None] * dx  # cross(Q, D)
        with np.errstate(divide="ignore", invalid="ignore"):
            u = (ax * dy - ay * dx) / den  # along the sensor ray, 1 at the candidate
            v = (ax * qy[:, None] - ay * qx[:, None]) / den  # along the segment
        hit = (np.abs(den) > 1e-15) & (u > 1e-9) & (u < 1 - 1e-7) & (v >= 0) & (v <= 1)
        own = np.arange(ns)[None, :] == jj[:, None]  # a segment does not hide itself
        occ[ii, jj] = np.any(hit & ~own, axis=1)
        return occ

    def sweep(self, hold: bool = False, sector: Optional[Tuple[float, float]] = None) -> Scan:
        """One servo sweep: a :class:`hll.Scan` in the robot frame, with ``truth``.

        Time advances by the sweep (and the servo's fly-back).  Readings
        are ordered by bearing; ``truth["reading_times"]`` gives each its
        time.  See the module docstring for the range model.

        Parameters
        ----------
        hold : bool
            Freeze the people and the cat for this sweep (they resume where
            they stood afterwards): the paper's static protocol, two sweeps
            of one leg posture (§VI-A), for which the true motion is zero.
        sector : (centre_deg, half_deg), optional
            Sweep only the configured bearings within centre ± half
            (:func:`hll.scan.sector_bearings`), in proportionally less
            time; the servo's slew to the sector is not modelled.
        """
        v = self.config.servo
        reverse = v.alternate and self._sweeps % 2 == 1
        span = (
            self._bearings_deg if sector is None else sector_bearings(self._bearings_deg, *sector)
        )
        order_deg = span[::-1] if reverse else span
        t0 = self.time
        n = len(order_deg)
        bearings = np.radians(order_deg)
        times_sweep = t0 + self.reading_period * np.arange(n)
        late = None
        duration = self.reading_period * n
        if self.config.sonar.echo_range > self.config.sonar.max_range:
            nominal = (np.full(n, t0) if hold else times_sweep) - self._held
            period, late = self._echo_timing(bearings, nominal)
            times_sweep = t0 + np.concatenate(([0.0], np.cumsum(period[:-1])))
            duration = float(period.sum())
        actor_sweep = np.full(n, t0) if hold else times_sweep
        actor_sweep = actor_sweep - self._held
        ranges, codes = self._readings(bearings, actor_sweep, late)
        if reverse:
            bearings, ranges, codes = bearings[::-1], ranges[::-1], codes[::-1]
            times, actor_times = times_sweep[::-1], actor_sweep[::-1]
        else:
            times, actor_times = times_sweep, actor_sweep
        self.time = t0 + duration + (0.0 if v.alternate else self.flyback_s)
        actor_mid = (t0 if hold else t0 + duration / 2) - self._held
        truth = self._truth(t0, duration, times, actor_times, actor_mid, codes, hold)
        if hold:
            self._held += self.time - t0
        self._sweeps += 1
        return Scan(bearings, ranges, timestamp=t0, truth=truth, times=times)

    def scan(self, sector: Optional[Tuple[float, float]] = None) -> Scan:
        """:meth:`sweep` (the robot loop's ``Scanner`` seam)."""
        return self.sweep(sector=sector)

    def pair(self) -> Tuple[Scan, Scan]:
        """Two successive sweeps at the current robot pose (reference, current)."""
        return self.sweep(), self.sweep()

    def close(self) -> None:
        """Nothing to release (the ``Scanner`` seam's interface)."""

    def __enter__(self) -> Simulator:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _truth(
        self,
        t0: float,
        duration: float,
        times: np.ndarray,
        actor_times: np.ndarray,
        tmid: float,
        codes: np.ndarray,
        hold: bool,
    ) -> Dict:
        robot = self._pose.copy()
        pose = self._sensor().copy()
        out: Dict[str, Any] = {
            "env": self.world.name,
            "seed": self.seed,
            "sweep_index": self._sweeps,
            "time": t0,
            "duration": duration,
            "mid_time": t0 + duration / 2,
            "reading_times": times.tolist(),
            "held": hold,
            "actor_time": tmid,
            "robot_pose": robot.tolist(),
            "sensor_pose": pose.tolist(),
            "labels": [LABELS[c] if c >= 0 else None for c in codes],
        }
        if self.person is not None:
            lw = self._person_legs(np.array([tmid, *actor_times]))
            lr = _rot_into(lw, pose)
            rad = self.person.leg_radius
            out.update(
                legs_world=lw[0].tolist(),
                legs_robot=lr[0].tolist(),
                leg_radius=rad,
                pose=leg_pose(lr[0], [rad, rad]),
                person_pose=self._person_pose(tmid).tolist(),
                legs_robot_per_reading=lr[1:].tolist(),
                pose_per_reading=leg_poses(lr[1:], [rad, rad]).tolist(),
            )
        if self.cat is not None:
            cw = self.cat.position(tmid)
            out.update(cat_world=cw.tolist(), cat_robot=_rot_into(cw, pose).tolist())
        if self.person2 is not None:
            pw = self.person2.legs(tmid)
            out.update(
                person2_legs_world=pw.tolist(), person2_legs_robot=_rot_into(pw, pose).tolist()
            )
        return out


def truth_counts(scan: Scan) -> Dict[str, int]:
    """How many readings of ``scan`` each label produced (``"none"`` for no echo)."""
    counts: Dict[str, int] = {}
    for lab in (scan.truth or {}).get("labels", []):
        key = "none" if lab is None else lab
        counts[key] = counts.get(key, 0) + 1
    return counts
