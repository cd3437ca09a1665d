"""PigpioSonar through the fake pigpio daemon and the real pigpio client."""

from __future__ import annotations

import math
import socket
import threading
import time

import pytest
from fake_pigpiod import NO_ECHO, NO_OBJECT, STUCK_HIGH, FakePigpiod, distances

from hll.config import SonarConfig, speed_of_sound
from hll.hardware import HardwareError, PigpioConnectionError, PigpioSonar, open_sonar

# The reference reading: a 1160 µs echo at the default 20 °C.
#   c = 331.3 + 0.606 * 20 = 343.42 m/s
#   d = c * t / 2 = 343.42 * 1160e-6 / 2 = 0.1991836 m   (the /58 rule says 20.0 cm)
C20 = 331.3 + 0.606 * 20.0
R1160 = C20 * 1160e-6 / 2


def open_pair(echo, **kw):
    # a generous echo timeout unless a test is about the watchdog itself (it
    # passes timeout_s): under CI load the fake daemon's report can come late
    kw.setdefault("timeout_s", 0.2)
    d = FakePigpiod(echo)
    try:
        s = PigpioSonar(23, 24, host=d.host, port=d.port, **kw)
    except BaseException:
        d.stop()
        raise
    return d, s


def test_reference_arithmetic():
    assert SonarConfig().temperature_c == 20.0
    assert SonarConfig().timeout_s == 0.04  # no echo -> NaN within ~40 ms (issue 6)
    assert speed_of_sound(20.0) == pytest.approx(343.42)
    assert R1160 == pytest.approx(0.1991836, abs=1e-7)


def test_1160us_echo_reads_0200m(no_stray_threads):
    d, s = open_pair([1160], timeout_s=SonarConfig().timeout_s)  # its WDOG is asserted
    with d, s:
        r = s.read()
        assert s.last_width_us == 1160.0  # both edges' ticks, exact
        assert abs(r - 0.200) <= 0.002
        assert r == pytest.approx(R1160, abs=1e-9)
        names = [c[0] for c in d.commands]
        # the protocol the driver uses: TICK, WDOG 40 ms, TRIG 10 µs, WDOG 0
        i = names.index("TRIG")
        assert d.commands[i] == ("TRIG", 23, 10)
        assert d.commands[i - 1] == ("WDOG", 24, 40)
        assert d.commands[i - 2][0] == "TICK"
        assert d.commands[i + 1] == ("WDOG", 24, 0)
        assert ("MODES", 23, 1) in d.commands and ("MODES", 24, 0) in d.commands


@pytest.mark.parametrize("temp", [0.0, 35.0])
def test_temperature_compensation(temp, no_stray_threads):
    d, s = open_pair([1160], temperature_c=temp)
    with d, s:
        assert s.read() == pytest.approx((331.3 + 0.606 * temp) * 1160e-6 / 2, abs=1e-9)


def test_tick_wraparound(no_stray_threads):
    d, s = open_pair([1160])
    with d, s:
        d.next_tick_reply = 2**32 - 3000  # the ping starts 3 ms before the wrap
        d.next_trigger_tick = 2**32 - 1000  # rise at 2**32 - 540, fall at 620
        r = s.read()
        rise, fall = d.echoes[-1]
        assert rise > 2**32 - 1000 and fall < 1000  # the echo straddles the wrap
        assert s.last_width_us == 1160.0
        assert r == pytest.approx(R1160, abs=1e-9)


def test_no_echo_is_nan_within_timeout(no_stray_threads):
    d, s = open_pair(None, timeout_s=0.04)  # ECHO never rises
    with d, s:
        t = time.monotonic()
        r = s.read()
        dt = time.monotonic() - t
        assert math.isnan(r) and s.last_width_us is None
        assert s.last_outcome == "no-echo"  # the daemon's watchdog ended it, not the deadline
        # never before the timeout; the upper bound only rules out a hang (the outcome
        # above says the watchdog, not the 130 ms deadline, ended it; the latency itself,
        # median 40.3 ms, is measured by tests/hw_timing.py, not asserted under CI load)
        assert 0.035 < dt < 1.0


