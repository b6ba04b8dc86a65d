"""Baselines of the paper's Table 5, as thin SB3 subclasses and factories.

Random (:class:`RandomAgent`), DQN (:func:`make_dqn`), Double DQN (:class:`DoubleDQN`), D3QN
(:class:`D3QN`, dueling Double DQN on the joint state), DDPG (:class:`ArgmaxDDPG`, argmax adapter),
DDPG-MBE (:class:`DDPGMBE`, model-based value expansion); constant reference policies
(:class:`ConstantAgent`). QCOMBO and MQLC live in :mod:`sb3_mqlc.mqlc`.
"""

from sb3_mqlc.baselines.constant_agent import META_ACTIONS, ConstantAgent
from sb3_mqlc.baselines.d3qn import (
    BGAP_DUELING_ARCH,
    D3QN,
    DuelingDQNPolicy,
    DuelingQNetwork,
    JointActionVecEnv,
    make_d3qn,
)
from sb3_mqlc.baselines.ddpg import DDPG_KWARGS, ArgmaxActionVecEnv, ArgmaxDDPG, make_ddpg, vector_to_action
from sb3_mqlc.baselines.ddpg_mbe import DDPGMBE, DynamicsModel, make_ddpg_mbe
from sb3_mqlc.baselines.double_dqn import DoubleDQN, double_q_target, make_double_dqn
from sb3_mqlc.baselines.dqn import BGAP_DQN_KWARGS, make_dqn
from sb3_mqlc.baselines.random_agent import RandomAgent

__all__ = [
    "BGAP_DQN_KWARGS",
    "BGAP_DUELING_ARCH",
    "META_ACTIONS",
    "D3QN",
    "DDPGMBE",
    "DDPG_KWARGS",
    "ArgmaxActionVecEnv",
    "ArgmaxDDPG",
    "ConstantAgent",
    "DoubleDQN",
    "DuelingDQNPolicy",
    "DuelingQNetwork",
    "DynamicsModel",
    "JointActionVecEnv",
    "RandomAgent",
    "double_q_target",
    "make_d3qn",
    "make_ddpg",
    "make_ddpg_mbe",
    "make_double_dqn",
    "make_dqn",
    "vector_to_action",
]
