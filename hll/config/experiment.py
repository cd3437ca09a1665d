"""The paper's evaluation protocol (§VI) as run by ``hll.experiments``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

from hll.config.optimizers import OptimizerConfig

__all__ = ["ExperimentConfig"]


@dataclass(frozen=True)
class ExperimentConfig:
    """The paper's evaluation protocol (§VI) as run by ``hll.experiments``.

    Attributes
    ----------
    envs : tuple of str
        The four simulated environments.  Source: the paper, §VI-A, 1-4.
    errors_m : tuple of float
        Half-width (m) of the uniform initial error in dx and dy of
        Experiments 1-5.  Source: the paper, §VI-A (0.05 ... 0.25 m).
    errors_deg : tuple of float
        Half-width (degrees) of the uniform initial error in phi of
        Experiments 1-5.  Source: the paper, §VI-A (9 ... 45 degrees).
    reps : int
        Repetitions per experiment and environment.  Source: the paper (50).
    pairs_per_env : int
        Distinct static scan triples per environment; repetition r uses
        triple r mod ``pairs_per_env``.  Source: ours (the paper used one
        per environment); several keep one lucky (or unlucky) pair from
        deciding a row.
    tp_xy : float
        True-positive threshold (m) on |dx| and |dy|.  Source: the paper
        (0.075 m).
    tp_phi : float
        True-positive threshold (rad) on |phi|.  Source: the paper
        (0.075 rad).
    max_fev : int
        FE budget of every run.  Source: the paper (1000).
    seed : int
        Base seed of a campaign: scan triples, initial errors, optimizers.
    follow_distance : float
        Distance (m) the oracle follower brings the robot to the nearer
        leg's surface before a static triple is taken (as ``hll simulate``).
        Source: ours.
    min_leg_fraction : float
        A triple is used only if at least this fraction of the target
        readings EFBLR picked in both Υ1 and Υ2 are the person's legs (the
        simulator's truth labels).  Source: ours: the paper matched leg
        points, not a chair mistaken for legs.
    max_attempts : int
        Triples tried per environment before giving up on ``pairs_per_env``.
    table3_cycles : int
        Follow-loop cycles per Table III scenario at most (a cycle is two
        sweeps of about 4 s each plus 1.5 s driving; 150 cycles is about
        21 min of simulated time, enough for the paper's 11-22 m paths at
        the simulated person's 0.055 m/s).
    table3_method : str
        Matcher of the Table III runs (the paper's HLL-CMHS-sNDT); one of
        ``OptimizerConfig.METHODS``.
    """

    #: The values each string field takes (see :class:`hll.config.MatchConfig`).
    CHOICES = {"table3_method": OptimizerConfig.METHODS}

    envs: Tuple[str, ...] = ("corridor", "room", "concrete_wood", "stone_glass")
    errors_m: Tuple[float, ...] = (0.05, 0.10, 0.15, 0.20, 0.25)
    errors_deg: Tuple[float, ...] = (9.0, 18.0, 27.0, 36.0, 45.0)
    reps: int = 50
    pairs_per_env: int = 5
    tp_xy: float = 0.075
    tp_phi: float = 0.075
    max_fev: int = 1000
    seed: int = 0
    follow_distance: float = 0.18
    min_leg_fraction: float = 0.8
    max_attempts: int = 200
    table3_cycles: int = 150
    table3_method: str = "cednlgsa"
