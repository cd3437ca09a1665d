import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hll.scan import Scan, ScanFileError, load_scan


def test_points_follow_rep103():
    s = Scan(np.radians([0.0, 90.0, -90.0, 45.0]), [0.5, 0.2, 0.3, np.nan])
    p = s.points()
    assert p.shape == (3, 2)
    np.testing.assert_allclose(p, [[0.5, 0.0], [0.0, 0.2], [0.0, -0.3]], atol=1e-15)
    assert s.valid.tolist() == [True, True, True, False]


def test_csv_roundtrip(tmp_path):
    s = Scan(np.radians(np.arange(-90, 91, 2.0)), np.linspace(0.02, 0.8, 91), timestamp=12.5)
    r = s.ranges.copy()
    r[[3, 7]] = np.nan
    s = Scan(s.bearings, r, timestamp=12.5)
    s.to_csv(tmp_path / "a.csv")
    back = Scan.from_csv(tmp_path / "a.csv")
    np.testing.assert_allclose(back.bearings, s.bearings, atol=1e-8)
    np.testing.assert_allclose(back.ranges, s.ranges, atol=1e-6)
    assert np.isnan(back.ranges[[3, 7]]).all()
    assert back.timestamp == 12.5


def test_npz_roundtrip_is_exact(tmp_path):
    s = Scan(np.random.default_rng(0).uniform(-2, 2, 50), np.full(50, np.nan), timestamp=3.0)
    s.to_npz(tmp_path / "a.npz")
    back = load_scan(tmp_path / "a.npz")
    assert np.array_equal(back.bearings, s.bearings)
    assert np.isnan(back.ranges).all() and back.timestamp == 3.0


def test_csv_comments_empty_and_nan(tmp_path):
    f = tmp_path / "s.csv"
    f.write_text(
        "# made by hand\n# timestamp_s: 4\nangle_deg,range_cm\n"
        "# mid comment\n-90,\n0,nan\n90,35.5\n"
    )
    s = Scan.from_csv(f)
    assert s.timestamp == 4.0
    assert np.isnan(s.ranges[:2]).all() and s.ranges[2] == pytest.approx(0.355)
    np.testing.assert_allclose(s.bearings, np.radians([-90, 0, 90]))


@pytest.mark.parametrize(
    "body, line",
    [
        ("angle,range\n0,1\n", 1),
        ("angle_deg,range_cm\n0,1\n5,x\n", 3),
        ("angle_deg,range_cm\n0,1,2\n", 2),
        ("angle_deg,range_cm\n0,-4\n", 2),
        ("angle_deg,range_cm\ninf,4\n", 2),
        ("angle_deg,range_cm\n0,inf\n", 2),
    ],
)
def test_malformed_csv_names_file_and_line(tmp_path, body, line):
    f = tmp_path / "bad.csv"
    f.write_text(body)
    with pytest.raises(ScanFileError, match=rf"bad\.csv:{line}:"):
        Scan.from_csv(f)


def test_missing_header_and_missing_file(tmp_path):
    f = tmp_path / "empty.csv"
    f.write_text("# nothing\n")
    with pytest.raises(ScanFileError, match="empty.csv: no header"):
        Scan.from_csv(f)
    with pytest.raises(ScanFileError, match="nope.csv: cannot read"):
        Scan.from_csv(tmp_path / "nope.csv")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    with pytest.raises(ScanFileError, match="junk.npz"):
        load_scan(junk)


@pytest.mark.parametrize(
    "b, r",
    [([0.0, 1.0], [0.5]), ([np.nan], [0.5]), ([0.0], [-0.1]), ([0.0], [np.inf])],
)
def test_invalid_scans_raise(b, r):
    with pytest.raises(ValueError):
        Scan(b, r)


def test_scan_arrays_are_read_only():
    s = Scan([0.0], [0.5])
    with pytest.raises(ValueError):
        s.ranges[0] = 1.0


@settings(max_examples=150, deadline=None)
@given(st.text(alphabet="angle_dr,cm0123456789.-+ \n#naif:e", max_size=200))
def test_fuzzed_csv_reads_or_raises_scan_file_error(tmp_path_factory, text):
    f = tmp_path_factory.mktemp("fz") / "f.csv"
    f.write_text(text)
    try:
        s = Scan.from_csv(f)
    except ScanFileError:
        return
    assert len(s.bearings) == len(s.ranges)
    assert all(math.isnan(v) or v >= 0 for v in s.ranges)


def test_per_reading_times_round_trip_and_date_readings(tmp_path):
    s = Scan([-0.1, 0.0, 0.1], [0.5, float("nan"), 0.7], timestamp=3.0, times=[3.0, 3.06, 3.12])
    assert s.time_of([0, 2]) == pytest.approx(3.06)
    assert Scan([0.0], [0.5], timestamp=2.0).time_of([0]) == 2.0  # no times: the timestamp
    for path in (tmp_path / "s.csv", tmp_path / "s.npz"):
        s.to_csv(path) if path.suffix == ".csv" else s.to_npz(path)
        back = load_scan(path)
        np.testing.assert_array_equal(back.times, s.times)
    with pytest.raises(ValueError, match="times"):
        Scan([0.0, 0.1], [0.5, 0.5], times=[1.0])
    with pytest.raises(ValueError, match="times must be finite"):
        Scan([0.0], [0.5], times=[float("nan")])
    bad = tmp_path / "bad.csv"
    bad.write_text("angle_deg,range_cm,time_s\n0,50,inf\n")
    with pytest.raises(ScanFileError, match="bad.csv:2: time must be finite"):
        Scan.from_csv(bad)
    bad.write_text("angle_deg,range_cm,time_s\n0,50\n")
    with pytest.raises(ScanFileError, match="bad.csv:2: expected 3 fields"):
        Scan.from_csv(bad)


def test_sector_bearings_keep_their_width_at_the_ends():
    from hll.scan import sector_bearings

    b = np.arange(-90.0, 91.0, 2.0)
    mid = sector_bearings(b, 10.0, 60.0)
    assert mid[0] == -50.0 and mid[-1] == 70.0
    edge = sector_bearings(b, 80.0, 60.0)  # shifted inwards, still 120° wide
    assert edge[0] == -30.0 and edge[-1] == 90.0
    assert np.array_equal(sector_bearings(b, 0.0, 95.0), b)  # wider than the sweep
    with pytest.raises(ValueError):
        sector_bearings(b, np.nan, 60.0)
    with pytest.raises(ValueError):
        sector_bearings(b, 0.0, 0.0)
