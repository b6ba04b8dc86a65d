"""Each row's learning curve averaged over its later points (``sb3-mqlc curve-average``).

Where the curves swing between two policies from one evaluation point to the next (``dense``), the
final model's row is a draw from that swing. :func:`curve_average_table` reads an experiment
folder's ``curves.csv`` (every curve point: row, training seed, joint step, mean reward on the
curve seeds 1 500 000+) and reports, per row, each seed's mean curve reward over the points at
``from_step`` and later, then the mean ± 95 % t-interval, the IQM with its stratified-bootstrap CI
and P(MQLC >) over seeds (:mod:`sb3_mqlc.experiments.stats`), plus how many of those points beat
a threshold (e.g. the best constant policy). It is an average, not a selection: no point is
chosen, so the curve seeds are not reused for both choosing and scoring.

    sb3-mqlc curve-average docs/results/rerun/dense-paper --from-step 10000 --above 106.23
"""

from __future__ import annotations

import csv
from collections import defaultdict
from pathlib import Path

import numpy as np

from sb3_mqlc.experiments.report import REFERENCE_ROW
from sb3_mqlc.experiments.stats import format_ci, format_interval, iqm_ci, probability_of_improvement_ci

CURVES_FILE = "curves.csv"


def curve_means(path: str | Path, from_step: int, above: float | None) -> dict[str, list[tuple[int, float, int, int]]]:
    """Per row: ``(seed, mean reward of the points >= from_step, points above ``above``, points)``.

    :raises ValueError: no curve point at ``from_step`` or later
    """
    points: dict[tuple[str, int], list[float]] = defaultdict(list)
    with open(path, newline="") as fh:
        for line in csv.DictReader(fh):
            if int(line["joint_steps"]) >= from_step:
                points[(line["row"], int(line["train_seed"]))].append(float(line["reward"]))
    if not points:
        raise ValueError(f"{path}: no curve point at joint step {from_step} or later")
    rows: dict[str, list[tuple[int, float, int, int]]] = defaultdict(list)
    for (row, seed), rewards in sorted(points.items(), key=lambda item: item[0][1]):
        high = sum(r > above for r in rewards) if above is not None else 0
        rows[row].append((seed, float(np.mean(rewards)), high, len(rewards)))
    return rows


def curve_average_table(
    folder: str | Path, from_step: int = 10_000, above: float | None = None, trained_only: bool = False
) -> str:
    """Markdown: per row, the per-seed curve means, mean ± 95 % t, IQM [95 % CI], P(MQLC >) [95 % CI]
    and, with ``above``, the points above it.

    :param folder: an experiment folder with ``curves.csv``
    :param from_step: first joint step averaged
    :param above: also count the points with a higher reward than this
    :param trained_only: leave out the rows whose seeds all have the same curve mean (a flat curve:
        the constant and random rows), the reference row excepted
    :raises FileNotFoundError: ``folder`` or its ``curves.csv`` does not exist
    """
    path = Path(folder) / CURVES_FILE
    if not path.is_file():
        what = "no such folder" if not Path(folder).is_dir() else f"no {CURVES_FILE} in"
        raise FileNotFoundError(f"{what}: {str(folder)!r}")
    rows = curve_means(path, from_step, above)
    rows = dict(sorted(rows.items(), key=lambda item: (item[0] != REFERENCE_ROW, item[0].startswith("all "), item[0])))
    reference = np.array([m for _, m, _, _ in rows.get(REFERENCE_ROW, [])])
    count = f" | points > {above:g}" if above is not None else ""
    lines = [
        f"| Method | per-seed curve mean | mean ± 95 % t | IQM [95 % CI] | P({REFERENCE_ROW} >) [95 % CI]{count} |",
        "|---|---|---|---|---|" + ("---|" if count else ""),
    ]
    for row, seeds in rows.items():
        means = np.array([m for _, m, _, _ in seeds])
        if trained_only and np.ptp(means) == 0 and row != REFERENCE_ROW:
            continue
        value, low, high = iqm_ci(means)
        poi = "—"
        if reference.size and row != REFERENCE_ROW:
            poi = format_interval(*probability_of_improvement_ci(reference, means))
        cells = [", ".join(f"{m:.1f}" for m in means), format_ci(means), format_interval(value, low, high), poi]
        if count:
            cells.append(f"{sum(h for _, _, h, _ in seeds)} / {sum(n for _, _, _, n in seeds)}")
        lines.append(f"| {row} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
