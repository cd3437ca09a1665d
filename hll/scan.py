"""One sonar sweep: bearings, ranges, a timestamp; CSV and NPZ files.

Frame: x forward, y left, bearings counter-clockwise from +x (ROS REP-103).
Units are metres and radians inside; the CSV exchange format uses degrees
and centimetres, as a sonar user writes them:

.. code-block:: text

    # hll scan v1
    # timestamp_s: 12.5
    angle_deg,range_cm
    -90,
    -88,45.3
    -86,nan

Comment lines start with ``#``; ``# key: value`` comments before the header
carry metadata (``timestamp_s`` is read back).  An empty field or ``nan`` is
no echo.  An optional third column ``time_s`` (header
``angle_deg,range_cm,time_s``) gives each reading's time.
"""

from __future__ import annotations

import math
import numbers
import os
import re
import zipfile
import zlib
from dataclasses import dataclass, field
from typing import Any, BinaryIO, Dict, Optional, Union

import numpy as np

from hll._files import open_regular, read_regular
from hll._median import median

PathLike = Union[str, "os.PathLike[str]"]

CSV_HEADER = "angle_deg,range_cm"
CSV_HEADER_TIMED = CSV_HEADER + ",time_s"


def _real_array(name: str, values: Any) -> np.ndarray:
    """``values`` as a flat float64 copy; TypeError naming ``name`` unless real numbers."""
    try:
        a = np.asarray(values)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of real numbers: {exc}") from None
    if a.dtype.kind == "O":  # a list mixing Python numbers and other objects
        if not all(
            isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) for v in a.flat
        ):
            raise TypeError(f"{name} must be real numbers (m, rad, s), got {values!r:.80}")
    elif a.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be real numbers (m, rad, s), got {a.dtype} values")
    return np.array(a, dtype=np.float64).reshape(-1)


MAX_SCAN_BYTES = 8 * 1024 * 1024
"""Largest scan file read (CSV, or NPZ packed and each array unpacked): 8 MiB.

A real sweep has 61-91 readings (a CSV of about 2 kB); 8 MiB holds some
250 000 CSV lines or a million float64 values, far past any sonar, and
bounds what a wrong file (``/dev/zero``, a log) costs to refuse.
"""

#: The arrays of a scan NPZ; others in the file are ignored.
_NPZ_KEYS = ("bearings_rad", "ranges_m", "timestamp_s", "times_s")
#: What numpy and zipfile raise on a damaged NPZ (empty, truncated, not a zip, bad array).
_NPZ_ERRORS = (
    zipfile.BadZipFile,
    zipfile.LargeZipFile,
    zlib.error,
    EOFError,
    KeyError,
    ValueError,
    TypeError,
    NotImplementedError,
    RuntimeError,
)

#: A CSV number: ASCII decimal with optional exponent, or inf / nan (judged by the caller).
_NUMBER = re.compile(
    r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:inf|nan)", re.I
)


class ScanFileError(ValueError):
    """A scan file that cannot be read; the message names the file and line."""


def _number(text: str) -> float:
    """``text`` as a float, accepting only what :data:`_NUMBER` allows (ValueError else).

    Python's ``float`` also reads ``4_5`` (45) and non-ASCII digits
    (``"\\uff14\\uff15"``, fullwidth 45): a file with those is not what its
    writer meant, so it is refused rather than guessed.
    """
    t = text.strip()
    if not _NUMBER.fullmatch(t):
        raise ValueError(f"not a number: {text!r}")
    return float(t)


def _os_reason(exc: OSError) -> str:
    """An OSError's reason without the repeated file name."""
    return exc.strerror or str(exc)


