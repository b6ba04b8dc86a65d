"""B-GAP human drivers: parameters and the aggressive ratio."""

from __future__ import annotations

import pytest
from highway_env.vehicle.behavior import IDMVehicle

from sb3_mqlc.envs import DRIVER_TYPES, MultiAgentHighwayEnv
from sb3_mqlc.envs.behaviors import AggressiveVehicle, ConservativeVehicle, VeryAggressiveVehicle, driver_mix

BGAP = {
    AggressiveVehicle: dict(
        ACC_MAX=9,
        COMFORT_ACC_MAX=6,
        COMFORT_ACC_MIN=-9,
        DISTANCE_WANTED=0.5,
        TIME_WANTED=1.2,
        DELTA=4,
        POLITENESS=0,
        LANE_CHANGE_MIN_ACC_GAIN=0.1,
        LANE_CHANGE_MAX_BRAKING_IMPOSED=9,
        LANE_CHANGE_DELAY=0.5,
    ),
    VeryAggressiveVehicle: dict(
        ACC_MAX=10,
        COMFORT_ACC_MAX=6,
        COMFORT_ACC_MIN=-9,
        DISTANCE_WANTED=6,
        TIME_WANTED=1.2,
        DELTA=5,
        POLITENESS=-1,
        LANE_CHANGE_MIN_ACC_GAIN=0.1,
        LANE_CHANGE_MAX_BRAKING_IMPOSED=10,
        LANE_CHANGE_DELAY=0.5,
    ),
    ConservativeVehicle: dict(
        ACC_MAX=6,
        COMFORT_ACC_MAX=3,
        COMFORT_ACC_MIN=-5,
        DISTANCE_WANTED=10,
        TIME_WANTED=1.5,
        DELTA=4,
        POLITENESS=0,
        LANE_CHANGE_MIN_ACC_GAIN=0.2,
        LANE_CHANGE_MAX_BRAKING_IMPOSED=2,
        LANE_CHANGE_DELAY=1.0,
    ),
}


@pytest.mark.parametrize("cls", list(BGAP))
def test_driver_types_carry_bgap_parameters(cls):
    for name, value in BGAP[cls].items():
        assert getattr(cls, name) == value, name
    assert issubclass(cls, IDMVehicle)


def test_driver_type_registry():
    assert DRIVER_TYPES == {
        "conservative": ConservativeVehicle,
        "aggressive": AggressiveVehicle,
        "very_aggressive": VeryAggressiveVehicle,
    }


def test_aggressive_drivers_keep_their_exponent_and_desire_high_speeds():
    env = MultiAgentHighwayEnv(scenario="dense", config={"aggressive_ratio": 1.0, "duration": 2})
    env.reset(seed=0)
    humans = [v for v in env.road.vehicles if v not in env.controlled_vehicles]
    for v in humans:
        assert v.DELTA == (5.0 if isinstance(v, VeryAggressiveVehicle) else 4.0)
        assert 35.0 <= v.target_speed <= 40.0


@pytest.mark.parametrize(("count", "ratio", "expected"), [(15, 0.5, 8), (20, 0.25, 5), (8, 0.0, 0), (8, 1.0, 8)])
def test_ratio_of_aggressive_drivers_is_respected(count, ratio, expected):
    env = MultiAgentHighwayEnv(
        scenario="normal", config={"vehicles_count": count, "aggressive_ratio": ratio, "duration": 2}
    )
    env.reset(seed=4)
    humans = [v for v in env.road.vehicles if v not in env.controlled_vehicles]
    assert len(humans) == count
    assert sum(isinstance(v, AggressiveVehicle) for v in humans) == expected
    assert sum(type(v) is ConservativeVehicle for v in humans) == count - expected


def test_driver_mix_splits_very_aggressive_share():
    mix = driver_mix(10, 0.6, 0.5)
    assert mix.count(VeryAggressiveVehicle) == 3 and mix.count(AggressiveVehicle) == 3
    assert mix.count(ConservativeVehicle) == 4
