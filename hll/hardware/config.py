"""The robot's hardware configuration: pigpio daemon, sonar, servo, sweep, drive.

Frozen dataclasses, one per table of the robot's TOML file
(:func:`hll.hardware.load_robot_config`).  Pins are BCM GPIO numbers (what
pigpio, lgpio and gpiozero call GPIO n), not header pin numbers.  Validation
of each value lives here, so a bad value is refused however it arrives (TOML
file, code, ``dataclasses.replace``); the loader adds the file and key to the
message.

This module imports nothing but the standard library, so that ``hll.config``
re-exports it without loading any GPIO library.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, Optional, Tuple

__all__ = [
    "GPIO_MAX",
    "GPIO_MIN",
    "DriveConfig",
    "PigpioConfig",
    "RobotConfig",
    "ServoConfig",
    "SonarConfig",
    "SweepConfig",
    "speed_of_sound",
]

GPIO_MIN = 0
GPIO_MAX = 27
"""The BCM GPIOs on the 40-pin header of every Raspberry Pi since the B+."""


def _check_gpio(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{name}: a GPIO number must be an integer, got {value!r}")
    if not GPIO_MIN <= value <= GPIO_MAX:
        raise ValueError(
            f"{name}: GPIO {value} is outside {GPIO_MIN}-{GPIO_MAX} "
            "(BCM numbering of the 40-pin header, not physical pin numbers)"
        )


def _check_range(
    name: str, value: float, lo: float, hi: float, *, lo_open: bool = False, unit: str = ""
) -> None:
    """``lo <= value <= hi`` (``lo < value`` with ``lo_open``), finite; ValueError naming it."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if ok:
        ok = (value > lo if lo_open else value >= lo) and value <= hi
    if not ok:
        left = "(" if lo_open else "["
        u = f" {unit}" if unit else ""
        raise ValueError(f"{name}: must be in {left}{lo:g}, {hi:g}]{u}, got {value!r}")


def speed_of_sound(temperature_c: float) -> float:
    """Speed of sound in dry air (m/s) at ``temperature_c`` °C: 331.3 + 0.606·T."""
    return 331.3 + 0.606 * float(temperature_c)


@dataclass(frozen=True)
class PigpioConfig:
    """Where the pigpio daemon listens.

    Attributes
    ----------
    host : str or None
        Host of ``pigpiod``; None reads ``PIGPIO_ADDR`` (the pigpio client's
        own variable), else ``localhost``: the daemon runs on the robot.
    port : int or None
        Its TCP port; None reads ``PIGPIO_PORT``, else 8888 (pigpio's default).
    timeout_s : float
        Socket timeout (s) of the command connection, in (0, 30].  The pigpio
        client has none, so a daemon that stops answering would block a read
        forever; 2 s is far above any command's round trip (about 0.1 ms).
        Past 30 s a hung daemon would hold the robot (and its stop) that long.
    """

    host: Optional[str] = None
    port: Optional[int] = None
    timeout_s: float = 2.0

    def __post_init__(self) -> None:
        if self.port is not None and not 0 < self.port < 65536:
            raise ValueError(f"port: must be 1-65535, got {self.port!r}")
        _check_range("timeout_s", self.timeout_s, 0.0, 30.0, lo_open=True, unit="s")