def test_echo_stuck_high_is_nan_not_a_hang(no_stray_threads):
    # timeout 0.1 s (deadline 0.25 s): which of the two ended the read is
    # asserted, and under CI load a report 40 ms late once beat the 0.13 s
    # deadline of the default 40 ms timeout
    d, s = open_pair([STUCK_HIGH, 1160], timeout_s=0.1)
    with d, s:
        t = time.monotonic()
        assert math.isnan(s.read())
        assert s.last_outcome == "stuck-high"
        assert time.monotonic() - t < 1.0  # bounded: not a hang (latency: tests/hw_timing.py)
        # still high: the module ignores the next trigger; still NaN, still bounded
        t = time.monotonic()
        assert math.isnan(s.read())
        assert s.last_outcome == "no-echo"  # no rise in this ping
        assert time.monotonic() - t < 1.0


def test_no_object_pulse_is_rejected(no_stray_threads):
    d, s = open_pair([NO_OBJECT, 1160])  # the HC-SR04's 38 ms "nothing there" pulse
    with d, s:
        assert math.isnan(s.read())
        assert s.last_width_us == 38000.0
        assert s.read() == pytest.approx(R1160, abs=1e-9)  # and the next ping is fine


def test_out_of_range_rejected_and_configurable(no_stray_threads):
    script = list(distances([0.01, 0.20, 0.85, 2.0]))
    # a generous timeout: this is about the range limits, not the watchdog
    # (tested on its own), and a loaded machine delays the fake daemon
    d, s = open_pair(list(script), timeout_s=0.2)
    with d, s:
        got = [s.read() for _ in range(4)]
    assert math.isnan(got[0])  # below 2 cm
    assert got[1] == pytest.approx(0.20, abs=2e-4)  # ticks are whole µs: 0.17 mm
    assert math.isnan(got[2]) and math.isnan(got[3])  # beyond the paper's 80 cm
    d, s = open_pair(list(script), min_range_m=0.005, max_range_m=4.0, timeout_s=0.2)
    with d, s:
        got = [s.read() for _ in range(4)]
    assert got == pytest.approx([0.01, 0.20, 0.85, 2.0], abs=2e-4)


def test_median_of_k_and_cycle(no_stray_threads):
    # a ghost echo (0.5 m) among three pings: the median ignores it
    d, s = open_pair([1160, 2900, 1170, NO_ECHO, NO_ECHO, NO_ECHO], samples=3)
    with d, s:
        r = s.read()
        assert r == pytest.approx(C20 * 1170e-6 / 2, abs=1e-9)
        assert math.isnan(s.read())  # no ping of three has an echo
        gaps = [b - a for a, b in zip(d.trigger_times, d.trigger_times[1:])]
        assert len(gaps) == 5 and min(gaps) >= 0.059  # the 60 ms cycle


def test_median_of_two_valid(no_stray_threads):
    d, s = open_pair([1160, NO_ECHO, 1180], samples=3)
    with d, s:
        assert s.read() == pytest.approx(C20 * 1170e-6 / 2, abs=1e-9)


def _free_port() -> int:
    with socket.socket() as sk:
        sk.bind(("127.0.0.1", 0))
        return sk.getsockname()[1]


def test_daemon_not_running_clear_error(capsys, no_stray_threads):
    port = _free_port()
    t = time.monotonic()
    with pytest.raises(PigpioConnectionError) as ei:
        PigpioSonar(23, 24, host="127.0.0.1", port=port)
    assert time.monotonic() - t < 2.0
    msg = str(ei.value)
    assert f"127.0.0.1:{port}" in msg
    assert "sudo systemctl start pigpiod" in msg and "sudo pigpiod" in msg
    assert "refused" in msg.lower()
    assert capsys.readouterr().out == ""  # pigpio's own banner is suppressed


def test_daemon_vanishes_before_replying(no_stray_threads):
    d, s = open_pair([1160, 1160])
    with d:
        assert s.read() == pytest.approx(R1160, abs=1e-9)
        d.vanish_after_triggers = 2
        d.vanish_replies = False  # dies on receiving TRIG
        t = time.monotonic()
        with pytest.raises(PigpioConnectionError, match="lost the pigpio daemon"):
            s.read()
        assert time.monotonic() - t < 1.0
        with pytest.raises(PigpioConnectionError):
            s.read()  # stays failed, clearly
        s.close()
        s.close()


