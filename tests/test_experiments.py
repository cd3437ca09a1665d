"""The Table II / Table III reproductions on a reduced scale (a few seconds)."""

from __future__ import annotations

import csv
import json
import math
import os
import sys
from dataclasses import replace

import numpy as np
import pytest

from hll.config import PAPER, with_motion_error
from hll.experiments import report, table2, table3
from hll.match import STATUSES

ENV = "corridor"
METHODS = ("newton", "gwo", "dnlgsa")
EXPERIMENTS = (1, 5)
REPS = 2
CFG = replace(PAPER, experiment=replace(PAPER.experiment, pairs_per_env=2))  # Table II runs PAPER
N_RUNS = len(EXPERIMENTS) * REPS * len(METHODS) * len(table2.PROTOCOLS)


def campaign(out, **kw):
    cfg = kw.pop("config", CFG)
    args = dict(envs=[ENV], reps=REPS, methods=METHODS, experiments=EXPERIMENTS, progress=False)
    args.update(kw)
    return table2.run_campaign(str(out), config=cfg, **args)


def numbers(rows):
    """Rows by key, without the wall time (the only column allowed to differ)."""
    return {table2.row_key(r): {k: v for k, v in r.items() if k != "time_s"} for r in rows}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("t2ref")
    camp = campaign(out)
    return out, camp


def test_csv_schema_and_content(reference):
    out, camp = reference
    with open(os.path.join(out, table2.CSV_NAME), newline="") as fh:
        header = next(csv.reader(fh))
    assert tuple(header) == table2.COLUMNS
    rows = camp.rows
    assert len(rows) == N_RUNS and camp.ran == N_RUNS and camp.skipped == 0
    assert len({table2.row_key(r) for r in rows}) == N_RUNS
    assert len(camp.pairs[ENV]) == 2
    ex = CFG.experiment
    for r in rows:
        assert r["status"] in STATUSES
        assert r["correct"] in ("0", "1") and r["positive"] in ("0", "1")
        assert (r["positive"] == "1") == (r["status"] == "ok")
        assert 1 <= int(r["nfev"]) <= ex.max_fev
        k = int(r["experiment"])
        half = np.array([ex.errors_m[k - 1]] * 2 + [math.radians(ex.errors_deg[k - 1])])
        x0 = np.array([float(r[c]) for c in ("x0_dx", "x0_dy", "x0_phi")])
        assert np.all(np.abs(x0) <= half)
        z = np.array([float(r[c]) for c in ("dx", "dy", "phi")])
        if r["correct"] == "1":
            assert np.all(np.abs(z) < [ex.tp_xy, ex.tp_xy, ex.tp_phi])
        elif np.all(np.isfinite(z)):
            assert np.any(np.abs(z) >= [ex.tp_xy, ex.tp_xy, ex.tp_phi])
        if r["method"] != "newton" and np.all(np.isfinite(z)):
            centre = np.zeros(3) if r["protocol"] == "paper" else x0
            assert np.all(np.abs(z - centre) <= half + 1e-12)  # stayed in its box
    # every method of one (experiment, rep) got the same guess and seed
    guesses = {}
    for r in rows:
        g = (r["x0_dx"], r["x0_dy"], r["x0_phi"], r["seed"])
        assert guesses.setdefault((r["experiment"], r["rep"]), g) == g
    # Newton does not depend on the protocol
    by = numbers(rows)
    for key, r in by.items():
        if key[4] == "newton" and key[0] == "paper":
            other = by[("offset",) + key[1:]]
            assert {k: v for k, v in r.items() if k != "protocol"} == {
                k: v for k, v in other.items() if k != "protocol"
            }


def test_search_boxes():
    spec = table2.RunSpec("paper", ENV, 0, 1, 0, "gwo", 1, (0.02, -0.03, 0.1), (0.05, 0.05, 0.2))
    assert np.allclose(table2.search_box(spec), [[-0.05, 0.05], [-0.05, 0.05], [-0.2, 0.2]])
    off = replace(spec, protocol="offset")
    assert np.allclose(table2.search_box(off), [[-0.03, 0.07], [-0.08, 0.02], [-0.1, 0.3]])
    assert table2.search_box(replace(spec, method="newton")) is None


