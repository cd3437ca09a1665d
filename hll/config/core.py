"""The top-level :class:`Config`, :data:`DEFAULT` and the ``with_*`` helpers."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Dict, FrozenSet, Optional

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
    False: the static protocol's sweeps); matching is sNDT alone
    (``MatchConfig.centres = "off"``) and ``"ok"`` means the optimizer
    converged (``MatchConfig.status = "converged"``).  ``hll match --paper``, Table II and
    Fig. 8 use it.  Everything the paper leaves open keeps ``config``'s
    value.
    """
    cfg = config or DEFAULT
    return replace(
        cfg,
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
        "robot_radius", "clearance", "person_clear", "confirm",
        # one sector for both sweeps of a pair: inert with track_sector None (whole sweeps)
        "pair_sector",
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
