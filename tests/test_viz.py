"""The live view and MCAP files (hll.viz): what a client and a reader actually receive.

Needs the ``viz`` extra (``pip install -e ".[viz]"``: the Foxglove SDK, mcap,
websockets); without it only the tests of the missing-extra message run.  The
server listens on loopback only, on a free port, and every wait is bounded.
Protobuf payloads are decoded with the small wire-format reader below, field
numbers read from the schema the file carries, so nothing is taken on trust.
"""

from __future__ import annotations

import asyncio
import json
import math
import os
import struct
import subprocess
import sys
import threading
import time
from collections import Counter
from importlib.resources import files
from typing import Any, Dict, List, Tuple

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hll.loop import run_loop
from hll.platform import SimPlatform
from hll.scan import Scan

#: Topics present in every cycle (the person's pose and paths need a track; truth the simulator).
EVERY_CYCLE = {
    "/sonar/scan": 2,
    "/tf": 2,
    "/perception/clusters": 1,
    "/perception/legs": 1,
    "/tracking": 1,
    "/robot/pose": 1,
    "/robot/path": 1,
    "/cmd": 1,
}


def _sim(seed: int = 0) -> SimPlatform:
    from hll.sim import Simulator

    return SimPlatform(Simulator("corridor", seed=seed))


# -- a minimal protobuf wire reader ---------------------------------------------------------


def _varint(buf: bytes, i: int) -> Tuple[int, int]:
    shift = value = 0
    while True:
        b = buf[i]
        i += 1
        value |= (b & 0x7F) << shift
        if not b & 0x80:
            return value, i
        shift += 7


def _fields(buf: bytes) -> Dict[int, List[Any]]:
    """Field number → values (int for varints, bytes for length-delimited, raw 8/4 bytes)."""
    out: Dict[int, List[Any]] = {}
    i = 0
    while i < len(buf):
        key, i = _varint(buf, i)
        num, wire = key >> 3, key & 7
        if wire == 0:
            v, i = _varint(buf, i)
        elif wire == 1:
            v, i = buf[i : i + 8], i + 8
        elif wire == 2:
            n, i = _varint(buf, i)
            v, i = buf[i : i + n], i + n
        elif wire == 5:
            v, i = buf[i : i + 4], i + 4
        else:  # pragma: no cover - groups are not used by these schemas
            raise ValueError(f"wire type {wire}")
        out.setdefault(num, []).append(v)
    return out


def _field_numbers(descriptor_set: bytes, message: str) -> Dict[str, int]:
    """``{field name: number}`` of ``message`` (``"LaserScan"``) in a FileDescriptorSet."""
    for file in _fields(descriptor_set).get(1, []):
        for msg in _fields(file).get(4, []):
            m = _fields(msg)
            if m[1][0].decode() == message:
                return {_fields(f)[1][0].decode(): _fields(f)[3][0] for f in m.get(2, [])}
    raise KeyError(message)


def _double(raw: bytes) -> float:
    return struct.unpack("<d", raw)[0]


def _doubles(packed: List[bytes]) -> List[float]:
    data = b"".join(packed)
    return list(struct.unpack(f"<{len(data) // 8}d", data))


# -- reading an MCAP back ------------------------------------------------------------------


def _read_mcap(path) -> Tuple[Dict[str, Tuple[str, str, bytes]], List[Tuple[str, int, bytes]]]:
    """``({topic: (schema name, schema encoding, schema data)}, [(topic, log_time, data)])``."""
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        assert summary is not None
        channels = {
            c.topic: (
                summary.schemas[c.schema_id].name,
                summary.schemas[c.schema_id].encoding,
                summary.schemas[c.schema_id].data,
            )
            for c in summary.channels.values()
        }
        messages = [(c.topic, m.log_time, m.data) for _, c, m in reader.iter_messages()]
    return channels, messages


# -- without the extra ---------------------------------------------------------------------


@pytest.fixture
def no_foxglove(monkeypatch):
    """``import foxglove`` fails, as where the extra is not installed."""
    monkeypatch.setitem(sys.modules, "foxglove", None)


