"""The robot loop: it follows, records and replays, and every exit path stops the motors.

Motors and servo are gpiozero devices on ``MockFactory`` pins; the sonar is
a test double that answers from the HC-SR04 cone model at the servo's
actual bearing, over a leg pair walking away from the robot.

The safety tests raise each fault while the motors run and read the pins'
duty before the fault, when the platform's close begins, and after.
"""

from __future__ import annotations

import io
import os
import signal
import time
from dataclasses import replace

import numpy as np
import pytest
from gpiozero.pins.mock import MockFactory, MockPWMPin

from hll.config import DEFAULT
from hll.hardware import Drive, GpiozeroServo, HardwareError, SweepScanner
from hll.loop import run_loop, summarize
from hll.platform import HardwarePlatform
from hll.sim import cone_ranges

MOTOR_PINS = (5, 6, 13, 19)
SERVO_PIN = 18
ANGLES = list(range(-90, 91, 2))


class FakeClock:
    """Time that passes only when the robot pings (60 ms a reading) or drives."""

    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t

    def sleep(self, dt):
        self.t += dt


class WalkingLegsSonar:
    """Echoes from two legs 40–55 cm ahead that drift with every reading; hooks for failures."""

    def __init__(self, servo, *, on_read=None, legs=True, clock=None):
        self.servo, self.n, self.on_read, self.legs, self.closed = servo, 0, on_read, legs, False
        self.clock = clock

    def read(self):
        self.n += 1
        if self.clock is not None:
            self.clock.t += 0.06  # the HC-SR04's ping cycle
        if self.on_read is not None:
            self.on_read(self.n)
        if not self.legs:
            return float("nan")
        drift = 0.0004 * self.n  # the person walks slowly away
        circles = [(0.42 + drift, 0.09, 0.06), (0.47 + drift, -0.07, 0.06)]
        return float(cone_ranges([np.radians(self.servo.angle)], circles)[0])

    def close(self):
        self.closed = True


@pytest.fixture
def factory():
    f = MockFactory(pin_class=MockPWMPin)
    # held here: on close the drive parks these pins low and out of the factory's table
    f.motor_pins = [f.pin(p) for p in MOTOR_PINS]
    return f


def make_platform(factory, on_sleep=None, **sonar_kw):
    clock = FakeClock()  # one time base for scans and drive, independent of machine speed
    servo = GpiozeroServo(pin_factory=factory, sleep=lambda t: None)
    sonar = WalkingLegsSonar(servo, clock=clock, **sonar_kw)
    scanner = SweepScanner(servo, sonar, angles_deg=ANGLES, clock=clock)
    drive = Drive(pin_factory=factory)
    seen = []

    def sleep(t):  # the drive phase: record what the motor pins do meanwhile
        seen.append(motors(factory))
        if on_sleep is not None:
            on_sleep(len(seen))
        clock.sleep(t)

    return HardwarePlatform(scanner, drive, sleep=sleep, clock=clock), sonar, seen


def motors(factory):
    return [float(p.state) for p in factory.motor_pins]


def parked(factory):
    """The motor pins are outputs driven low (not gpiozero's floating inputs)."""
    return all(p.function == "output" and p.state == 0 for p in factory.motor_pins)


def servo_released(factory):
    pin = factory.pin(SERVO_PIN)
    return pin.state == 0 and pin.frequency is None


#: The paper's sweep: the whole span every cycle (the fake legs drift per reading, and
#: a shorter tracked sweep would leave them under SCE's rd_th)
FULL_SWEEP = replace(DEFAULT, follow=replace(DEFAULT.follow, track_sector=None))


def test_loop_follows_then_stops_and_releases(factory):
    platform, sonar, seen = make_platform(factory)
    res = run_loop(platform, cycles=3, method="newton", config=FULL_SWEEP, log=lambda s: None)
    assert res.reason == "cycles" and len(res.cycles) == 3
    assert all(c.status == "ok" for c in res.cycles)
    assert any(any(v > 0 for v in s) for s in seen)  # it did drive towards the legs
    assert motors(factory) == [0, 0, 0, 0] and servo_released(factory) and sonar.closed
    s = summarize(res)
    assert s["ok_cycles"] == 3 and s["path_length_m"] > 0


