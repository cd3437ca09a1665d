"""The shared close idiom (hll.closing.Closeable) and board detection (hll.hardware.board)."""

from __future__ import annotations

import threading

import pytest
from fake_device_tree import device_tree
from gpiozero.pins.mock import MockFactory, MockPWMPin

from hll.closing import Closeable
from hll.config import ServoConfig
from hll.hardware import (
    Board,
    Drive,
    GpiozeroServo,
    SweepScanner,
    detect_board,
    on_raspberry_pi,
    pin_backend,
    servo_backend,
)
from hll.hardware.board import gpiochip
from hll.platform import HardwarePlatform, Platform, SimPlatform


class Counting(Closeable):
    def __init__(self) -> None:
        self.calls = 0

    def _close(self) -> None:
        self.calls += 1


def test_close_is_idempotent_and_with_closes():
    c = Counting()
    assert not c.closed
    with c as same:
        assert same is c
    assert c.closed and c.calls == 1
    c.close()
    c.close()
    assert c.calls == 1


def test_with_closes_on_an_exception():
    c = Counting()
    with pytest.raises(KeyError), c:
        raise KeyError("x")
    assert c.closed and c.calls == 1


def test_concurrent_closes_release_once():
    c = Counting()
    ts = [threading.Thread(target=c.close) for _ in range(8)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert c.calls == 1


def test_closed_before_init_ran():
    # like gpiozero: close() must be safe on an object whose __init__ failed early
    obj = Counting.__new__(Counting)
    assert not obj.closed


@pytest.fixture
def factory():
    return MockFactory(pin_class=MockPWMPin)


def test_every_device_and_platform_is_closeable(factory):
    assert issubclass(Platform, Closeable)
    drive = Drive(pin_factory=factory)
    servo = GpiozeroServo(ServoConfig(gpio=18), pin_factory=factory)
    sonar = Counting()
    scanner = SweepScanner(servo, sonar, angles_deg=[0.0])
    platform = HardwarePlatform(scanner, drive, sleep=lambda s: None)
    for obj in (drive, servo, scanner, platform):
        assert isinstance(obj, Closeable)
    platform.close()
    platform.close()
    assert platform.closed and drive.closed and scanner.closed and servo.closed
    assert sonar.calls == 1


def test_sim_platform_close():
    from hll.sim import Simulator

    p = SimPlatform(Simulator("corridor", seed=0))
    p.v = 0.3
    with p:
        pass
    assert p.closed and p.v == 0.0


@pytest.mark.parametrize(
    "compatible, model, pi, pi5",
    [
        (["raspberrypi,5-model-b", "brcm,bcm2712"], "Raspberry Pi 5 Model B Rev 1.0", True, True),
        (["raspberrypi,4-model-b", "brcm,bcm2711"], "Raspberry Pi 4 Model B Rev 1.4", True, False),
        (None, "Raspberry Pi Compute Module 4 Rev 1.0", True, False),
        (["raspberrypi,5-compute-module", "brcm,bcm2712"], None, False, True),
        (None, None, False, False),
    ],
)
def test_one_board_reading_serves_every_choice(tmp_path, compatible, model, pi, pi5):
    root = device_tree(tmp_path, compatible, model)
    board = detect_board(root)
    assert isinstance(board, Board)
    assert board.raspberry_pi is pi and on_raspberry_pi(root) is pi
    assert board.pi5 is pi5
    assert pin_backend("sonar", root=root) == ("lgpio" if pi5 else "pigpio")
    assert servo_backend("auto", root=root) == ("lgpio" if pi5 else "pigpio")
    from hll.platform import on_raspberry_pi as platform_on_pi

    assert platform_on_pi(root) is pi


def test_pin_backend_names():
    assert pin_backend("servo", "gpiozero") == "gpiozero"
    assert pin_backend("servo", "lgpio") == "lgpio"
    with pytest.raises(
        ValueError, match="servo backend: one of 'auto', 'pigpio', 'lgpio', 'gpiozero'"
    ):
        pin_backend("servo", "bogus")
    with pytest.raises(ValueError, match="sonar backend: one of 'auto', 'pigpio', 'lgpio', got"):
        pin_backend("sonar", "gpiozero")
    with pytest.raises(ValueError, match="device"):
        pin_backend("drive")


def test_gpiochip(tmp_path):
    (tmp_path / "dev").mkdir()
    assert gpiochip(str(tmp_path)) == 0
    (tmp_path / "dev" / "gpiochip4").touch()
    assert gpiochip(str(tmp_path)) == 4
