"""Traffic scenarios of the paper's Table 4, keyed by name."""

from __future__ import annotations

SCENARIOS: dict[str, dict[str, int]] = {
    "sparse": {"controlled_vehicles": 2, "vehicles_count": 8, "lanes_count": 6},
    "normal": {"controlled_vehicles": 3, "vehicles_count": 15, "lanes_count": 6},
    "dense": {"controlled_vehicles": 5, "vehicles_count": 30, "lanes_count": 6},
}
"""AVs (``controlled_vehicles``), human drivers (``vehicles_count``) and lanes per scenario."""


def scenario_config(name: str) -> dict[str, int]:
    """The config overrides of scenario ``name``; ``ValueError`` naming the known ones otherwise."""
    if name not in SCENARIOS:
        raise ValueError(f"unknown scenario {name!r}; choose one of {sorted(SCENARIOS)}")
    return dict(SCENARIOS[name])
