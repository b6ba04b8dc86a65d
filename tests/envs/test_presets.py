"""Traffic presets (`config={"preset": "paper"}`) and the authors' termination rule (`termination="first"`)."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_mqlc.envs import SCENARIOS, AggressiveVehicle, MultiAgentHighwayEnv, VeryAggressiveVehicle
from sb3_mqlc.envs.presets import PRESETS, preset_config, resolve_config


def _humans(env: MultiAgentHighwayEnv) -> list:
    return [v for v in env.road.vehicles if v not in env.controlled_vehicles]


def _spacing_ratios(env: MultiAgentHighwayEnv) -> list[float]:
    """Each human's offset from the farthest vehicle placed before it, over highway-env's default offset.

    highway-env's ``Vehicle.create_random`` puts a vehicle ``spacing * (12 + speed) *
    exp(-5/40 * lanes) * U(0.9, 1.1)`` ahead of the farthest one placed so far; vehicles are in
    ``road.vehicles`` in placement order and have not moved after ``reset``.
    """
    lanes = env.config["lanes_count"]
    ratios, placed = [], []
    for vehicle in env.road.vehicles:
        if placed and vehicle not in env.controlled_vehicles:
            default_offset = (12 + vehicle.speed) * np.exp(-5 / 40 * lanes)
            ratios.append((vehicle.position[0] - max(placed)) / default_offset)
        placed.append(vehicle.position[0])
    return ratios


@pytest.mark.parametrize("preset", ["paper", "paper-literal"])
@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_paper_presets_build_their_counts_types_spacing_and_speed_limit(scenario, preset):
    env = MultiAgentHighwayEnv(scenario=scenario, config={"preset": preset, "duration": 2})
    env.reset(seed=5)
    expected = PRESETS[preset][scenario]
    n = SCENARIOS[scenario]["controlled_vehicles"]
    humans = _humans(env)
    assert len(env.controlled_vehicles) == n and len(humans) == expected["vehicles_count"]
    table_4 = SCENARIOS[scenario]["vehicles_count"]  # the paper's count of human drivers
    assert len(humans) == (table_4 if preset == "paper" else n * table_4)
    # every human driver aggressive, half of them (rounded) very aggressive
    very = sum(isinstance(h, VeryAggressiveVehicle) for h in humans)
    assert all(isinstance(h, AggressiveVehicle) for h in humans)
    assert very == round(len(humans) * 0.5)
    # half of highway-env's spacing (the fork's 0.5 / vehicles_density with density 1)
    ratios = _spacing_ratios(env)
    assert len(ratios) == len(humans) and min(ratios) >= 0.5 * 0.9 - 1e-9 and max(ratios) <= 0.5 * 1.1 + 1e-9
    assert {lane.speed_limit for lane in env.road.network.lanes_list()} == {30.0}


def test_default_preset_is_todays_traffic():
    default = MultiAgentHighwayEnv(scenario="normal", config={"duration": 2})
    named = MultiAgentHighwayEnv(scenario="normal", config={"preset": "default", "duration": 2})
    assert default.config == named.config and default.config["preset"] == "default"
    default.reset(seed=1)
    humans = _humans(default)
    assert len(humans) == 15 and sum(isinstance(h, AggressiveVehicle) for h in humans) == round(15 * 0.5)
    ratios = _spacing_ratios(default)
    assert min(ratios) >= 0.9 - 1e-9 and max(ratios) <= 1.1 + 1e-9


def test_user_config_wins_over_the_preset():
    config = resolve_config("normal", {"preset": "paper", "vehicles_count": 7, "speed_limit": None})
    assert config["vehicles_count"] == 7 and config["speed_limit"] is None
    assert config["aggressive_ratio"] == 1.0 and config["controlled_vehicles"] == 3


def test_unknown_preset_is_a_clear_error():
    with pytest.raises(ValueError, match=r"preset must be one of \['default', 'paper', 'paper-literal'\], got 'papr'"):
        MultiAgentHighwayEnv(scenario="normal", config={"preset": "papr"})
    with pytest.raises(ValueError, match="preset"):
        MultiAgentHighwayEnv.validate_config({"preset": 3})
    with pytest.raises(ValueError, match="no scenario 'foggy'"):
        preset_config("paper", "foggy")


@pytest.mark.parametrize("termination, ends", [("any", True), ("first", False)])
def test_termination_first_ends_only_on_the_first_avs_crash(termination, ends):
    env = MultiAgentHighwayEnv(scenario="sparse", config={"vehicles_count": 0, "termination": termination})
    env.reset(seed=0)
    env.controlled_vehicles[1].crashed = True  # the second AV has crashed
    _, _, terminated, _, info = env.step(np.ones(2, dtype=np.int64))
    assert terminated is ends and info["crashed"].tolist() == [False, True]
    env.controlled_vehicles[0].crashed = True  # now the first one: the episode ends either way
    assert env.step(np.ones(2, dtype=np.int64))[2] is True


def test_unknown_termination_is_a_clear_error():
    with pytest.raises(ValueError, match=r"termination must be one of \['any', 'first'\], got 'all'"):
        MultiAgentHighwayEnv(scenario="normal", config={"termination": "all"})
