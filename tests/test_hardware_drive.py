"""Drive on gpiozero's MockFactory: kinematics, limits, watchdog, every exit stops."""

from __future__ import annotations

import threading
import time

import pytest
from gpiozero.pins.mock import MockFactory, MockPWMPin

from hll.config import DriveConfig
from hll.hardware import Drive, HardwareError, make_robot

PINS = (5, 6, 13, 19)  # left fwd, left back, right fwd, right back


@pytest.fixture
def factory():
    f = MockFactory(pin_class=MockPWMPin)
    # held: a closed drive parks its pins low and out of the factory's table, where
    # factory.pin(n) would then make a fresh pin that reads 0 whatever happened
    f.held = {n: f.pin(n) for n in (5, 6, 7, 8, 12, 13, 16, 19)}
    return f


def states(factory, pins=PINS):
    return [float(factory.held[p].state) for p in pins]


def test_straight_and_turn_duties(factory):
    with Drive(pin_factory=factory) as d:
        assert d.command(0.2, 0.0) == pytest.approx((0.4, 0.4))  # 0.2 / 0.5 m/s
        assert states(factory) == pytest.approx([0.4, 0, 0.4, 0])
        # spin on the spot at 1 rad/s: wheels at ∓ 0.075 m/s
        assert d.command(0.0, 1.0) == pytest.approx((-0.15, 0.15))
        assert states(factory) == pytest.approx([0, 0.15, 0.15, 0])
        assert d.command(-0.1, 0.0) == pytest.approx((-0.2, -0.2))
        assert states(factory) == pytest.approx([0, 0.2, 0, 0.2])


def test_speed_limits_and_saturation(factory):
    cfg = DriveConfig(max_linear_m_s=0.3, max_angular_rad_s=1.5, max_wheel_speed_m_s=0.3)
    with Drive(cfg, pin_factory=factory) as d:
        assert d.limit(5.0, -9.0) == (0.3, -1.5)
        assert d.limit(float("nan"), float("nan")) == (0.0, 0.0)
        # 0.3 m/s with 1.5 rad/s: wheels 0.1875 / 0.4125 m/s → right saturates;
        # both scale so that the curvature (ratio) is kept
        dl, dr = d.command(1.0, 3.0)
        assert dr == pytest.approx(1.0)
        assert dl / dr == pytest.approx(0.1875 / 0.4125)
        assert max(states(factory)) <= 1.0


def test_watchdog_stops_motors(factory):
    cfg = DriveConfig(timeout_s=0.1)
    with Drive(cfg, pin_factory=factory) as d:
        d.command(0.2, 0.0)
        t = time.monotonic()
        while time.monotonic() - t < 0.06:  # commands keep it going
            d.command(0.2, 0.0)
            time.sleep(0.01)
        t = time.monotonic()  # before the last command: its deadline is at least t + 0.1
        d.command(0.2, 0.0)
        assert states(factory)[0] == pytest.approx(0.4) and d.watchdog_trips == 0
        while states(factory)[0] != 0 and time.monotonic() - t < 2.0:
            time.sleep(0.005)
        stopped_after = time.monotonic() - t
        assert states(factory) == [0, 0, 0, 0]
        # timeout 0.1 s, checked every 20 ms; the upper bound allows for a busy CI box
        assert 0.095 < stopped_after < 0.6
        assert d.watchdog_trips == 1
        d.command(0.1, 0.0)  # a new command drives again
        assert states(factory)[0] == pytest.approx(0.2)


def test_close_stops_and_is_idempotent(factory):
    d = Drive(pin_factory=factory)
    d.command(0.2, 0.5)
    d.close()
    assert states(factory) == [0, 0, 0, 0]
    d.close()
    with pytest.raises(RuntimeError, match="closed"):
        d.command(0.1, 0.0)
    assert not any(t.name == "hll-drive-watchdog" for t in threading.enumerate())


def test_exception_inside_with_stops_motors(factory):
    with pytest.raises(KeyError):
        with Drive(pin_factory=factory) as d:
            d.command(0.3, 0.0)
            assert states(factory)[0] > 0
            raise KeyError("an error in the robot loop")
    assert states(factory) == [0, 0, 0, 0]
    assert d.closed


def test_stop(factory):
    with Drive(pin_factory=factory) as d:
        d.command(0.3, 0.0)
        d.stop()
        assert states(factory) == [0, 0, 0, 0] and d.value == (0.0, 0.0)


def test_phase_enable_and_inversion(factory):
    cfg = DriveConfig(kind="phase-enable", left_pins=(5, 12), right_pins=(6, 13), invert_right=True)
    with Drive(cfg, pin_factory=factory) as d:
        d.command(0.1, 0.0)  # duty 0.2 forward on both wheels
        # left: phase low, enable 0.2; right (inverted wiring): phase high, enable 0.2
        assert states(factory, (5, 12, 6, 13)) == pytest.approx([0, 0.2, 1, 0.2])
    assert states(factory, (12, 13)) == [0, 0]


