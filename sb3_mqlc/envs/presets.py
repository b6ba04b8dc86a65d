"""Named traffic presets: ``config={"preset": "paper"}`` picks per-scenario settings at construction.

``"default"`` is the traffic this package has always built (the scenario's counts, half of the
human drivers aggressive, highway-env's spacing, no lane speed limit). ``"paper"`` is the
traffic of the authors' own code (pku-smart-city/source_code, ``MQLC/``, a B-GAP fork of
highway-env 1.1), read from its ``HighwayEnv._create_vehicles`` and ``_create_road``:

- every human driver is aggressive: the fork adds ``round(perc_aggressive * vehicles_count)``
  aggressive drivers (``perc_aggressive`` defaults to 1) *for each controlled vehicle* and then
  ``others - num_aggressive`` conservative ones, a negative count, so none; each aggressive driver is
  very aggressive with probability 1/2 (``np.random.randint(1, 5) < 3``);
- spacing ``0.5 / vehicles_density`` with the fork's default density 1, i.e. half of highway-env's
  spacing: our env spaces humans by ``1 / vehicles_density``, so ``vehicles_density = 2``;
- the road has ``speed_limit = 30`` (highway-env's IDM caps desired speeds at it, so aggressive
  drivers drive at most 30 m/s instead of B-GAP's 35-40).

How many drivers per controlled vehicle the authors ran cannot be read from the code (their notes
say the counts and the ratio were edited by hand in the installed package), so there are two
presets that differ only in ``vehicles_count``:

- ``"paper"``: the paper's Table 4 totals (8, 15, 30 human drivers), i.e. the fork run with
  ``vehicles_count = humans / controlled``;
- ``"paper-literal"``: the fork read literally with ``vehicles_count`` = Table 4's count, which
  puts ``controlled * humans`` drivers on the road (16, 45, 150).

docs/results/calibration.md measures both against the paper's Random row. A preset is applied
under the user's own ``config``: any key given there wins.
"""

from __future__ import annotations

from typing import Any

from sb3_mqlc.envs.config import retire_simulation
from sb3_mqlc.envs.scenarios import SCENARIOS, scenario_config

_PAPER_COMMON: dict[str, Any] = {
    "aggressive_ratio": 1.0,
    "very_aggressive_share": 0.5,
    "vehicles_density": 2.0,
    "speed_limit": 30.0,
}

PRESETS: dict[str, dict[str, dict[str, Any]]] = {
    "default": {name: {} for name in SCENARIOS},
    "paper": {
        "sparse": {**_PAPER_COMMON, "vehicles_count": 8},
        "normal": {**_PAPER_COMMON, "vehicles_count": 15},
        "dense": {**_PAPER_COMMON, "vehicles_count": 30},
    },
    "paper-literal": {
        "sparse": {**_PAPER_COMMON, "vehicles_count": 16},
        "normal": {**_PAPER_COMMON, "vehicles_count": 45},
        "dense": {**_PAPER_COMMON, "vehicles_count": 150},
    },
}
"""Config overrides per preset and scenario (on top of :data:`~sb3_mqlc.envs.scenarios.SCENARIOS`)."""


def preset_config(preset: str, scenario: str) -> dict[str, Any]:
    """The config overrides of ``preset`` on ``scenario``; ``ValueError`` naming the known ones otherwise.

    :param preset: a key of :data:`PRESETS`
    :param scenario: a key of :data:`~sb3_mqlc.envs.scenarios.SCENARIOS`
    """
    if not isinstance(preset, str) or preset not in PRESETS:
        raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {preset!r}")
    if scenario not in PRESETS[preset]:
        raise ValueError(f"preset {preset!r} has no scenario {scenario!r}; it has {sorted(PRESETS[preset])}")
    return dict(PRESETS[preset][scenario])


def resolve_config(scenario: str, config: dict[str, Any] | None = None) -> dict[str, Any]:
    """The env config of ``scenario`` with ``config["preset"]`` (default ``"default"``) expanded.

    Order, later wins: the scenario's counts, the preset's settings, the user's ``config``.

    :param scenario: ``"sparse"``, ``"normal"`` or ``"dense"``
    :param config: user overrides, possibly holding ``"preset"``
    """
    user = retire_simulation(dict(config or {}))
    preset = user.get("preset", "default")
    return {**scenario_config(scenario), **preset_config(preset, scenario), **user, "preset": preset}