def test_daemon_vanishes_mid_ping(no_stray_threads):
    d, s = open_pair([1160, 1160])
    with d:
        d.vanish_after_triggers = 1  # accepts TRIG, then dies before the echo
        t = time.monotonic()
        with pytest.raises(PigpioConnectionError):
            s.read()
        assert time.monotonic() - t < 1.0  # the deadline, then the liveness check
        s.close()


def test_close_is_idempotent_and_leaves_nothing(no_stray_threads):
    d = FakePigpiod([1160])
    with d:
        client_threads = set(threading.enumerate())
        with PigpioSonar(23, 24, host=d.host, port=d.port, timeout_s=0.2) as s:
            assert d.notification_count() == 1
            assert len(set(threading.enumerate()) - client_threads) >= 1  # pigpio's thread
            s.read()
        assert s.closed and s.pi is None
        s.close()
        with pytest.raises(HardwareError, match="closed"):
            s.read()
        time.sleep(0.05)
        assert d.notification_count() == 0
        assert set(threading.enumerate()) - client_threads == set()


def test_shared_connection_is_not_stopped():
    from hll.hardware import _pigpio

    with FakePigpiod([1160]) as d:
        pi = _pigpio.connect(d.host, d.port)
        try:
            with PigpioSonar(23, 24, pi=pi, timeout_s=0.2) as s:
                assert s.read() == pytest.approx(R1160, abs=1e-9)
            assert pi.connected
            assert pi.get_current_tick() > 0
        finally:
            _pigpio.stop(pi)
        assert not pi.connected


def test_open_sonar_pigpio_off_pi5(tmp_path, no_stray_threads):
    from hll.config import PigpioConfig, RobotConfig

    with FakePigpiod([1160]) as d:
        cfg = RobotConfig(pigpio=PigpioConfig(host=d.host, port=d.port))
        with open_sonar(cfg, root=str(tmp_path)) as s:  # no device tree: not a Pi 5
            assert isinstance(s, PigpioSonar)
            assert s.read() == pytest.approx(R1160, abs=1e-9)


def test_invalid_arguments():
    with pytest.raises(ValueError, match="echo_gpio"):
        PigpioSonar(23, 40, host="127.0.0.1", port=1)
    with pytest.raises(ValueError, match="max_range_m"):
        PigpioSonar(23, 24, host="127.0.0.1", port=1, max_range_m=0.01)


def test_delay_between_arming_and_trigger_is_not_no_echo(no_stray_threads):
    """Descheduled for 45 ms after WDOG and before TRIG: the watchdog fires
    before the trigger; that report must not end the ping."""
    from hll.hardware import _pigpio

    with FakePigpiod([1160]) as d:
        pi = _pigpio.connect(d.host, d.port)
        real = pi.gpio_trigger

        def slow_trigger(*args):
            time.sleep(0.045)
            return real(*args)

        pi.gpio_trigger = slow_trigger
        try:
            with PigpioSonar(23, 24, pi=pi, timeout_s=0.2) as s:
                assert s.read() == pytest.approx(R1160, abs=1e-9)
                assert s.last_outcome == "echo"
        finally:
            _pigpio.stop(pi)


@pytest.mark.parametrize("cls_name", ["PigpioSonar", "LgpioSonar"])
def test_driver_defaults_are_sonar_config(cls_name):
    """The drivers' keyword defaults come from SonarConfig (one parameter source)."""
    import dataclasses
    import inspect

    from hll.hardware import sonar

    params = inspect.signature(getattr(sonar, cls_name)).parameters
    shared = [f.name for f in dataclasses.fields(SonarConfig) if f.name in params]
    assert {"timeout_s", "cycle_s", "max_range_m", "temperature_c"} <= set(shared)
    for name in shared:
        if params[name].default is not inspect.Parameter.empty:
            assert params[name].default == getattr(SonarConfig(), name), name