def test_tracked_sweeps_visit_only_the_sector(factory):
    """Once the legs are tracked, the servo sweeps ±track_sector around them."""
    platform, _, _ = make_platform(factory)
    orders = []
    scan = platform.scanner.scan

    def spy(sector=None):
        out = scan(sector)
        orders.append(platform.scanner.last_order)
        return out

    platform.scanner.scan = spy
    res = run_loop(platform, cycles=2, method="newton", log=lambda s: None)
    assert res.cycles[0].status == "ok"
    half = DEFAULT.follow.track_sector
    assert len(orders[0]) == len(ANGLES) and len(orders[1]) == len(ANGLES)  # not yet tracked
    for order in orders[2:]:
        assert max(order) - min(order) <= 2 * half and len(order) < len(ANGLES)
        assert min(order) <= 0 <= max(order)  # the legs are ahead


FAULTS = ["exception", "lost sensor", "ctrl-c", "sigterm", "sighup"]


@pytest.fixture(autouse=True)
def sighup_guard():
    """SIGHUP's default action would end the test run as it ends the robot's program;
    this handler (which motors_safe must replace, then restore) makes that a failure."""
    old = signal.signal(signal.SIGHUP, lambda signum, frame: None)
    yield
    signal.signal(signal.SIGHUP, old)


def fault(kind):
    """Raise ``kind`` here, as the robot would meet it."""
    if kind == "exception":
        raise RuntimeError("a bug in the loop")
    if kind == "lost sensor":
        raise HardwareError("lost the pigpio daemon at localhost:8888")
    if kind == "ctrl-c":
        raise KeyboardInterrupt
    os.kill(os.getpid(), {"sigterm": signal.SIGTERM, "sighup": signal.SIGHUP}[kind])
    time.sleep(1)  # the handler raises in here (PEP 475)
    raise AssertionError(f"{kind} was not turned into an exception")


def run_with_fault(platform, kind):
    """Run the loop; check how it ended for ``kind``."""
    expect = {"exception": RuntimeError, "lost sensor": HardwareError}.get(kind)
    if expect is not None:
        with pytest.raises(expect):
            run_loop(platform, cycles=5, method="newton", log=lambda s: None)
        return
    res = run_loop(platform, cycles=5, method="newton", log=lambda s: None)
    assert res.reason == ("interrupted" if kind == "ctrl-c" else "terminated")


def spy_close(platform, factory):
    """Record the motors' duties when the platform's close begins."""
    at_close = []
    real_close = platform.close

    def close():
        at_close.append(motors(factory))
        real_close()

    platform.close = close
    return at_close


def check_stopped(factory, before, at_close, handlers):
    assert before and max(before[0]) > 0  # the motors ran when the fault came
    assert at_close == [[0, 0, 0, 0]]  # stopped first, before anything is closed
    assert motors(factory) == [0, 0, 0, 0] and parked(factory) and servo_released(factory)
    assert {s: signal.getsignal(s) for s in handlers} == handlers


def handlers():
    return {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}


@pytest.mark.parametrize("kind", [k for k in FAULTS if k != "lost sensor"])
def test_a_fault_inside_a_move_stops_the_motors(factory, kind):
    """The fault comes from the wait inside the first move, the wheels turning."""
    before, old = [], handlers()

    def on_sleep(n):
        if n == 3:
            before.append(motors(factory))
            fault(kind)

    platform, _, seen = make_platform(factory, on_sleep=on_sleep)
    at_close = spy_close(platform, factory)
    run_with_fault(platform, kind)
    check_stopped(factory, before, at_close, old)


@pytest.mark.parametrize("kind", FAULTS)
def test_a_fault_while_the_motors_run_during_a_sweep_stops_them(factory, kind):
    """The motors still run when the fault comes from the sonar, and nothing in the drive
    stops them: ``motors_safe`` must (a drive whose own stop was cut short, or the first
    moments of a move that overlaps the sweep)."""
    before, old = [], handlers()
    platform, sonar, seen = make_platform(factory)

    def on_read(n):
        if n == 200:  # cycle 2's first sweep, after a move
            platform.driver.command(0.2, 0.0)
            before.append(motors(factory))
            fault(kind)

    sonar.on_read = on_read
    at_close = spy_close(platform, factory)
    run_with_fault(platform, kind)
    assert any(max(s) > 0 for s in seen)  # it had moved before
    check_stopped(factory, before, at_close, old)


