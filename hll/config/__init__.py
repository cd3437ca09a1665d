"""Every tunable parameter of hll, in one place.

Frozen dataclasses with the paper's values where the paper gives them, and
ours where it does not; each field's docstring gives its meaning, unit,
source and reason, and ``docs/tuning.md`` the measurements behind our
values.  Derive variants with ``dataclasses.replace``::

    from dataclasses import replace
    cfg = replace(DEFAULT, ndt=replace(DEFAULT.ndt, cell_size=0.08))

Every name is importable from ``hll.config``; the sub-modules group them:

- :mod:`hll.config.perception`: DBSCAN / SCE and EFBLR (``ClusterConfig``,
  ``LegConfig``).
- :mod:`hll.config.matching`: sNDT, Newton and the matcher (``NDTConfig``,
  ``NewtonConfig``, ``MatchConfig``).
- :mod:`hll.config.optimizers`: the optimizers and their convergence test
  (``OptimizerConfig``, ``ConvergenceConfig``, one class per method).
- :mod:`hll.config.chaos`: FOVIS and the FOChS generator (``ChaosConfig``).
- :mod:`hll.config.follow`: tracking and the follower (``FollowConfig``).
- :mod:`hll.config.sim`: the simulator (``SimConfig`` and its parts).
- :mod:`hll.config.experiment`: the paper's protocol (``ExperimentConfig``).
- :mod:`hll.config.core`: ``Config``, ``DEFAULT``, ``PAPER`` (the paper's
  method, :func:`paper_config`), :func:`paper_loop` (the paper's loop and
  method), ``with_sweep``, ``with_track_sector``, ``with_motion_error``,
  ``with_settings`` (``SECTION.FIELD=VALUE`` strings: the CLIs' ``--set``).
- :mod:`hll.hardware.config`: the robot (``RobotConfig`` and its tables),
  beside its TOML loader; it imports no GPIO library.
"""

from hll.config.chaos import ChaosConfig
from hll.config.core import (
    DEFAULT,
    PAPER,
    Config,
    paper_config,
    paper_loop,
    parse_setting,
    settings_clash,
    with_motion_error,
    with_settings,
    with_sweep,
    with_track_sector,
)
from hll.config.experiment import ExperimentConfig
from hll.config.follow import FollowConfig
from hll.config.matching import MatchConfig, NDTConfig, NewtonConfig
from hll.config.optimizers import (
    CoBiDEConfig,
    ConvergenceConfig,
    DFSABCConfig,
    DNLGSAConfig,
    EPSOConfig,
    GWOConfig,
    IRDPSOConfig,
    OptimizerConfig,
)
from hll.config.perception import ClusterConfig, LegConfig
from hll.config.sim import (
    DEFAULT_MATERIALS,
    GaitConfig,
    MaterialConfig,
    RobotSimConfig,
    ServoSimConfig,
    SimConfig,
    SonarSimConfig,
)
from hll.hardware.config import (
    GPIO_MAX,
    GPIO_MIN,
    DriveConfig,
    PigpioConfig,
    RobotConfig,
    ServoConfig,
    SonarConfig,
    SweepConfig,
    speed_of_sound,
)

__all__ = [
    "DEFAULT",
    "DEFAULT_MATERIALS",
    "PAPER",
    "GPIO_MAX",
    "GPIO_MIN",
    "ChaosConfig",
    "ClusterConfig",
    "CoBiDEConfig",
    "Config",
    "ConvergenceConfig",
    "DFSABCConfig",
    "DNLGSAConfig",
    "DriveConfig",
    "EPSOConfig",
    "ExperimentConfig",
    "FollowConfig",
    "GWOConfig",
    "GaitConfig",
    "IRDPSOConfig",
    "LegConfig",
    "MatchConfig",
    "MaterialConfig",
    "NDTConfig",
    "NewtonConfig",
    "OptimizerConfig",
    "PigpioConfig",
    "RobotConfig",
    "RobotSimConfig",
    "ServoConfig",
    "ServoSimConfig",
    "SimConfig",
    "SonarConfig",
    "SonarSimConfig",
    "SweepConfig",
    "paper_config",
    "speed_of_sound",
    "paper_loop",
    "parse_setting",
    "settings_clash",
    "with_motion_error",
    "with_settings",
    "with_sweep",
    "with_track_sector",
]