@dataclass(frozen=True)
class SonarConfig:
    """The HC-SR04 ranger and how it is read.

    Attributes
    ----------
    trigger_gpio, echo_gpio : int
        BCM GPIOs of TRIG and ECHO (23 / 24, the pair most HC-SR04 wiring
        guides use).  ECHO is a 5 V output: it reaches the Pi through a
        divider (1 kΩ over 2 kΩ gives 3.3 V).
    temperature_c : float
        Air temperature (°C) for the speed of sound 331.3 + 0.606·T m/s;
        20 °C (343.4 m/s) is a room.  A 10 °C error is 1.8 % of range.
        In [-40, 85]: the industrial temperature range, past any the module
        works in.
    min_range_m, max_range_m : float
        Readings outside [min, max] are NaN.  The paper's usable span of the
        HC-SR04 is 2-80 cm (§VI-A); the module itself answers to about 4 m.
        ``min_range_m`` in [0, max_range_m), ``max_range_m`` in (min_range_m,
        5]: 5 m is past the 4 m any HC-SR04 answers to.
    timeout_s : float
        No echo edge for this long after the trigger (or an echo that stays
        high this long) gives NaN.  The HC-SR04 drops a missed echo after
        about 38 ms, so 40 ms waits out every genuine pulse.  In (0, 1] s and
        at least the round trip of ``max_range_m`` (else no reading that far
        could ever arrive); past 1 s a 91-bearing sweep with no echoes
        would take over a minute and a half.
    cycle_s : float
        Least time between two triggers: 60 ms, the datasheet's measurement
        cycle, so that the previous ping's echoes have died away.  In [0, 1] s,
        for the sweep-time reason of ``timeout_s``.  Shorter cycles swept
        faster but followed worse in the simulator, which models the late
        echoes (docs/tuning.md#servosimconfig-ping_cycle_s).
    samples : int
        Pings per reading; the reading is the median of those with an echo
        (NaN when none has one).  1 keeps a 91-bearing sweep at 5.5 s; 3
        rejects single ghost echoes at three times the sweep time.  In
        [1, 15]: 15 pings make a 91-bearing sweep last 82 s, past any use.
    trigger_us : int
        Trigger pulse width (µs); the datasheet asks for at least 10.
    backend : str
        ``"auto"`` (lgpio on a Raspberry Pi 5, which pigpio does not support;
        pigpio elsewhere), ``"pigpio"`` or ``"lgpio"``.
    """

    trigger_gpio: int = 23
    echo_gpio: int = 24
    temperature_c: float = 20.0
    min_range_m: float = 0.02
    max_range_m: float = 0.80
    timeout_s: float = 0.04
    cycle_s: float = 0.06
    samples: int = 1
    trigger_us: int = 10
    backend: str = "auto"

    def __post_init__(self) -> None:
        _check_gpio("trigger_gpio", self.trigger_gpio)
        _check_gpio("echo_gpio", self.echo_gpio)
        if self.trigger_gpio == self.echo_gpio:
            raise ValueError(f"echo_gpio: the same GPIO as trigger_gpio ({self.echo_gpio})")
        if not -40.0 <= self.temperature_c <= 85.0:  # also refuses NaN
            raise ValueError(f"temperature_c: {self.temperature_c!r} is outside -40..85 °C")
        _check_range("min_range_m", self.min_range_m, 0.0, 5.0, unit="m")
        _check_range("max_range_m", self.max_range_m, 0.0, 5.0, lo_open=True, unit="m")
        if not self.max_range_m > self.min_range_m:
            raise ValueError(
                f"max_range_m: must exceed min_range_m ({self.min_range_m}), "
                f"got {self.max_range_m!r}"
            )
        _check_range("timeout_s", self.timeout_s, 0.0, 1.0, lo_open=True, unit="s")
        round_trip = 2.0 * self.max_range_m / speed_of_sound(self.temperature_c)
        if self.timeout_s < round_trip:
            raise ValueError(
                f"timeout_s: {self.timeout_s!r} s is shorter than the echo of max_range_m "
                f"({self.max_range_m} m: {round_trip * 1e3:.1f} ms)"
            )
        _check_range("cycle_s", self.cycle_s, 0.0, 1.0, unit="s")
        if not 1 <= self.samples <= 15:
            raise ValueError(f"samples: must be in [1, 15], got {self.samples!r}")
        if not 1 <= self.trigger_us <= 100:
            raise ValueError(f"trigger_us: pigpio accepts 1-100 µs, got {self.trigger_us!r}")
        if self.backend not in ("auto", "pigpio", "lgpio"):
            raise ValueError(f"backend: one of 'auto', 'pigpio', 'lgpio', got {self.backend!r}")