def test_a_second_ctrl_c_in_the_drives_own_stop(factory):
    """Ctrl-C in a move, then again as the drive stops itself: its stop never runs, and
    the motors keep turning until ``motors_safe`` stops them."""
    before, old = [], handlers()

    def on_sleep(n):
        if n == 3:
            before.append(motors(factory))
            raise KeyboardInterrupt

    platform, _, _ = make_platform(factory, on_sleep=on_sleep)
    real_stop, platform_stop_calls = platform.driver.stop, []

    def stop():
        platform_stop_calls.append(motors(factory))
        if len(platform_stop_calls) == 1:
            raise KeyboardInterrupt  # the second Ctrl-C, as the drive's finally begins
        real_stop()

    platform.driver.stop = stop
    at_close = spy_close(platform, factory)
    res = run_loop(platform, cycles=5, method="newton", log=lambda s: None)
    assert res.reason == "interrupted"
    assert max(platform_stop_calls[1]) > 0  # still running when motors_safe stopped them
    check_stopped(factory, before, at_close, old)


def test_second_ctrl_c_during_shutdown_still_stops(factory):
    platform, _, _ = make_platform(factory)
    stops = []
    real_stop = platform.driver.stop

    def stop_then_interrupt():
        real_stop()
        stops.append(1)
        if len(stops) == 1:
            os.kill(os.getpid(), signal.SIGINT)  # the user hits Ctrl-C again while we stop

    platform.driver.stop = stop_then_interrupt

    def interrupt(n):
        if n == 100:
            raise KeyboardInterrupt

    platform.scanner.sonar.on_read = interrupt
    res = run_loop(platform, cycles=5, method="newton", log=lambda s: None)
    assert res.reason == "interrupted" and len(stops) >= 2
    assert motors(factory) == [0, 0, 0, 0] and servo_released(factory)


def test_lost_legs_stop_the_robot(factory):
    platform, _, seen = make_platform(factory, legs=False)
    res = run_loop(platform, cycles=10, method="newton", log=lambda s: None)
    assert res.reason == "lost" and len(res.cycles) == 3
    assert all(c.status == "no_legs_reference" for c in res.cycles)
    assert all(s == [0, 0, 0, 0] for s in seen)  # never drove without a target
    assert motors(factory) == [0, 0, 0, 0] and servo_released(factory)


def test_record_and_replay(factory, tmp_path):
    from hll.run import replay

    platform, _, _ = make_platform(factory)
    run_loop(platform, cycles=2, method="dnlgsa", seed=4, record=str(tmp_path), log=lambda s: None)
    lines = (tmp_path / "cycles.jsonl").read_text().splitlines()
    assert len(lines) == 2 and len(list((tmp_path / "scans").iterdir())) == 4
    out = []
    assert replay(str(tmp_path), log=out.append) == 0
    assert "largest difference from the recording: 0.00e+00" in out[-1]


def test_replay_of_a_broken_recording(tmp_path, capsys):
    from hll.run import replay

    (tmp_path / "meta.json").write_text("{not json")
    assert replay(str(tmp_path)) == 2
    assert "not a recording" in capsys.readouterr().err


