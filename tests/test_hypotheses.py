"""Association hypotheses (hll.hypotheses): the followed track, the alternatives, the wiring."""

from __future__ import annotations

import copy
from dataclasses import replace

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from hll.config import DEFAULT, FollowConfig, paper_loop
from hll.hypotheses import Hypotheses, _Branch
from hll.loop import run_loop
from hll.pipeline import extract_legs
from hll.platform import SimPlatform
from hll.sim import Simulator
from hll.tracking import PersonTracker, track_scans


def _config(**follow):
    return replace(DEFAULT, follow=replace(DEFAULT.follow, **follow))


@pytest.fixture(scope="module")
def walk(walking_pairs):
    """The walking pairs (conftest) extracted, with the legs at each second sweep's end."""
    return [
        (pose, extract_legs(ref, cur), sim.legs_world(cur.timestamp))
        for pose, ref, cur, sim in walking_pairs
    ]


def _cycle(source, tracker, pose, exs, config):
    fixes = source(tracker, pose, exs, config)
    if not fixes:  # as the loop does
        tracker.miss(exs[-1].scan.timestamp)
    return fixes


def test_without_a_switch_the_followed_track_is_the_nearest_association(walk):
    cfg = _config(switch_margin=1e9)
    a, b = PersonTracker(cfg.follow), PersonTracker(cfg.follow)
    hyp = Hypotheses()
    n_alt = 0
    for pose, exs, _ in walk:
        fa = _cycle(track_scans, a, pose, exs, cfg)
        fb = _cycle(hyp, b, pose, exs, cfg)
        assert [(f[0], f[2]) for f in fa] == [(f[0], f[2]) for f in fb]
        np.testing.assert_allclose(b.x, a.x, atol=1e-12)
        np.testing.assert_allclose(b.P, a.P, atol=1e-12)
        assert hyp.branches[0].track is b  # the loop's tracker is the followed one
        assert len(hyp.branches) <= cfg.follow.hypotheses
        n_alt += len(hyp.branches) - 1
    assert n_alt > 0  # alternatives were kept all along


def test_an_alternative_that_keeps_finding_the_person_takes_over(walk):
    """The followed track sits 0.6 m beside the person (it took a decoy); the
    alternative on the person gains with every leg fix and takes over."""
    cfg = DEFAULT
    pose, exs, legs = walk[2]
    t0 = exs[0].scan.timestamp - 1.0
    person = legs.mean(axis=0)
    heading = np.array([np.cos(pose[2]), np.sin(pose[2])])
    off = person + 0.6 * np.array([-heading[1], heading[0]])  # beside them, not in the gate
    wrong, right = PersonTracker(cfg.follow), PersonTracker(cfg.follow)
    for trk, p in ((wrong, off), (right, person)):  # standing there for 10 s: a narrow gate
        for dt in np.arange(-10.0, 0.1, 0.5):
            trk.update(t0 + dt, p, sigma=0.03)
    right.static_map = wrong.static_map
    for margin, expect_on_person in ((DEFAULT.follow.switch_margin, True), (1e9, False)):
        tracker = copy.deepcopy(wrong)
        hyp = Hypotheses()
        alt = copy.deepcopy(right)
        alt.static_map = tracker.static_map
        hyp.branches = [_Branch(0.0, tracker, [], False), _Branch(-0.5, alt, [], False)]
        fixes = hyp(tracker, pose, exs, _config(switch_margin=margin))
        on_person = np.linalg.norm(tracker.position - person) < 0.2
        assert on_person == expect_on_person, (margin, tracker.position, person, off)
        if expect_on_person:
            assert fixes and all(np.linalg.norm(f[1] - person) < 0.25 for f in fixes)


def test_log_likelihood_is_the_innovations_gaussian():
    trk = PersonTracker(FollowConfig())
    trk.update(0.0, [1.0, 2.0])
    trk.update(1.0, [1.1, 2.0])
    t, fix, sigma = 2.5, np.array([1.3, 1.9]), 0.1
    _, cov = trk._propagated(t)
    want = multivariate_normal(trk.at(t), cov[:2, :2] + sigma**2 * np.eye(2)).logpdf(fix)
    assert trk.log_likelihood(t, fix, sigma) == pytest.approx(want, rel=1e-12)
    assert trk.log_likelihood(t, trk.at(t), sigma) > trk.log_likelihood(t, fix, sigma)


@pytest.mark.parametrize(
    "bad",
    [
        dict(hypotheses=0),
        dict(hypotheses=True),
        dict(hypotheses=2.0),
        dict(p_detect=(1.0, 0.2)),
        dict(p_detect=(0.9,)),
        dict(clutter=(0.5, 0.0, 2.0)),
        dict(clutter=(0.5, 2.0)),
        dict(p_detect=0.9),
        dict(switch_margin=-1.0),
        dict(switch_margin=float("nan")),
        dict(hypothesis_merge=-0.1),
    ],
)
def test_bad_hypothesis_settings_are_refused(bad):
    with pytest.raises(ValueError):
        FollowConfig(**bad)


def _records(config, fix_source=None):
    res = run_loop(
        SimPlatform(Simulator("corridor", seed=2)),
        cycles=3,
        method="newton",
        seed=2,
        config=config,
        log=lambda line: None,
        fix_source=fix_source,
    )
    return [(c.track, c.fix_sources, c.command) for c in res.cycles]


def test_settings_of_other_numeric_types_are_taken():
    FollowConfig(hypotheses=np.int64(3), p_detect=[0.9, 0.2], switch_margin=0)


def test_the_loop_keeps_hypotheses_by_default_and_not_in_the_papers_loop(monkeypatch):
    import hll.loop

    made = []

    class Spy(Hypotheses):
        def __init__(self) -> None:
            super().__init__()
            made.append(self)

    monkeypatch.setattr(hll.loop, "Hypotheses", Spy)
    assert DEFAULT.follow.hypotheses > 1
    assert paper_loop(DEFAULT).follow.hypotheses == 1
    got = _records(DEFAULT)
    assert len(made) == 1 and made[0].branches  # the run's own, and it was used
    assert got == _records(DEFAULT, Hypotheses())
    one = _config(hypotheses=1)
    assert _records(one) == _records(one, track_scans)
    assert len(made) == 1  # not with hypotheses 1


def test_the_static_memory_learns_before_the_first_fix(walk):
    """Cycles without a target still teach the static memory, as track_scans does."""
    import dataclasses

    a, b = PersonTracker(DEFAULT.follow), PersonTracker(DEFAULT.follow)
    hyp = Hypotheses()
    for pose, exs, _ in walk[:3]:
        blind = [dataclasses.replace(ex, target=None) for ex in exs]
        assert _cycle(track_scans, a, pose, blind, DEFAULT) == []
        assert _cycle(hyp, b, pose, blind, DEFAULT) == []
    assert a.static_map.cycles == b.static_map.cycles == 3
    assert a.static_map.known_points().shape == b.static_map.known_points().shape
