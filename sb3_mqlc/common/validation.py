"""One validation layer: small typed checkers shared by the env config, the algorithms and the CLI.

Every checker either returns the value as a plain Python type or raises a ``TypeError`` (wrong
kind of value: a string where a number belongs, a bool where an integer belongs) or a
``ValueError`` (right kind, outside what is allowed: NaN, inf, a negative learning rate), each
naming the field, the value and what is allowed. Written here rather than taken from a library
(pydantic, attrs validators) because the rules are few, the messages must name the paper's
fields, and the package has no such dependency.

MQLC's own settings are checked beside MQLC (:mod:`sb3_mqlc.mqlc.validation`) with these checkers.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper, VecFrameStack, VecNormalize

MAX_SEED = 2**32 - 1
"""NumPy's seed bound (``np.random.seed`` rejects larger values)."""


def _is_int(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _is_real(value: Any) -> bool:
    return _is_int(value) or isinstance(value, (float, np.floating))


def _interval(minimum: float | None, maximum: float | None, min_open: bool, max_open: bool) -> str:
    if minimum is None and maximum is None:
        return ""
    if maximum is None:
        return f" {'>' if min_open else '>='} {minimum}"
    if minimum is None:
        return f" {'<' if max_open else '<='} {maximum}"
    return f" in {'(' if min_open else '['}{minimum}, {maximum}{')' if max_open else ']'}"


def check_int(name: str, value: Any, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as an ``int`` within ``[minimum, maximum]`` (``None``: unbounded).

    :param name: the field, as the user spelled it
    :param value: the value to check
    :param minimum: smallest allowed value
    :param maximum: largest allowed value
    :raises TypeError: not an integer (bools and floats such as 2.0 or 2.7 are refused)
    :raises ValueError: outside the bounds
    """
    allowed = "an integer" + _interval(minimum, maximum, False, False)
    if not _is_int(value):
        raise TypeError(f"{name} must be {allowed}, got {value!r} ({type(value).__name__})")
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return int(value)


def check_float(
    name: str,
    value: Any,
    minimum: float | None = None,
    maximum: float | None = None,
    *,
    min_open: bool = False,
    max_open: bool = False,
) -> float:
    """``value`` as a finite ``float`` within the bounds (``min_open``: strictly above ``minimum``).

    :param name: the field
    :param value: the value to check (an int or a float; not a bool or a string)
    :param minimum: lower bound
    :param maximum: upper bound
    :param min_open: exclude ``minimum`` itself
    :param max_open: exclude ``maximum`` itself
    :raises TypeError: not a real number
    :raises ValueError: NaN, infinite or outside the bounds
    """
    allowed = "a finite number" + _interval(minimum, maximum, min_open, max_open)
    if not _is_real(value):
        raise TypeError(f"{name} must be {allowed}, got {value!r} ({type(value).__name__})")
    number = float(value)
    too_low = minimum is not None and (number <= minimum if min_open else number < minimum)
    too_high = maximum is not None and (number >= maximum if max_open else number > maximum)
    if not math.isfinite(number) or too_low or too_high:
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return number


def check_bool(name: str, value: Any) -> bool:
    """``value`` as a ``bool``; ``TypeError`` for anything else (``0``, ``"yes"``, ``None``)."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {value!r} ({type(value).__name__})")
    return bool(value)


def check_choice(name: str, value: Any, choices: Iterable[Any]) -> Any:
    """``value`` if it is one of ``choices``; ``ValueError`` listing them otherwise."""
    options = list(choices)
    try:
        known = value in options
    except TypeError:  # e.g. an unhashable or uncomparable value
        known = False
    if not known or isinstance(value, (bool, np.bool_)) != any(isinstance(c, bool) for c in options):
        raise ValueError(f"{name} must be one of {options}, got {value!r}")
    return value


def check_pair(
    name: str,
    value: Any,
    minimum: float | None = None,
    maximum: float | None = None,
    *,
    strict: bool = False,
) -> tuple[float, float]:
    """``value`` as ``(low, high)``: two finite numbers within the bounds, ``low <= high``.

    :param name: the field
    :param value: a list or tuple of two numbers
    :param minimum: lower bound of both
    :param maximum: upper bound of both
    :param strict: require ``low < high``
    :raises TypeError: not a sequence of two numbers
    :raises ValueError: NaN, infinite, outside the bounds or in the wrong order
    """
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)) or len(value) != 2:
        raise TypeError(f"{name} must be [low, high] (two numbers), got {value!r}")
    low = check_float(f"{name}[0]", value[0], minimum, maximum)
    high = check_float(f"{name}[1]", value[1], minimum, maximum)
    if low > high or (strict and low == high):
        order = "low < high" if strict else "low <= high"
        raise ValueError(f"{name} must be [low, high] with {order}, got {list(value)!r}")
    return low, high


