"""Baselines of the paper's Table 5, as thin SB3 subclasses and factories."""

from sb3_mqlc.baselines.dqn import BGAP_DQN_KWARGS, make_dqn

__all__ = ["BGAP_DQN_KWARGS", "make_dqn"]