def test_resume_after_interruption_gives_the_same_numbers(tmp_path, reference):
    _, ref = reference
    part = campaign(tmp_path, max_runs=5, jobs=2)
    assert part.ran == 5 and len(part.rows) == 5
    path = tmp_path / table2.CSV_NAME
    with open(path, "a") as fh:  # killed in the middle of writing a line
        fh.write("paper,corridor,0,1,0,gwo,123,0.05")
    again = campaign(tmp_path)
    assert again.skipped == 5 and again.ran == N_RUNS - 5
    keys = [table2.row_key(r) for r in again.rows]
    assert len(keys) == len(set(keys)) == N_RUNS
    assert numbers(again.rows) == numbers(ref.rows)  # deterministic, order-free
    done = campaign(tmp_path)  # nothing left to do
    assert done.ran == 0 and done.skipped == N_RUNS and len(done.rows) == N_RUNS


def test_a_campaign_of_another_identity_is_refused(tmp_path):
    campaign(tmp_path, methods=("newton",), experiments=(1,), reps=1)
    other = replace(CFG, experiment=replace(CFG.experiment, seed=1))
    with pytest.raises(ValueError, match="fresh --out"):
        campaign(tmp_path, methods=("newton",), experiments=(1,), reps=1, config=other)
    with pytest.raises(ValueError, match="unknown methods"):
        campaign(tmp_path, methods=("simplex",))


def test_summary_definitions():
    def row(correct, positive, phi, cf, fun=-50.0, t=0.01):
        return {"protocol": "paper", "method": "gwo", "experiment": "2", "correct": correct,
                "positive": positive, "phi": repr(phi), "converged_fev": cf, "time_s": repr(t),
                "nfev": "1000", "env": ENV, "pair": "0", "fun": repr(fun), "status": "ok",
                "dx": "0.0", "dy": "0.0"}  # fmt: skip

    rows = [row("1", "1", 0.01, "100", fun=-60.0), row("1", "1", -0.03, "300"),
            row("0", "1", 0.5, "50", fun=-70.0), row("1", "0", 0.02, ""),
            row("0", "0", float("nan"), "", fun=float("nan"))]  # fmt: skip
    s = table2.summarize_rows(rows)[("paper", "gwo", 2)]
    assert (s.n, s.tp, s.fp, s.fn, s.tn) == (5, 2, 1, 1, 1)
    assert s.mae_phi == pytest.approx((0.01 + 0.03 + 0.5) / 3)  # over positives
    assert s.mae_phi_correct == pytest.approx((0.01 + 0.03 + 0.02) / 3)
    # phi* = 0.01, the lowest SF among correct runs (not the wrong -70 one)
    assert s.mae_phi_opt == pytest.approx((0.0 + 0.04 + 0.01) / 3)
    assert s.speed == pytest.approx(200.0)  # over true positives only
    assert s.pct(s.tp) == pytest.approx(40.0)
    glob = table2.sf_optima(rows)[(ENV, 0)]
    assert glob["fun"] == -70.0 and glob["phi"] == 0.5


