"""Figures of the paper's experiments: training curves (Figures 5, 6, 8) and urgency (Figure 7)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

URGENCY_BINS = (0.5, 1.0, 1.5)
"""Edges of Figure 7's pie: <0.5, 0.5-1, 1-1.5, >1.5."""


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def align_curves(curves: Sequence[Sequence[dict]], metric: str = "reward") -> tuple[np.ndarray, np.ndarray]:
    """(joint steps, values ``(seeds, points)``) of several seeds' curves, on the first one's steps.

    Seeds evaluated at other steps are interpolated onto the common steps.
    """
    steps = np.array([p["joint_steps"] for p in curves[0]], dtype=np.float64)
    values = []
    for curve in curves:
        x = np.array([p["joint_steps"] for p in curve], dtype=np.float64)
        y = np.array([p[metric] for p in curve], dtype=np.float64)
        values.append(np.interp(steps, x, y))
    return steps, np.array(values)


def plot_curves(
    curves: dict[str, Sequence[Sequence[dict]]],
    path: str | Path,
    metric: str = "reward",
    title: str = "",
    ylabel: str | None = None,
    finals: dict[str, Sequence[float]] | None = None,
    episodes_per_point: int | None = None,
) -> Path:
    """Mean over seeds with a min-max band, one line per row; saved as PNG at ``path``.

    :param finals: optional per-seed final-evaluation means per row, drawn as a second panel
        (mean and min-max over seeds)
    :param episodes_per_point: evaluation episodes each curve point averages (said in the title)
    """
    plt = _pyplot()
    if finals:
        fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.4), dpi=120, gridspec_kw={"width_ratios": [1.7, 1]})
    else:
        fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    colors = {}
    for i, (row, runs) in enumerate(curves.items()):
        steps, values = align_curves(runs, metric)
        color = colors[row] = plt.cm.tab10(i % 10)
        seeds = f"{len(runs)} seed{'s' if len(runs) != 1 else ''}"
        ax.plot(steps, values.mean(axis=0), color=color, label=f"{row} ({seeds})", lw=1.8)
        ax.fill_between(steps, values.min(axis=0), values.max(axis=0), color=color, alpha=0.08, lw=0)
    if finals:
        rows = list(finals)
        means = [float(np.mean(finals[r])) for r in rows]
        lo = [max(m - float(np.min(finals[r])), 0.0) for m, r in zip(means, rows)]
        hi = [max(float(np.max(finals[r])) - m, 0.0) for m, r in zip(means, rows)]
        y = np.arange(len(rows))[::-1]
        bx.barh(y, means, xerr=[lo, hi], color=[colors.get(r, "gray") for r in rows], alpha=0.8, capsize=3)
        for yi, r in zip(y, rows):
            bx.scatter(finals[r], [yi] * len(finals[r]), color="k", s=8, zorder=3)
        bx.set_yticks(y, rows, fontsize=8)
        bx.set_xlabel(f"final evaluation {metric} (dots: seeds, bar: min-max)", fontsize=8)
        bx.grid(alpha=0.3, axis="x")
    ax.set_xlabel("training joint env steps")
    ax.set_ylabel(
        ylabel
        or {"reward": "evaluation episode reward", "length": "episode length [steps]", "speed": "mean speed [m/s]"}.get(
            metric, metric
        )
    )
    per_point = f"; a point: {episodes_per_point} episodes per seed" if episodes_per_point else ""
    ax.set_title(
        (title or "Training curves (deterministic evaluation; band = min-max over seeds)") + per_point, fontsize=10
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return _save(plt, fig, path)


def urgency_fractions(values: np.ndarray, edges: Sequence[float] = URGENCY_BINS) -> dict[str, float]:
    """Share of the urgency values in each interval of Figure 7's pie."""
    values = np.asarray(values, dtype=np.float64).ravel()
    bounds = [-np.inf, *edges, np.inf]
    names = [f"< {edges[0]}"] + [f"{a}-{b}" for a, b in zip(edges[:-1], edges[1:])] + [f"> {edges[-1]}"]
    return {
        name: float(np.mean((values >= lo) & (values < hi))) for name, lo, hi in zip(names, bounds[:-1], bounds[1:])
    }


def plot_urgency(values: np.ndarray, path: str | Path, threshold: float | None = 1.0, title: str = "") -> Path:
    """Figure 7: (a) histogram of the urgency values, (b) pie chart of the intervals."""
    plt = _pyplot()
    values = np.asarray(values, dtype=np.float64).ravel()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.8), dpi=120)
    ax1.hist(values, bins=40, color="tab:blue", alpha=0.8)
    if threshold is not None:
        ax1.axvline(threshold, color="tab:red", ls="--", label=f"threshold ε = {threshold:g}")
        ax1.legend(fontsize=8)
    ax1.set_xlabel("urgency")
    ax1.set_ylabel("decision instances")
    ax1.set_title("(a) histogram of urgency", fontsize=10)
    fractions = urgency_fractions(values)
    labels = [k for k, v in fractions.items() if v > 0]
    ax2.pie(
        [fractions[k] for k in labels],
        labels=labels,
        autopct="%1.0f%%",
        startangle=90,
        colors=[plt.cm.Pastel1(i) for i in range(len(labels))],
    )
    ax2.set_title("(b) share of urgency intervals", fontsize=10)
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(plt, fig, path)


def _save(plt: Any, fig: Any, path: str | Path) -> Path:
    """Lay out, write (creating the folder) and close ``fig``."""
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
