"""The seam between the robot loop and a robot: simulated or real.

A :class:`Platform` sweeps (``scan``), drives for a while then stops
(``drive``), stops at once (``stop``), knows its pose (``pose``) and closes
idempotently.  :class:`SimPlatform` wraps :class:`hll.sim.Simulator`;
:class:`HardwarePlatform` wraps a :class:`hll.hardware.Scanner` and a
:class:`hll.hardware.Drive`.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable, Dict, Optional, Tuple

import numpy as np
import numpy.typing as npt

from hll.closing import Closeable
from hll.scan import Scan

Pose = Tuple[float, float, float]


def on_raspberry_pi(root: str = "/") -> bool:
    """True on a Raspberry Pi (:func:`hll.hardware.board.on_raspberry_pi`)."""
    from hll.hardware.board import on_raspberry_pi as on_pi

    return on_pi(root)


class Platform(Closeable):
    """What the loop needs of a robot (subclasses implement it)."""

    kind = "abstract"

    def scan(self, sector: Optional[Tuple[float, float]] = None) -> Scan:  # pragma: no cover
        """One sweep; within ``(centre_deg, half_deg)`` only, if given."""
        raise NotImplementedError

    def drive(self, v: float, omega: float, duration: float) -> None:  # pragma: no cover
        raise NotImplementedError

    def stop(self) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def pose(self) -> Pose:  # pragma: no cover - interface
        raise NotImplementedError

    def now(self) -> float:  # pragma: no cover - interface
        """The platform's clock (s), the time base of its scans' timestamps."""
        raise NotImplementedError

    def pose_truth(self) -> Optional[Pose]:
        """True robot pose (world) now, where known (simulation); else None."""
        return None

    def person_truth(self) -> Optional[np.ndarray]:
        """True person position (world, 2,) now, where known (simulation)."""
        return None

    def _close(self) -> None:  # pragma: no cover - interface
        raise NotImplementedError


class SimPlatform(Platform):
    """The simulator as a robot: sweeps and motion advance simulated time.

    With ``RobotSimConfig.motion_error`` > 0 the simulated drive does not do
    exactly what it is told: each move's speed and turn rate are off by a
    relative error drawn per move, and :meth:`pose` is then dead reckoning
    from the commands, as on the robot (:class:`HardwarePlatform`); with 0
    the loop sees the simulator's true pose.
    """

    kind = "simulator"

    def __init__(self, sim: Any) -> None:
        self.sim = sim
        self.v = self.omega = 0.0
        self._error = float(sim.config.robot.motion_error)
        # the drive's own stream: the simulator's first five children are its own
        self._rng = np.random.default_rng(np.random.SeedSequence(sim.seed).spawn(6)[5])
        self._dr = np.asarray(sim.robot_pose, dtype=np.float64).copy()

    def scan(self, sector: Optional[Tuple[float, float]] = None) -> Scan:
        return self.sim.scan(sector)

    def drive(self, v: float, omega: float, duration: float) -> None:
        self.v, self.omega = v, omega
        if self._error > 0:
            e_v, e_w = self._rng.normal(0.0, self._error, 2)
            self.sim.move_robot(v * (1.0 + e_v), omega * (1.0 + e_w), duration)
            self._dr = dead_reckon(self._dr, v, omega, duration)
        else:
            self.sim.move_robot(v, omega, duration)
        self.stop()

    def stop(self) -> None:
        self.v = self.omega = 0.0

    def pose(self) -> Pose:
        if self._error > 0:
            return tuple(float(q) for q in self._dr)  # type: ignore[return-value]
        return self.sim.robot_pose

    def pose_truth(self) -> Optional[Pose]:
        return tuple(float(q) for q in self.sim.robot_pose)  # type: ignore[return-value]

    def now(self) -> float:
        return float(self.sim.time)

    def person_truth(self) -> Optional[np.ndarray]:
        legs = self.sim.legs_world()
        return None if legs is None else np.asarray(legs).mean(axis=0)

    def _close(self) -> None:
        self.stop()


def dead_reckon(pose: npt.ArrayLike, v: float, omega: float, dt: float) -> np.ndarray:
    """``pose`` (x, y, theta) after ``dt`` s at ``(v, omega)``: a unicycle's exact arc."""
    x, y, th = (float(q) for q in np.asarray(pose, dtype=np.float64))
    if abs(omega) > 1e-9:
        x += v / omega * (math.sin(th + omega * dt) - math.sin(th))
        y -= v / omega * (math.cos(th + omega * dt) - math.cos(th))
    else:
        x += v * dt * math.cos(th)
        y += v * dt * math.sin(th)
    return np.array([x, y, math.remainder(th + omega * dt, 2 * math.pi)])


class HardwarePlatform(Platform):
    """A real robot: a sweep scanner and a differential drive.

    The pose is dead-reckoned from the commands (no wheel encoders on the
    paper's robot): exact only as far as the wheels do what they are told.
    """

    kind = "hardware"

    def __init__(
        self,
        scanner: Any,
        drive: Any,
        *,
        sleep: Callable[[float], None] = time.sleep,
        clock: Optional[Callable[[], float]] = None,
    ) -> None:
        self.scanner = scanner
        self.driver = drive
        self._sleep = sleep
        # the time base of the scans' timestamps: the scanner's own clock; monotonic,
        # since a Pi has no RTC and NTP may step the wall clock mid-run
        self._clock = clock or getattr(scanner, "_clock", None) or time.monotonic
        self._pose = np.zeros(3)

    def scan(self, sector: Optional[Tuple[float, float]] = None) -> Scan:
        return self.scanner.scan(sector)

    def drive(self, v: float, omega: float, duration: float) -> None:
        """Drive for ``duration`` s (:meth:`hll.hardware.Drive.run_for`), then stop.

        The pose advances by the motion the motors were told, for the time
        they actually ran: all of ``duration``, or until the watchdog
        stopped them or an exception ended the move (the pose is updated
        before the exception propagates).
        """
        try:
            self.driver.run_for(v, omega, duration, sleep=self._sleep, clock=self._clock)
        finally:
            run = self.driver.last_run
            if run is not None:
                self._advance(run.v, run.omega, run.seconds)

    def _advance(self, v: float, omega: float, dt: float) -> None:
        """Dead-reckon ``dt`` s at ``(v, omega)`` (:func:`dead_reckon`)."""
        self._pose = dead_reckon(self._pose, v, omega, dt)

    def stop(self) -> None:
        self.driver.stop()

    def pose(self) -> Pose:
        return tuple(float(v) for v in self._pose)  # type: ignore[return-value]

    def now(self) -> float:
        return float(self._clock())

    def _close(self) -> None:
        """Stop the motors, then close the drive, then the scanner."""
        try:
            self.driver.stop()
        finally:
            try:
                self.driver.close()
            finally:
                self.scanner.close()


def describe(platform: Platform) -> Dict[str, Any]:
    """A short JSON-able description (for the record's metadata)."""
    out: Dict[str, Any] = {"kind": platform.kind}
    sim = getattr(platform, "sim", None)
    if sim is not None:
        out.update(env=sim.world.name, seed=sim.seed)
    return out
