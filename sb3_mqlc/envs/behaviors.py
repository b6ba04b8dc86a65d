"""Human drivers after B-GAP (Mavrogiannis et al.): conservative, aggressive, very aggressive.

Conservative drivers are highway-env's own :class:`IDMVehicle`. The aggressive types are IDMVehicle
subclasses with the IDM/MOBIL parameters of the B-GAP repository and B-GAP's higher desired speeds
(35-40 m/s, top speed 50 m/s). highway-env's own ``AggressiveVehicle`` is a linear-model vehicle and
not what B-GAP uses.
"""

from __future__ import annotations

from highway_env.vehicle.behavior import IDMVehicle


class ConservativeVehicle(IDMVehicle):
    """B-GAP's conservative driver: highway-env's IDMVehicle defaults, unchanged.

    All three driver types are plain highway-env ``IDMVehicle`` s that change only parameters, so
    the compiled core (:mod:`sb3_mqlc.envs.compiled.behavior`) runs their rules as IDMVehicle's.
    """


class AggressiveVehicle(IDMVehicle):
    """B-GAP's ``AggressiveCar``: hard acceleration, short gaps, impolite, quick lane changes."""

    ACC_MAX = 9.0  # [m/s2]
    COMFORT_ACC_MAX = 6.0  # [m/s2]
    COMFORT_ACC_MIN = -9.0  # [m/s2]
    DISTANCE_WANTED = 0.5  # [m]
    TIME_WANTED = 1.2  # [s]
    DELTA = 4.0  # []
    DELTA_RANGE = [4.0, 4.0]  # [] randomize_behavior keeps B-GAP's exponent (and draws as IDMVehicle does)
    POLITENESS = 0.0  # in [0, 1]
    LANE_CHANGE_MIN_ACC_GAIN = 0.1  # [m/s2]
    LANE_CHANGE_MAX_BRAKING_IMPOSED = 9.0  # [m/s2]
    LANE_CHANGE_DELAY = 0.5  # [s]
    MAX_SPEED = 50.0  # [m/s]
    DESIRED_SPEED_RANGE = (35.0, 40.0)  # [m/s]

    def randomize_behavior(self) -> None:
        """Draw the IDM exponent as IDMVehicle does, then a B-GAP desired speed in [35, 40] m/s."""
        super().randomize_behavior()
        self.target_speed = self.road.np_random.uniform(*self.DESIRED_SPEED_RANGE)


class VeryAggressiveVehicle(AggressiveVehicle):
    """B-GAP's ``VeryAggressiveCar``: even harder acceleration and a negative politeness."""

    ACC_MAX = 10.0  # [m/s2]
    DISTANCE_WANTED = 6.0  # [m]
    DELTA = 5.0  # []
    DELTA_RANGE = [5.0, 5.0]  # []
    POLITENESS = -1.0  # [] (B-GAP's, outside highway-env's [0, 1]: MOBIL counts the others' loss as a gain)
    LANE_CHANGE_MAX_BRAKING_IMPOSED = 10.0  # [m/s2]


DRIVER_TYPES: dict[str, type[IDMVehicle]] = {
    "conservative": ConservativeVehicle,
    "aggressive": AggressiveVehicle,
    "very_aggressive": VeryAggressiveVehicle,
}
"""Driver classes keyed by the type string used in configs."""


def driver_mix(count: int, aggressive_ratio: float, very_aggressive_share: float) -> list[type[IDMVehicle]]:
    """The driver classes of ``count`` human drivers, in a fixed order (the env shuffles them).

    ``round(count * aggressive_ratio)`` drivers are aggressive; of those,
    ``round(aggressive * very_aggressive_share)`` are very aggressive.
    """
    aggressive = round(count * aggressive_ratio)
    very = round(aggressive * very_aggressive_share)
    return (
        [VeryAggressiveVehicle] * very
        + [AggressiveVehicle] * (aggressive - very)
        + [ConservativeVehicle] * (count - aggressive)
    )
