import json
import platform

import numpy as np
import pytest

from hll.cli import example_paths, main
from hll.config import DEFAULT
from hll.match import STATUSES
from hll.scan import Scan


def test_example_paths_are_shipped():
    for p in example_paths():
        assert len(Scan.from_csv(p).points()) >= 20


def test_match_example_json(capsys):
    assert main(["match", "--example", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "ok"
    assert {"dx_m", "dy_m", "phi_rad", "cov", "nfev", "backend"} <= set(out)
    # the example's legs moved by (3.0 cm, -2.0 cm, 6 deg); the sonar arcs follow the sensor,
    # so the estimate is near, not equal: translation within 2 cm, rotation within 5 deg
    assert abs(out["dx_m"] - 0.03) < 0.02 and abs(out["dy_m"] + 0.02) < 0.02
    assert abs(out["phi_rad"] - 0.1047) < 0.0873


def test_match_text_and_x0(capsys):
    ref, cur = example_paths()
    assert main(["match", ref, cur, "--x0", "1", "-1", "2"]) == 0
    text = capsys.readouterr().out
    assert "status   ok" in text and "dx" in text and "phi" in text


def test_bad_file_is_a_clear_error(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("angle_deg,range_cm\n0,abc\n")
    assert main(["match", str(bad), str(bad)]) == 2
    assert "bad.csv:2:" in capsys.readouterr().err


def test_unknown_method_and_missing_args(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["match", "--example", "--method", "nope"])
    assert exc.value.code == 2 and "invalid choice" in capsys.readouterr().err
    assert main(["match"]) == 2
    with pytest.raises(SystemExit):
        main([])


def test_match_pipeline_reports_patterns_and_no_extract(capsys):
    assert main(["match", "--example", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["pattern_reference"] == "TLT" and out["pattern_current"] == "TLT"
    assert main(
        ["match", "--example", "--json", "--no-extract", "--method", "gwo", "--seed", "1"]
    ) in (0, 1)
    out = json.loads(capsys.readouterr().out)
    assert out["pattern_reference"] is None and out["method"] == "gwo" and out["nfev"] == 1000


def test_experiment_dispatch(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["experiment", "table1", "--help"])
    assert exc.value.code == 0 and "--seeds" in capsys.readouterr().out


def test_simulate_writes_scans_that_match(tmp_path, capsys):
    out = tmp_path / "sim"
    argv = ["simulate", "--env", "corridor", "--scans", "2", "--seed", "1", "--out", str(out)]
    assert main(argv) == 0
    capsys.readouterr()
    assert (out / "truth.json").exists()
    a, b = sorted(out.glob("scan_*.csv"))
    scan = Scan.from_csv(a)
    servo = DEFAULT.sim.servo
    assert len(scan) == round((servo.stop_deg - servo.start_deg) / servo.step_deg) + 1
    assert scan.times is not None and np.all(np.diff(scan.times) > 0)
    assert main(["match", str(a), str(b), "--json"]) in (0, 1)
    assert json.loads(capsys.readouterr().out)["status"] in STATUSES


def test_plot_writes_a_figure(tmp_path, capsys):
    ref, cur = example_paths()
    out = tmp_path / "pair.png"
    assert main(["plot", ref, cur, "-o", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG" and "figure written" in capsys.readouterr().out
    assert main(["plot", str(tmp_path / "missing.csv"), cur]) == 2


#: ``hll match --example --method M --seed 7 --json`` before issue 18 (the then
#: default: the paper's sNDT), per backend: dx, dy, phi, fun, nfev, converged_fev.
BEFORE_ISSUE_18 = {
    ("cython", "newton"): (
        0.027502611012871724, -0.01170063102222143, 0.05741519338438416,
        -77.87658987920345, 14, 10,
    ),
    ("cython", "cednlgsa"): (
        0.027145881583575563, -0.008560215887178438, 0.06395600101960852,
        -79.56346849771882, 1000, 651,
    ),
    ("pure", "newton"): (
        0.027502611012830674, -0.011700631022620533, 0.05741519338590834,
        -77.87658987920341, 16, 10,
    ),
    ("pure", "cednlgsa"): (
        0.027238169783778715, -0.00895735442030196, 0.06517636424017333,
        -79.55927494319472, 1000, 644,
    ),
}  # fmt: skip


@pytest.mark.parametrize("method", ["newton", "cednlgsa"])
def test_paper_reproduces_the_former_default(method, capsys):
    """The same z, score and convergence evaluation; real numbers to 1e-9 relative,
    since a new NumPy moves their last bits (2026-12-24: 1e-15 in the pure dx), and
    ``nfev`` within 2: Newton's stopping test after convergence compares steps near
    ``xtol`` and a last bit moved it from 16 to 17 evaluations (pure backend).

    The figures are x86-64's.  Elsewhere (aarch64 fuses multiply-adds) the
    last bits differ from the first step and CEDNLGSA's search amplifies
    them (arm64 under qemu, 2026-12-24: 0.07 mm in dx, 4e-4 rad in phi):
    there the same answer to 1 mm and 2 mrad, the same status."""
    from hll import backend

    assert main(["match", "--example", "--paper", "--method", method, "--seed", "7",
                 "--json"]) == 0  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    *reals, nfev, converged_fev = BEFORE_ISSUE_18[(backend(), method)]
    got = [out["dx_m"], out["dy_m"], out["phi_rad"], out["fun"]]
    assert out["status"] == "ok" and out["converged"] and out["registration"] == "sndt"
    if platform.machine() != "x86_64":
        assert got == pytest.approx(reals, abs=1e-3)
        assert abs(got[2] - reals[2]) < 2e-3
        return
    assert got == pytest.approx(reals, rel=1e-9, abs=1e-12)
    assert out["converged_fev"] == converged_fev
    assert abs(out["nfev"] - nfev) <= (0 if backend() == "cython" else 2)


def test_centres_flag_takes_every_mode_and_refuses_paper_with_it(capsys):
    from hll.cli import CENTRES
    from hll.match import CENTRE_MODES

    assert set(CENTRES) == set(CENTRE_MODES)
    for mode in ("off", "closed"):
        assert main(["match", "--example", "--centres", mode, "--json"]) in (0, 1)
        out = json.loads(capsys.readouterr().out)
        assert out["status"] in STATUSES
    with pytest.raises(SystemExit) as exc:
        main(["match", "--example", "--paper", "--centres", "off"])
    assert exc.value.code == 2 and "not allowed with" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["match", "--example", "--centres", "nope"])


def test_plot_shows_the_leg_centres_when_they_gave_z(tmp_path, monkeypatch):
    from dataclasses import replace

    import matplotlib.figure

    from hll.pipeline import localize_scans
    from hll.plot import plot_pair
    from hll.sim import leg_pair_scan

    rng = np.random.default_rng(0)
    ref = leg_pair_scan([(0.45, 0.12), (0.38, -0.15)], rng=rng)
    cur = leg_pair_scan([(0.50, 0.16), (0.40, -0.10)], rng=rng, timestamp=6.0)
    drawn = []

    def keep(fig, path, **kw):
        ax = fig.axes[3]
        drawn.append((ax.get_title(), ax.get_legend_handles_labels()[1]))

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", keep)
    for mode in ("closed", "off"):
        cfg = replace(DEFAULT, match=replace(DEFAULT.match, centres=mode))
        plot_pair(localize_scans(ref, cur, config=cfg), str(tmp_path / f"{mode}.png"))
    (t_closed, l_closed), (t_off, l_off) = drawn
    assert "leg-centre registration" in t_closed and "sNDT" in t_off
    assert {"reference leg centres", "current leg centres"} <= set(l_closed)
    assert not any("centres" in label for label in l_off)
