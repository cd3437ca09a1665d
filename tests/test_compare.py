"""hll experiment compare: Table III runs paired run for run, and the sign test."""

from __future__ import annotations

import json

import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.stats import binomtest

from hll.experiments import compare, table3
from hll.experiments.compare import compare_runs, kept, load_runs, sign_test


def _run(env, seed, ok, reason="duration", loop="ours"):
    return {"env": env, "map": env, "seed": seed, "loop": loop, "reason": reason,
            "track_end_ok": ok}  # fmt: skip


def _write(path, runs):
    path.write_text(json.dumps(runs))
    return str(path)


def test_sign_test_known_answers():
    assert sign_test(0, 0) == 1.0
    assert sign_test(3, 3) == 1.0
    assert sign_test(5, 0) == pytest.approx(2 / 32)  # both tails of 5 coin flips
    assert sign_test(0, 5) == pytest.approx(2 / 32)
    assert sign_test(25, 13) == pytest.approx(binomtest(25, 38).pvalue)
    with pytest.raises(ValueError):
        sign_test(-1, 2)


@given(st.integers(0, 150), st.integers(0, 150))
def test_sign_test_matches_scipy(won, lost):
    expected = 1.0 if won + lost == 0 else binomtest(won, won + lost).pvalue
    assert sign_test(won, lost) == pytest.approx(expected, rel=1e-9, abs=1e-300)


def test_kept_counts_as_table3_does():
    runs = [
        _run("room", 1, True),
        _run("room", 2, False),  # ran to the end on a chair
        _run("room", 3, True, reason="lost"),
        _run("room", 4, True, reason="cycles"),  # stopped by the cycle cap
    ]
    assert [kept(r) for r in runs] == [True, False, False, False]
    text = "\n".join(table3._robustness(runs + [dict(runs[0], seed=5)]))
    assert "| room | 5 | 3/5 | 2/5 |" in text  # its robustness table keeps the same two


def test_pairs_by_scenario_loop_and_seed():
    base = [_run("room", 1, True), _run("room", 2, False), _run("room", 3, True, "lost")]
    base += [_run("cat", 7, True), _run("cat", 7, False, loop="paper")]
    new = [_run("room", 2, True), _run("room", 3, True), _run("room", 1, False, "lost")]
    new += [_run("cat", 7, False, loop="paper"), _run("cat", 7, True)]  # order does not matter
    c = compare_runs(base, new)
    assert [tuple(r) for r in c.rows] == [
        ("room", "ours", 3, 1, 2, 2, 1, 1, 1),
        ("cat", "ours", 1, 1, 1, 0, 0, 0, 0),
        ("cat", "paper", 1, 0, 0, 0, 0, 0, 0),
    ]
    t = c.total
    assert (t.runs, t.kept_base, t.kept_new, t.won, t.lost) == (5, 2, 3, 2, 1)
    assert c.p_value == pytest.approx(1.0)
    text = compare.markdown_compare(c)
    assert "| room [ours] | 3 | 1 | 2 | 2 | 1 | 1 / 1 |" in text
    assert "| **all** | 5 | **2** | **3** | 2 | 1 | 1 / 1 |" in text


@given(st.lists(st.tuples(st.booleans(), st.booleans()), min_size=1, max_size=60))
def test_counts_are_consistent_and_symmetric(pairs):
    base = [_run("corridor", i, a) for i, (a, _) in enumerate(pairs)]
    new = [_run("corridor", i, b) for i, (_, b) in enumerate(pairs)]
    c, back = compare_runs(base, new), compare_runs(new, base)
    t, tb = c.total, back.total
    assert t.kept_new - t.kept_base == t.won - t.lost
    assert (tb.won, tb.lost) == (t.lost, t.won)
    assert c.p_value == back.p_value
    assert 0.0 < c.p_value <= 1.0
    same = compare_runs(base, base)
    assert (same.total.won, same.total.lost, same.p_value) == (0, 0, 1.0)