@pytest.mark.parametrize("flags", [["--view"], ["--mcap", "x.mcap"], ["--view", "--mcap", "x"]])
def test_view_and_mcap_without_the_extra_say_what_to_install(no_foxglove, flags, capsys, tmp_path):
    from hll.run import main

    os.chdir(tmp_path)
    assert main(["--sim", "--cycles", "1", *flags]) == 2
    out, err = capsys.readouterr()
    assert out == ""  # nothing ran: no simulator line
    assert len(err.strip().splitlines()) == 1
    assert 'pip install "hll[viz]"' in err or "Python >= 3.10" in err
    assert not os.listdir(tmp_path)


def test_export_mcap_without_the_extra_says_what_to_install(no_foxglove, capsys, tmp_path):
    from hll.cli import main

    assert main(["export-mcap", str(tmp_path), "-o", str(tmp_path / "x.mcap")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "hll[viz]" in err
    assert not (tmp_path / "x.mcap").exists()


def test_below_python_3_10_the_line_says_why(monkeypatch):
    import hll.viz

    monkeypatch.setattr(hll.viz.sys, "version_info", (3, 9, 18, "final", 0))
    why = hll.viz.unavailable("--view")
    assert why is not None and "Python >= 3.10" in why and "3.9.18" in why


def test_the_loop_does_not_import_the_sdk():
    code = "import sys, hll.run, hll.cli, hll.viz, hll.viz.cli; sys.exit('foxglove' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], timeout=120).returncode == 0


# -- the queue -----------------------------------------------------------------------------


@settings(max_examples=50, deadline=None)
@given(size=st.integers(1, 8), n=st.integers(0, 30))
def test_frame_queue_keeps_the_newest_and_counts_the_dropped(size, n):
    pytest.importorskip("foxglove")
    from hll.viz.publisher import FrameQueue

    q = FrameQueue(size)
    for i in range(n):
        q.put(i)
        assert len(q) <= size
    assert q.dropped == max(0, n - size)
    q.close()
    got = []
    while True:
        ok, item = q.get(timeout=0.01)
        if not ok:
            break
        got.append(item)
    assert got == list(range(max(0, n - size), n))


def test_frame_queue_refuses_a_size_below_one():
    pytest.importorskip("foxglove")
    from hll.viz.publisher import FrameQueue

    with pytest.raises(ValueError, match="size"):
        FrameQueue(0)


def test_a_stalled_publisher_never_blocks_the_loop(tmp_path, monkeypatch):
    """The publisher thread stuck: the loop's calls return at once, memory stays bounded."""
    pytest.importorskip("foxglove")
    from hll.viz.publisher import VizPublisher

    release = threading.Event()
    pub = VizPublisher(mcap=str(tmp_path / "stall.mcap"), offset=0.0, queue_size=4)
    monkeypatch.setattr(pub, "_publish", lambda item: release.wait(10))
    try:
        pub.log("first")  # taken by the thread, which then stalls
        time.sleep(0.05)
        worst = 0.0
        for i in range(200):
            t0 = time.perf_counter()
            pub.log(f"line {i}")
            pub.status(f"status {i}")
            worst = max(worst, time.perf_counter() - t0)
        assert worst < 0.5  # the thread is stalled for good: a blocking call would hang
        assert len(pub.queue) == 4
        assert pub.dropped == 400 - 4
    finally:
        release.set()
        pub.close()
    assert "frames dropped" in pub.summary()


# -- pure conversions ----------------------------------------------------------------------


def test_scan_grid_passes_an_even_sweep_as_it_is_and_places_an_uneven_one():
    pytest.importorskip("foxglove")
    from hll.viz.scene import scan_grid

    b = np.radians(np.arange(-90.0, 90.1, 3.0))
    r = np.where(np.arange(b.size) % 5 == 0, np.nan, 2.0 + b)
    start, end, ranges = scan_grid(Scan(b, r, 0.0))
    assert (start, end) == (b[0], b[-1])
    np.testing.assert_array_equal(ranges, r)
    # uneven: 0°, 2°, 6°, 8° on a 2° grid, NaN at 4°
    ub = np.radians([8.0, 0.0, 2.0, 6.0])  # unsorted too
    start, end, ranges = scan_grid(Scan(ub, [4.0, 1.0, 2.0, 3.0], 0.0))
    assert start == 0.0 and end == pytest.approx(np.radians(8.0))
    np.testing.assert_array_equal(ranges, [1.0, 2.0, np.nan, 3.0, 4.0])
    assert scan_grid(Scan([], [], 0.0))[2].size == 0


@pytest.mark.parametrize("angle", [0.0, 0.5, -1.2])
def test_covariance_ellipse_is_the_k_sigma_contour(angle):
    pytest.importorskip("foxglove")
    from hll.viz.scene import ELLIPSE_K, ellipse

    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    cov = rot @ np.diag([0.09, 0.01]) @ rot.T
    pts, a, b, got = ellipse((2.0, -1.0), cov)
    assert a == pytest.approx(ELLIPSE_K * 0.3) and b == pytest.approx(ELLIPSE_K * 0.1)
    assert math.cos(2 * (got - angle)) == pytest.approx(1.0)  # the axis, either way round
    d = pts - [2.0, -1.0]
    m = np.einsum("ni,ij,nj->n", d, np.linalg.inv(cov), d)
    np.testing.assert_allclose(m, ELLIPSE_K**2)
    assert ellipse((0, 0), [[np.nan, 0], [0, 1]]) is None
    assert ellipse((0, 0), [1.0]) is None


def test_loopback_hosts():
    pytest.importorskip("foxglove")
    from hll.viz.publisher import is_loopback

    assert all(is_loopback(h) for h in ("127.0.0.1", "127.1.2.3", "::1", "localhost"))
    assert not any(is_loopback(h) for h in ("0.0.0.0", "192.168.1.5", "::", "robot.local"))


def test_a_non_loopback_host_is_warned_about(monkeypatch):
    pytest.importorskip("foxglove")
    import argparse

    import hll.viz.publisher as publisher
    from hll.viz import cli

    class Fake:
        server, port = object(), 8765

        def __init__(self, **kw):
            self.kw = kw

    monkeypatch.setattr(publisher, "VizPublisher", Fake)  # nothing binds to the LAN here
    said: List[str] = []
    args = argparse.Namespace(view=True, view_host="0.0.0.0", view_port=8765, mcap=None)
    pub = cli.start(args, lambda: 0.0, said.append)
    assert pub.kw["host"] == "0.0.0.0"
    assert "warning" in said[0] and "without authentication" in said[0]
    said.clear()
    cli.start(
        argparse.Namespace(**{**vars(args), "view_host": "127.0.0.1"}), lambda: 0.0, said.append
    )
    assert not any("warning" in s for s in said)


# -- the live view -------------------------------------------------------------------------


class Client(threading.Thread):
    """A Foxglove WebSocket client: subscribes to every advertised channel, counts what comes."""

    def __init__(self, port: int) -> None:
        super().__init__(daemon=True, name="test-foxglove-client")
        self.port = port
        self.ready = threading.Event()
        self.channels: Dict[int, Dict[str, Any]] = {}
        self.frames: List[Tuple[str, int, bytes]] = []
        self.error: Any = None

    def run(self) -> None:
        try:
            asyncio.run(self._main())
        except Exception as exc:  # noqa: BLE001 - reported by the test
            self.error = exc

    async def _main(self) -> None:
        import websockets

        url = f"ws://127.0.0.1:{self.port}"
        async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=10) as ws:
            by_sub: Dict[int, str] = {}
            deadline = time.monotonic() + 10
            while len(self.channels) < 12 and time.monotonic() < deadline:
                msg = json.loads(await asyncio.wait_for(ws.recv(), 10))
                if msg["op"] == "advertise":
                    for ch in msg["channels"]:
                        self.channels[ch["id"]] = ch
            subs = [{"id": i + 1, "channelId": cid} for i, cid in enumerate(self.channels)]
            by_sub = {s["id"]: self.channels[s["channelId"]]["topic"] for s in subs}
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            self.ready.set()
            try:
                while True:
                    data = await asyncio.wait_for(ws.recv(), 30)
                    if isinstance(data, bytes) and data[0] == 1:  # MessageData
                        _, sub, log_time = struct.unpack("<BIQ", data[:13])
                        self.frames.append((by_sub[sub], log_time, data[13:]))
            except websockets.ConnectionClosed:
                pass


def test_live_view_serves_every_channel_to_a_subscribed_client():
    pytest.importorskip("foxglove")
    pytest.importorskip("websockets")
    from hll.viz.publisher import VizPublisher
    from hll.viz.scene import TOPICS, nanos

    platform = _sim()
    pub = VizPublisher(host="127.0.0.1", port=0, clock=platform.now)
    client = Client(pub.port)
    client.start()
    try:
        assert client.ready.wait(15), client.error
        deadline = time.monotonic() + 10
        while not all(ch.has_sinks() for ch in pub.channels.values()):
            assert time.monotonic() < deadline, "the server never took the subscriptions"
            time.sleep(0.01)
        res = run_loop(
            platform, cycles=3, method="newton", observer=pub, log=pub.log, status=pub.status
        )
    finally:
        pub.close()
    client.join(15)
    assert not client.is_alive() and client.error is None
    assert {c["topic"]: c["schemaName"] for c in client.channels.values()} == TOPICS
    n = len(res.cycles)
    assert n == 3
    got = Counter(t for t, _, _ in client.frames)
    for topic, per_cycle in EVERY_CYCLE.items():
        assert got[topic] == per_cycle * n, topic
    assert got["/log"] >= n  # a cycle line each, and the status lines
    assert got == Counter({t: k for t, k in pub.published.items() if k})
    cmds = [(lt, json.loads(d)) for t, lt, d in client.frames if t == "/cmd"]
    for (lt, cmd), rec in zip(cmds, res.cycles):
        assert [cmd["v"], cmd["w"]] == rec.command and cmd["status"] == rec.status
        assert lt == nanos(rec.time, pub.offset)
    assert abs(pub.offset + platform.now() - time.time()) < 600  # dated near now


def test_no_client_no_work():
    """A server nobody watches: the cycles are queued and dropped unconverted."""
    pytest.importorskip("foxglove")
    from hll.viz.publisher import VizPublisher

    platform = _sim()
    with VizPublisher(host="127.0.0.1", port=0, clock=platform.now) as pub:
        run_loop(platform, cycles=1, method="newton", observer=pub, log=lambda s: None)
    assert sum(pub.published.values()) == 0 and pub.error_count == 0


# -- MCAP ----------------------------------------------------------------------------------


def test_hll_run_mcap_writes_the_channels(tmp_path, capsys):
    pytest.importorskip("foxglove")
    pytest.importorskip("mcap")
    from hll.run import main
    from hll.viz.scene import TOPICS

    path, summary = tmp_path / "run.mcap", tmp_path / "s.json"
    argv = ["--sim", "--cycles", "3", "--method", "newton", "--mcap", str(path)]
    assert main([*argv, "--json", str(summary)]) == 0
    assert "messages published" in capsys.readouterr().out
    cycles = json.loads(summary.read_text())["cycles"]
    channels, messages = _read_mcap(path)
    assert set(EVERY_CYCLE) | {"/log"} <= set(channels) <= set(TOPICS)
    for topic, (name, encoding, data) in channels.items():
        assert name == TOPICS[topic]
        assert encoding == ("jsonschema" if topic == "/cmd" else "protobuf")
        assert data  # the schema itself travels with the file
    got = Counter(t for t, _, _ in messages)
    assert got["/sonar/scan"] == cycles * 2
    for topic, per_cycle in EVERY_CYCLE.items():
        assert got[topic] == per_cycle * cycles, topic
    # every LaserScan decodes: frame, angles and ranges of a real sweep
    num = _field_numbers(channels["/sonar/scan"][2], "LaserScan")
    times = []
    for topic, lt, data in messages:
        if topic != "/sonar/scan":
            continue
        f = _fields(data)
        assert f[num["frame_id"]] == [b"sonar"]
        start, end = _double(f[num["start_angle"]][0]), _double(f[num["end_angle"]][0])
        assert -math.pi / 2 - 1e-9 <= start < end <= math.pi / 2 + 1e-9
        ranges = np.array(_doubles(f[num["ranges"]]))
        assert ranges.size > 10 and np.any(np.isfinite(ranges))
        assert np.all(ranges[np.isfinite(ranges)] >= 0)
        times.append(lt)
    assert times == sorted(times) and len(set(times)) == len(times)


def test_export_mcap_equals_the_live_file_of_the_same_run(tmp_path):
    """Recorded then exported: every channel but the log carries the same bytes as live."""
    pytest.importorskip("foxglove")
    pytest.importorskip("mcap")
    from hll.viz.export import export_recording
    from hll.viz.publisher import VizPublisher

    rec_dir, live, exported = tmp_path / "rec", tmp_path / "live.mcap", tmp_path / "exp.mcap"
    platform = _sim(seed=3)
    with VizPublisher(mcap=str(live), offset=100.0) as pub:
        res = run_loop(
            platform, cycles=3, method="newton", record=str(rec_dir), observer=pub, log=pub.log
        )
    assert export_recording(str(rec_dir), str(exported), offset=100.0) == len(res.cycles) == 3
    ch_live, msgs_live = _read_mcap(live)
    ch_exp, msgs_exp = _read_mcap(exported)
    assert ch_exp == ch_live
    for topic in set(ch_live) - {"/log"}:
        a = [(lt, d) for t, lt, d in msgs_live if t == topic]
        b = [(lt, d) for t, lt, d in msgs_exp if t == topic]
        assert a == b, topic
    assert sum(t == "/log" for t, _, _ in msgs_exp) == 3


def test_a_mounted_sonar_is_placed_on_the_robot_live_and_exported(tmp_path):
    """``base_link → sonar`` carries ``FollowConfig.sonar_mount``, live and from a recording."""
    pytest.importorskip("foxglove")
    pytest.importorskip("mcap")
    from dataclasses import replace

    from hll.config import DEFAULT
    from hll.sim import Simulator
    from hll.viz.export import export_recording
    from hll.viz.publisher import VizPublisher

    mount = (0.08, -0.02)
    robot = replace(DEFAULT.sim.robot, sonar_mount=mount)
    cfg = replace(
        DEFAULT,
        sim=replace(DEFAULT.sim, robot=robot),
        follow=replace(DEFAULT.follow, sonar_mount=mount),
    )
    rec_dir, live, exported = tmp_path / "rec", tmp_path / "live.mcap", tmp_path / "exp.mcap"
    platform = SimPlatform(Simulator("corridor", seed=0, config=cfg.sim))
    with VizPublisher(mcap=str(live), offset=100.0) as pub:
        run_loop(platform, cycles=2, config=cfg, record=str(rec_dir), observer=pub, log=pub.log)
    export_recording(str(rec_dir), str(exported), offset=100.0)
    for path in (live, exported):
        channels, messages = _read_mcap(path)
        schema = channels["/tf"][2]
        tfs = _field_numbers(schema, "FrameTransforms")["transforms"]
        tf = _field_numbers(schema, "FrameTransform")
        vec = _field_numbers(schema, "Vector3")
        seen = []
        for topic, _, data in messages:
            if topic != "/tf":
                continue
            for raw in _fields(data)[tfs]:
                f = _fields(raw)
                if f[tf["child_frame_id"]] == [b"sonar"]:
                    t = _fields(f[tf["translation"]][0])
                    seen.append(tuple(_double(t[vec[k]][0]) if vec[k] in t else 0.0 for k in "xy"))
        assert seen and all(np.allclose(s, mount) for s in seen), (path.name, seen)


@pytest.mark.parametrize("bad", [[1.5, 0.0], [0.1], ["a", 0.0], [True, 0.0], 0.08, None])
def test_export_refuses_a_malformed_sonar_mount(bad, tmp_path):
    pytest.importorskip("foxglove")
    pytest.importorskip("mcap")
    from hll.viz.export import export_recording

    rec_dir = tmp_path / "rec"
    run_loop(_sim(), cycles=1, method="newton", record=str(rec_dir), log=lambda s: None)
    meta = json.loads((rec_dir / "meta.json").read_text())
    (rec_dir / "meta.json").write_text(json.dumps({**meta, "sonar_mount": bad}))
    with pytest.raises(ValueError, match="sonar_mount"):
        export_recording(str(rec_dir), str(tmp_path / "e.mcap"))


def test_hll_export_mcap_command(tmp_path, capsys):
    pytest.importorskip("foxglove")
    pytest.importorskip("mcap")
    from hll.cli import main

    rec_dir = tmp_path / "rec"
    run_loop(_sim(), cycles=2, method="newton", record=str(rec_dir), log=lambda s: None)
    out = tmp_path / "run.mcap"
    assert main(["export-mcap", str(rec_dir), "-o", str(out)]) == 0
    assert "2 cycles written" in capsys.readouterr().out
    _, messages = _read_mcap(out)
    assert sum(t == "/sonar/scan" for t, _, _ in messages) == 4
    # dated when recorded: meta.json's time, give or take the run
    first = min(lt for _, lt, _ in messages) / 1e9
    assert abs(first - os.path.getmtime(rec_dir / "meta.json")) < 60


def test_export_mcap_of_something_else_is_refused(tmp_path, capsys):
    pytest.importorskip("foxglove")
    from hll.cli import main

    assert main(["export-mcap", str(tmp_path), "-o", str(tmp_path / "x.mcap")]) == 2
    assert "not a recording" in capsys.readouterr().err
    (tmp_path / "meta.json").write_text("{}")
    (tmp_path / "cycles.jsonl").write_text('{"cycle": 0}\n')
    assert main(["export-mcap", str(tmp_path), "-o", str(tmp_path / "x.mcap")]) == 2
    assert "not a recording" in capsys.readouterr().err


def test_export_of_an_empty_recording_is_refused(tmp_path):
    pytest.importorskip("foxglove")
    pytest.importorskip("mcap")
    from hll.viz.export import export_recording

    (tmp_path / "meta.json").write_text("{}")
    (tmp_path / "cycles.jsonl").write_text("")
    with pytest.raises(ValueError, match="no cycle recorded"):  # as --replay refuses it
        export_recording(str(tmp_path), str(tmp_path / "e.mcap"))


# -- the layout ----------------------------------------------------------------------------


def test_the_shipped_layout_opens_the_channels():
    layout = json.loads((files("hll") / "data" / "foxglove-layout.json").read_text())
    panels = layout["configById"]
    assert {p.split("!")[0] for p in panels} == {"3D", "Plot", "RosOut"}

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(panels)
    topics = set(_topics())
    three_d = panels["3D!hll"]
    assert set(three_d["topics"]) <= topics and "/sonar/scan" in three_d["topics"]
    assert three_d["followTf"] in ("base_link", "world", "sonar")
    assert panels["RosOut!hll"]["topicToRender"] == "/log"
    assert {p["value"].split(".")[0] for p in panels["Plot!hll"]["paths"]} == {"/cmd"}


def _topics() -> List[str]:
    """The channels' topics, read from hll/viz/scene.py's source (no SDK needed)."""
    import ast

    src = (files("hll") / "viz" / "scene.py").read_text()
    for node in ast.walk(ast.parse(src)):
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "TOPICS":
            return list(ast.literal_eval(node.value))
    raise AssertionError("TOPICS not found")
