"""Shared fixtures: the kernel twins, leg clouds, a walking person's scan pairs."""

from __future__ import annotations

import importlib
import threading
import time

import numpy as np
import pytest
from fake_lgpio import lgpio_fake  # noqa: F401  (the real lgpio over a fake lg C library)

from hll._backend import PURE


def kernel_modules(compiled: str, pure: str):
    """The kernel modules to test: both twins, or only the pure one under HLL_PURE=1."""
    mods = [importlib.import_module(pure)]
    if not PURE:
        mods.insert(0, importlib.import_module(compiled))  # must import: no silent skip
    return mods


@pytest.fixture(params=kernel_modules("hll._core", "hll._core_py"), ids=lambda m: m.__name__)
def core_mod(request):
    """Each available ``_core`` twin in turn."""
    return request.param


def rot(phi: float) -> np.ndarray:
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def apply_inverse(points: np.ndarray, z) -> np.ndarray:
    """Current points whose image under z = (dx, dy, phi) is ``points``."""
    return (points - np.asarray(z[:2])) @ rot(z[2])


@pytest.fixture
def leg_cloud():
    """A noisy simulated HC-SR04 leg-pair cloud (about 30 points)."""
    from hll.sim import leg_pair_scan

    return leg_pair_scan([(0.45, 0.09), (0.5, -0.08)], rng=np.random.default_rng(7)).points()


@pytest.fixture
def no_stray_threads():
    """Fails the test if it leaves threads behind (daemon's or client's)."""
    before = set(threading.enumerate())
    yield
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:
        extra = [t for t in threading.enumerate() if t not in before and t.is_alive()]
        if not extra:
            return
        time.sleep(0.02)
    pytest.fail(f"threads left running: {[t.name for t in extra]}")


@pytest.fixture(scope="module")
def walking_pairs():
    """Simulated pairs of a walking person (room), with the truth of each sweep."""
    from hll.sim import Simulator

    sim = Simulator("room", seed=3)
    out = []
    for _ in range(8):
        ref, cur = sim.pair()
        out.append((sim.robot_pose, ref, cur, sim))
        sim.follow_person(max_duration=3.0, distance=0.25)
    return out
