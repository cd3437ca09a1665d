"""Bad scan files and bad robot configs: one clear error naming the file, never a traceback.

The corpus is ``tests/data/bad/`` (its README says what is wrong with each
file); FIFOs, devices and files over the size limit are made here in
``tmp_path``.  Each file goes through ``Scan.from_csv`` / ``from_npz`` and
through ``hll match`` (exit 2, one line on stderr), ``--motion`` and ``hll
plot``.  The robot configs go through ``load_robot_config`` (a
``ConfigError`` naming the key) and ``python -m hll.run`` (exit 2, one line).
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from hll.cli import example_paths, main
from hll.hardware import ConfigError, load_robot_config
from hll.scan import MAX_SCAN_BYTES, Scan, ScanFileError, load_scan

BAD = Path(__file__).parent / "data" / "bad"

#: corpus file -> a fragment of its ScanFileError
CORPUS = {
    "truncated.npz": "not an hll scan NPZ",
    "empty.npz": "not an hll scan NPZ",
    "not_a_zip.npz": "not an hll scan NPZ",
    "wrong_shape.npz": "bearings_rad must be a 1-D real array, got shape (5, 2)",
    "timestamp_array.npz": "timestamp_s must be a real scalar",
    "missing_ranges.npz": "no array 'ranges_m'",
    "complex.npz": "of complex128",
    "strings.npz": "bearings_rad must be a 1-D real array",
    "length_mismatch.npz": "differ in length",
    "negative_range.npz": "index 1",
    "empty.csv": "no header",
    "fullwidth.csv": ":2: not a number",
    "arabic_digits.csv": ":2: not a number",
    "underscore.csv": ":2: not a number",
    "timestamp_underscore.csv": "timestamp_s is not a number",
    "complex.csv": ":2: not a number",
    "complex_j.csv": ":2: not a number",
    "utf16.csv": "not UTF-8 text",
    "binary.csv": "not UTF-8 text",
    "no_header.csv": ":1: expected header",
}


def test_the_corpus_is_all_here():
    on_disk = {p.name for p in BAD.iterdir() if p.suffix in (".csv", ".npz")}
    assert on_disk == set(CORPUS) | {"bom.csv"}


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_bad_file_raises_scan_file_error_naming_it(name):
    with pytest.raises(ScanFileError) as ei:
        load_scan(BAD / name)
    msg = str(ei.value)
    assert str(BAD / name) in msg and CORPUS[name] in msg and "\n" not in msg


def test_python_float_would_have_read_them():
    # the refusals are of text float() takes: the point of the strict parser
    assert float("4_5") == float("\uff14\uff15") == 45.0 and float("\u0663") == 3.0


def test_a_byte_order_mark_is_accepted():
    s = Scan.from_csv(BAD / "bom.csv")
    np.testing.assert_allclose(s.ranges[:2], [0.45, 0.445])
    assert math.isnan(s.ranges[2])


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_hll_match_exits_2_with_one_line(name, capsys):
    good = example_paths()[0]
    path = str(BAD / name)
    for argv in ([path, good], [good, path], [good, good, "--motion", path]):
        assert main(["match", *argv]) == 2
        line = _one_line(capsys)
        assert line.startswith("hll match: ") and name in line


def test_hll_plot_exits_2_with_one_line(tmp_path, capsys):
    good = example_paths()[0]
    for name in ("truncated.npz", "fullwidth.csv"):
        assert main(["plot", good, str(BAD / name), "-o", str(tmp_path / "p.png")]) == 2
        assert name in _one_line(capsys)
    assert not (tmp_path / "p.png").exists()


# -- files that are not files, or too large ----------------------------------------------


def _fifo(tmp_path: Path, name: str) -> Path:
    p = tmp_path / name
    os.mkfifo(p)
    return p


def _sparse(tmp_path: Path, name: str) -> Path:
    p = tmp_path / name
    with open(p, "wb") as fh:  # a hole: no disk used, but stat says 9 MiB
        fh.truncate(MAX_SCAN_BYTES + 1)
    return p


SPECIAL = {
    "fifo.csv": (_fifo, "a FIFO"),
    "fifo.npz": (_fifo, "a FIFO"),
    "huge.csv": (_sparse, "over the limit"),
    "huge.npz": (_sparse, "over the limit"),
    "dir.csv": (lambda t, n: (t / n).mkdir() or t / n, "a directory"),
}


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX")
@pytest.mark.parametrize("name", sorted(SPECIAL))
def test_fifos_devices_and_huge_files_are_refused_before_reading(tmp_path, name, capsys):
    make, says = SPECIAL[name]
    path = make(tmp_path, name)
    with pytest.raises(ScanFileError, match=says):  # a FIFO with no writer: would block
        load_scan(path)
    assert main(["match", str(path), example_paths()[0]]) == 2
    assert says in _one_line(capsys)


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_dev_zero_is_refused_at_once():
    for reader in (Scan.from_csv, Scan.from_npz):
        with pytest.raises(ScanFileError, match="a character device"):
            reader("/dev/zero")


def test_a_small_zip_that_unpacks_huge_is_refused(tmp_path):
    p = tmp_path / "bomb.npz"
    big = np.zeros(MAX_SCAN_BYTES // 8 + 1)  # compresses to kilobytes
    np.savez_compressed(p, bearings_rad=big, ranges_m=big, timestamp_s=0.0)
    assert p.stat().st_size < 100_000
    with pytest.raises(ScanFileError, match="unpacks to"):
        Scan.from_npz(p)


def _valid_npz() -> bytes:
    buf = io.BytesIO()
    Scan([-0.1, 0.0, 0.1], [0.5, float("nan"), 0.6], timestamp=2.0, times=[2, 2.1, 2.2]).to_npz(buf)
    return buf.getvalue()


VALID_NPZ = _valid_npz()


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    cut=st.integers(0, len(VALID_NPZ)),
    flips=st.lists(st.tuples(st.integers(0, len(VALID_NPZ) - 1), st.integers(0, 255)), max_size=8),
)
def test_a_mangled_npz_reads_or_raises_scan_file_error(tmp_path_factory, cut, flips):
    data = bytearray(VALID_NPZ)
    for i, b in flips:
        data[i] = b
    p = tmp_path_factory.mktemp("npz") / "s.npz"
    p.write_bytes(bytes(data[:cut]) if cut < len(data) // 2 else bytes(data))
    try:
        s = Scan.from_npz(p)
    except ScanFileError as exc:
        assert str(p) in str(exc)
        return
    assert len(s.bearings) == len(s.ranges)


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=12))
@example("\x85#\x80")  # NEL: str.splitlines broke the line there (found by this test in CI)
def test_a_range_cell_is_a_plain_decimal_or_refused(tmp_path_factory, cell):
    f = tmp_path_factory.mktemp("cell") / "c.csv"
    f.write_text(f"angle_deg,range_cm\n0,{cell}\n", encoding="utf-8")
    try:
        s = Scan.from_csv(f)
    except ScanFileError:
        return
    text = cell.strip()
    # what was read is ASCII text that means that number
    assert text == "" or (text.isascii() and "_" not in text and "j" not in text.lower())
    if text and not math.isnan(s.ranges[0]):
        assert s.ranges[0] == pytest.approx(float(text) / 100)


# -- exit codes and the output path ----------------------------------------------------------


def test_match_exit_codes(tmp_path, capsys, monkeypatch):
    ref, cur = example_paths()
    assert main(["match", ref, cur]) == 0
    wall = tmp_path / "wall.csv"  # no legs in either scan: read and matched, not ok
    wall.write_text("angle_deg,range_cm\n" + "".join(f"{a},{150}\n" for a in range(-90, 91, 3)))
    capsys.readouterr()
    assert main(["match", str(wall), str(wall)]) == 1
    assert capsys.readouterr().err == ""
    assert main(["match", str(tmp_path / "missing.csv"), cur]) == 2
    _one_line(capsys)

    import hll.pipeline

    def bug(*a, **k):
        raise RuntimeError("boom")

    monkeypatch.setattr(hll.pipeline, "localize_scans", bug)
    assert main(["match", ref, cur]) == 3
    line = _one_line(capsys)
    assert "internal error RuntimeError: boom" in line
    monkeypatch.setenv("HLL_DEBUG", "1")
    with pytest.raises(RuntimeError):
        main(["match", ref, cur])


@pytest.mark.parametrize(
    "out, says",
    [
        ("missing/dir/p.png", "no directory"),
        ("p.xyz", "unknown figure format"),
        (".", "is a directory"),
    ],
)
def test_plot_checks_its_output_before_the_work(tmp_path, capsys, monkeypatch, out, says):
    import hll.pipeline

    def work(*a, **k):
        raise AssertionError("the work ran before the output path was checked")

    monkeypatch.setattr(hll.pipeline, "localize_scans", work)
    ref, cur = example_paths()
    assert main(["plot", ref, cur, "-o", str(tmp_path / out)]) == 2
    assert says in _one_line(capsys)


# -- robot configs ---------------------------------------------------------------------------

#: (table, key, value) out of range; the error must name the key
OUT_OF_RANGE = [
    ("pigpio", "timeout_s", "inf"),
    ("pigpio", "timeout_s", "nan"),
    ("pigpio", "timeout_s", "3600"),
    ("sonar", "timeout_s", "inf"),
    ("sonar", "timeout_s", "0.001"),  # shorter than the echo from 0.8 m
    ("sonar", "cycle_s", "inf"),
    ("sonar", "cycle_s", "-1"),
    ("sonar", "max_range_m", "inf"),
    ("sonar", "max_range_m", "40"),
    ("sonar", "min_range_m", "nan"),
    ("sonar", "samples", "1000000000000"),
    ("sonar", "samples", "0"),
    ("sonar", "temperature_c", "nan"),
    ("sonar", "trigger_us", "1000000"),
    ("servo", "min_angle_deg", "-720"),
    ("servo", "max_angle_deg", "inf"),
    ("servo", "seconds_per_60deg", "inf"),
    ("servo", "settle_margin_s", "1e9"),
    ("servo", "frame_us", "1000000000"),
    ("sweep", "step_deg", "inf"),
    ("sweep", "step_deg", "1e-9"),
    ("sweep", "step_deg", "nan"),
    ("sweep", "start_deg", "-720"),
    ("sweep", "stop_deg", "720"),
    ("sweep", "start_deg", "nan"),
    ("drive", "wheel_base_m", "inf"),
    ("drive", "max_wheel_speed_m_s", "inf"),
    ("drive", "max_linear_m_s", "1e300"),
    ("drive", "max_angular_rad_s", "nan"),
    ("drive", "timeout_s", "inf"),
    ("drive", "timeout_s", "-1"),
]


@pytest.mark.parametrize("table, key, value", OUT_OF_RANGE)
def test_each_field_has_a_sane_range(tmp_path, table, key, value):
    f = tmp_path / "robot.toml"
    f.write_text(f"[{table}]\n{key} = {value}\n")
    with pytest.raises(ConfigError) as ei:
        load_robot_config(f)
    msg = str(ei.value)
    assert str(f) in msg and f"[{table}] {key}:" in msg and "\n" not in msg


def test_a_sweep_of_half_degrees_over_a_full_turn_is_the_longest(tmp_path):
    f = tmp_path / "robot.toml"
    f.write_text("[sweep]\nstart_deg = -180\nstop_deg = 180\nstep_deg = 0.5\n")
    assert len(load_robot_config(f).sweep.angles_deg()) == 721


CONFIG_FILES = {
    "utf16.toml": (lambda p: p.write_text("[sonar]\nsamples = 3\n", encoding="utf-16"), "UTF-8"),
    "binary.toml": (lambda p: p.write_bytes(bytes(range(256))), "UTF-8"),
    "huge_int.toml": (lambda p: p.write_text("[sonar]\nsamples = " + "9" * 5000), "TOML"),
    "big_float.toml": (lambda p: p.write_text("[sonar]\ntimeout_s = " + "9" * 400), "too large"),
    "fifo.toml": (lambda p: os.mkfifo(p), "a FIFO"),
    "huge.toml": (lambda p: open(p, "wb").truncate(2 << 20), "over the limit"),
}


@pytest.mark.parametrize("name", sorted(CONFIG_FILES))
def test_unreadable_configs_are_config_errors(tmp_path, name):
    p = tmp_path / name
    make, says = CONFIG_FILES[name]
    make(p)
    with pytest.raises(ConfigError, match=says) as ei:
        load_robot_config(p)
    assert str(p) in str(ei.value)


def test_hll_run_reports_a_bad_config_on_the_robot(tmp_path, capsys, monkeypatch):
    import hll.run

    f = tmp_path / "robot.toml"
    f.write_text("[sweep]\nstep_deg = 1e-9\n")
    monkeypatch.setattr(hll.run, "on_raspberry_pi", lambda: True)
    assert hll.run.main(["--config", str(f), "--cycles", "1"]) == 2
    line = _one_line(capsys)
    assert "[sweep] step_deg" in line and str(f) in line


def test_hll_run_validates_a_config_given_with_sim(tmp_path, capsys):
    import hll.run
    from hll.hardware import example_config_path

    bad = tmp_path / "robot.toml"
    bad.write_text("[sonar]\nsamples = 1000000000000\n")
    assert hll.run.main(["--sim", "--config", str(bad), "--cycles", "1"]) == 2
    assert "[sonar] samples" in _one_line(capsys)
    argv = ["--sim", "--config", example_config_path(), "--cycles", "1", "--method", "newton"]
    assert hll.run.main(argv) == 0
    assert "is valid, but not used in simulation" in capsys.readouterr().out