def test_markdown_layout_and_figure(reference):
    out, camp = reference
    text = table2.write_report(camp, "test", CFG)
    assert os.path.exists(out / table2.MD_NAME)
    for p in table2.PROTOCOLS:
        assert os.path.getsize(out / f"fig8_{p}.png") > 10_000
        assert f"## Protocol `{p}`" in text
        env_table = table2.markdown_by_env(camp.rows, p, 5, METHODS).splitlines()
        assert env_table[0] == f"| Approach | {ENV} correct % |" and len(env_table) == 2 + 3
    stats = table2.summarize_rows(camp.rows)
    md = table2.markdown_table2(stats, "offset", experiments=EXPERIMENTS).splitlines()
    ncol = 1 + 3 * len(EXPERIMENTS)
    assert md[0].count("|") == ncol + 1 and md[1] == "|" + "---|" * ncol
    assert "### Per environment, Experiment 5" in text
    assert "E1 Accuracy MAE (rad)" in md[0] and "E5 Time (s)" in md[0]
    labels = [line.split("|")[1].strip() for line in md[2:]]
    assert labels == ["HLL-sNDT", "HLL-DNLGSA-sNDT", "HLL-GWO-sNDT"]  # the paper's row order
    newton = md[2].split("|")[2:-1]
    assert len(newton) == ncol - 1
    assert newton[0].strip().endswith("(2.31E-02)") and newton[1].strip().endswith("(016)")
    assert newton[3].strip().endswith("(7.64E-02)")  # Experiment 5's paper value


def test_dask_scheduler_without_dask_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask", None)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    spec = table2.RunSpec("paper", ENV, 0, 1, 0, "newton", 1, (0.0, 0.0, 0.0), (0.05, 0.05, 0.1))
    pts = np.zeros((3, 2))
    with pytest.raises(SystemExit, match="dask.distributed"):
        list(table2.execute([((spec,), pts, pts, CFG)], scheduler="tcp://127.0.0.1:1"))


def test_table3_scenario_and_report(tmp_path):
    s = table3.run_scenario(ENV, str(tmp_path), cycles=3, seed=0, config=CFG)
    assert s["map"] == "Map1" and s["method"] == "cednlgsa"
    assert 1 <= s["cycles"] <= 3 and s["reason"] in ("cycles", "lost", "duration")
    assert sum(s["statuses"].values()) == s["cycles"]
    for k in ("path_length_m", "time_s", "robot_path_mae_x_m", "robot_path_rmse_m"):
        assert math.isfinite(s[k]) and s[k] >= 0
    assert os.path.getsize(tmp_path / s["png"]) > 10_000
    md = table3.markdown([s]).splitlines()
    row = next(line for line in md if line.startswith("| Map1"))
    assert row.count("|") == 7 and "(13.01)" in row and "(0.0652)" in row


def test_report_index(tmp_path):
    assert report.main(["--out", str(tmp_path), "--quick", "--skip", "table2", "table3"]) == 0
    idx = (tmp_path / "README.md").read_text()
    assert "[table1.md](table1.md)" in idx and "quick" in idx
    assert "MT-PRNG" in (tmp_path / "table1.md").read_text()


def _csv_without_wall_time(out):
    """The runs CSV's lines (header included) without ``time_s``, the only column that may
    differ between two runs of one campaign."""
    with open(os.path.join(out, table2.CSV_NAME), newline="") as fh:
        rows = list(csv.reader(fh))
    drop = rows[0].index("time_s")
    return [r[:drop] + r[drop + 1 :] for r in rows]


def test_dask_backend_gives_the_csv_of_joblib(tmp_path, reference):
    """``--scheduler``: the campaign on a dask.distributed LocalCluster (in-process, no
    network) writes the CSV of the joblib (loky) run, line for line (CI: ``.[dist]``)."""
    distributed = pytest.importorskip("dask.distributed")
    ref_out, _ = reference
    joblib_out, dask_out = tmp_path / "joblib", tmp_path / "dask"
    campaign(joblib_out, jobs=2)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        assert cluster.scheduler_address.startswith("inproc://")  # no socket opened
        camp = campaign(dask_out, scheduler=cluster.scheduler_address)
        ran_there = sum(w.state.executed_count for w in cluster.workers.values())
    assert ran_there > 0  # the runs went through the cluster, not this process
    assert camp.ran == N_RUNS and len(camp.rows) == N_RUNS
    csv_joblib = _csv_without_wall_time(joblib_out)
    assert len(csv_joblib) == 1 + N_RUNS
    assert _csv_without_wall_time(dask_out) == csv_joblib
    assert _csv_without_wall_time(ref_out) == csv_joblib  # and of the in-process run


