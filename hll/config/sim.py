"""The sonar world simulator's parameters (``hll.sim``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Tuple

__all__ = [
    "DEFAULT_MATERIALS",
    "GaitConfig",
    "MaterialConfig",
    "RobotSimConfig",
    "ServoSimConfig",
    "SimConfig",
    "SonarSimConfig",
]


@dataclass(frozen=True)
class MaterialConfig:
    """How one surface material returns a 40 kHz HC-SR04 ping.

    At 40 kHz the wavelength is about 8.6 mm.  A surface much smoother than
    that (smooth concrete, glass, polished steel) is a mirror: it returns
    an echo only where a ray of the cone meets it near normal incidence, and
    an oblique ping is reflected away (a dropout) or comes back after a
    second bounce (a multipath artifact, a range that is too long).  Rough
    or soft surfaces (stone, wood grain, corrugated cardboard, cloth, fur)
    scatter diffusely and return an echo over a wide range of incidence
    angles, weaker the more grazing.

    Attributes
    ----------
    name : str
        Key used by worlds and world files.
    specular : bool
        Mirror-like surface (see above).  Only specular surfaces give
        multipath artifacts.
    max_incidence_deg : float
        Largest angle (degrees) between a ray of the cone and the surface
        normal at the reflecting point for which an echo comes back.  For a
        specular surface this is the width of its specular lobe (a few
        degrees); for a diffuse one the angle beyond which the backscattered
        energy falls under the HC-SR04's threshold.
    p_detect : float
        Probability that an echo that geometry allows is actually reported
        when the surface faces the sensor (weak or absorbed echoes are
        sometimes missed: cardboard and fur absorb more than wood or
        stone).  For a diffuse surface it falls linearly to 0 over the last
        ``SonarSimConfig.incidence_soft_deg`` before ``max_incidence_deg``
        (the backscatter weakens towards grazing incidence), so missed
        echoes gather at the ends of an object's arc, as on a real sensor,
        rather than in its middle.
    p_multipath : float
        For a specular surface hit at too oblique an incidence: probability
        that the ping, bounced off it, comes back from elsewhere and is
        reported as a longer false range (see ``SonarSimConfig.multipath_factor``).
    """

    name: str
    specular: bool
    max_incidence_deg: float
    p_detect: float = 0.98
    p_multipath: float = 0.0


#: The built-in materials.  Specular lobes of a few degrees and diffuse
#: cut-offs of 45-85 degrees follow the usual sonar-modelling practice
#: (Kuc & Siegel 1987; Leonard & Durrant-Whyte 1992: a smooth wall is seen
#: only over the bearings where its normal is inside the beam); the exact
#: numbers are not measured and are meant to be changed per experiment.
DEFAULT_MATERIALS: Tuple[MaterialConfig, ...] = (
    MaterialConfig("concrete", True, 10.0, 0.99, 0.15),  # smooth painted concrete
    MaterialConfig("glass", True, 5.0, 0.99, 0.25),  # glass door panes
    MaterialConfig("steel", True, 7.0, 0.99, 0.20),  # steel furniture, tubes
    MaterialConfig("plaster", False, 45.0, 0.99, 0.0),  # painted plaster: nearly specular
    MaterialConfig("wood", False, 60.0, 0.99, 0.0),  # wooden walls, doors, frames, legs
    MaterialConfig("cardboard", False, 70.0, 0.97, 0.0),  # corrugated boxes absorb
    MaterialConfig("stone", False, 80.0, 0.99, 0.0),  # rough stone walls
    MaterialConfig("cloth", False, 80.0, 0.99, 0.0),  # trousers on legs
    MaterialConfig("fur", False, 85.0, 0.97, 0.0),  # a cat
)


@dataclass(frozen=True)
class SonarSimConfig:
    """The simulated HC-SR04's range model.

    Attributes
    ----------
    half_angle_deg : float
        Half the beam cone (degrees).  The paper: a 30° cone (the datasheet
        says 15°; the paper's effective figure is used).  The first echo
        from anywhere inside the cone is reported on the beam axis.
    min_range, max_range : float
        Valid readings (m): the paper's 2-80 cm.  A first echo outside is
        no echo (NaN).
    resolution : float
        Range quantisation (m): 0.3 cm (paper).
    noise_std : float
        Gaussian range noise (m) at zero range: about the resolution.
        Source: ours.
    noise_rel : float
        Extra noise per metre of range (0.5 % of range), from timing jitter
        and the speed-of-sound uncertainty: about 0.6 cm in all at 60 cm.
        Source: ours.
    incidence_soft_deg : float
        Width (degrees) of the band below a diffuse material's
        ``max_incidence_deg`` over which its detection probability falls
        linearly from ``p_detect`` to 0.
    p_spurious : float
        Probability that a reading is a spurious echo (crosstalk, electrical
        noise) uniform in [min_range, max_range], labelled ``"artifact"``.
    multipath_factor : tuple of float
        A multipath artifact's range is the specular surface's range times
        a factor drawn uniformly from this interval (the bounce path is
        longer than the direct one; the mirrored path is not traced).
    echo_range : float
        Farthest reflector (m) whose echo the module hears: the datasheet's
        4 m (REFERENCES.md §5).  Echoes between ``max_range`` and this give
        no reading but end the echo pulse, which sets the reading's time,
        and they can come back after the next trigger as false short
        ranges (``"crosstalk"``) when pings come faster than
        ``echo_range / speed_of_sound`` apart (see
        ``Simulator._echo_timing``).  ``<= max_range`` switches the timing
        model off: every reading then takes ``reading_period``.
    echo_timeout_s : float
        How long ECHO stays high when no echo comes: about 38 ms
        (REFERENCES.md §5).
    speed_of_sound : float
        m/s: 343.4 at 20 °C (331.3 + 0.606 T).
    """

    half_angle_deg: float = 15.0
    min_range: float = 0.02
    max_range: float = 0.80
    resolution: float = 0.003
    noise_std: float = 0.003
    noise_rel: float = 0.005
    incidence_soft_deg: float = 15.0
    p_spurious: float = 0.005
    multipath_factor: Tuple[float, float] = (1.3, 2.0)
    echo_range: float = 4.0
    echo_timeout_s: float = 0.038
    speed_of_sound: float = 343.4


@dataclass(frozen=True)
class ServoSimConfig:
    """The servo sweep and its timing.

    Attributes
    ----------
    start_deg, stop_deg, step_deg : float
        Sweep from ``start_deg`` to ``stop_deg`` (inclusive) in steps of
        ``step_deg`` (degrees, counter-clockwise from the robot's forward
        axis).  Source: the paper's 180° span; the step is ours (the paper
        gives none).  3° gives 61 readings: 3.7 s per sweep at 60 ms per ping, against 5.5 s at 2°,
        so a 0.05 m/s walker moves 0.18 m per sweep instead of 0.27 m,
        and the follower keeps them in the 80 cm range longer; the 30°
        cone still covers each point ten times.
    sec_per_60deg : float
        Servo speed (SG90: about 0.1 s per 60°).
    settle_s : float
        Wait after each servo move before pinging (vibration dies out).
    ping_cycle_s : float
        Shortest time between pings (HC-SR04 datasheet: ≥ 60 ms, so that
        the last ping's echoes have died out).  Each reading takes
        ``max(ping_cycle_s, pulse + move + settle_s)``, the pulse lasting
        until the first echo from within ``SonarSimConfig.echo_range`` (or
        its ``echo_timeout_s``); faster pings can hear the last ping's late
        echoes (``"crosstalk"``).  Faster pings followed worse (see
        docs/tuning.md#servosimconfig-ping_cycle_s).
    alternate : bool
        Sweep back and forth (every other sweep runs stop → start) instead
        of flying back to ``start_deg`` before each sweep.
    """

    start_deg: float = -90.0
    stop_deg: float = 90.0
    step_deg: float = 3.0
    sec_per_60deg: float = 0.1
    settle_s: float = 0.02
    ping_cycle_s: float = 0.06
    alternate: bool = False


@dataclass(frozen=True)
class GaitConfig:
    """The walking person (defaults; a world file may override per person).

    Attributes
    ----------
    speed : float
        Walking speed (m/s).  The paper's person walked slowly (Table III:
        11-22 m in 3.4-6.8 min, about 0.055 m/s).  Slowness matters: a
        61-reading sweep takes about 4 s (60 ms per ping), so at 0.05 m/s
        the person moves 0.2 m during one sweep and stays in the 80 cm
        range for a pair of sweeps from about 0.35 m.
    step_length : float
        Distance between the feet at double support (m); a slow walker's
        step, which makes the FWS pose's 20-40 cm straddle.
    stance_fraction : float
        Fraction of a stride a foot is on the ground (walking: 0.6, so both
        feet are down 20 % of the time).
    leg_radius : float
        Radius (m) of each leg at sonar height; legs are 10-20 cm wide.
    hip_half_width : float
        Lateral distance (m) from the path to each leg's centre in stance.
    swing_half_width : float
        The same at mid-swing: the swinging leg passes close to the stance
        leg (legs together, TLT).
    pace_jitter : float
        Relative variation of the walking pace (and pause lengths), in
        [0, 1): people do not walk like clockwork, and a fixed pace would
        let the regular sweeps sample the gait at the same few phases.
        Per-walker phases come from the simulator's seed.  Source: ours.
        See docs/tuning.md#gaitconfig-pace_jitter.
    stance_ease_s : float
        Time (s) a stopping person takes to set the feet side by side, and
        to start walking again (a step takes about this long).
    corner_radius : float
        Paths turn on smooth arcs cut this far (m) from each waypoint, not
        on the spot (a turning foot would otherwise jump sideways).
    pause_s : float
        Standing time (s) at each waypoint of the path (feet side by side:
        the TLA pose, and the paper's static protocol of two scans of one
        posture).  A 4 s pause covers most of one sweep.
    """

    speed: float = 0.05
    step_length: float = 0.30
    stance_fraction: float = 0.6
    leg_radius: float = 0.06
    hip_half_width: float = 0.11
    swing_half_width: float = 0.062
    pace_jitter: float = 0.3
    stance_ease_s: float = 0.6
    corner_radius: float = 0.25
    pause_s: float = 4.0


@dataclass(frozen=True)
class RobotSimConfig:
    """The simulated robot.

    Attributes
    ----------
    radius : float
        Footprint radius (m) for collision detection (a small DD-WMR).
    substep_s : float
        Integration step (s) of ``move_robot``; collisions are checked at
        each.
    motion_error : float
        Standard deviation of the relative error of each move's speed and
        turn rate (drawn per move, independently) that the simulated drive
        makes (:class:`hll.platform.SimPlatform`).  The paper's robot has no
        wheel encoders, so on it the loop's pose is dead reckoning from the
        commands; with a positive value the simulated loop's is too, and
        only the experiments' figures see the true pose.  Source: ours;
        0 (the drive does what it is told, the true pose) so that every
        figure measured before stays; the paper gives no drive errors.
        See docs/tuning.md#robotsimconfig-motion_error.
    sonar_mount : (float, float)
        Where the sonar's axis (the servo's turning axis) stands on the
        simulated robot (m): ahead of its rotation centre (the midpoint of
        the wheels) and to the left.  The readings are taken from there;
        the pose, the footprint and the drive's arcs are the rotation
        centre's.  The loop is told its robot's mount by
        ``FollowConfig.sonar_mount``.  Source: ours; (0, 0), the sonar
        turning on the rotation centre, as every figure measured before.
        See docs/tuning.md#followconfig-sonar_mount.
    """

    radius: float = 0.12
    substep_s: float = 0.02
    motion_error: float = 0.0
    sonar_mount: Tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class SimConfig:
    """The sonar world simulator (``hll.sim``).

    Attributes
    ----------
    sonar : SonarSimConfig
        Range model.
    servo : ServoSimConfig
        Sweep geometry and timing.
    gait : GaitConfig
        Walking person defaults.
    robot : RobotSimConfig
        Robot footprint and kinematics.
    materials : tuple of MaterialConfig
        Material table, looked up by name.
    """

    sonar: SonarSimConfig = field(default_factory=SonarSimConfig)
    servo: ServoSimConfig = field(default_factory=ServoSimConfig)
    gait: GaitConfig = field(default_factory=GaitConfig)
    robot: RobotSimConfig = field(default_factory=RobotSimConfig)
    materials: Tuple[MaterialConfig, ...] = DEFAULT_MATERIALS

    def material(self, name: str) -> MaterialConfig:
        """The material called ``name``; ``KeyError`` naming the known ones."""
        for m in self.materials:
            if m.name == name:
                return m
        known = ", ".join(m.name for m in self.materials)
        raise KeyError(f"unknown material {name!r} (known: {known})")
