"""The moving-legs matching protocol (hll.experiments.matching) and leg point placement."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from hll.config import DEFAULT
from hll.experiments import matching
from hll.pipeline import PLACEMENTS, extract_legs, leg_points
from hll.scan import Scan
from hll.sim import leg_pair_scan

FAST = replace(DEFAULT, match=replace(DEFAULT.match, max_fev=200))


def _apply(z, pts):
    c, s = math.cos(z[2]), math.sin(z[2])
    return np.asarray(pts) @ np.array([[c, s], [-s, c]]) + z[:2]  # R(phi) m + t


@pytest.fixture(scope="module")
def pairs():
    return matching.make_pairs("room", 4, (0.10, 18.0), seed=3)


def test_pairs_carry_the_exact_z_of_a_rigid_re_sensed_motion(pairs):
    assert len(pairs) == 4
    for p in pairs:
        assert np.all(np.abs(p.z[:2]) <= 0.10) and abs(p.z[2]) <= math.radians(18.0)
        ref, cur = np.array(p.ref.truth["legs_robot"]), np.array(p.cur.truth["legs_robot"])
        assert np.allclose(_apply(p.z, cur), ref, atol=1e-12)  # z maps current onto reference
        assert p.ref.truth["held"] and p.cur.truth["held"]
        assert p.legs_moved == pytest.approx(np.mean(np.hypot(*(cur - ref).T)))
        d = np.hypot(cur[:, 0], cur[:, 1])  # the displaced legs stay in view
        assert np.all((d >= matching.LEG_RANGE[0]) & (d <= matching.LEG_RANGE[1]))
        labels = p.cur.truth["labels"]
        assert sum(lab in ("leg0", "leg1") for lab in labels) >= 3  # and are re-sensed
    assert max(p.legs_moved for p in pairs) > 0.03  # the legs really moved
    again = matching.make_pairs("room", 4, (0.10, 18.0), seed=3)
    assert all(np.array_equal(a.z, b.z) for a, b in zip(pairs, again))
    assert all(np.array_equal(a.cur.ranges, b.cur.ranges, equal_nan=True)
               for a, b in zip(pairs, again))  # fmt: skip


def test_oracle_segments_are_runs_of_one_target_leg():
    labels = [None, "leg0", "leg0", "leg1", "static", "leg1", "leg1", "cat", "leg0"]
    scan = Scan(np.linspace(-1, 1, 9), np.full(9, 0.5), truth={"labels": labels})
    assert matching.oracle_segments(scan) == [(1, 2), (3, 3), (5, 6), (8, 8)]


def test_summary_separates_extraction_failures_from_matching_failures():
    e = np.array(
        [
            [0.01, 0.02, 0.01],  # success
            [0.01, 0.01, 0.20],  # rotation fails
            [0.10, 0.01, 0.01],  # translation fails
            [np.inf, np.inf, np.inf],  # matched, no estimate
            [np.nan, np.nan, np.nan],  # no legs in a scan
        ]
    )
    s = matching.summarise(e)
    assert s["legs"] == pytest.approx(0.8)
    assert s["success"] == pytest.approx(0.2) and s["given_legs"] == pytest.approx(0.25)
    assert s["trans_ok"] == pytest.approx(0.5) and s["rot_ok"] == pytest.approx(0.5)
    assert s["med_phi"] == pytest.approx(0.01)


def test_evaluate_oracle_and_efblr_on_a_few_pairs(pairs):
    res = matching.evaluate(pairs, ["newton", "cednlgsa"], FAST, seed=0)
    assert set(res) == {(x, m) for x in matching.EXTRACTIONS for m in ("newton", "cednlgsa")}
    for e in res.values():
        assert e.shape == (4, 4)  # errors and the status ok flag
    # the global search finds most of these small motions on the true leg readings
    s = matching.summarise(res[("oracle", "cednlgsa")])
    assert s["legs"] == 1.0 and s["trans_ok"] >= 0.5


def test_main_writes_the_report(tmp_path, capsys):
    out = tmp_path / "m.md"
    rc = matching.main(["--pairs", "2", "--envs", "corridor", "--boxes", "0.05:9",
                        "--methods", "newton", "--variants", "default", "circle",
                        "--out", str(out)])  # fmt: skip
    assert rc == 0
    text = out.read_text()
    assert "python -m hll.experiments.matching" in text and "| corridor | ±0.05 m / ±9° |" in text
    assert "| circle |" in text and "given legs" in text
    assert text.strip() in capsys.readouterr().out


def test_set_changes_the_config_every_variant_starts_from(tmp_path, monkeypatch, capsys):
    seen = []

    def spy(jobs, envs, *args, config, **kwargs):
        seen.append(config)
        return matching.run(envs, *args, config=config, **kwargs)

    monkeypatch.setattr(matching, "run_jobs", spy)
    argv = ["--pairs", "2", "--envs", "corridor", "--boxes", "0.05:9", "--methods", "newton",
            "--variants", "default", "--out", str(tmp_path / "m.md")]  # fmt: skip
    assert matching.main(argv + ["--set", "ndt.cell_size=0.05", "match.centres=off"]) == 0
    assert seen[-1].ndt.cell_size == 0.05 and seen[-1].match.centres == "off"
    text = (tmp_path / "m.md").read_text()
    assert "--set ndt.cell_size=0.05 match.centres=off" in text
    # the tables say what they ran with, not "Defaults"
    assert "### Defaults with ndt.cell_size=0.05, match.centres=off, per environment" in text
    assert matching.main(argv) == 0
    assert seen[-1] == matching.DEFAULT
    assert "### Defaults, per environment" in (tmp_path / "m.md").read_text()
    capsys.readouterr()
    assert matching.main(argv + ["--set", "ndt.cell_sise=0.05"]) == 2
    assert "cell_size" in capsys.readouterr().err  # the nearest name is offered


def test_axis_placement_is_the_beam_axis_and_the_pipeline_default():
    scan = leg_pair_scan([(0.45, 0.12), (0.40, -0.10)])
    segs = [(0, len(scan) - 1)]
    pts = leg_points(scan, segs)
    v = scan.valid
    expect = np.column_stack((scan.ranges[v] * np.cos(scan.bearings[v]),
                              scan.ranges[v] * np.sin(scan.bearings[v])))  # fmt: skip
    assert np.allclose(pts, expect)
    assert DEFAULT.match.point_placement in PLACEMENTS
    with pytest.raises(ValueError):
        leg_points(scan, segs, replace(DEFAULT, match=replace(DEFAULT.match, point_placement="x")))


@pytest.mark.parametrize("mode", ["compress", "circle"])
def test_beam_aware_placement_shrinks_the_arc_to_the_leg(mode):
    leg, rad = np.array([0.50, 0.05]), 0.075
    scan = leg_pair_scan([leg], leg_radius=rad)
    segs = [(int(np.flatnonzero(scan.valid)[0]), int(np.flatnonzero(scan.valid)[-1]))]
    cfg = replace(DEFAULT, match=replace(DEFAULT.match, point_placement=mode))
    axis, placed = leg_points(scan, segs), leg_points(scan, segs, cfg)
    assert len(placed) == len(axis)
    span = lambda p: np.ptp(np.arctan2(p[:, 1], p[:, 0]))  # noqa: E731
    assert span(axis) > math.radians(30)  # the cone smears the leg over 30+ degrees
    assert span(placed) < 0.5 * span(axis)
    dist = np.hypot(*(placed - leg).T)
    if mode == "circle":  # on the leg circle, facing the sensor
        assert np.allclose(dist, rad, atol=0.01)
    else:
        assert np.all(dist < 2 * rad)
    assert np.hypot(*(placed.mean(0) - leg)) < np.hypot(*(axis.mean(0) - leg))


def test_pipeline_uses_the_configured_placement(pairs):
    cfg = replace(DEFAULT, match=replace(DEFAULT.match, point_placement="circle"))
    p = next(p for p in pairs if extract_legs(p.ref, p.cur)[0].target is not None)
    a, _ = extract_legs(p.ref, p.cur)
    b, _ = extract_legs(p.ref, p.cur, config=cfg)
    assert np.allclose(b.points, leg_points(p.ref, a.target.segments, cfg))
    assert len(a.points) == len(b.points) and not np.allclose(a.points, b.points)


def test_oracle_leg_segments_are_each_legs_longest_run():
    labels = [None, "leg1", "leg1", "leg0", "leg1", "leg1", "leg1", "static", "leg0", "leg0"]
    scan = Scan(np.linspace(-1, 1, 10), np.full(10, 0.5), truth={"labels": labels})
    assert matching.oracle_leg_segments(scan) == [(4, 6), (8, 9)]
    scan.truth["labels"] = [None] * 8
    assert matching.oracle_leg_segments(scan) == []


def test_centres_variant_takes_the_closed_form_on_oracle_legs(pairs):
    cfg = matching.VARIANTS["centres"][1](FAST)
    assert cfg.match.centres == "closed" and DEFAULT.match.centres == "symfit"
    sndt = replace(FAST, match=replace(FAST.match, centres="off"))
    base = matching.evaluate(pairs, ["newton"], sndt, seed=0, extractions=["oracle"])
    res = matching.evaluate(pairs, ["newton"], cfg, seed=0, extractions=["oracle"])
    e, e0 = res[("oracle", "newton")], base[("oracle", "newton")]
    assert e.shape == (4, 4) and np.all(np.isfinite(e))
    assert not np.allclose(e, e0)  # the centres, not sNDT, gave these
    assert np.median(e[:, 2]) < 0.075  # the closed form finds the rotation on these pairs


def test_make_pairs_names_a_world_without_a_person():
    from hll.sim.environments import environment
    from hll.sim.world import with_actors

    alone = with_actors(environment("room"), person=None)
    with pytest.raises(ValueError, match="'room' has no person"):
        matching.make_pairs(alone, 1, (0.10, 18.0), seed=3)


def test_oracle_segments_need_the_simulators_ground_truth():
    real = Scan(np.radians([-10.0, 0.0, 10.0]), np.array([0.5, 0.4, 0.5]))
    with pytest.raises(ValueError, match="no ground truth"):
        matching.oracle_segments(real)
    with pytest.raises(ValueError, match="no ground truth"):
        matching.oracle_leg_segments(real)