@dataclass(frozen=True)
class ServoConfig:
    """The SG90 servo that turns the sonar, and its calibration.

    The pulse width is linear in the bearing: ``min_pulse_us`` points the
    sonar at ``min_angle_deg`` and ``max_pulse_us`` at ``max_angle_deg``
    (robot frame, counter-clockwise positive).  A servo mounted the other way
    up swaps the two angles.  ``hll calibrate servo`` finds all four on the
    robot and prints them as TOML.

    Attributes
    ----------
    gpio : int
        BCM GPIO of the signal wire (18: free of the sonar and motor pins).
    min_pulse_us, max_pulse_us : int
        End pulses (µs), the most the servo is ever sent.  The defaults,
        544 / 2400, are a safe range for an uncalibrated servo: the end points
        of the Arduino Servo library, which nearly every hobby servo travels
        without reaching its end stop.  The SG90's nominal 500 / 2500 (the
        widest pigpio and lgpio accept) drives many clones into their stops,
        where the motor stalls, heats and strips its gears.  Until calibrated,
        bearings are approximate: a servo with the datasheet's 500-2500 µs
        for 180° points at -86°, -2.5° and +81° when told -90°, 0° and 90°.
    min_angle_deg, max_angle_deg : float
        Bearings (°) the two end pulses point at.  -90 / 90: the servo's
        low end points right, the sonar sweeps counter-clockwise with the
        pulse.  Each in [-180, 180] (a bearing), and they differ: no hobby
        servo turns more than a full turn.
    seconds_per_60deg : float
        Slew time; the SG90 datasheet gives 0.1 s / 60° at 4.8 V.  In
        [0, 2] s: the slowest hobby servos take about 1 s.
    settle_margin_s : float
        Added to every move's slew time, for the horn's overshoot and the
        sensor's vibration to die down (20 ms: one servo frame).  In [0, 1] s:
        more is a pause per reading longer than the ping itself by far.
    frame_us : int
        Servo frame (µs): 20 000 µs is 50 Hz (gpiozero and lgpio backends;
        pigpio fixes 50 Hz).  Longer than ``max_pulse_us`` and at most
        50 000 (20 Hz): below that rate an analogue servo relaxes between
        pulses.
    backend : str
        ``"pigpio"`` (DMA-timed servo pulses, jitter-free), ``"lgpio"``
        (lgpio's ``tx_servo``, 1 µs steps: the Pi 5 driver), ``"gpiozero"``
        (gpiozero's ``Servo`` on its default pin factory; on lgpio that rounds
        pulses to 200 µs, so not on a Pi 5), or ``"auto"``: lgpio on a
        Raspberry Pi 5, which has no pigpio, pigpio elsewhere.
    """

    gpio: int = 18
    min_pulse_us: int = 544
    max_pulse_us: int = 2400
    min_angle_deg: float = -90.0
    max_angle_deg: float = 90.0
    seconds_per_60deg: float = 0.1
    settle_margin_s: float = 0.02
    frame_us: int = 20000
    backend: str = "auto"

    def __post_init__(self) -> None:
        _check_gpio("gpio", self.gpio)
        for name in ("min_pulse_us", "max_pulse_us"):
            v = getattr(self, name)
            if not 500 <= v <= 2500:
                raise ValueError(f"{name}: servo pulses are 500-2500 µs, got {v!r}")
        if not self.min_pulse_us < self.max_pulse_us:
            raise ValueError(
                f"max_pulse_us: must exceed min_pulse_us ({self.min_pulse_us}), "
                f"got {self.max_pulse_us!r}"
            )
        _check_range("min_angle_deg", self.min_angle_deg, -180.0, 180.0, unit="°")
        _check_range("max_angle_deg", self.max_angle_deg, -180.0, 180.0, unit="°")
        if self.min_angle_deg == self.max_angle_deg:
            raise ValueError("max_angle_deg: must differ from min_angle_deg")
        _check_range("seconds_per_60deg", self.seconds_per_60deg, 0.0, 2.0, unit="s")
        _check_range("settle_margin_s", self.settle_margin_s, 0.0, 1.0, unit="s")
        if not self.max_pulse_us < self.frame_us <= 50000:
            raise ValueError(
                f"frame_us: must exceed max_pulse_us ({self.max_pulse_us}) and be at most "
                f"50000 (20 Hz), got {self.frame_us!r}"
            )
        if self.backend not in ("auto", "pigpio", "lgpio", "gpiozero"):
            raise ValueError(
                f"backend: one of 'auto', 'pigpio', 'lgpio', 'gpiozero', got {self.backend!r}"
            )


