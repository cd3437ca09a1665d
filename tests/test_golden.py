"""Fixed-seed results stay bit for bit what they were (tools/golden.py).

A change meant to alter results regenerates the files with
``python tools/golden.py write`` (once per backend) and says so; any other
change must leave them identical.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("golden", ROOT / "tools" / "golden.py")
golden = importlib.util.module_from_spec(spec)
spec.loader.exec_module(golden)


def test_fixed_seed_outputs_are_unchanged(tmp_path):
    folder = golden.golden_dir()
    if not folder.is_dir():
        pytest.skip(f"no golden files for {folder.name} (tools/golden.py write makes them)")
    got = golden.produce(tmp_path)
    assert golden.compare(got, folder) == []


def test_compare_tolerates_last_bits_only(tmp_path):
    (tmp_path / "r.json").write_text('{"a": 0.1, "n": 3, "s": "ok"}')
    (tmp_path / "t.csv").write_text("k,x\n1,0.25\n")
    same = {"r.json": '{"a": 0.10000000000000002, "n": 3, "s": "ok"}', "t.csv": "k,x\n1,0.25\n"}
    assert golden.compare(same, tmp_path) == []
    for name, text in [
        ("r.json", '{"a": 0.1001, "n": 3, "s": "ok"}'),  # a real change
        ("r.json", '{"a": 0.1, "n": 4, "s": "ok"}'),  # integers exactly
        ("r.json", '{"a": 0.1, "n": 3.0, "s": "ok"}'),  # an integer became a real
        ("r.json", '{"a": 0.1, "n": 3, "s": "no"}'),
        ("r.json", '{"a": 0.1, "n": 3}'),
        ("t.csv", "k,x\n2,0.25\n"),
        ("t.csv", "k,x\n1,0.25\n1,0.25\n"),
    ]:
        assert golden.compare({name: text}, tmp_path) == [name], text