def test_enable_pins(factory):
    cfg = DriveConfig(enable_pins=(12, 16))
    with Drive(cfg, pin_factory=factory) as d:
        d.command(0.1, 0.0)
        assert states(factory, (12, 16)) == [1, 1]
        assert states(factory)[0] == pytest.approx(0.2)


def test_make_robot_cleans_up_on_failure(factory):
    from gpiozero import GPIOPinInUse, OutputDevice

    bad = DriveConfig(left_pins=(5, 6), right_pins=(7, 8))
    holder = OutputDevice(7, pin_factory=factory)  # the right motor's pin is taken
    with pytest.raises(HardwareError, match="used twice") as info:  # a pin library's error
        make_robot(bad, pin_factory=factory)
    assert isinstance(info.value.__cause__, GPIOPinInUse)
    OutputDevice(5, pin_factory=factory).close()  # the left motor's pins were freed
    holder.close()


# -- timed moves on the real clock with the real watchdog thread ---------------------------------

TIMEOUT = 0.15  # watchdog; run_for feeds it every 50 ms
MOVE = 0.45  # three watchdog timeouts


class Sampler:
    """Reads the left forward pin's duty every 2 ms in a thread: ``(t, duty)`` pairs."""

    def __init__(self, factory):
        self.pin = factory.held[PINS[0]]
        self.samples = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        while not self._stop.wait(0.002):
            self.samples.append((time.monotonic(), float(self.pin.state)))

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()

    def between(self, t0, t1):
        return [d for t, d in self.samples if t0 <= t <= t1]


def test_run_for_keeps_the_motors_on_for_the_whole_move(factory):
    with Drive(DriveConfig(timeout_s=TIMEOUT), pin_factory=factory) as d, Sampler(factory) as s:
        assert d.feed_period_s == pytest.approx(TIMEOUT / 3)
        t0 = time.monotonic()
        run = d.run_for(0.2, 0.0, MOVE)
        t1 = time.monotonic()
        assert states(factory) == [0, 0, 0, 0]  # stopped after the move
        time.sleep(0.02)
    during = s.between(t0 + 0.01, t1 - 0.01)
    assert len(during) > 50 and all(duty == pytest.approx(0.4) for duty in during)
    assert s.samples[-1][1] == 0
    assert d.watchdog_trips == 0 and not run.tripped
    assert MOVE <= run.seconds <= t1 - t0 and (run.v, run.omega) == pytest.approx((0.2, 0.0))


def test_run_for_stalled_feeding_still_trips(factory):
    """A thread blocked mid-move (here: its sleep) stops feeding; the watchdog stops the
    motors about timeout_s after the last feed, and the move does not restart them."""
    calls = []

    def blocked(dt):
        calls.append(dt)
        time.sleep(3 * TIMEOUT if len(calls) == 2 else dt)

    with Drive(DriveConfig(timeout_s=TIMEOUT), pin_factory=factory) as d, Sampler(factory) as s:
        t0 = time.monotonic()
        run = d.run_for(0.2, 0.0, 10 * MOVE, sleep=blocked)
        t1 = time.monotonic()
        time.sleep(0.05)
    assert d.watchdog_trips == 1 and run.tripped and len(calls) == 2  # ended at the stall
    fed = TIMEOUT / 3  # the last feed, after the first sleep
    assert fed + TIMEOUT <= run.seconds <= fed + TIMEOUT + 0.25  # not the 4.5 s asked
    assert s.between(t0 + 0.01, t0 + fed) and all(
        duty == pytest.approx(0.4) for duty in s.between(t0 + 0.01, t0 + fed)
    )
    late = s.between(t0 + run.seconds + 0.05, t1 + 0.05)
    assert late and all(duty == 0 for duty in late)  # stopped during the stall, and after


def test_run_for_stops_on_an_exception_and_records_the_time_run(factory):
    calls = []

    def interrupted(dt):
        calls.append(dt)
        if len(calls) == 3:
            assert states(factory)[0] == pytest.approx(0.4)  # running when the fault comes
            raise KeyboardInterrupt
        time.sleep(dt)

    with Drive(DriveConfig(timeout_s=TIMEOUT), pin_factory=factory) as d:
        t0 = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            d.run_for(0.2, 0.0, MOVE, sleep=interrupted)
        assert states(factory) == [0, 0, 0, 0]
        run = d.last_run
        assert run is not None and not run.tripped
        assert 2 * TIMEOUT / 3 <= run.seconds <= time.monotonic() - t0


def test_run_for_with_nothing_to_do(factory):
    with Drive(pin_factory=factory) as d:
        d.command(0.2, 0.0)
        for duration in (0.0, -1.0, float("nan")):
            assert d.run_for(0.2, 0.0, duration) is d.last_run
            assert d.last_run.seconds == 0.0 and states(factory) == [0, 0, 0, 0]