@dataclass(frozen=True, eq=False)
class Scan:
    """A sonar sweep.

    Parameters
    ----------
    bearings : array_like, shape (N,)
        Beam directions (rad), counter-clockwise from the robot's forward axis.
    ranges : array_like, shape (N,)
        Ranges (m); NaN where there was no echo.
    timestamp : float
        Time of the sweep (s), any epoch.
    truth : dict, optional
        Ground truth attached by the simulator (ignored by the estimator).
    times : array_like, shape (N,), optional
        Time of each reading (s, the epoch of ``timestamp``): a sweep takes
        seconds, and a walking person moves meanwhile, so the loop dates a
        leg fix by its own readings.  None when unknown.

    Raises
    ------
    TypeError
        When bearings, ranges or times are not real numbers (complex,
        strings, booleans, None) or the timestamp is not a real number.
    ValueError
        On mismatched lengths, non-finite bearings, times or timestamp,
        negative or infinite ranges (use NaN for no echo).
    """

    bearings: np.ndarray
    ranges: np.ndarray
    timestamp: float = 0.0
    truth: Optional[Dict[str, Any]] = field(default=None, repr=False)
    times: Optional[np.ndarray] = field(default=None, repr=False)

    def __post_init__(self) -> None:
        b = _real_array("bearings", self.bearings)
        r = _real_array("ranges", self.ranges)
        if b.shape != r.shape:
            raise ValueError(f"bearings ({b.size}) and ranges ({r.size}) differ in length")
        if not np.all(np.isfinite(b)):
            raise ValueError("bearings must be finite")
        bad = ~np.isnan(r) & ~((r >= 0) & np.isfinite(r))
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"range {r[i]!r} at index {i} is invalid: ranges are finite and >= 0, "
                "NaN for no echo"
            )
        stamp = self.timestamp
        if isinstance(stamp, (bool, np.bool_)) or not isinstance(stamp, numbers.Real):
            raise TypeError(f"timestamp must be a real number (s), got {stamp!r}")
        if not math.isfinite(float(stamp)):
            raise ValueError(f"timestamp must be finite, got {stamp!r}")
        if self.times is not None:
            t = _real_array("times", self.times)
            if t.shape != b.shape:
                raise ValueError(f"times ({t.size}) and bearings ({b.size}) differ in length")
            if not np.all(np.isfinite(t)):
                raise ValueError("times must be finite")
            t.setflags(write=False)
            object.__setattr__(self, "times", t)
        b.setflags(write=False)
        r.setflags(write=False)
        object.__setattr__(self, "bearings", b)
        object.__setattr__(self, "ranges", r)
        object.__setattr__(self, "timestamp", float(self.timestamp))

    def __len__(self) -> int:
        return self.bearings.size

    @property
    def valid(self) -> np.ndarray:
        """Boolean mask of readings with an echo."""
        return ~np.isnan(self.ranges)

    def time_of(self, indices) -> float:
        """When the readings ``indices`` were taken: their mean time (s).

        Without per-reading :attr:`times`, the scan's ``timestamp``.
        """
        idx = np.asarray(indices, dtype=np.intp).reshape(-1)
        if self.times is None or idx.size == 0:
            return self.timestamp
        return float(np.mean(self.times[idx]))

    def points(self) -> np.ndarray:
        """Echo points (M, 2) in the robot frame (m); readings without echo are left out."""
        ok = self.valid
        r, b = self.ranges[ok], self.bearings[ok]
        return np.column_stack((r * np.cos(b), r * np.sin(b)))

    # -- files -----------------------------------------------------------------

    @classmethod
    def from_csv(cls, path: PathLike) -> Scan:
        """Read a scan in the CSV exchange format (see the module docstring).

        Numbers are ASCII decimals (``-88``, ``45.3``, ``4.5e1``) or ``nan``;
        what Python's ``float`` would also take (``4_5``, fullwidth or other
        Unicode digits) is refused, as are complex values.  A UTF-8 byte order
        mark (spreadsheets write one) is skipped.

        Raises
        ------
        ScanFileError
            Naming the file (and the line): unreadable, not a regular file (a
            FIFO, a device), over :data:`MAX_SCAN_BYTES`, or malformed.
        """
        name = os.fspath(path)
        try:
            text = read_regular(name, MAX_SCAN_BYTES).decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise ScanFileError(f"{name}: cannot read: not UTF-8 text ({exc.reason})") from exc
        except OSError as exc:
            raise ScanFileError(f"{name}: cannot read: {_os_reason(exc)}") from exc
        # lines end at \n, \r\n or \r only: str.splitlines also breaks at NEL
        # (\x85), \u2028, \x0b, \x0c, \x1c-\x1e, which would turn a bad cell
        # such as "\x85#x" into an empty cell and a comment line
        lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
        meta: Dict[str, str] = {}
        angles, ranges, times = [], [], []
        header_seen = False
        ncol = 2
        for lineno, raw in enumerate(lines, start=1):
            line = raw.strip()
            if not line:
                continue
            if line.startswith("#"):
                key, sep, value = line[1:].partition(":")
                if sep and not header_seen:
                    meta[key.strip()] = value.strip()
                continue
            if not header_seen:
                head = line.replace(" ", "").lower()
                if head not in (CSV_HEADER, CSV_HEADER_TIMED):
                    raise ScanFileError(
                        f"{name}:{lineno}: expected header {CSV_HEADER!r} "
                        f"or {CSV_HEADER_TIMED!r}, got {line!r}"
                    )
                header_seen = True
                ncol = head.count(",") + 1
                continue
            cells = line.split(",")
            if len(cells) != ncol:
                want = CSV_HEADER if ncol == 2 else CSV_HEADER_TIMED
                raise ScanFileError(
                    f"{name}:{lineno}: expected {ncol} fields {want!r}, got {len(cells)}"
                )
            try:
                angle = _number(cells[0])
                rtxt = cells[1].strip()
                rng = float("nan") if rtxt == "" else _number(rtxt)
                if ncol == 3:
                    times.append(_number(cells[2]))
            except ValueError:
                raise ScanFileError(f"{name}:{lineno}: not a number in {line!r}") from None
            if ncol == 3 and not math.isfinite(times[-1]):
                raise ScanFileError(f"{name}:{lineno}: time must be finite, got {cells[2]!r}")
            if not math.isfinite(angle):
                raise ScanFileError(f"{name}:{lineno}: angle must be finite, got {cells[0]!r}")
            if not (math.isnan(rng) or (math.isfinite(rng) and rng >= 0)):
                raise ScanFileError(
                    f"{name}:{lineno}: range must be >= 0 cm, empty or nan, got {cells[1]!r}"
                )
            angles.append(angle)
            ranges.append(rng)
        if not header_seen:
            raise ScanFileError(f"{name}: no header line {CSV_HEADER!r}")
        try:
            stamp = _number(meta.get("timestamp_s", "0"))
        except ValueError:
            raise ScanFileError(f"{name}: timestamp_s is not a number") from None
        try:
            return cls(
                np.radians(np.asarray(angles, dtype=np.float64)),
                np.asarray(ranges, dtype=np.float64) / 100.0,
                timestamp=stamp,
                times=np.asarray(times, dtype=np.float64) if ncol == 3 else None,
            )
        except (ValueError, TypeError) as exc:  # the constructor's checks
            raise ScanFileError(f"{name}: {exc}") from exc

    def to_csv(self, path: PathLike) -> None:
        """Write the scan in the CSV exchange format (0.01 cm, 1e-6 degree precision)."""
        times = self.times
        timed = times is not None
        head = CSV_HEADER_TIMED if timed else CSV_HEADER
        out = ["# hll scan v1", f"# timestamp_s: {self.timestamp!r}", head]
        for i, (a, r) in enumerate(zip(np.degrees(self.bearings), self.ranges * 100.0)):
            line = f"{a:.6f}," + ("" if math.isnan(r) else f"{r:.4f}")
            out.append(line + (f",{float(times[i])!r}" if times is not None else ""))
        with open(os.fspath(path), "w", encoding="utf-8") as fh:
            fh.write("\n".join(out) + "\n")

    @classmethod
    def from_npz(cls, path: PathLike) -> Scan:
        """Read a scan written by :meth:`to_npz` (exact, SI units).

        Raises
        ------
        ScanFileError
            Naming the file, for every way the file can be wrong: unreadable,
            not a regular file, over :data:`MAX_SCAN_BYTES` (packed or
            unpacked), not a zip (empty, truncated), a missing array, an array
            of the wrong shape or type (``bearings_rad``, ``ranges_m`` and
            ``times_s`` 1-D real, ``timestamp_s`` one real number), or values
            the :class:`Scan` refuses.
        """
        name = os.fspath(path)
        try:
            with open_regular(name, MAX_SCAN_BYTES) as fh:
                with zipfile.ZipFile(fh) as zf:  # sizes first: a small zip can unpack huge
                    for info in zf.infolist():
                        if info.file_size > MAX_SCAN_BYTES:
                            raise ScanFileError(
                                f"{name}: not an hll scan NPZ: {info.filename} unpacks to "
                                f"{info.file_size} bytes, over the limit of {MAX_SCAN_BYTES}"
                            )
                fh.seek(0)
                with np.load(fh, allow_pickle=False) as z:
                    arrays = {k: z[k] for k in z.files if k in _NPZ_KEYS}
        except ScanFileError:
            raise
        except OSError as exc:
            raise ScanFileError(f"{name}: cannot read: {_os_reason(exc)}") from exc
        except _NPZ_ERRORS as exc:
            why = str(exc) or type(exc).__name__
            raise ScanFileError(f"{name}: not an hll scan NPZ: {why}") from exc
        for key in ("bearings_rad", "ranges_m", "timestamp_s"):
            if key not in arrays:
                raise ScanFileError(f"{name}: not an hll scan NPZ: no array {key!r}")
        for key, arr in arrays.items():
            want_ndim = 0 if key == "timestamp_s" else 1
            if arr.dtype.kind not in "fiu" or arr.ndim != want_ndim:
                want = "a real scalar" if want_ndim == 0 else "a 1-D real array"
                raise ScanFileError(
                    f"{name}: not an hll scan NPZ: {key} must be {want}, "
                    f"got shape {arr.shape} of {arr.dtype}"
                )
        try:
            return cls(
                arrays["bearings_rad"],
                arrays["ranges_m"],
                timestamp=float(arrays["timestamp_s"]),
                times=arrays.get("times_s"),
            )
        except (ValueError, TypeError) as exc:  # the constructor's checks
            raise ScanFileError(f"{name}: {exc}") from exc

    def to_npz(self, path: Union[PathLike, BinaryIO]) -> None:
        """Write the scan as NPZ (bearings_rad, ranges_m, timestamp_s[, times_s]).

        ``path`` may also be a binary file object (:class:`hll.recording.Recorder`
        writes to memory first, to checksum the bytes).
        """
        # Any: np.savez's stub would check a dict of arrays against its allow_pickle keyword
        extra: dict[str, Any] = {} if self.times is None else {"times_s": self.times}
        np.savez(
            path if hasattr(path, "write") else os.fspath(path),  # type: ignore[arg-type]
            bearings_rad=self.bearings,
            ranges_m=self.ranges,
            timestamp_s=np.float64(self.timestamp),
            **extra,
        )


