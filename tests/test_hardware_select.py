"""Choosing the sonar driver (Pi 5 → lgpio) and LgpioSonar on lgpio.

The lgpio module is the real one (``lgpio.py`` 0.2.2) over a fake of lg's C
library (``tests/fake_lgpio.py``) that follows lg's alert and watchdog
semantics: reports come through a FIFO that lgpio's own callback thread
reads, and the watchdog reports once per stream of edges, counted from the
last report, never before the first edge after a claim.
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
from fake_device_tree import device_tree
from fake_lgpio import FakeLg, load_lgpio, unload_lgpio

from hll.config import RobotConfig, SonarConfig
from hll.hardware import HardwareError, LgpioSonar, is_raspberry_pi_5, open_sonar, sonar_backend


@pytest.mark.parametrize(
    "compatible, model, expected",
    [
        (["raspberrypi,5-model-b", "brcm,bcm2712"], "Raspberry Pi 5 Model B Rev 1.0", True),
        (["raspberrypi,5-compute-module", "brcm,bcm2712"], None, True),
        (None, "Raspberry Pi 500 Rev 1.0", True),
        (["raspberrypi,4-model-b", "brcm,bcm2711"], "Raspberry Pi 4 Model B Rev 1.4", False),
        (
            ["raspberrypi,3-model-b-plus", "brcm,bcm2837"],
            "Raspberry Pi 3 Model B Plus Rev 1.3",
            False,
        ),
        (None, None, False),  # a PC: no device tree
    ],
)
def test_pi5_detection(tmp_path, compatible, model, expected):
    root = device_tree(tmp_path, compatible, model)
    assert is_raspberry_pi_5(root) is expected
    assert sonar_backend("auto", root=root) == ("lgpio" if expected else "pigpio")
    assert sonar_backend("pigpio", root=root) == "pigpio"  # explicit wins


def test_unknown_backend():
    with pytest.raises(ValueError, match="backend"):
        sonar_backend("rpigpio")


def test_open_sonar_on_pi5_without_lgpio_says_what_to_install(tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "lgpio", None)  # import lgpio → ImportError
    root = device_tree(tmp_path, ["raspberrypi,5-model-b", "brcm,bcm2712"])
    with pytest.raises(HardwareError, match="python3-lgpio"):
        open_sonar(RobotConfig(), root=root)


RANGE_1160 = (331.3 + 0.606 * 20) * 1160e-6 / 2  # 0.1991836 m


def timed_ping(s):
    t = time.monotonic()
    w = s.ping_width()
    return w, s.last_outcome, time.monotonic() - t


def test_fake_lg_watchdog_follows_lg(lgpio_fake):
    """The fake's watchdog is lg's: none before the first edge after a claim,
    then one per stream of edges, stamped last report + watchdog."""
    lg, fake = lgpio_fake
    h = lg.gpiochip_open(0)
    lg.gpio_claim_alert(h, 24, lg.BOTH_EDGES)
    seen = []
    cb = lg.callback(h, 24, lg.BOTH_EDGES, lambda *a: seen.append(a[2:]))
    lg.gpio_set_watchdog_micros(h, 24, 5000)
    time.sleep(0.03)
    assert seen == []  # armed, no edge yet: no timeout
    t = time.monotonic_ns()
    fake.schedule(t, 0, 24, 1)
    time.sleep(0.04)
    assert seen == [(1, t), (2, t + 5_000_000)]  # one timeout, 5 ms after the rise
    cb.cancel()
    lg.gpiochip_close(h)


def test_lgpio_sonar_reads_echoes(lgpio_fake):
    lg, fake = lgpio_fake
    dev = fake.attach_hcsr04(0, 23, 24, [1160, 1160, 1160])
    with LgpioSonar(23, 24, chip=0, lgpio=lg) as s:
        assert s.read() == pytest.approx(RANGE_1160, abs=1e-9)
        assert s.last_width_us == 1160.0 and s.last_outcome == "echo"
        assert s.read() == pytest.approx(RANGE_1160, abs=1e-9)
        assert np.diff(dev.triggers).min() >= 0.06e9  # the 60 ms cycle
        assert fake.watchdog_us.get((0, 24), 0) == 0  # lg's watchdog is not used
    assert fake.claims == {} and not fake.gpio_handles  # pins freed, chip closed


def test_lgpio_ping_without_echo_ends_as_no_echo(lgpio_fake):
    """No rise: the ping ends after timeout_s (40 ms) as no-echo, first after the
    claim (lg sends no timeout then) and after an echo (lg's one timeout per
    stream is stamped from the last report, before this trigger)."""
    lg, fake = lgpio_fake
    fake.attach_hcsr04(0, 23, 24, [None, 1160, None])
    with LgpioSonar(23, 24, chip=0, lgpio=lg) as s:
        for expect in (None, 1160.0, None):
            w, outcome, dt = timed_ping(s)
            assert w == expect
            if expect is None:
                assert outcome == "no-echo"
                # the outcome says the timeout, not the 130 ms deadline, ended it; the
                # upper bound only rules out a hang (a loaded CI box wakes threads late)
                assert s.timeout_s <= dt < 1.0, dt
        assert math.isnan(s.ping())


def test_lgpio_echo_stuck_high(lgpio_fake):
    lg, fake = lgpio_fake
    fake.attach_hcsr04(0, 23, 24, ["stuck"])
    with LgpioSonar(23, 24, chip=0, lgpio=lg) as s:
        w, outcome, dt = timed_ping(s)
        assert w is None and outcome == "stuck-high" and s.timeout_s <= dt < 1.0  # no hang


def test_lgpio_stale_edges_are_ignored(lgpio_fake):
    """A glitch on ECHO just before the trigger, reported after it (lg holds
    reports 0.5 ms), is not taken for the echo."""
    lg, fake = lgpio_fake
    fake.attach_hcsr04(0, 23, 24, [("stale", 1160), 1160])
    with LgpioSonar(23, 24, chip=0, lgpio=lg) as s:
        assert s.read() == pytest.approx(RANGE_1160, abs=1e-9)
        assert s.last_width_us == 1160.0
    glitch = [r for r in fake.reports if r[3] in (0, 1)][:2]
    assert [r[3] for r in glitch] == [1, 0]  # the glitch was reported


def test_lgpio_dead_callback_thread_is_an_error(lgpio_fake, monkeypatch):
    """Another callback that raises ends lgpio's callback thread; the sonar
    says so instead of returning NaN for ever."""
    lg, fake = lgpio_fake
    monkeypatch.setattr(threading, "excepthook", lambda args: None)
    fake.attach_hcsr04(0, 23, 24, [1160, 1160])
    with LgpioSonar(23, 24, chip=0, lgpio=lg) as s:

        def broken(*a):
            raise RuntimeError("a buggy callback")

        other = lg.callback(s._h, 24, lg.BOTH_EDGES, broken)
        with pytest.raises(HardwareError, match="callback thread has stopped"):
            s.read()
        other.cancel()
    assert not lg._notify_thread.is_alive()


def test_lgpio_setup_failure_is_clear(tmp_path):
    fake = FakeLg(str(tmp_path), chips=(0,))
    lg = load_lgpio(fake)
    try:
        with pytest.raises(HardwareError, match="gpiochip4"):
            LgpioSonar(23, 24, chip=4, lgpio=lg)
    finally:
        unload_lgpio(lg, fake)


def test_open_sonar_picks_lgpio_on_pi5(tmp_path, lgpio_fake):
    lg, fake = lgpio_fake
    root = device_tree(tmp_path, ["raspberrypi,5-model-b", "brcm,bcm2712"])
    fake.attach_hcsr04(0, 23, 24, [1160])
    with open_sonar(SonarConfig(), root=root, chip=0) as s:  # imports lgpio
        assert isinstance(s, LgpioSonar) and s.chip == 0 and s._lg is lg
        assert s.read() == pytest.approx(RANGE_1160, abs=1e-9)


def test_open_scanner_on_pi5_uses_no_pigpio(tmp_path, monkeypatch, lgpio_fake):
    """On a Pi 5: lgpio sonar, lgpio servo, and no pigpio connection at all."""
    from hll.config import SweepConfig
    from hll.hardware import LgpioServo, _pigpio, open_scanner, servo_backend

    def no_pigpio(*a, **k):
        raise AssertionError("tried to connect to pigpiod on a Pi 5")

    lg, fake = lgpio_fake
    monkeypatch.setattr(_pigpio, "connect", no_pigpio)
    root = device_tree(tmp_path, ["raspberrypi,5-model-b", "brcm,bcm2712"])
    assert servo_backend("auto", root=root) == "lgpio"
    fake.attach_hcsr04(0, 23, 24, [1160] * 3)
    cfg = RobotConfig(sweep=SweepConfig(start_deg=-10, stop_deg=10, step_deg=10))
    with open_scanner(cfg, root=root, chip=0) as sc:
        assert isinstance(sc.sonar, LgpioSonar) and isinstance(sc.servo, LgpioServo)
        sc.servo._sleep = lambda t: None
        s = sc.scan()
        pulses = [on for g, on, _ in fake.pulse_log if g == 18]
    assert s.ranges == pytest.approx([RANGE_1160] * 3, abs=1e-6)
    assert pulses == [1369, 1472, 1575] or pulses == [1575, 1472, 1369]
    assert fake.pulse_us(18) == 0 and not fake.gpio_handles
