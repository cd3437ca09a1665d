"""A sonar on a servo as a scanner: one back-and-forth sweep per ``scan()``.

The robot loop talks to a :class:`Scanner` (and a ``Drive``); this module's
:class:`SweepScanner` is the real one, the simulator supplies another.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable, List, Optional, Protocol, Sequence, Tuple, runtime_checkable

import numpy as np

from hll.closing import Closeable
from hll.config import RobotConfig, SweepConfig
from hll.scan import Scan, sector_bearings

__all__ = ["Scanner", "Servo", "Sonar", "SweepScanner", "open_scanner"]


@runtime_checkable
class Sonar(Protocol):
    """A ranger: ``read()`` → metres, NaN for no echo."""

    def read(self) -> float: ...

    def close(self) -> None: ...


@runtime_checkable
class Servo(Protocol):
    """Something that points the sonar: ``move_to`` waits until it is there."""

    def move_to(self, angle_deg: float) -> float: ...

    def release(self) -> None: ...

    def close(self) -> None: ...


@runtime_checkable
class Scanner(Protocol):
    """What the robot loop reads scans from (hardware or simulator).

    ``scan()`` returns one sweep as an :class:`hll.Scan` (bearings in
    radians, robot frame, counter-clockwise positive, sorted; NaN for no
    echo); ``close()`` is idempotent.
    """

    def scan(self) -> Scan: ...

    def close(self) -> None: ...


class SweepScanner(Closeable):
    """Sweeps ``servo`` across ``angles_deg``, reading ``sonar`` at each.

    Parameters
    ----------
    servo : Servo
        Points the sonar (``move_to`` waits for the slew).
    sonar : Sonar
        Reads a range (m) or NaN.
    angles_deg : sequence of float, optional
        Bearings (°, robot frame); default ``SweepConfig().angles_deg()``,
        -90..90° in 2° steps.  Taken in increasing order on the first
        sweep.
    alternate : bool
        Reverse the order on every other sweep (back and forth; default
        off, as :class:`hll.hardware.config.SweepConfig`).
    owns_devices : bool
        ``close`` closes servo and sonar too (default True).
    clock : callable
        Time stamps (s), default ``time.monotonic``: a Raspberry Pi has no
        real-time clock and NTP may step the wall clock mid-run, which
        would corrupt the readings' times and the tracker's velocities.

    Notes
    -----
    A scan's ``timestamp`` is the time of its first reading (the sweep's
    start), as the simulator stamps its sweeps: the loop's timing (the
    pair's period, where it expects the legs, when a miss is dated) was
    measured so.  Each reading's own time is in the scan's ``times``;
    :attr:`last_times` keeps them in acquisition order with
    :attr:`last_order`.
    """

    def __init__(
        self,
        servo: Servo,
        sonar: Sonar,
        *,
        angles_deg: Optional[Sequence[float]] = None,
        alternate: bool = False,
        owns_devices: bool = True,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if angles_deg is None:
            angles_deg = SweepConfig().angles_deg()
        a = [float(x) for x in angles_deg]
        if not a:
            raise ValueError("angles_deg: at least one bearing")
        if any(not math.isfinite(x) for x in a):
            raise ValueError("angles_deg: bearings must be finite")
        if len(set(a)) != len(a):
            raise ValueError("angles_deg: duplicate bearings")
        self.angles_deg = tuple(sorted(a))
        self.servo = servo
        self.sonar = sonar
        self.alternate = bool(alternate)
        self.owns_devices = owns_devices
        self._clock = clock
        self._forward = True
        self.sweeps = 0
        self.last_order: Sequence[float] = ()
        self.last_times: Sequence[float] = ()
        self.finalizers: List[Callable[[], None]] = []
        """Called by :meth:`close` after the devices (a shared connection)."""

    @classmethod
    def from_config(
        cls, config: RobotConfig, *, servo: Servo, sonar: Sonar, **kw: Any
    ) -> SweepScanner:
        """A scanner with ``config.sweep``'s bearings."""
        return cls(
            servo,
            sonar,
            angles_deg=config.sweep.angles_deg(),
            alternate=config.sweep.alternate,
            **kw,
        )

    def next_order(self, sector: Optional[Tuple[float, float]] = None) -> List[float]:
        """The bearings (°) the next sweep visits, in order (within ``sector``, if given)."""
        span = (
            self.angles_deg
            if sector is None
            else tuple(float(a) for a in sector_bearings(self.angles_deg, *sector))
        )
        return list(span if self._forward else span[::-1])

    def scan(self, sector: Optional[Tuple[float, float]] = None) -> Scan:
        """One sweep.

        Parameters
        ----------
        sector : (centre_deg, half_deg), optional
            Visit only the bearings within centre ± half
            (:func:`hll.scan.sector_bearings`).

        Returns
        -------
        Scan
            Readings sorted by bearing (rad), NaN for no echo; timestamp the
            middle of the sweep.

        Raises
        ------
        HardwareError
            A device failed (the servo is released before it propagates).
        """
        if self._closed:
            raise RuntimeError("SweepScanner is closed")
        order = self.next_order(sector)
        ranges: List[float] = []
        times: List[float] = []
        try:
            for a in order:
                self.servo.move_to(a)
                ranges.append(float(self.sonar.read()))
                times.append(self._clock())
        except BaseException:
            try:
                self.servo.release()
            except Exception:
                pass
            raise
        if self.alternate:
            self._forward = not self._forward
        self.sweeps += 1
        self.last_order, self.last_times = tuple(order), tuple(times)
        idx = np.argsort(order)
        return Scan(
            np.radians(np.asarray(order)[idx]),
            np.asarray(ranges)[idx],
            timestamp=times[0],
            times=np.asarray(times)[idx],
        )

    def _close(self) -> None:
        """Release the servo; close servo and sonar when owned; then the
        finalizers.  Every step runs; the first error is raised at the end."""
        errors = []
        for dev in (self.servo, self.sonar) if self.owns_devices else ():
            try:
                dev.close()
            except Exception as exc:  # close the other one regardless
                errors.append(exc)
        if not self.owns_devices:
            try:
                self.servo.release()
            except Exception as exc:
                errors.append(exc)
        for fn in self.finalizers:
            try:
                fn()
            except Exception as exc:
                errors.append(exc)
        if errors:
            raise errors[0]


