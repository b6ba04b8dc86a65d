"""The typed checkers of the validation layer: values, types and messages."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sb3_mqlc.common.validation import (
    check_bool,
    check_choice,
    check_float,
    check_floats,
    check_int,
    check_pair,
    check_schedule,
    check_seed,
    check_train_freq,
)
from sb3_mqlc.mqlc.validation import check_arbitration_settings


def test_int_refuses_bools_floats_and_strings_and_names_the_field():
    assert check_int("top_n", np.int64(3), 1, 5) == 3 and isinstance(check_int("top_n", np.int64(3)), int)
    for value in (True, 2.0, 2.7, "2", None):
        with pytest.raises(TypeError, match=r"top_n must be an integer in \[1, 5\]"):
            check_int("top_n", value, 1, 5)
    with pytest.raises(ValueError, match=r"top_n must be an integer in \[1, 5\], got 6"):
        check_int("top_n", 6, 1, 5)


def test_float_refuses_nan_inf_and_out_of_range():
    assert check_float("reg_coef", 0, 0.0) == 0.0
    for value in (math.nan, math.inf, -math.inf, -0.1):
        with pytest.raises(ValueError, match="reg_coef must be a finite number >= 0.0"):
            check_float("reg_coef", value, 0.0)
    with pytest.raises(ValueError, match=r"tau must be a finite number in \(0.0, 1.0\]"):
        check_float("tau", 0.0, 0.0, 1.0, min_open=True)
    with pytest.raises(TypeError, match="gamma"):
        check_float("gamma", "0.9", 0.0, 1.0)
    with pytest.raises(TypeError, match="gamma"):
        check_float("gamma", False, 0.0, 1.0)


def test_pairs_bools_choices_seeds_and_train_freq():
    assert check_pair("speeds", (20, 30), 0.0) == (20.0, 30.0)
    with pytest.raises(ValueError, match="low < high"):
        check_pair("speeds", [30, 30], strict=True)
    with pytest.raises(TypeError, match="speeds"):
        check_pair("speeds", "20-30")
    assert check_bool("flag", np.bool_(True)) is True
    with pytest.raises(TypeError, match="flag"):
        check_bool("flag", 1)
    with pytest.raises(ValueError, match=r"mode must be one of \['a', 'b'\], got \['a'\]"):
        check_choice("mode", ["a"], ("a", "b"))
    with pytest.raises(ValueError, match="seed"):
        check_seed("seed", -1)
    assert check_train_freq("train_freq", (2, "episode")) == (2, "episode")
    with pytest.raises(ValueError, match=r"train_freq\[1\]"):
        check_train_freq("train_freq", (2, "epoch"))


def test_schedules_and_per_agent_floats():
    assert check_schedule("learning_rate", 1e-3) == 1e-3
    with pytest.raises(ValueError, match="learning_rate"):
        check_schedule("learning_rate", -1e-3)  # gradient ascent
    with pytest.raises(ValueError, match=r"learning_rate\(0.0\)"):
        check_schedule("learning_rate", lambda progress: math.nan if progress == 0.0 else 1e-3)
    np.testing.assert_array_equal(check_floats("agent_weights", 0.5, 3), [0.5, 0.5, 0.5])
    with pytest.raises(ValueError, match="3 numbers"):
        check_floats("agent_weights", [1.0, 1.0], 3)
    with pytest.raises(ValueError, match=r"agent_weights\[1\]"):
        check_floats("agent_weights", [1.0, math.nan, 1.0], 3)


def test_arbitration_settings():
    assert check_arbitration_settings("priority", 2, 1.0, ("priority", "global"), 5) == ("priority", 2, 1.0)
    with pytest.raises(TypeError, match="top_n"):
        check_arbitration_settings("priority", 2.7, 1.0, ("priority",), 5)
    with pytest.raises(ValueError, match="urgency_threshold"):
        check_arbitration_settings("priority", 2, math.nan, ("priority",), 5)


ANY_VALUE = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=3),
    st.lists(st.integers(), max_size=2),
)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(value=ANY_VALUE)
def test_float_checker_returns_a_finite_value_in_range_or_names_the_field(value):
    try:
        out = check_float("lr", value, 0.0, 1.0, min_open=True)
    except (TypeError, ValueError) as exc:
        assert str(exc).startswith("lr must be a finite number in (0.0, 1.0]")
        return
    assert isinstance(out, float) and 0.0 < out <= 1.0 and not isinstance(value, bool)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(value=ANY_VALUE)
def test_int_checker_returns_an_int_in_range_or_names_the_field(value):
    try:
        out = check_int("n", value, 1, 10)
    except (TypeError, ValueError) as exc:
        assert str(exc).startswith("n must be an integer in [1, 10]")
        return
    assert type(out) is int and 1 <= out <= 10 and out == value and not isinstance(value, bool)
