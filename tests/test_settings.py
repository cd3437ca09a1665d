"""``--set SECTION.FIELD=VALUE``: :func:`hll.config.with_settings` and the CLIs that take it."""

from __future__ import annotations

from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hll.config import (
    DEFAULT,
    Config,
    MatchConfig,
    paper_loop,
    parse_setting,
    settings_clash,
    with_settings,
)


def test_settings_reach_any_field_at_any_depth():
    cfg = with_settings(
        DEFAULT,
        [
            "follow.accel_noise=0.005",
            "sim.gait.speed=0.08",
            "match.centres=off",
            "follow.gate=(0.3, 0.8)",
            "follow.track_sector=None",
            "follow.hypotheses=1",
            "follow.avoid=False",
            "follow.distance=1",  # an int for a float field
        ],
    )
    f = cfg.follow
    assert (f.accel_noise, f.gate, f.track_sector, f.hypotheses, f.avoid) == (
        0.005,
        (0.3, 0.8),
        None,
        1,
        False,
    )
    assert f.distance == 1.0 and isinstance(f.distance, float)
    assert cfg.sim.gait.speed == 0.08 and cfg.match.centres == "off"
    # everything else is untouched
    assert cfg.ndt == DEFAULT.ndt and cfg.sim.servo == DEFAULT.sim.servo


def test_a_setting_is_the_same_as_replace_and_the_last_one_wins():
    want = replace(DEFAULT, follow=replace(DEFAULT.follow, accel_noise=0.005))
    assert with_settings(DEFAULT, ["follow.accel_noise=0.005"]) == want
    assert with_settings(DEFAULT, ["follow.accel_noise=0.3", "follow.accel_noise=0.005"]) == want
    assert with_settings(DEFAULT, []) is DEFAULT
    # quoted strings and words alike; spaces around the parts are ignored
    assert with_settings(DEFAULT, [" match.centres = 'fit' "]).match.centres == "fit"


def test_parse_setting():
    assert parse_setting("follow.gate=(0.3,0.8)") == (("follow", "gate"), (0.3, 0.8))
    assert parse_setting("match.centres=symfit") == (("match", "centres"), "symfit")
    assert parse_setting("a.b=x=y") == (("a", "b"), "x=y")


@pytest.mark.parametrize(
    "text, says",
    [
        ("follow.acel_noise=1", "did you mean accel_noise"),
        ("folow.distance=1", "did you mean follow"),
        ("follow=1", "follow is a section"),
        ("follow.accel_noise.x=1", "is a value, not a section"),
        ("follow.accel_noise", "SECTION.FIELD=VALUE"),
        ("=3", "SECTION.FIELD=VALUE"),
        ("follow..x=1", "SECTION.FIELD=VALUE"),
        ("follow.accel_noise=abc", "follow.accel_noise is float"),
        ("follow.hypotheses=1.5", "follow.hypotheses is int"),
        ("follow.avoid=1", "follow.avoid is bool"),
        ("follow.gate=(1, 2, 3)", "takes 2 values"),
        ("follow.p_detect=(2, 0.5)", "p_detect must be two probabilities"),  # the section's check
        ("match.centres=bogus", "match.centres is one of off, closed"),
        ("chaos.scheme=implicit", "chaos.scheme is one of explicit, sequential"),
        ("experiment.table3_method=pso", "experiment.table3_method is one of newton, dnlgsa"),
        ("follow.sonar_mount=(2, 0)", "sonar_mount must be two offsets"),
    ],
)
def test_a_bad_setting_is_a_clear_error(text, says):
    with pytest.raises(ValueError) as err:
        with_settings(DEFAULT, [text])
    assert says in str(err.value)