def test_table3_repetitions_add_a_robustness_table(tmp_path):
    out = table3.run_table3(
        str(tmp_path), envs=[ENV], cycles=5, duration=10.0, seed=0, config=CFG, reps=2
    )
    assert [s["rep"] for s in out] == [0, 1] and out[0]["seed"] != out[1]["seed"]
    assert out[0]["png"] and out[1]["png"] is None  # a map for the first only
    for s in out:
        assert 0.0 <= s["track_ok_fraction"] <= 1.0 and isinstance(s["track_end_ok"], bool)
    md = (tmp_path / "table3.md").read_text()
    robustness = md[md.index("Robustness over seeds") :].splitlines()
    row = next(line for line in robustness if line.startswith("| Map1"))
    ran = sum(s["reason"] == "duration" for s in out)
    assert ran >= 1  # 10 s of following: two cycles, then "duration"
    kept = sum(s["reason"] == "duration" and s["track_end_ok"] for s in out)
    assert row.startswith(f"| Map1 (corridor) | 2 | {ran}/2 | {kept}/2 |")
    assert json.loads((tmp_path / "table3.json").read_text())[1]["rep"] == 1
    from hll.experiments import compare

    c = compare.compare_runs(*(compare.load_runs(str(tmp_path)),) * 2)  # the real file's fields
    assert (c.total.runs, c.total.kept_base, c.total.won, c.total.lost) == (2, kept, 0, 0)
    with pytest.raises(ValueError, match="reps"):
        table3.run_table3(str(tmp_path), envs=[ENV], cycles=1, config=CFG, reps=0)


def assert_fixes_the_true_person(sim, source) -> None:
    """Two loop cycles on ``sim`` fed by ``source``: fixes made, every one the true person."""
    from hll.loop import run_loop
    from hll.platform import SimPlatform

    fixes = []

    def spy(tracker, pose, exs, config):
        out = source(tracker, pose, exs, config)
        fixes.extend(out)
        return out

    run_loop(SimPlatform(sim), cycles=2, method="newton", log=lambda s: None, fix_source=spy)
    assert fixes and all(src == "oracle" for _, _, src in fixes)
    for t, p, _ in fixes:  # noise 0: the true person, at the beam's time
        np.testing.assert_allclose(p, sim.legs_world(t).mean(axis=0), atol=1e-12)


def test_follow_oracle_feeds_the_loop_the_truth(capsys):
    from hll.experiments import follow_oracle
    from hll.sim import Simulator

    sim = Simulator(ENV, seed=0)
    source = follow_oracle.oracle_fixes(sim, 0.0, np.random.default_rng(0))
    assert_fixes_the_true_person(sim, source)
    argv = ["--envs", ENV, "--seeds", "1", "--cycles", "2", "--noise", "0.05"]
    assert follow_oracle.main(argv) == 0
    out = capsys.readouterr().out
    assert "| the loop's own | 1 |" in out and "| truth + 5 cm noise | 1 |" in out
    assert follow_oracle.main(["--noise", "-1"]) == 2


def test_follow_oracle_set_reaches_every_run(monkeypatch, capsys):
    from hll.experiments import follow_oracle

    seen = []

    def spy(env, seed, cycles, noise, config):
        seen.append(config)
        return dict(env=env, seed=seed, noise=noise, cycles=1, completed=True, on_person=1.0)

    monkeypatch.setattr(follow_oracle, "run_one", spy)
    argv = ["--envs", ENV, "--seeds", "1", "--cycles", "1", "--noise", "0.05"]
    assert follow_oracle.main(argv + ["--set", "follow.distance=0.25"]) == 0
    assert len(seen) == 2 and all(c.follow.distance == 0.25 for c in seen)
    assert follow_oracle.main(argv + ["--set", "follow.distanse=0.25"]) == 2
    assert "distance" in capsys.readouterr().err