def test_motion_inverts_the_kinematics(factory):
    cfg = DriveConfig(max_linear_m_s=0.3, max_angular_rad_s=1.5, max_wheel_speed_m_s=0.3)
    with Drive(cfg, pin_factory=factory) as d:
        assert d.motion(*d.duties(0.2, 0.5)) == pytest.approx((0.2, 0.5))
        # beyond the limits: what the wheels are told, clipped and scaled
        v, w = d.motion(*d.duties(1.0, 3.0))
        assert w / v == pytest.approx(1.5 / 0.3) and v < 0.3


class _Scanner:
    def close(self):
        pass


def test_platform_pose_integrates_the_time_the_motors_ran(factory):
    from hll.platform import HardwarePlatform

    drive = Drive(DriveConfig(timeout_s=TIMEOUT), pin_factory=factory)
    with HardwarePlatform(_Scanner(), drive) as p:
        p.drive(0.2, 0.0, MOVE)
        ran = drive.last_run.seconds
        assert MOVE <= ran < MOVE + 0.2
        assert p.pose() == pytest.approx((0.2 * ran, 0.0, 0.0))
        # a stall: the watchdog stopped the wheels, the pose goes only as far as they did
        calls = []

        def blocked(dt):
            calls.append(dt)
            time.sleep(3 * TIMEOUT if len(calls) == 1 else dt)

        p._sleep = blocked
        x0 = p.pose()[0]
        p.drive(0.2, 0.0, MOVE)
        assert drive.last_run.tripped
        assert p.pose()[0] - x0 == pytest.approx(0.2 * drive.last_run.seconds)
        assert drive.last_run.seconds < 2 * TIMEOUT + 0.1  # not the 0.45 s asked

        # an exception mid-move: the pose still advances by the time until then
        def fail(dt):
            raise RuntimeError("sensor unplugged")

        p._sleep = fail
        x0 = p.pose()[0]
        with pytest.raises(RuntimeError):
            p.drive(0.2, 0.0, MOVE)
        assert 0 < p.pose()[0] - x0 == pytest.approx(0.2 * drive.last_run.seconds)
        assert drive.last_run.seconds < TIMEOUT and states(factory) == [0, 0, 0, 0]
        # beyond the drive's limits: the pose uses what the wheels were told (max_linear_m_s)
        p._sleep = time.sleep
        x0 = p.pose()[0]
        p.drive(1.0, 0.0, 0.1)
        top = DriveConfig().max_linear_m_s
        assert p.pose()[0] - x0 == pytest.approx(top * drive.last_run.seconds)


def test_close_leaves_the_motor_pins_driven_low(factory):
    """gpiozero's close makes outputs floating inputs; the drive drives them low again and
    keeps them so when gpiozero's exit handler closes the pin factory."""
    pins = [factory.held[p] for p in PINS]
    d = Drive(pin_factory=factory)
    d.command(0.2, 0.5)
    d.close()
    assert [p.function for p in pins] == ["output"] * 4 and [p.state for p in pins] == [0] * 4
    assert set(d.parked_pins) == set(pins)
    factory.close()  # what gpiozero's atexit handler does
    assert [p.function for p in pins] == ["output"] * 4 and [p.state for p in pins] == [0] * 4
    Drive(pin_factory=factory).close()  # the pins can be used again


def test_phase_enable_pins_are_parked_too(factory):
    cfg = DriveConfig(kind="phase-enable", left_pins=(5, 12), right_pins=(6, 13))
    pins = [factory.held[p] for p in (5, 12, 6, 13)]
    with Drive(cfg, pin_factory=factory) as d:
        d.command(0.1, 0.0)
    assert [p.function for p in pins] == ["output"] * 4 and [p.state for p in pins] == [0] * 4


def test_scan_times_and_the_platform_clock_are_monotonic(factory):
    """A Pi has no RTC and NTP steps the wall clock: scans are timed by time.monotonic."""
    from hll.hardware import GpiozeroServo, SweepScanner
    from hll.platform import HardwarePlatform

    class Sonar:
        def read(self):
            return 0.5

        def close(self):
            pass

    servo = GpiozeroServo(pin_factory=factory, sleep=lambda t: None)
    scanner = SweepScanner(servo, Sonar(), angles_deg=[-10.0, 0.0, 10.0])
    m0 = time.monotonic()
    scan = scanner.scan()
    m1 = time.monotonic()
    assert m0 <= scan.times.min() == scan.timestamp <= scan.times.max() <= m1
    with HardwarePlatform(scanner, Drive(pin_factory=factory)) as p:
        assert m1 <= p.now() <= time.monotonic()
    with HardwarePlatform(_Scanner(), Drive(pin_factory=factory)) as p:  # no clock of its own
        assert m1 <= p.now() <= time.monotonic()
