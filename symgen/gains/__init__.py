"""Sampled-data stability of the generated step: the linear map about held poses, the gain margins, tune.

The step of Eqs. (14)–(21) runs every ``controller.dt`` with a zero-order hold on τ.  Linearised about
a held pose, one controller period is a linear map of dimension 3n; the loop holds where its spectral
radius is below 1 (docs/gains.md).  One job per module:

=================  =========================================================================
``poses``          `check`'s configuration sample, the well-conditioned poses, the data at each
``linear_map``     the plant's zero-order-hold discretisation and the 3n × 3n map T
``margins``        the largest factor per gain, the report `symgen check` reads
``proposal``       `propose`: the gains `symgen tune` prints
``tune_file``      the robot-file text edit, `write_tuned` and `tune`
=================  =========================================================================

May import: the modules of its own package.
"""

from .linear_map import LinearMap, expm, plant_discretisation, range_projector
from .margins import (
    BISECTIONS,
    GAINS,
    HOPELESS,
    LABEL,
    MAX_POSES,
    UNBOUNDED,
    WARN_FACTOR,
    Margin,
    MarginReport,
    largest_factor,
    margins,
    settings_gains,
)
from .poses import (
    FD_STEP,
    PoseModels,
    RegressorEvaluator,
    best_conditioned,
    cos_pitch,
    pose_models,
    sample_configurations,
    usable_poses,
)
from .proposal import (
    BANDWIDTH_PER_RATE,
    DEFAULT_BANDWIDTH_HZ,
    STEP_ERROR,
    TORQUE_SHARE,
    TUNE_FACTOR,
    VELOCITY_POLE,
    Proposal,
    ProposalError,
    propose,
)
from .tune_file import TuneFileError, tune, tuned_text, write_tuned

__all__ = [
    "BANDWIDTH_PER_RATE", "BISECTIONS", "DEFAULT_BANDWIDTH_HZ", "FD_STEP", "GAINS", "HOPELESS", "LABEL",
    "MAX_POSES", "STEP_ERROR", "TORQUE_SHARE", "TUNE_FACTOR", "UNBOUNDED", "VELOCITY_POLE", "WARN_FACTOR",
    "LinearMap", "Margin", "MarginReport", "PoseModels", "Proposal", "ProposalError", "RegressorEvaluator",
    "TuneFileError",
    "best_conditioned", "cos_pitch", "expm", "largest_factor", "margins", "plant_discretisation",
    "pose_models", "propose", "range_projector", "sample_configurations", "settings_gains", "tune",
    "tuned_text", "usable_poses", "write_tuned",
]
