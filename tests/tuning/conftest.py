"""Tiny settings shared by the tuning tests: a trial costs a few seconds on a 2-core CPU."""

from __future__ import annotations

import json

TINY = {"controlled_vehicles": 2, "vehicles_count": 3, "duration": 4}
TINY_JSON = json.dumps(TINY)

TINY_TUNE_ARGS = [
    "--scenario",
    "sparse",
    "--config",
    TINY_JSON,
    "--timesteps",
    "16",
    "--n-evaluations",
    "2",
    "--eval-episodes",
    "1",
    "--n-startup-trials",
    "1",
    "--no-plots",
]
"""``sb3-mqlc tune`` arguments of a tiny study (add --algo, --n-trials, --out, ...)."""
