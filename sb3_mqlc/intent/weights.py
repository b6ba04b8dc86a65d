"""Saving, loading and resolving predictor weights.

A weights file is a ``torch.save`` of a plain dict (so ``torch.load(..., weights_only=True)`` reads
it without unpickling code)::

    {"format": "sb3_mqlc.intent.predictor", "version": 1, "kind": "gcn_gru" | "lstm",
     "config": {constructor arguments}, "state_dict": {...}, "meta": {data, training, metrics}}

The defaults trained on the env's own data ship in ``sb3_mqlc/intent/weights/``.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any

import torch

from sb3_mqlc.intent.predictors import (
    BASELINE_PREDICTORS,
    NEURAL_PREDICTORS,
    NeuralPredictor,
    TrajectoryPredictor,
    make_predictor,
)

FORMAT = "sb3_mqlc.intent.predictor"
VERSION = 1
WEIGHTS_DIR = Path(__file__).parent / "weights"
DEFAULT_WEIGHTS: dict[str, Path] = {kind: WEIGHTS_DIR / f"{kind}.pt" for kind in NEURAL_PREDICTORS}
"""Shipped default weights of every learned predictor."""

INTENTION_NAMES = tuple(DEFAULT_WEIGHTS) + tuple(BASELINE_PREDICTORS)


def save_predictor(predictor: NeuralPredictor, path: str | Path, meta: dict[str, Any] | None = None) -> Path:
    """Write ``predictor``'s kind, constructor config and parameters to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().cpu().clone() for k, v in predictor.state_dict().items()}
    torch.save(
        {
            "format": FORMAT,
            "version": VERSION,
            "kind": predictor.name,
            "config": predictor.config(),
            "state_dict": state,
            "meta": dict(meta or {}),
        },
        path,
    )
    return path


def read_weights(path: str | Path) -> dict[str, Any]:
    """The raw dict of a weights file, checked; clear errors for a missing or invalid file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"predictor weights file {str(path)!r} does not exist")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # truncated zip, not a torch file, pickled code, ...
        raise ValueError(
            f"{str(path)!r} is not a readable sb3_mqlc predictor weights file "
            f"(torch.load(weights_only=True) failed: {type(exc).__name__}: {exc})"
        ) from exc
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise ValueError(f"{str(path)!r} is not an sb3_mqlc predictor weights file (no format={FORMAT!r} tag)")
    if payload.get("version") != VERSION:
        raise ValueError(
            f"{str(path)!r} has weights format version {payload.get('version')!r}; "
            f"this sb3_mqlc reads version {VERSION}"
        )
    if payload.get("kind") not in NEURAL_PREDICTORS:
        raise ValueError(
            f"{str(path)!r} holds predictor kind {payload.get('kind')!r}; known kinds: {sorted(NEURAL_PREDICTORS)}"
        )
    for key in ("config", "state_dict"):
        if not isinstance(payload.get(key), dict):
            raise ValueError(f"{str(path)!r} has no {key!r} dict")
    return payload


def load_predictor(path: str | Path) -> NeuralPredictor:
    """Rebuild the predictor saved at ``path`` (eval mode, CPU)."""
    payload = read_weights(path)
    try:
        predictor = make_predictor(payload["kind"], **payload["config"])
        if not isinstance(predictor, NeuralPredictor):
            raise TypeError(f"{payload['kind']!r} has no weights to load")
        predictor.load_state_dict(payload["state_dict"], strict=True)
    except (TypeError, RuntimeError, ValueError) as exc:
        raise ValueError(
            f"{str(path)!r}: the saved parameters do not fit a {payload['kind']} predictor "
            f"with config {payload['config']}: {exc}"
        ) from exc
    predictor.meta = payload.get("meta", {})
    return predictor.eval()


def validate_intention(value: Any) -> None:
    """Check the env option ``intention``: None, a predictor name, or a path to a weights file.

    Raises ``ValueError`` for a bad type or name, ``FileNotFoundError`` for a missing file.
    """
    if value is None:
        return
    if not isinstance(value, (str, Path)):
        raise ValueError(
            f"intention must be None, one of {list(INTENTION_NAMES)} or a path to predictor weights, got {value!r}"
        )
    if str(value) in INTENTION_NAMES:
        return
    path = Path(value)
    if path.suffix != ".pt" and not path.exists():
        raise ValueError(
            f"intention must be None, one of {list(INTENTION_NAMES)} or a path to a predictor "
            f"weights file (.pt), got {value!r}"
        )
    if not path.is_file():
        raise FileNotFoundError(f"intention weights file {str(path)!r} does not exist")


def resolve_predictor(
    value: str | Path, vehicles: int | None = None, history_length: int | None = None, dt: float | None = None
) -> TrajectoryPredictor:
    """The predictor named by the env option ``intention`` (weights cached per file and mtime).

    ``vehicles`` (V), ``history_length`` (T_P) and ``dt`` (the policy period [s]), when given, must
    match what learned weights were trained for; ``ValueError`` says what does not fit.
    """
    validate_intention(value)
    if str(value) in BASELINE_PREDICTORS:
        return make_predictor(str(value))
    path = DEFAULT_WEIGHTS.get(str(value), Path(value)).resolve()
    if not path.is_file():
        raise FileNotFoundError(f"predictor weights file {str(path)!r} does not exist")
    predictor = _cached_load(str(path), path.stat().st_mtime_ns)
    wanted = {"vehicles": vehicles, "history_length": history_length, "dt": dt}
    for name, value_wanted in wanted.items():
        have = getattr(predictor, name)
        if value_wanted is not None and abs(float(have) - float(value_wanted)) > 1e-9:
            raise ValueError(
                f"predictor weights {str(path)!r} were trained for {name}={have}, but the env "
                f"needs {name}={value_wanted} (observed_vehicles, T_P, 1 / policy_frequency); "
                f"train weights for this setting with `sb3-mqlc predictor train`"
            )
    return predictor


@lru_cache(maxsize=16)
def _cached_load(path: str, mtime_ns: int) -> NeuralPredictor:
    return load_predictor(path)