def check_schedule(name: str, value: Any, minimum: float = 0.0) -> float | Callable[[float], float]:
    """A learning rate: a finite float above ``minimum``, or an SB3 schedule (a callable of the
    remaining progress) whose values at the start (1.0) and the end (0.0) are finite, the start
    above ``minimum`` and the end at least ``minimum``.

    :raises TypeError: neither a number nor a callable
    :raises ValueError: NaN, inf, zero or negative rate (gradient ascent)
    """
    if callable(value):
        check_float(f"{name}(1.0)", value(1.0), minimum, min_open=True)
        check_float(f"{name}(0.0)", value(0.0), minimum)
        return value
    if not _is_real(value):
        raise TypeError(f"{name} must be a finite number > {minimum} or a schedule, got {value!r}")
    return check_float(name, value, minimum, min_open=True)


def check_seed(name: str, value: Any) -> int | None:
    """``None`` or an integer in ``[0, 2**32 - 1]`` (what NumPy and torch accept as a seed)."""
    if value is None:
        return None
    return check_int(name, value, 0, MAX_SEED)


def check_floats(name: str, value: Any, count: int, minimum: float | None = None) -> np.ndarray:
    """``value`` as ``(count,)`` finite floats: one number for all, or ``count`` numbers.

    :raises TypeError: not a number or a sequence of numbers
    :raises ValueError: the wrong count, NaN, inf or below ``minimum``
    """
    if _is_real(value):
        return np.full(count, check_float(name, value, minimum))
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise TypeError(f"{name} must be a number or {count} numbers, got {value!r}")
    items = list(np.asarray(value, dtype=object).reshape(-1))
    if len(items) != count:
        raise ValueError(f"{name} must be a number or {count} numbers (one per agent), got {value!r}")
    return np.array([check_float(f"{name}[{i}]", v, minimum) for i, v in enumerate(items)], dtype=np.float64)


def check_train_freq(name: str, value: Any) -> int | tuple[int, str]:
    """SB3's ``train_freq``: an integer >= 1 or ``(integer >= 1, "step" | "episode")``."""
    if isinstance(value, (tuple, list)):
        if len(value) != 2:
            raise TypeError(f'{name} must be an integer >= 1 or (n, "step" | "episode"), got {value!r}')
        check_choice(f"{name}[1]", value[1], ("step", "episode"))
        return check_int(f"{name}[0]", value[0], 1), str(value[1])
    return check_int(name, value, 1)


def check_gradient_steps(name: str, value: Any) -> int:
    """SB3's ``gradient_steps``: an integer >= 1, or -1 (as many as env steps collected)."""
    if _is_int(value) and value == -1:
        return -1
    if not _is_int(value):
        raise TypeError(f"{name} must be an integer >= 1 or -1, got {value!r} ({type(value).__name__})")
    if value < 1:
        raise ValueError(f"{name} must be an integer >= 1 or -1, got {value!r}")
    return int(value)


# --- the algorithms' settings ---------------------------------------------------------------------


