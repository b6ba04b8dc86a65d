"""ADE / FDE of trajectory predictors on held-out episodes.

ADE is the mean Euclidean error [m] over the predicted points of every present vehicle, FDE the
mean error at the final horizon. The predictors here predict one point, T_F = 1 s ahead, so ADE
and FDE coincide by definition; both are reported for the usual table shape. ``ADE others``
leaves out row 0, the controlled vehicle itself, whose next position depends on the action its
(random) policy takes next, which no predictor sees.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from sb3_mqlc.intent.data import TrajectoryDataset
from sb3_mqlc.intent.predictors import ConstantVelocityPredictor, PolynomialPredictor, TrajectoryPredictor
from sb3_mqlc.intent.weights import DEFAULT_WEIGHTS, load_predictor

ORDER = ("gcn_gru", "lstm", "constant_velocity", "polynomial")


def displacement_errors(predictor: TrajectoryPredictor, data: TrajectoryDataset) -> dict[str, float]:
    """ADE, FDE, ADE without the ego row, and the 95th percentile error [m] of ``predictor`` on ``data``."""
    pred = predictor.predict(data.history, data.mask)
    err = np.linalg.norm(pred - data.target, axis=-1)
    present = data.mask.astype(bool)
    others = present.copy()
    others[:, 0] = False
    values = err[present]
    return {
        "ade": float(values.mean()),
        "fde": float(values.mean()),
        "ade_others": float(err[others].mean()) if others.any() else float("nan"),
        "p95": float(np.percentile(values, 95)),
        "points": int(present.sum()),
    }


def default_predictors(weights: dict[str, str | Path] | None = None) -> dict[str, TrajectoryPredictor]:
    """The learned predictors (``weights``: name -> path; default: the shipped files that exist)
    followed by constant velocity and the polynomial fit."""
    if weights is None:
        weights = {name: path for name, path in DEFAULT_WEIGHTS.items() if Path(path).is_file()}
    predictors: dict[str, TrajectoryPredictor] = {name: load_predictor(path) for name, path in weights.items()}
    predictors["constant_velocity"] = ConstantVelocityPredictor()
    predictors["polynomial"] = PolynomialPredictor()
    return predictors


def evaluate_all(predictors: dict[str, TrajectoryPredictor], paths: list[str | Path]) -> list[dict[str, Any]]:
    """One entry per data file: its scenario, size and every predictor's errors."""
    out = []
    for path in paths:
        data = TrajectoryDataset.load(path)
        out.append(
            {
                "data": str(path),
                "scenario": data.meta.get("scenario", Path(path).stem),
                "episodes": int(len(data.episodes)),
                "samples": len(data),
                "seeds": data.meta.get("seeds"),
                "results": {name: displacement_errors(p, data) for name, p in predictors.items()},
            }
        )
    return out


def markdown_table(results: list[dict[str, Any]]) -> str:
    """The ADE/FDE table (metres), one block of rows per scenario, best ADE in bold."""
    lines = [
        "| scenario | predictor | ADE [m] | FDE [m] | ADE others [m] | P95 [m] | points |",
        "|---|---|---|---|---|---|---|",
    ]
    for entry in results:
        res = entry["results"]
        names = [n for n in ORDER if n in res] + [n for n in res if n not in ORDER]
        best = min(res[n]["ade"] for n in names)
        for name in names:
            r = res[name]
            ade = f"**{r['ade']:.3f}**" if r["ade"] == best else f"{r['ade']:.3f}"
            lines.append(
                f"| {entry['scenario']} | {name} | {ade} | {r['fde']:.3f} | {r['ade_others']:.3f} | "
                f"{r['p95']:.3f} | {r['points']} |"
            )
    return "\n".join(lines)
