"""The joint off-policy base class: its constructor pass-through and what it leaves to subclasses."""

from __future__ import annotations

import inspect

import pytest

from sb3_mqlc import MQLC, VDN
from sb3_mqlc.common.joint_off_policy import JointOffPolicyAlgorithm, base_settings


def test_base_settings_takes_the_base_parameters_with_overrides():
    arguments = {name: index for index, name in enumerate(inspect.signature(VDN).parameters)}
    settings = base_settings(arguments, policy_kwargs={"net_arch": [8]})
    base = [
        n for n in inspect.signature(JointOffPolicyAlgorithm.__init__).parameters if n not in ("self", "policy", "env")
    ]
    assert list(settings) == base  # every base parameter, in order; nothing of the subclass's own
    assert settings["policy_kwargs"] == {"net_arch": [8]} and settings["gamma"] == arguments["gamma"]
    with pytest.raises(KeyError, match="max_grad_norm"):
        base_settings({k: v for k, v in arguments.items() if k != "max_grad_norm"})


@pytest.mark.parametrize("cls", [MQLC, VDN])
def test_every_base_parameter_is_a_parameter_of_the_algorithms(cls):
    """A subclass passes its own arguments through :func:`base_settings`: it must have them all."""
    base = set(inspect.signature(JointOffPolicyAlgorithm.__init__).parameters) - {"self"}
    assert base <= set(inspect.signature(cls).parameters)


def test_common_knows_no_algorithm():
    import sb3_mqlc.common.joint_off_policy as module

    source = inspect.getsource(module)
    assert "sb3_mqlc.mqlc" not in source and "sb3_mqlc.vdn" not in source and "sb3_mqlc.qmix" not in source