@dataclass(frozen=True)
class SweepConfig:
    """The bearings of one sonar sweep.

    Attributes
    ----------
    start_deg, stop_deg, step_deg : float
        Bearings ``start, start + step, ..., stop`` (°, robot frame): the
        paper's 180° span; 3° steps (61 readings) match the simulator's
        default sweep, and at the 60 ms sonar cycle take about 3.7 s.
        ``start_deg`` and ``stop_deg`` in [-180, 180] (bearings; the servo
        turns at most half a turn either way), ``start_deg < stop_deg``.
        ``step_deg`` in [0.5, 90]: the SG90's dead band is about 5 µs, 0.5°,
        so a finer step does not move it (and 0.5° over 360° is 721
        readings, bounding a sweep's length).
    alternate : bool
        Sweep back and forth (each sweep starts where the last ended), so
        the servo never slews 180° between sweeps.  The returned scans are
        sorted by bearing either way.  Off by default: every sweep runs
        ``start_deg`` → ``stop_deg`` and the servo flies back between them
        (0.3 s for 180° on an SG90), as the simulator's default sweep
        (``ServoSimConfig.alternate``), on which the loop was measured:
        with back-and-forth sweeps the simulated loop kept the person in
        97 of 200 Table III runs against 144 (docs/tuning.md#sweep-direction).
    """

    start_deg: float = -90.0
    stop_deg: float = 90.0
    step_deg: float = 3.0
    alternate: bool = False

    def __post_init__(self) -> None:
        _check_range("start_deg", self.start_deg, -180.0, 180.0, unit="°")
        _check_range("stop_deg", self.stop_deg, -180.0, 180.0, unit="°")
        _check_range("step_deg", self.step_deg, 0.5, 90.0, unit="°")
        if not self.stop_deg > self.start_deg:
            raise ValueError(
                f"stop_deg: must exceed start_deg ({self.start_deg}), got {self.stop_deg!r}"
            )

    def angles_deg(self) -> Tuple[float, ...]:
        """The sweep's bearings (°), increasing."""
        n = int(math.floor((self.stop_deg - self.start_deg) / self.step_deg + 1e-9)) + 1
        return tuple(self.start_deg + i * self.step_deg for i in range(n))


