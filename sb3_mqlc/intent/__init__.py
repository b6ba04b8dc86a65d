"""Intention prediction (the paper's Omega_I): trajectory histories, predictors, data, training.

Imports flow ``common <- intent <- envs``: nothing here imports :mod:`sb3_mqlc.envs` (recording
trajectories from the env is :func:`sb3_mqlc.envs.trajectories.collect`). See ``docs/intention.md``.
"""

from sb3_mqlc.intent.data import TrajectoryDataset
from sb3_mqlc.intent.evaluation import displacement_errors
from sb3_mqlc.intent.features import IntentionFeatures
from sb3_mqlc.intent.history import AgentHistories, AgentHistory
from sb3_mqlc.intent.predictors import (
    ConstantVelocityPredictor,
    GCNGRUPredictor,
    LSTMPredictor,
    NeuralPredictor,
    PolynomialPredictor,
    TrajectoryPredictor,
    make_predictor,
)
from sb3_mqlc.intent.training import TrainConfig, train_predictor
from sb3_mqlc.intent.weights import (
    DEFAULT_WEIGHTS,
    INTENTION_NAMES,
    load_predictor,
    resolve_predictor,
    save_predictor,
    validate_intention,
)

__all__ = [
    "DEFAULT_WEIGHTS",
    "INTENTION_NAMES",
    "AgentHistories",
    "AgentHistory",
    "ConstantVelocityPredictor",
    "GCNGRUPredictor",
    "IntentionFeatures",
    "LSTMPredictor",
    "NeuralPredictor",
    "PolynomialPredictor",
    "TrainConfig",
    "TrajectoryDataset",
    "TrajectoryPredictor",
    "displacement_errors",
    "load_predictor",
    "make_predictor",
    "resolve_predictor",
    "save_predictor",
    "train_predictor",
    "validate_intention",
]
