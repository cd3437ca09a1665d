"""SweepScanner: pigpio servo + sonar through the fake daemon (echoes from
the simulator's beam model at the servo's actual bearing), and gpiozero's
MockFactory for the servo pins."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from fake_pigpiod import NO_OBJECT, FakePigpiod
from gpiozero.pins.mock import MockFactory, MockPWMPin

from hll.config import ServoConfig, speed_of_sound
from hll.hardware import (
    GpiozeroServo,
    PigpioConnectionError,
    PigpioServo,
    PigpioSonar,
    Scanner,
    SweepScanner,
    _pigpio,
)
from hll.scan import Scan
from hll.sim.sonar import cone_ranges

LEGS = np.array([[0.45, 0.09, 0.06], [0.50, -0.08, 0.06]])  # (x, y, radius) m
ANGLES = [-30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0]


SERVO = ServoConfig()


def bearing_of_pulse(pw: int, cfg: ServoConfig = SERVO) -> float:
    """The bearing (°) a calibrated servo points at for pulse ``pw``."""
    f = (pw - cfg.min_pulse_us) / (cfg.max_pulse_us - cfg.min_pulse_us)
    return cfg.min_angle_deg + f * (cfg.max_angle_deg - cfg.min_angle_deg)


def pulse_of_bearing(a: float, cfg: ServoConfig = SERVO) -> float:
    """The pulse (µs) a calibration sends for bearing ``a``."""
    f = (a - cfg.min_angle_deg) / (cfg.max_angle_deg - cfg.min_angle_deg)
    return cfg.min_pulse_us + f * (cfg.max_pulse_us - cfg.min_pulse_us)


def simulated_echo(daemon: FakePigpiod):
    """The HC-SR04 echo for where the servo points now (the simulator's cone model)."""
    pw = daemon.servo_pulsewidth(18)
    if pw == 0:
        return NO_OBJECT
    r = cone_ranges([math.radians(bearing_of_pulse(pw))], LEGS)[0]
    return NO_OBJECT if np.isnan(r) else 2.0 * r / speed_of_sound(20.0) * 1e6


def pigpio_scanner(d: FakePigpiod, sleeps=None):
    pi = _pigpio.connect(d.host, d.port)
    servo = PigpioServo(pi=pi, sleep=(sleeps.append if sleeps is not None else time.sleep))
    # a generous echo timeout: these tests are about the sweep's plumbing;
    # under CI load a 40 ms watchdog once fired before the fake daemon's echo
    sonar = PigpioSonar(23, 24, pi=pi, timeout_s=0.2)
    sc = SweepScanner(servo, sonar, angles_deg=ANGLES)
    sc.finalizers.append(lambda: _pigpio.stop(pi))
    return sc


def test_sweep_through_daemon_matches_simulator(no_stray_threads):
    with FakePigpiod(simulated_echo) as d:
        with pigpio_scanner(d, sleeps=[]) as sc:
            assert isinstance(sc, Scanner)
            s1 = sc.scan()
            s2 = sc.scan()
            assert sc.last_order == tuple(ANGLES)  # one-way by default: up, fly back, up
        log = [pw for _, g, pw in d.servo_log if g == 18]
    expected = cone_ranges(np.radians(ANGLES), LEGS)
    for s in (s1, s2):
        assert isinstance(s, Scan)
        np.testing.assert_allclose(s.bearings, np.radians(ANGLES))  # sorted either way
        np.testing.assert_allclose(s.ranges, expected, atol=5e-4, equal_nan=True)
    assert np.isfinite(s1.ranges).sum() >= 3  # the legs are seen
    # pulses in visiting order: up, up again, then released
    pulses = [round(pulse_of_bearing(a)) for a in ANGLES]
    assert log == pulses + pulses + [0]
    assert s2.timestamp > s1.timestamp
    for s in (s1, s2):  # stamped at the first reading, as the simulator's sweeps
        assert s.timestamp == s.times.min()


def test_daemon_vanishes_mid_sweep(no_stray_threads):
    with FakePigpiod(simulated_echo) as d:
        sc = pigpio_scanner(d, sleeps=[])
        d.vanish_after_triggers = 3
        t = time.monotonic()
        with pytest.raises(PigpioConnectionError):
            sc.scan()
        assert time.monotonic() - t < 1.5
        sc.close()  # must not hang or raise on the dead connection
        sc.close()


class RecordingSonar:
    """A test double: records the servo's bearing at each read."""

    def __init__(self, servo, fail_at=None):
        self.servo, self.seen, self.closed, self.fail_at = servo, [], False, fail_at

    def read(self):
        if self.fail_at is not None and len(self.seen) == self.fail_at:
            raise RuntimeError("sensor unplugged")
        self.seen.append(self.servo.angle)
        return 0.3 + 0.001 * self.servo.angle

    def close(self):
        self.closed = True


@pytest.fixture
def factory():
    return MockFactory(pin_class=MockPWMPin)


def duty(angle_deg: float) -> float:
    """Duty on the servo pin for a bearing: pulse / 20 ms frame (default calibration)."""
    return pulse_of_bearing(angle_deg) / 20000


def test_mock_sweep_order_alternation_and_release(factory):
    sleeps = []
    servo = GpiozeroServo(pin_factory=factory, sleep=sleeps.append)
    sonar = RecordingSonar(servo)
    pin = factory.pin(18)
    with SweepScanner(servo, sonar, angles_deg=[30, -30, 0, 60], alternate=True) as sc:
        a = sc.scan()  # the bearings in any order in; sorted out
        b = sc.scan()
        c = sc.scan()
        assert pin.frequency == 50
    up, down = [-30.0, 0.0, 30.0, 60.0], [60.0, 30.0, 0.0, -30.0]
    assert sonar.seen == up + down + up
    states = [s.state for s in pin.states][1:]  # after the initial "off"
    moves = [duty(x) for x in up + down[1:] + up[1:]]  # no pulse change at the turn
    assert states[:-1] == pytest.approx(moves)
    assert states[-1] == 0 and pin.frequency is None  # released on close
    assert sonar.closed
    for s in (a, b, c):
        np.testing.assert_allclose(s.bearings, np.radians(up))
        np.testing.assert_allclose(s.ranges, [0.3 + 0.001 * x for x in up])
    # settle times: full span first (unknown start), then |step| / 60° * 0.1 s + 20 ms
    assert sleeps[0] == pytest.approx(180 / 60 * 0.1 + 0.02)
    assert sleeps[1] == pytest.approx(30 / 60 * 0.1 + 0.02)
    assert sleeps[4] == pytest.approx(0.02)  # 60 → 60 at the turn: no slew


def test_mock_sweeps_one_way_by_default(factory):
    sleeps = []
    servo = GpiozeroServo(pin_factory=factory, sleep=sleeps.append)
    sonar = RecordingSonar(servo)
    with SweepScanner(servo, sonar, angles_deg=[30, -30, 0, 60]) as sc:
        scans = [sc.scan(), sc.scan()]
    up = [-30.0, 0.0, 30.0, 60.0]
    assert sonar.seen == up + up
    # the fly-back: the second sweep's first move is the whole 90° span back
    assert sleeps[4] == pytest.approx(90 / 60 * 0.1 + 0.02)
    for s in scans:
        assert s.timestamp == s.times[0]  # the first reading's time
        np.testing.assert_allclose(s.bearings, np.radians(up))


def test_mock_servo_released_when_sweep_fails(factory):
    servo = GpiozeroServo(pin_factory=factory, sleep=lambda t: None)
    sonar = RecordingSonar(servo, fail_at=2)
    sc = SweepScanner(servo, sonar, angles_deg=ANGLES)
    with pytest.raises(RuntimeError, match="unplugged"):
        with sc:
            sc.scan()
    pin = factory.pin(18)
    assert pin.state == 0 and pin.frequency is None
    assert servo.closed and sonar.closed


def test_servo_calibration():
    from hll.hardware.servo import _Servo

    s = _Servo(ServoConfig(min_pulse_us=544, max_pulse_us=2400))
    assert s.pulse_width_us(-90) == 544 and s.pulse_width_us(90) == 2400
    assert s.pulse_width_us(0) == pytest.approx(1472)
    flipped = _Servo(
        ServoConfig(min_pulse_us=500, max_pulse_us=2500, min_angle_deg=90, max_angle_deg=-90)
    )  # mounted upside down
    assert flipped.pulse_width_us(90) == 500 and flipped.pulse_width_us(-45) == 2000
    with pytest.raises(ValueError, match="outside"):
        s.pulse_width_us(95)
    assert s.settle_time(0, 60) == pytest.approx(0.12)


def test_pigpio_servo_pulses_and_release(no_stray_threads):
    with FakePigpiod() as d:
        with PigpioServo(host=d.host, port=d.port, sleep=lambda t: None) as s:
            s.move_to(-90)
            s.move_to(45)
            assert d.servo_pulsewidth(18) == 1936  # 544 + (2400 - 544) * 135 / 180
        assert d.servo_pulsewidth(18) == 0
        assert [pw for _, _, pw in d.servo_log] == [544, 1936, 0]  # the safe default range
        s.close()


def test_open_scanner_from_config(tmp_path, no_stray_threads):
    from hll.config import PigpioConfig, RobotConfig, SweepConfig
    from hll.hardware import open_scanner

    with FakePigpiod(simulated_echo) as d:
        cfg = RobotConfig(
            pigpio=PigpioConfig(host=d.host, port=d.port),
            sweep=SweepConfig(start_deg=-30, stop_deg=30, step_deg=10),
        )
        with open_scanner(cfg, root=str(tmp_path)) as sc:  # not a Pi 5: pigpio sonar
            assert isinstance(sc.sonar, PigpioSonar) and isinstance(sc.servo, PigpioServo)
            assert sc.sonar.pi is sc.servo.pi  # one shared connection
            s = sc.scan()
        np.testing.assert_allclose(
            s.ranges, cone_ranges(np.radians(ANGLES), LEGS), atol=5e-4, equal_nan=True
        )
        assert d.servo_pulsewidth(18) == 0
        time.sleep(0.05)
        assert d.notification_count() == 0


def test_open_scanner_without_daemon_leaves_nothing(tmp_path, no_stray_threads):
    import socket

    from hll.config import PigpioConfig, RobotConfig
    from hll.hardware import open_scanner

    with socket.socket() as sk:
        sk.bind(("127.0.0.1", 0))
        port = sk.getsockname()[1]
    with pytest.raises(PigpioConnectionError, match=f"127.0.0.1:{port}"):
        open_scanner(
            RobotConfig(pigpio=PigpioConfig(host="127.0.0.1", port=port)), root=str(tmp_path)
        )