def test_the_choices_are_the_ones_the_code_checks():
    from hll.chaos.volta import _SCHEMES
    from hll.match import CENTRE_MODES, STATUS_RULES
    from hll.pipeline import PLACEMENTS

    assert CENTRE_MODES is MatchConfig.CHOICES["centres"]
    assert STATUS_RULES is MatchConfig.CHOICES["status"]
    assert PLACEMENTS is MatchConfig.CHOICES["point_placement"]
    assert _SCHEMES == DEFAULT.chaos.CHOICES["scheme"]
    from hll.optimize import METHODS

    assert METHODS is DEFAULT.optimize.METHODS is DEFAULT.experiment.CHOICES["table3_method"]
    for name, allowed in MatchConfig.CHOICES.items():
        assert getattr(DEFAULT.match, name) in allowed
        for value in allowed:
            assert getattr(with_settings(DEFAULT, [f"match.{name}={value}"]).match, name) == value


@settings(max_examples=300, deadline=None)
@given(
    st.one_of(
        st.text(max_size=40),
        st.builds(
            lambda s, f, v: f"{s}.{f}={v}",
            st.sampled_from(["follow", "match", "sim", "sim.gait", "ndt", "x"]),
            st.sampled_from(["distance", "gate", "centres", "speed", "cell_size", "p_detect", "y"]),
            st.text(max_size=20),
        ),
    )
)
def test_any_text_gives_a_config_or_a_value_error(text):
    try:
        cfg = with_settings(DEFAULT, [text])
    except ValueError as exc:
        assert str(exc)
    else:
        assert isinstance(cfg, Config)


def test_settings_clash_names_what_the_papers_loop_sets():
    sets = ["follow.track_sector=30", "follow.accel_noise=0.02"]
    cfg = with_settings(DEFAULT, sets)
    assert settings_clash(cfg, sets, paper_loop) == "follow.track_sector (it sets None)"
    assert settings_clash(cfg, sets[1:], paper_loop) == ""
    # a setting the paper's loop keeps reaches it
    assert paper_loop(cfg).follow.accel_noise == 0.02


def test_run_passes_the_settings_to_the_loop(monkeypatch, capsys):
    import hll.run

    seen = {}
    real = hll.run.run_loop

    def spy(platform, **kw):
        seen["config"] = kw["config"]
        return real(platform, **{**kw, "cycles": 1})

    monkeypatch.setattr(hll.run, "run_loop", spy)
    code = hll.run.main(
        ["--sim", "--cycles", "1", "--set", "follow.distance=0.25", "sim.gait.speed=0.06"]
    )
    assert code == 0
    assert seen["config"].follow.distance == 0.25 and seen["config"].sim.gait.speed == 0.06
    capsys.readouterr()


@pytest.mark.parametrize(
    "argv, says",
    [
        (["--set", "follow.bogus=1"], "follow has no 'bogus'"),
        (["--set", "follow.distance=near"], "follow.distance is float"),
        (["--paper", "--set", "follow.track_sector=30"], "paper's loop sets follow.track_sector"),
    ],
)
def test_run_refuses_a_bad_setting(argv, says, capsys):
    from hll.run import main

    assert main(["--sim", "--cycles", "1", *argv]) == 2
    assert says in capsys.readouterr().err


def test_table3_passes_the_settings_and_refuses_bad_ones(monkeypatch, tmp_path, capsys):
    from hll.experiments import table3

    seen = {}

    def spy(out, **kw):
        seen.update(kw)
        return []

    monkeypatch.setattr(table3, "run_table3", spy)
    out = str(tmp_path / "t3")
    assert table3.main(["--out", out, "--set", "follow.accel_noise=0.005"]) == 0
    assert seen["config"].follow.accel_noise == 0.005
    assert "--set follow.accel_noise=0.005" in seen["command"]
    assert table3.main(["--out", out, "--set", "follow.accel_noise=fast"]) == 2
    assert "follow.accel_noise is float" in capsys.readouterr().err
    # both loops: the paper's loop keeps its own sweep, ours takes the setting
    assert table3.main(["--out", out, "--set", "follow.track_sector=30"]) == 0
    assert table3.main(["--out", out, "--paper", "--set", "follow.track_sector=30"]) == 2
    assert "the paper's loop sets follow.track_sector" in capsys.readouterr().err