def test_map_plot_writes_a_png(factory, tmp_path):
    from hll.mapplot import plot_run

    platform, _, _ = make_platform(factory)
    res = run_loop(platform, cycles=2, method="newton", log=lambda s: None)
    out = tmp_path / "map.png"
    plot_run(res, str(out), platform=platform)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_python_m_hll_run_on_the_simulator(tmp_path, capsys):
    from hll.run import main

    code = main(
        [
            "--sim",
            "--env",
            "room",
            "--cycles",
            "2",
            "--method",
            "newton",
            "--plot",
            str(tmp_path / "m.png"),
            "--json",
            str(tmp_path / "s.json"),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0 and out.splitlines()[0].startswith("hll.run: simulator")
    assert "summary" in out and (tmp_path / "m.png").exists()
    import json

    assert json.loads((tmp_path / "s.json").read_text())["cycles"] >= 1


def test_run_rejects_a_bad_servo_step(capsys):
    from hll.run import main

    assert main(["--sim", "--step-deg", "0", "--cycles", "1"]) == 2
    assert "step_deg must be > 0" in capsys.readouterr().err


@pytest.mark.parametrize("bad", ["0", "-5", "2000"])
def test_run_rejects_a_bad_ping_cycle(capsys, bad):
    from hll.run import main

    assert main(["--sim", "--ping-ms", bad, "--cycles", "1"]) == 2
    err = capsys.readouterr().err
    assert "--ping-ms" in err and "ping cycle must be in (0, 1] s" in err


def test_the_ping_cycle_reaches_the_simulator_and_the_paper_loop():
    from hll.config import DEFAULT, paper_loop, with_sweep
    from hll.sim import Simulator

    cfg = with_sweep(DEFAULT, ping_s=0.04)
    assert cfg.sim.servo.ping_cycle_s == 0.04 and paper_loop(cfg).sim.servo.ping_cycle_s == 0.04
    # in the room every reading has an echo within 4 m: the 40 ms cycle binds
    # wherever that echo is nearer than (40 - 25) ms * c / 2 = 2.6 m
    fast = Simulator("room", seed=1, config=cfg).sweep()
    slow = Simulator("room", seed=1, config=DEFAULT).sweep()
    assert np.min(np.diff(fast.times)) == pytest.approx(0.04)
    assert np.min(np.diff(slow.times)) == pytest.approx(0.06)
    assert fast.truth["duration"] < 0.8 * slow.truth["duration"]


@pytest.mark.parametrize("bad", ["0", "95", "-10"])
def test_run_rejects_a_bad_sweep_sector(capsys, bad):
    from hll.run import main

    assert main(["--sim", "--sector-deg", bad, "--cycles", "1"]) == 2
    assert "half_deg must be in (0, 90]" in capsys.readouterr().err


def test_sweep_sector_narrows_the_simulated_sweep():
    """±60° at 3°: 41 bearings inside the sector, and 2/3 of the 180° sweep's time."""
    from hll.config import DEFAULT, with_sweep
    from hll.sim import Simulator

    wide = Simulator("corridor", seed=1).sweep()
    narrow = Simulator("corridor", seed=1, config=with_sweep(DEFAULT, half_deg=60)).sweep()
    assert len(narrow) == 41 and np.degrees(np.abs(narrow.bearings)).max() <= 60 + 1e-9
    span = lambda s: s.times[-1] - s.times[0]  # noqa: E731
    assert span(narrow) == pytest.approx(span(wide) * 40 / 60, rel=0.02)


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_status_line_is_live_on_a_terminal_only():
    from hll.run import StatusLine

    tty, pipe = _Terminal(), io.StringIO()
    for stream in (tty, pipe):
        line = StatusLine(stream, total=2)
        line.show("cycle 1: sweep 1/2")
        line.log("[1/2] ...")
        line.show("cycle 2: sweep 1/2")
        line.log("legs lost for 5 cycles: motors stopped")  # not a cycle: not counted
        line.clear()
    shown = tty.getvalue().split("\r")
    assert "cycle 1: sweep 1/2 | 0/2 cycles [00:00<?, ?cycle/s]" in shown
    assert any(s.startswith("cycle 2: sweep 1/2 | 1/2 cycles [00:00<") for s in shown)
    assert not any("2/2 cycles" in s for s in shown)
    assert "[1/2] ...\n" in shown and "legs lost for 5 cycles: motors stopped\n" in shown
    assert shown[-1] == "" and not shown[-2].strip()  # cleared: the cursor on a blank line
    assert all("\n" not in s or s in ("[1/2] ...\n", "legs lost for 5 cycles: motors stopped\n")
               for s in shown)  # fmt: skip
    # a log file holds the log lines only
    assert pipe.getvalue() == "[1/2] ...\nlegs lost for 5 cycles: motors stopped\n"


def test_loop_reports_what_it_is_doing():
    from hll.platform import SimPlatform
    from hll.sim import Simulator

    seen = []
    platform = SimPlatform(Simulator("corridor", seed=0))
    run_loop(platform, cycles=2, method="newton", log=lambda s: None, status=seen.append)
    assert seen[:3] == ["cycle 1: sweep 1/2", "cycle 1: sweep 2/2", "cycle 1: legs and matching"]
    assert seen[3].startswith("cycle 1: driving v=") and seen[4] == "cycle 2: sweep 1/2"


def test_velocity_from_z_is_an_option_and_a_bad_source_is_refused():
    from hll.platform import SimPlatform
    from hll.sim import Simulator

    with pytest.raises(ValueError, match="velocity_source"):
        run_loop(SimPlatform(Simulator("corridor", seed=0)), cycles=1, velocity_source="legs")
    res = run_loop(
        SimPlatform(Simulator("corridor", seed=0)),
        cycles=2,
        method="newton",
        log=lambda s: None,
        velocity_source="z",
    )
    assert len(res.cycles) == 2 and res.cycles[-1].track is not None
