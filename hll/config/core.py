"""The top-level :class:`Config`, :data:`DEFAULT` and the ``with_*`` helpers."""

from __future__ import annotations

import ast
import difflib
from dataclasses import dataclass, field, fields, is_dataclass, replace
from typing import Any, Callable, Dict, FrozenSet, Optional, Sequence, Tuple

from hll.config.chaos import ChaosConfig
from hll.config.experiment import ExperimentConfig
from hll.config.follow import FollowConfig
from hll.config.matching import MatchConfig, NDTConfig, NewtonConfig
from hll.config.optimizers import OptimizerConfig
from hll.config.perception import ClusterConfig, LegConfig
from hll.config.sim import SimConfig

__all__ = [
    "DEFAULT",
    "FOLLOW_BEYOND_PAPER",
    "FOLLOW_KEPT_IN_PAPER_LOOP",
    "PAPER",
    "Config",
    "paper_config",
    "paper_loop",
    "parse_setting",
    "settings_clash",
    "with_settings",
    "with_sweep",
    "with_track_sector",
]


@dataclass(frozen=True)
class Config:
    """All of hll's parameters."""

    ndt: NDTConfig = field(default_factory=NDTConfig)
    newton: NewtonConfig = field(default_factory=NewtonConfig)
    match: MatchConfig = field(default_factory=MatchConfig)
    optimize: OptimizerConfig = field(default_factory=OptimizerConfig)
    cluster: ClusterConfig = field(default_factory=ClusterConfig)
    legs: LegConfig = field(default_factory=LegConfig)
    follow: FollowConfig = field(default_factory=FollowConfig)
    chaos: ChaosConfig = field(default_factory=ChaosConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    experiment: ExperimentConfig = field(default_factory=ExperimentConfig)


DEFAULT = Config()


def paper_config(config: Optional[Config] = None) -> Config:
    """``config`` (default :data:`DEFAULT`) with the paper's method where ours differs.

    EFBLR's FWS is a triplet only (``LegConfig.fws_separate`` False) and
    the moving-leg slacks stay off scans of still legs (``still_slack``
    False: the static protocol's sweeps); SCE takes whole clusters
    (``ClusterConfig.sce_common_span`` False); matching is sNDT alone
    (``MatchConfig.centres = "off"``) and ``"ok"`` means the optimizer
    converged (``MatchConfig.status = "converged"``).  ``hll match --paper``, Table II and
    Fig. 8 use it.  Everything the paper leaves open keeps ``config``'s
    value.
    """
    cfg = config or DEFAULT
    return replace(
        cfg,
        cluster=replace(cfg.cluster, sce_common_span=False),
        legs=replace(cfg.legs, fws_separate=False, still_slack=False),
        match=replace(cfg.match, centres="off", status="converged"),
    )


#: The paper's method (:func:`paper_config` of :data:`DEFAULT`).
PAPER = paper_config()


def with_sweep(
    config: Config,
    *,
    step_deg: Optional[float] = None,
    half_deg: Optional[float] = None,
    ping_s: Optional[float] = None,
) -> Config:
    """``config`` with the simulated servo's step, half-width and/or ping cycle changed.

    Parameters
    ----------
    config : Config
    step_deg : float, optional
        Servo step (°); None keeps the config's.
    half_deg : float, optional
        The sweep covers ±``half_deg`` (the paper: ±90); None keeps the config's.
    ping_s : float, optional
        Least time between two pings (s, ``ServoSimConfig.ping_cycle_s``);
        None keeps the config's.

    Raises
    ------
    ValueError
        If ``step_deg`` is not > 0, ``half_deg`` not in (0, 90] or
        ``ping_s`` not in (0, 1].
    """
    servo = config.sim.servo
    if step_deg is not None:
        if not step_deg > 0:
            raise ValueError(f"step_deg must be > 0, got {step_deg!r}")
        servo = replace(servo, step_deg=float(step_deg))
    if half_deg is not None:
        if not 0 < half_deg <= 90:
            raise ValueError(f"half_deg must be in (0, 90], got {half_deg!r}")
        servo = replace(servo, start_deg=-float(half_deg), stop_deg=float(half_deg))
    if ping_s is not None:
        if not 0 < ping_s <= 1:
            raise ValueError(f"the ping cycle must be in (0, 1] s, got {ping_s!r}")
        servo = replace(servo, ping_cycle_s=float(ping_s))
    return replace(config, sim=replace(config.sim, servo=servo))


def with_track_sector(config: Config, half_deg: Optional[float]) -> Config:
    """``config`` with ``follow.track_sector`` = ``half_deg`` (0: the whole sweep; None: unchanged).

    Raises
    ------
    ValueError
        If ``half_deg`` is not in [0, 90] (:class:`FollowConfig`'s check).
    """
    if half_deg is None:
        return config
    return replace(config, follow=replace(config.follow, track_sector=half_deg or None))


def with_motion_error(config: Config, motion_error: Optional[float]) -> Config:
    """``config`` with ``sim.robot.motion_error`` = ``motion_error`` (None: unchanged).

    Raises
    ------
    ValueError
        Unless ``motion_error`` is in [0, 1).
    """
    if motion_error is None:
        return config
    if not 0 <= motion_error < 1:
        raise ValueError(f"the motion error must be in [0, 1), got {motion_error!r}")
    robot = replace(config.sim.robot, motion_error=float(motion_error))
    return replace(config, sim=replace(config.sim, robot=robot))


FOLLOW_BEYOND_PAPER: Dict[str, Any] = {
    # the paper sweeps its whole 180° span for every scan
    "track_sector": None,
    # its SCE forgets everything between pairs: no standing person from the static memory
    "standing_fixes": False,
    # and it has no search: the track ends after a few pairs without legs (3, as before
    # the search), and the gate never widens past gate[1] (search_gate <= gate[1])
    "search_s": 0.0,
    "search_gate": 0.0,
    "lost_cycles": 3,
    # nor obstacle avoidance: the paper's robot drives its command
    "avoid": False,
    # a lone stance cluster as a cluster fix, as before the rule (the paper has no
    # cluster fixes; this keeps its loop's Table III figures as they were measured)
    "stance_alone": True,
    # one association, the nearest candidate (no hypotheses kept)
    "hypotheses": 1,
}
"""The :class:`FollowConfig` settings that go beyond the paper's loop, each with the paper's value.

:func:`paper_loop` sets them.  A new follow feature beyond the paper (memory
across cycles, a standing-person state, ...) adds its field here with the
value that switches it off; ``tests/test_scenarios.py`` checks that every
field of :class:`FollowConfig` is either here or in
:data:`FOLLOW_KEPT_IN_PAPER_LOOP`.
"""

FOLLOW_KEPT_IN_PAPER_LOOP: FrozenSet[str] = frozenset(
    {
        # the follower and its person track: the paper follows the person but gives no
        # controller or tracker; any follower needs these, and they remember only the person
        "distance", "k_v", "k_omega", "max_v", "max_omega", "min_gap", "move_s",
        "search_range",
        "sigma_position", "sigma_velocity", "accel_noise", "max_speed", "gate",
        "far_range", "sigma_far",
        # cluster fixes when EFBLR finds no pattern: built from the pair's own SCE output
        # (C_mov, and a static cluster next to a moving one), no memory of the static world
        "cluster_margin", "stance_clusters",
        # the hypotheses' scoring: inert with hypotheses 1
        "switch_margin", "p_detect", "clutter", "hypothesis_merge",
        # the static memory's settings: inert with standing_fixes off
        "standing_pattern", "standing_close", "walk_m",
        "static_cell", "static_cycles", "static_tolerance", "static_exclude",
        # the avoidance's footprint: inert with avoid off
        "robot_radius", "clearance", "person_clear", "confirm", "avoid_turn", "avoid_desmear",
        # one sector for both sweeps of a pair: inert with track_sector None (whole sweeps)
        "pair_sector",
        # where the sonar stands on the robot: the robot's geometry, not a method
        "sonar_mount",
    }
)  # fmt: skip
"""The :class:`FollowConfig` fields :func:`paper_loop` leaves as they are, and why (see source)."""


def paper_loop(config: Config) -> Config:
    """``config`` with every loop setting beyond the paper set to the paper's value.

    The paper's cycle (§II, Fig. 1): at one robot pose, two sweeps over the
    whole 180° span; SCE on that pair alone removes what did not move, EFBLR
    finds the legs, CMHS-sNDT matches them; the robot moves; and again.
    So: the sweep covers ±90° (``sim.servo``) and every sweep covers all of
    it (:data:`FOLLOW_BEYOND_PAPER`: ``follow.track_sector = None``); no
    static memory across pairs and no search (the same table); and the
    paper's method, :func:`paper_config` (FWS a triplet, sNDT alone).  The
    servo step, which the paper does not give, and the other perception and
    matching settings are left as they are; so are the follower and tracker
    settings the paper gives no values for (:data:`FOLLOW_KEPT_IN_PAPER_LOOP`).

    Parameters
    ----------
    config : Config

    Returns
    -------
    Config
        The paper's loop, with the paper's method (:func:`paper_config`):
        on today's defaults it differs from ``config`` in the fields of
        :data:`FOLLOW_BEYOND_PAPER`, and in what :func:`paper_config` sets.
    """
    config = paper_config(config)
    follow = replace(config.follow, **FOLLOW_BEYOND_PAPER)
    servo = replace(config.sim.servo, start_deg=-90.0, stop_deg=90.0)
    return replace(config, follow=follow, sim=replace(config.sim, servo=servo))


def parse_setting(text: str) -> Tuple[Tuple[str, ...], Any]:
    """``"follow.accel_noise=0.005"`` as ``(("follow", "accel_noise"), 0.005)``.

    The value is a Python literal (``0.3``, ``(0.3, 0.8)``, ``None``,
    ``True``, ``'symfit'``); anything else is taken as a string, so
    ``match.centres=symfit`` works unquoted.

    Raises
    ------
    ValueError
        Without ``=``, or with an empty name or an empty part of it.
    """
    name, eq, raw = str(text).partition("=")
    path = tuple(part.strip() for part in name.split("."))
    if not eq or not all(path):
        raise ValueError(
            f"a setting is SECTION.FIELD=VALUE (e.g. follow.accel_noise=0.005), got {text!r}"
        )
    raw = raw.strip()
    try:
        value = ast.literal_eval(raw)
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        value = raw
    return path, value


def _coerce(where: str, old: Any, new: Any) -> Any:
    """``new`` as the type of the field's present value ``old``, or ValueError."""
    if old is None or new is None:
        return new  # an optional field, or a setting that turns it off
    if isinstance(old, bool) or isinstance(new, bool):
        if isinstance(old, bool) and isinstance(new, bool):
            return new
    elif isinstance(old, float) and isinstance(new, (int, float)):
        return float(new)
    elif isinstance(old, int) and isinstance(new, int):
        return new
    elif isinstance(old, str) and isinstance(new, str):
        return new
    elif isinstance(old, tuple) and isinstance(new, (tuple, list)):
        if len(old) == len(new) or not old:
            return tuple(_coerce(where, o, n) for o, n in zip(old, new)) if old else tuple(new)
        raise ValueError(f"{where} takes {len(old)} values, got {len(new)}")
    raise ValueError(f"{where} is {type(old).__name__} ({old!r}); got {new!r}")


def _set(node: Any, path: Tuple[str, ...], value: Any, done: Tuple[str, ...]) -> Any:
    """``node`` (a dataclass) with the field at ``path`` set to ``value``."""
    names = [f.name for f in fields(node)]
    head, where = path[0], ".".join(done + (path[0],))
    if head not in names:
        near = difflib.get_close_matches(head, names, n=3)
        hint = f"; did you mean {', '.join(near)}?" if near else f"; it has {', '.join(names)}"
        owner = ".".join(done) or "the config"
        raise ValueError(f"{owner} has no {head!r}{hint}")
    old = getattr(node, head)
    if len(path) > 1:
        if not is_dataclass(old):
            raise ValueError(f"{where} is a value, not a section: set {where}=VALUE")
        return replace(node, **{head: _set(old, path[1:], value, done + (head,))})
    if is_dataclass(old):
        sub = ", ".join(f.name for f in fields(old))
        raise ValueError(f"{where} is a section: set one of its fields ({sub})")
    value = _coerce(where, old, value)
    allowed = getattr(type(node), "CHOICES", {}).get(head)
    if allowed is not None and value not in allowed:
        raise ValueError(f"{where} is one of {', '.join(allowed)}; got {value!r}")
    return replace(node, **{head: value})


def with_settings(config: Config, settings: Sequence[str]) -> Config:
    """``config`` with each ``SECTION.FIELD=VALUE`` of ``settings`` applied, in order.

    Any field of :class:`Config`, at any depth (``follow.accel_noise=0.005``,
    ``sim.gait.speed=0.08``, ``match.centres=symfit``); the value keeps the
    field's type (an int for a float is fine), one of its ``CHOICES`` where
    the section lists them (:class:`MatchConfig`), and passes the section's
    own checks.  The command lines' ``--set`` (``hll experiment table3``,
    ``hll experiment matching``, ``python -m hll.run``), so that a variant
    of docs/tuning.md or docs/matching.md is one command.

    Raises
    ------
    ValueError
        For a malformed setting, an unknown name (with the nearest names),
        a value of another type, or one the section's checks refuse; the
        message names the setting.
    """
    for text in settings:
        path, value = parse_setting(text)
        try:
            config = _set(config, path, value, ())
        except (TypeError, ValueError) as exc:
            raise ValueError(f"--set {text}: {exc}") from None
    return config


def settings_clash(
    config: Config, settings: Sequence[str], loop: Callable[[Config], Config]
) -> str:
    """The settings of ``settings`` that ``loop`` (e.g. :func:`paper_loop`) overrides, as text.

    ``config`` already has ``settings`` applied; a setting clashes when the
    loop's config no longer holds the value it set.  "" when none does.
    """
    derived = loop(config)
    bad = []
    for text in settings:
        path, _ = parse_setting(text)
        here, there = config, derived
        for name in path:
            here, there = getattr(here, name), getattr(there, name)
        if here != there:
            bad.append(f"{'.'.join(path)} (it sets {there!r})")
    return ", ".join(bad)
