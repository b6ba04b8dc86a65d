"""MQLC's (and QCOMBO's) own settings, checked with the shared checkers of
:mod:`sb3_mqlc.common.validation`, so that the algorithm and its policy apply the same rules."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from sb3_mqlc.common.validation import check_choice, check_float, check_int, check_off_policy_kwargs, check_schedule


def check_arbitration_settings(
    arbitration: Any, top_n: Any, urgency_threshold: Any, modes: Sequence[str], n_actions: int | None = None
) -> tuple[str, int, float]:
    """MQLC's execution settings (Algorithm 1, Eq. 13), for the algorithm and the policy alike.

    :param arbitration: one of ``modes``
    :param top_n: proposals of a low-priority agent, an integer in ``[1, n_actions]``
    :param urgency_threshold: epsilon of Eq. 13, a finite number >= 0 (urgency is never negative,
        so a negative threshold makes every agent high priority)
    :param modes: the allowed arbitration modes
    :param n_actions: actions per agent (``None``: not known yet)
    :return: ``(arbitration, top_n, urgency_threshold)``
    """
    check_choice("arbitration", arbitration, modes)
    return (
        str(arbitration),
        check_int("top_n", top_n, 1, n_actions),
        check_float("urgency_threshold", urgency_threshold, 0.0),
    )


def check_mqlc_kwargs(kwargs: dict[str, Any]) -> None:
    """MQLC's (and QCOMBO's) own settings present in ``kwargs``, after :func:`check_off_policy_kwargs`:
    ``global_learning_rate``, the Boltzmann temperatures, ``reg_coef`` (lambda),
    ``speed_variance_weight`` (alpha), ``max_joint_actions``. ``agent_weights`` needs N and the
    arbitration settings the action space: they are checked once the env is known.
    """
    check_off_policy_kwargs(kwargs)
    rules: dict[str, Callable[[str, Any], Any]] = {
        "global_learning_rate": check_schedule,
        "boltzmann_initial_temperature": lambda n, v: check_float(n, v, 0.0, min_open=True),
        "boltzmann_final_temperature": lambda n, v: check_float(n, v, 0.0, min_open=True),
        "reg_coef": lambda n, v: check_float(n, v, 0.0),
        "speed_variance_weight": lambda n, v: check_float(n, v, 0.0),
        "max_joint_actions": lambda n, v: check_int(n, v, 1),
    }
    for name, rule in rules.items():
        if name not in kwargs or (name == "speed_variance_weight" and kwargs[name] is None):
            continue  # speed_variance_weight=None: taken from urgency_kwargs
        rule(name, kwargs[name])
    if kwargs.get("urgency_kwargs") is not None and not isinstance(kwargs["urgency_kwargs"], dict):
        raise TypeError(f"urgency_kwargs must be a dict of UrgencyConfig fields, got {kwargs['urgency_kwargs']!r}")