def test_truth_choice_takes_the_candidate_nearest_the_truth_or_none():
    """The association ceiling's referee: of the loop's own candidates, the one on the person."""
    from types import SimpleNamespace

    from hll.experiments.follow_oracle import truth_choice

    legs = np.zeros((4, 2, 2))
    legs[:, 0], legs[:, 1] = [0.5, -0.1], [0.5, 0.1]  # the pair's centre at (0.5, 0)
    ex = SimpleNamespace(scan=SimpleNamespace(truth={"legs_robot_per_reading": legs.tolist()}))
    decoy = (0.01, np.array([0.5, 0.4]), np.array([0, 1]), "legs")  # nearest the prediction
    person = (0.20, np.array([0.52, 0.03]), np.array([2, 3]), "cluster")
    choose = truth_choice(0.35)
    assert choose(ex, [decoy, person]) is person
    assert choose(ex, [decoy]) is None  # 0.4 m off the person: no fix at all
    assert truth_choice(0.5)(ex, [decoy]) is decoy
    assert choose(ex, []) is None


def test_truth_placed_moves_the_chosen_fix_to_the_truth_one_leg_fixes_alone_if_asked():
    """The placement ceiling: the truth's choice, at the truth; one-leg fixes alone on request."""
    from types import SimpleNamespace

    from hll.experiments.follow_oracle import one_leg, truth_placed

    legs = np.zeros((4, 2, 2))
    legs[:, 0], legs[:, 1] = [0.5, -0.1], [0.5, 0.1]  # the pair's centre at (0.5, 0)
    labels = ["leg0", "leg0", "leg0", "leg1"]
    truth = {"legs_robot_per_reading": legs.tolist(), "labels": labels}
    ex = SimpleNamespace(scan=SimpleNamespace(truth=truth))
    near_leg = (0.0, np.array([0.5, -0.1]), np.array([0, 1]), "legs")  # one leg: 0.1 m off
    pair = (0.0, np.array([0.55, 0.0]), np.array([2, 3]), "cluster")  # both legs: 5 cm off
    assert one_leg(ex, near_leg[2]) and not one_leg(ex, pair[2])
    for cand in (near_leg, pair):
        got = truth_placed()(ex, [cand])
        assert got[0] == cand[0] and got[2] is cand[2] and got[3] == cand[3]
        np.testing.assert_allclose(got[1], [0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(truth_placed(only_one_leg=True)(ex, [near_leg])[1], [0.5, 0.0])
    assert truth_placed(only_one_leg=True)(ex, [pair]) is pair  # both legs: its own place
    far = (0.0, np.array([0.5, 0.5]), np.array([0, 1]), "legs")
    assert truth_placed()(ex, [far]) is None  # beyond max_error: no fix, as truth_choice


def test_table3_oracle_association_fixes_the_true_person_and_says_so(tmp_path):
    """``--association oracle``: every fix is the simulator's person, and the report says so."""
    from hll.sim import Simulator

    assert table3._fix_source("oracle") is None  # without a simulator: the name checked only
    sim = Simulator(ENV, seed=1)
    assert_fixes_the_true_person(sim, table3._fix_source("oracle", sim))
    s = table3.run_scenario(
        ENV, str(tmp_path), cycles=1, seed=0, config=CFG, plot=False, association="oracle"
    )
    assert s["association"] == "oracle"
    assert "(fixes: the true person in every sweep" in table3.markdown([dict(s, rep=0)])
    assert "(fixes:" not in table3.markdown([dict(s, rep=0, association="config")])
    drifting = with_motion_error(CFG, 0.1)  # the loop's frame is dead reckoning: refused
    with pytest.raises(ValueError, match="exact drive"):
        table3.run_table3(str(tmp_path), envs=[ENV], config=drifting, association="oracle")


def test_table3_association_truth_runs_the_loop_on_its_own_candidates(tmp_path):
    s = table3.run_scenario(
        ENV, str(tmp_path), cycles=2, seed=0, config=CFG, plot=False, association="truth"
    )
    assert s["association"] == "truth" and 1 <= s["cycles"] <= 2
    with pytest.raises(ValueError, match="association"):
        table3.run_scenario(ENV, str(tmp_path), cycles=1, config=CFG, association="psychic")
