"""``hll export-mcap``: a ``--record`` folder as an MCAP file (needs the ``viz`` extra).

The recording (NPZ scans + JSONL cycles, :mod:`hll.recording`) stays the
source of truth for ``--replay``; this writes the channels the live view
serves (:mod:`hll.viz.scene`).  A recording keeps the scans and each
cycle's estimates but not the clusters, verdicts and leg patterns, so they
are extracted again from the recorded scans with the recorded gate, as
``--replay`` does (extraction draws nothing random: the same clusters as
the run with the default config).  The loop's status lines are not
recorded; the cycle lines are rebuilt from the records.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any, Callable, Dict, Optional

from hll.config import DEFAULT, Config
from hll.config.follow import sonar_mount_ok
from hll.loop import CycleRecord, CycleView
from hll.pipeline import extract_legs
from hll.recording import META, cycle_scans, open_recording, read_recording
from hll.summary import cycle_line
from hll.viz.publisher import VizPublisher

__all__ = ["export_recording", "record_from_line"]


def record_from_line(line: Dict[str, Any]) -> CycleRecord:
    """The :class:`hll.loop.CycleRecord` of one line of ``cycles.jsonl``.

    Keys the record does not know (``"scans"``, newer fields) are ignored;
    fields with defaults may be missing.

    Raises
    ------
    ValueError
        When a field without a default is missing.
    """
    names = {f.name for f in dataclasses.fields(CycleRecord)}
    try:
        return CycleRecord(**{k: v for k, v in line.items() if k in names})
    except TypeError as exc:
        raise ValueError(f"cycle line without the fields of a record: {exc}") from None


def export_recording(
    directory: str,
    output: str,
    *,
    config: Optional[Config] = None,
    offset: Optional[float] = None,
    log: Callable[[str], None] = lambda s: None,
) -> int:
    """Write the recording in ``directory`` as the MCAP file ``output``; return the cycles written.

    Parameters
    ----------
    directory : str
        A ``python -m hll.run --record`` folder.
    output : str
        The MCAP file (overwritten).
    config : Config, optional
        For re-extracting the clusters and legs (default
        :data:`hll.config.DEFAULT`, as ``--replay``).
    offset : float, optional
        Seconds added to the platform's times; default: the recording's start
        (``meta.json``'s modification time) minus its first sweep's time, so
        the file is dated when it was recorded.
    log : callable
        Receives a line per cycle written.

    Raises
    ------
    OSError, ValueError
        When ``directory`` is not a readable recording.
    """
    cfg = config or DEFAULT
    meta, lines = read_recording(directory)
    mount = meta.get("sonar_mount", [0.0, 0.0])
    if not isinstance(mount, list) or not sonar_mount_ok(mount):
        raise ValueError(
            f"{directory}: meta.json's sonar_mount is not two offsets (m) under 1 m: {mount!r}"
        )
    recording = open_recording(directory)
    records = [record_from_line(c) for c in lines]
    if offset is None:
        offset = 0.0
        if lines:
            first = cycle_scans(recording, lines[0])[0]
            offset = os.path.getmtime(os.path.join(directory, META)) - first.timestamp
    total = len(records)
    with VizPublisher(mcap=output, offset=offset, queue_size=1) as pub:
        for c, rec in zip(lines, records):
            ref, cur, _ = cycle_scans(recording, c)
            er, ec = extract_legs(ref, cur, near=rec.near_robot, gate=rec.gate, config=cfg)
            pub.publish_cycle(CycleView(rec, ref, cur, er, ec, (mount[0], mount[1])))
            pub.publish_log(cycle_line(rec, total), rec.time)
            log(f"cycle {rec.cycle}: {rec.status}")
    return total