def check_off_policy_kwargs(kwargs: dict[str, Any]) -> None:
    """The SB3 off-policy settings present in ``kwargs`` (MQLC's and the DQN baselines'): learning
    rate, buffer and batch sizes, tau, gamma, train_freq, gradient_steps, target updates, epsilon
    schedule, gradient clipping, verbose, seed. Absent keys are skipped; others are not looked at.
    """
    rules: dict[str, Callable[[str, Any], Any]] = {
        "learning_rate": check_schedule,
        "buffer_size": lambda n, v: check_int(n, v, 1),
        "learning_starts": lambda n, v: check_int(n, v, 0),
        "batch_size": lambda n, v: check_int(n, v, 1),
        "tau": lambda n, v: check_float(n, v, 0.0, 1.0, min_open=True),
        "gamma": lambda n, v: check_float(n, v, 0.0, 1.0),
        "train_freq": check_train_freq,
        "gradient_steps": check_gradient_steps,
        "target_update_interval": lambda n, v: check_int(n, v, 1),
        # (0, 1]: SB3's LinearSchedule divides by the fraction (0 raises ZeroDivisionError)
        "exploration_fraction": lambda n, v: check_float(n, v, 0.0, 1.0, min_open=True),
        "exploration_initial_eps": lambda n, v: check_float(n, v, 0.0, 1.0),
        "exploration_final_eps": lambda n, v: check_float(n, v, 0.0, 1.0),
        "max_grad_norm": lambda n, v: check_float(n, v, 0.0, min_open=True),
        "stats_window_size": lambda n, v: check_int(n, v, 1),
        "verbose": lambda n, v: check_int(n, v, 0, 2),
        "seed": check_seed,
    }
    for name, rule in rules.items():
        if name in kwargs:
            rule(name, kwargs[name])


# --- SB3 wrappers that change what a feature-reading policy sees ----------------------------------


def check_feature_wrappers(env: Any, algo: str) -> None:
    """Refuse the wrappers that change the observation features or the reward of a joint env.

    MQLC's priority gate (urgency), h_sur and h_env read presence flags, metres and m/s out of the
    observation through :mod:`sb3_mqlc.common.obs_layout`, and L_ind reads ``info["agent_rewards"]``.

    - ``VecNormalize(norm_obs=True)`` rescales every feature by running statistics: refused (the
      env's features are already in [-1, 1]); ``norm_obs=False`` with ``norm_reward=True`` is
      supported (the per-agent rewards are scaled as R);
    - ``VecFrameStack`` stacks several frames into the feature axis: refused (intention carries
      the temporal information instead);
    - gymnasium's ``NormalizeObservation`` / ``NormalizeReward`` inside the envs: refused (the
      per-agent rewards in the infos would not be scaled as R).

    :param env: the algorithm's VecEnv (``None``: nothing to check)
    :param algo: the algorithm's name, for the message
    :raises ValueError: naming the wrapper and what to use instead
    """
    if env is None:
        return
    wrapper = env
    while isinstance(wrapper, VecEnvWrapper):
        if isinstance(wrapper, VecNormalize) and wrapper.norm_obs:
            raise ValueError(
                f"{algo} reads the observation features (presence, metres, m/s) for urgency and the graph, and "
                "VecNormalize(norm_obs=True) rescales them; the env's features are already in [-1, 1]: use "
                "VecNormalize(venv, norm_obs=False, norm_reward=True) to normalise rewards only"
            )
        if isinstance(wrapper, VecFrameStack):
            raise ValueError(
                f"{algo} reads the current frame's features of each vehicle and VecFrameStack stacks frames into "
                "them; remove VecFrameStack (for temporal information turn the env's intention on, e.g. "
                "config={'intention': 'gcn_gru'})"
            )
        wrapper = wrapper.venv
    for inner in (gym.wrappers.NormalizeObservation, gym.wrappers.NormalizeReward):
        if any(env.env_is_wrapped(inner)):
            raise ValueError(
                f"{algo} does not support gymnasium's {inner.__name__} inside the env (it changes the features or "
                "R but not info['agent_rewards']); use SB3's VecNormalize(venv, norm_obs=False, norm_reward=True)"
            )