@dataclass(frozen=True)
class DriveConfig:
    """Two-motor differential drive through gpiozero.

    Attributes
    ----------
    kind : str
        ``"motor"``: each motor on two PWM pins, forward and backward
        (L298N, L9110S, TB6612 with PWM on IN1/IN2; gpiozero ``Motor``).
        ``"phase-enable"``: a direction pin and a PWM pin (DRV8835, the
        Pololu and Cytron HATs; gpiozero ``PhaseEnableMotor``).
    left_pins, right_pins : tuple of int
        ``(forward, backward)`` for ``"motor"``, ``(phase, enable)`` for
        ``"phase-enable"``.  Defaults: 5/6 and 13/19, free of the sonar,
        servo and I2C/SPI/UART pins.
    enable_pins : tuple of int
        ``"motor"`` only: optional (left, right) enable pins driven high
        (an L298N with its ENA/ENB jumpers removed); empty for none.
    invert_left, invert_right : bool
        Reverse a motor wired the other way round.
    wheel_base_m : float
        Distance between the wheels' contact points (m); 0.15 m is a
        typical small two-wheel chassis.  Measure yours.  In (0, 2] m: a
        robot that this software can follow with fits in that.
    footprint_radius_m : float
        Radius (m) of the smallest circle round the rotation centre (the
        midpoint between the wheels) that holds the whole robot: the follow
        loop's obstacle avoidance (``FollowConfig.robot_radius``,
        :mod:`hll.avoid`) keeps it 5 cm from what the sonar saw.  0.12 m is
        the simulated robot's.  Measure yours (a chassis corner counts).
        In (0, 1] m.
    sonar_x_m, sonar_y_m : float
        Where the servo's turning axis (the sonar's) stands (m): ahead of
        the rotation centre and to its left
        (``FollowConfig.sonar_mount``).  The scans are taken from there and
        the moves turn about the rotation centre; a sonar 8 cm ahead of the
        wheels that the loop takes for one on them places every reading
        8 cm short along the heading, and a standing person seems to move
        as the robot turns.  0: on the rotation centre,
        as the simulated robot's.  Measure yours.  In [-0.5, 0.5] m.
    max_wheel_speed_m_s : float
        Wheel speed at full duty (m/s): a 6 V TT gear motor (about 200 rpm
        loaded) on a 65 mm wheel is about 0.6 m/s; 0.5 m/s is safe to start
        from.  Measure by driving a metre at a fixed duty.  In (0, 5] m/s.
    max_linear_m_s : float
        Forward speed limit (m/s): 0.35, a slow walk, since the sonar sees
        only 80 cm ahead; the follower's own limit
        (``FollowConfig.max_v``), so that the robot drives the moves the
        simulated loop was measured with (a 0.3 m/s cap kept the person in
        141 of 200 Table III runs against 144, docs/tuning.md).  In (0, 2]
        m/s: a brisk walk; faster than that a robot outruns its own sensor
        between two sweeps.
    max_angular_rad_s : float
        Turn-rate limit (rad/s).  In (0, 10] rad/s (about 1.6 turns a second).
    timeout_s : float
        Command watchdog: no ``command`` for this long stops the motors.
        0 disables it (not recommended).  In [0, 10] s: longer, and a robot
        whose program hung drives blind for longer than it takes to cross a
        room.
    """

    kind: str = "motor"
    left_pins: Tuple[int, ...] = (5, 6)
    right_pins: Tuple[int, ...] = (13, 19)
    enable_pins: Tuple[int, ...] = ()
    invert_left: bool = False
    invert_right: bool = False
    wheel_base_m: float = 0.15
    footprint_radius_m: float = 0.12
    sonar_x_m: float = 0.0
    sonar_y_m: float = 0.0
    max_wheel_speed_m_s: float = 0.5
    max_linear_m_s: float = 0.35
    max_angular_rad_s: float = 1.5
    timeout_s: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in ("motor", "phase-enable"):
            raise ValueError(f"kind: one of 'motor', 'phase-enable', got {self.kind!r}")
        object.__setattr__(self, "left_pins", tuple(self.left_pins))
        object.__setattr__(self, "right_pins", tuple(self.right_pins))
        object.__setattr__(self, "enable_pins", tuple(self.enable_pins))
        for name in ("left_pins", "right_pins"):
            pins = getattr(self, name)
            if len(pins) != 2:
                raise ValueError(f"{name}: two GPIOs, got {list(pins)!r}")
            for i, p in enumerate(pins):
                _check_gpio(f"{name}[{i}]", p)
        if self.enable_pins:
            if self.kind != "motor":
                raise ValueError("enable_pins: only for kind = 'motor'")
            if len(self.enable_pins) != 2:
                raise ValueError(f"enable_pins: two GPIOs or none, got {list(self.enable_pins)!r}")
            for i, p in enumerate(self.enable_pins):
                _check_gpio(f"enable_pins[{i}]", p)
        for name, hi, unit in (
            ("wheel_base_m", 2.0, "m"),
            ("footprint_radius_m", 1.0, "m"),
            ("max_wheel_speed_m_s", 5.0, "m/s"),
            ("max_linear_m_s", 2.0, "m/s"),
            ("max_angular_rad_s", 10.0, "rad/s"),
        ):
            _check_range(name, getattr(self, name), 0.0, hi, lo_open=True, unit=unit)
        for name in ("sonar_x_m", "sonar_y_m"):
            _check_range(name, getattr(self, name), -0.5, 0.5, unit="m")
        _check_range("timeout_s", self.timeout_s, 0.0, 10.0, unit="s")

    def pins(self) -> Dict[str, int]:
        """Every GPIO the drive uses, by config key (``"left_pins[0]"``: 5, ...)."""
        out: Dict[str, int] = {}
        for name in ("left_pins", "right_pins", "enable_pins"):
            for i, p in enumerate(getattr(self, name)):
                out[f"{name}[{i}]"] = p
        return out


@dataclass(frozen=True)
class RobotConfig:
    """The robot: pigpio daemon, sonar, servo, sweep and drive.

    Read from TOML by ``hll.hardware.load_robot_config``: one table per
    field (``[sonar]``, ``[servo]``, ...), one key per attribute.  No GPIO
    may serve two purposes.
    """

    pigpio: PigpioConfig = field(default_factory=PigpioConfig)
    sonar: SonarConfig = field(default_factory=SonarConfig)
    servo: ServoConfig = field(default_factory=ServoConfig)
    sweep: SweepConfig = field(default_factory=SweepConfig)
    drive: DriveConfig = field(default_factory=DriveConfig)

    def __post_init__(self) -> None:
        seen: Dict[int, str] = {}
        for key, gpio in self.pins().items():
            if gpio in seen:
                raise ValueError(f"{key}: GPIO {gpio} is already used by {seen[gpio]}")
            seen[gpio] = key

    def pins(self) -> Dict[str, int]:
        """Every GPIO in use, by dotted key (``"sonar.echo_gpio"``: 24, ...)."""
        out = {
            "sonar.trigger_gpio": self.sonar.trigger_gpio,
            "sonar.echo_gpio": self.sonar.echo_gpio,
            "servo.gpio": self.servo.gpio,
        }
        out.update({f"drive.{k}": v for k, v in self.drive.pins().items()})
        return out
