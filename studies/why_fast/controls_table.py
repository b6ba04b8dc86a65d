"""Print one table of control runs kept in several experiment folders, on the seeds they share.

    python studies/why_fast/controls_table.py \
        "DQN, γ 0.8=runs/rerun/normal-paper:dqn" "DQN, γ 0.99=runs/rerun/why-fast/dqn-gamma0.99:dqn" --seeds 0 1 2

Each argument is ``LABEL=FOLDER:ALGO`` (a folder that ``sb3-mqlc compare`` wrote, and the algorithm
of the runs to take from it). Per label: Length / Speed / Reward as the mean over the given
training seeds of each seed's mean over its evaluation episodes ± the 95 % t half-width over
seeds (``sb3_mqlc.experiments.stats.mean_ci``), the per-seed rewards and the crash rate over all
episodes. docs/results/why-fast.md ("why the learned rows drive fast") is made with it.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from sb3_mqlc.experiments.runner import load_experiment
from sb3_mqlc.experiments.stats import mean_ci


def _cell(values: np.ndarray) -> str:
    mean, half = mean_ci(values)
    return f"{mean:.2f}" if math.isnan(half) else f"{mean:.2f} ± {half:.2f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="LABEL=FOLDER:ALGO")
    parser.add_argument("--seeds", type=int, nargs="+", required=True, help="training seeds to take")
    args = parser.parse_args()
    print("| runs | Length | Speed | Reward | per-seed Reward | crash rate |")
    print("|---|---|---|---|---|---|")
    for item in args.runs:
        label, _, rest = item.partition("=")
        folder, _, algo = rest.rpartition(":")
        if not (label and folder and algo):
            raise SystemExit(f"each run must be LABEL=FOLDER:ALGO, got {item!r}")
        found = {s.seed: r for s, r in load_experiment(folder).items() if s.algo == algo}
        missing = sorted(set(args.seeds) - set(found))
        if missing:
            raise SystemExit(f"{folder}: no finished {algo} run for seeds {missing} (found {sorted(found)})")
        episodes = [found[seed]["episodes"] for seed in args.seeds]
        means = {k: np.array([np.mean([e[k] for e in eps]) for eps in episodes]) for k in ("length", "speed", "reward")}
        crash = np.mean([e["crashed"] for eps in episodes for e in eps])
        cells = " | ".join(_cell(means[k]) for k in ("length", "speed", "reward"))
        per_seed = ", ".join(f"{v:.1f}" for v in means["reward"])
        print(f"| {label} | {cells} | {per_seed} | {crash:.2f} |")


if __name__ == "__main__":
    main()
