"""Fixed-seed outputs that a refactor must reproduce.

``python tools/golden.py check`` runs a small fixed-seed Table II campaign and
a fixed-seed ``python -m hll.run --json`` summary and compares them, every
field but wall-clock times, with the files stored under
``tests/data/golden/<machine>-<backend>/``: text and integers exactly, real
numbers to :data:`REL_TOL`.  A new NumPy or CPU changes the last bits of
sums (seen 2026-12-23: 1 ulp in the run's errors, 5e-14 relative in Table
II's dx); a change of behaviour moves them by far more.  ``python tools/golden.py write``
stores them anew: do that only for a change that is *meant* to alter results,
and say so in the commit.  ``tests/test_golden.py`` runs the check.

Floating-point results differ between the two backends and between CPU
architectures (FMA on aarch64), hence one folder per machine and backend.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Dict, List

ROOT = Path(__file__).resolve().parent.parent
REL_TOL = 1e-9
"""Relative tolerance of real numbers in :func:`compare` (absolute below 1e-15)."""
RUN_ARGS = ["--sim", "--cycles", "4", "--seed", "3"]
TABLE2_ARGS = (
    "--methods newton dnlgsa cednlgsa gwo --reps 1 --pairs 1 --envs corridor --experiments 1 3"
    " --seed 5 --jobs 1 --no-progress"
).split()


def golden_dir() -> Path:
    """The folder of this machine's and backend's golden files."""
    backend = "pure" if os.environ.get("HLL_PURE", "").strip() not in ("", "0") else "cython"
    return ROOT / "tests" / "data" / "golden" / f"{platform.machine()}-{backend}"


def _drop_wall_clock_csv(text: str) -> str:
    rows = list(csv.DictReader(io.StringIO(text)))
    out = io.StringIO()
    if rows:
        names = [k for k in rows[0] if k != "time_s"]
        w = csv.DictWriter(out, names, extrasaction="ignore", lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    return out.getvalue()


def _drop_wall_clock_json(summary: Dict) -> Dict:
    return {k: v for k, v in summary.items() if not k.startswith("t_")}


def produce(workdir: Path) -> Dict[str, str]:
    """Run both fixed-seed commands in ``workdir``; their comparable outputs by file name."""
    env = dict(os.environ)
    run_json = workdir / "run.json"
    subprocess.run(
        [sys.executable, "-m", "hll.run", *RUN_ARGS, "--json", str(run_json)],
        cwd=workdir,
        env=env,
        check=True,
        stdout=subprocess.DEVNULL,
    )
    out = workdir / "t2"
    subprocess.run(
        [sys.executable, "-m", "hll.cli", "experiment", "table2", "--out", str(out), *TABLE2_ARGS],
        cwd=workdir,
        env=env,
        check=True,
        stdout=subprocess.DEVNULL,
    )
    summary = _drop_wall_clock_json(json.loads(run_json.read_text()))
    return {
        "run.json": json.dumps(summary, indent=1, sort_keys=True) + "\n",
        "table2_runs.csv": _drop_wall_clock_csv((out / "table2_runs.csv").read_text()),
    }


def _same_value(a: str, b: str) -> bool:
    """Whether two fields are equal: exactly, or as real numbers to :data:`REL_TOL`."""
    if a == b:
        return True
    try:
        x, y = float(a), float(b)
    except ValueError:
        return False
    if not all(any(c in v.lower() for c in ".e") for v in (a, b)):
        return False  # an integer on either side: exactly
    return math.isclose(x, y, rel_tol=REL_TOL, abs_tol=1e-15)


def _fields(name: str, text: str) -> List[str]:
    """The file's fields in order, each as text: CSV cells, or the JSON's scalars."""
    if name.endswith(".json"):
        out: List[str] = []

        def walk(v: object, key: str) -> None:
            if isinstance(v, dict):
                for k in sorted(v):
                    walk(v[k], f"{key}/{k}")
            elif isinstance(v, list):
                for i, x in enumerate(v):
                    walk(x, f"{key}[{i}]")
            else:
                out.extend([key, json.dumps(v)])

        walk(json.loads(text), "")
        return out
    return [cell for row in csv.reader(io.StringIO(text)) for cell in [*row, "\n"]]


def compare(got: Dict[str, str], folder: Path) -> List[str]:
    """Names of the files in ``got`` that differ from ``folder``'s (see :data:`REL_TOL`)."""
    bad = []
    for name, text in got.items():
        a, b = _fields(name, text), _fields(name, (folder / name).read_text())
        if len(a) != len(b) or not all(_same_value(x, y) for x, y in zip(a, b)):
            bad.append(name)
    return bad


def main(argv: List[str]) -> int:
    mode = argv[0] if argv else "check"
    folder = golden_dir()
    with tempfile.TemporaryDirectory() as tmp:
        got = produce(Path(tmp))
    if mode == "write":
        folder.mkdir(parents=True, exist_ok=True)
        for name, text in got.items():
            (folder / name).write_text(text)
        print(f"wrote {folder}")
        return 0
    if not folder.is_dir():
        print(f"no golden files for {folder.name}")
        return 2
    bad = compare(got, folder)
    print("identical" if not bad else f"differ: {bad}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