def open_scanner(
    config: Optional[RobotConfig] = None, *, pin_factory: Any = None, root: str = "/", **kw: Any
) -> SweepScanner:
    """The robot's scanner from its config: servo, sonar (the drivers that
    suit this machine: lgpio / gpiozero on a Pi 5, pigpio elsewhere, see
    :func:`hll.hardware.open_sonar`) and sweep.

    Parameters
    ----------
    config : RobotConfig, optional
        Default ``RobotConfig()``.
    pin_factory : optional
        gpiozero pin factory for a gpiozero servo.
    root : str
        Where ``/proc`` is (for tests).
    **kw
        Passed to the sonar driver.

    Notes
    -----
    pigpio devices share one daemon connection, stopped on ``close``.  On
    failure the parts already opened are closed again.
    """
    from hll.hardware import _pigpio
    from hll.hardware.servo import open_servo, servo_backend
    from hll.hardware.sonar import open_sonar, sonar_backend

    config = config or RobotConfig()
    pi = None
    opened: List[Any] = []
    try:
        uses_pigpio = (
            servo_backend(config.servo.backend, root=root) == "pigpio"
            or sonar_backend(config.sonar.backend, root=root) == "pigpio"
        )
        if uses_pigpio:
            pi = _pigpio.connect(
                config.pigpio.host, config.pigpio.port, timeout=config.pigpio.timeout_s
            )
        servo = open_servo(config, pi=pi, pin_factory=pin_factory, root=root)
        opened.append(servo)
        sonar = open_sonar(config, pi=pi, root=root, **kw)
        opened.append(sonar)
        scanner = SweepScanner.from_config(config, servo=servo, sonar=sonar)
    except BaseException:
        for dev in reversed(opened):
            try:
                dev.close()
            except Exception:
                pass
        if pi is not None:
            _pigpio.stop(pi)
        raise
    if pi is not None:  # the shared connection: stopped after both devices
        scanner.finalizers.append(lambda: _pigpio.stop(pi))
    return scanner