def test_unpaired_runs_are_refused_unless_partial():
    base = [_run("room", 1, True), _run("room", 2, True)]
    new = [_run("room", 1, False), _run("room", 9, True)]
    with pytest.raises(ValueError, match="1 base runs and 1 new runs have no partner"):
        compare_runs(base, new)
    c = compare_runs(base, new, strict=False)
    assert (c.total.runs, c.total.lost, c.only_base, c.only_new) == (1, 1, 1, 1)
    assert "Left out, without a partner: 1 base runs, 1 new runs." in compare.markdown_compare(c)
    with pytest.raises(ValueError, match="no run of one set pairs"):
        compare_runs(base, [_run("cat", 1, True)], strict=False)
    with pytest.raises(ValueError, match="appears twice"):
        compare_runs(base + base[:1], base)


@pytest.mark.parametrize(
    "content, match",
    [
        ("{not json", "not a table3.json"),
        ("{}", "non-empty list"),
        ("[]", "non-empty list"),
        ('[{"env": "room", "seed": 1}]', "run 0 is not a run summary"),
        ('[{"env": "room", "seed": "1", "reason": "lost"}]', "not an integer"),
        ('[{"env": "room", "seed": true, "reason": "lost"}]', "not an integer"),
    ],
)
def test_malformed_files_get_a_clear_error(tmp_path, content, match):
    path = tmp_path / "table3.json"
    path.write_text(content)
    with pytest.raises(ValueError, match=match):
        load_runs(str(path))
    with pytest.raises(ValueError, match="no such file"):
        load_runs(str(tmp_path / "missing"))
    (tmp_path / "bin.json").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ValueError, match="not a table3.json"):
        load_runs(str(tmp_path / "bin.json"))


def test_main_pools_seed_sets(tmp_path, capsys):
    (tmp_path / "a0").mkdir()
    (tmp_path / "b0").mkdir()
    a0 = _write(tmp_path / "a0" / "table3.json", [_run("room", 1, False)])
    _write(tmp_path / "b0" / "table3.json", [_run("room", 1, True)])
    a20 = _write(tmp_path / "a20.json", [_run("room", 21, False)])
    b20 = _write(tmp_path / "b20.json", [_run("room", 21, True)])
    out = tmp_path / "cmp.md"
    args = ["--base", str(tmp_path / "a0"), a20, "--new", str(tmp_path / "b0"), b20]
    assert compare.main(args + ["--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "base: a0, a20.json; new: b0, b20.json" in text
    assert "| room | 2 | 0 | 2 | 2 | 0 | 0 / 0 |" in text
    assert "p = 0.5." in text
    assert out.read_text().strip() == text.strip()
    assert compare.main(["--base", a0, "--new", b20]) == 2  # different seeds
    assert "no partner" in capsys.readouterr().err
    assert compare.main(["--base", a0, "--new", str(tmp_path / "nowhere")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_medians_of_the_accuracy_fields_over_paired_runs():
    base = [_run("room", i, True) for i in range(5)]
    new = [_run("room", i, True) for i in range(5)]
    for r, rmse in zip(base, (0.1, 0.3, None, float("nan"), 1.1)):  # None, NaN: left out
        r["track_rmse_m"] = rmse
    for r, rmse in zip(new, (0.2, 0.4, 0.6, 2.0, 0.5)):
        r["track_rmse_m"] = rmse
    base.append(_run("room", 99, True) | {"track_rmse_m": 5.0})  # unpaired: not counted
    c = compare_runs(base, new, strict=False)
    assert c.medians["track_rmse_m"] == pytest.approx((0.3, 0.5))  # medians, not means
    x_base, x_new = c.medians["robot_path_mae_x_m"]
    assert x_base != x_base and x_new != x_new  # no run has it: NaN
    text = compare.markdown_compare(c)
    assert "track RMSE 0.300 m / 0.500 m; robot-path MAE x — / —" in text