def bearing_step(bearings) -> float:
    """A sweep's bearing step: the median gap between neighbouring bearings (0 for < 2)."""
    b = np.asarray(bearings, dtype=np.float64)
    return median(np.abs(np.diff(b))) if b.size > 1 else 0.0


def sector_bearings(bearings_deg, centre_deg: float, half_deg: float) -> np.ndarray:
    """The bearings of a sweep that fall in a sector, kept as wide as asked.

    The sector ``centre_deg`` ± ``half_deg`` is shifted inwards where it
    would leave the sweep's own span, so that it always covers 2 ``half_deg``
    (or the whole sweep, if that is narrower).

    Parameters
    ----------
    bearings_deg : array_like
        The sweep's bearings (°), increasing.
    centre_deg, half_deg : float
        Sector centre and half-width (°); ``half_deg`` > 0.

    Returns
    -------
    ndarray
        The bearings inside the (shifted) sector, increasing.
    """
    b = np.asarray(bearings_deg, dtype=np.float64)
    if not half_deg > 0 or not np.isfinite(centre_deg):
        raise ValueError(
            f"sector needs a finite centre and half_deg > 0, got {centre_deg!r}, {half_deg!r}"
        )
    lo, hi = float(b[0]), float(b[-1])
    if hi - lo <= 2 * half_deg:
        return b.copy()
    c = min(max(float(centre_deg), lo + half_deg), hi - half_deg)
    return b[(b >= c - half_deg - 1e-9) & (b <= c + half_deg + 1e-9)]


def load_scan(path: PathLike) -> Scan:
    """Read a scan file by its suffix: ``.npz`` or CSV (anything else)."""
    return Scan.from_npz(path) if os.fspath(path).endswith(".npz") else Scan.from_csv(path)
