"""Print the calibration table of docs/results/calibration.md from the folders calibration.sh wrote.

    python studies/calibration/calibration_table.py runs/calibration [--paper-protocol]

Per scenario, preset and policy: Length / Speed / Reward as the mean over every evaluation episode
± the 95 % t half-width over episodes, and the crash rate. With ``--paper-protocol`` also the
means over the 90 % of episodes with the highest reward, which is how the authors' script
(``MQLC/result/random_result.py``: the 90 best of 100 test episodes) reported their rows.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np

from sb3_mqlc.experiments.stats import mean_ci

PAPER_RANDOM = {"sparse": (10.31, 24.13, 20.99), "normal": (8.64, 23.00, 18.33), "dense": (9.13, 21.06, 25.71)}
"""The paper's Table 5 Random row (Length, Speed, Reward)."""


def _cell(values: np.ndarray) -> str:
    mean, half = mean_ci(values)
    return f"{mean:.2f}" if math.isnan(half) else f"{mean:.2f} ± {half:.2f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", help="the parent of <scenario>-<preset>/ folders")
    parser.add_argument("--paper-protocol", action="store_true", help="add the best-90 %%-of-episodes means")
    args = parser.parse_args()
    head = "| scenario | preset | policy | Length | Speed | Reward | crash rate |"
    head += " best 90 %: Length / Speed / Reward |" if args.paper_protocol else ""
    print(head)
    print("|---" * (head.count("|") - 1) + "|")
    for scenario in ("sparse", "normal", "dense"):
        for preset in ("default", "paper", "paper-literal"):
            path = Path(args.folder) / f"{scenario}-{preset}" / "episodes.csv"
            if not path.exists():
                continue
            with open(path) as fh:
                rows = list(csv.DictReader(fh))
            for policy in dict.fromkeys(r["row"] for r in rows):
                eps = [r for r in rows if r["row"] == policy]
                data = {k: np.array([float(r[k]) for r in eps]) for k in ("length", "speed", "reward", "crashed")}
                cells = [_cell(data[k]) for k in ("length", "speed", "reward")]
                line = f"| {scenario} | {preset} | {policy} | {' | '.join(cells)} | {data['crashed'].mean():.2f} |"
                if args.paper_protocol:
                    best = np.argsort(-data["reward"], kind="stable")[: int(round(0.9 * len(eps)))]
                    line += " " + " / ".join(f"{data[k][best].mean():.2f}" for k in ("length", "speed", "reward"))
                    line += " |"
                print(line)
        if scenario in PAPER_RANDOM:
            length, speed, reward = PAPER_RANDOM[scenario]
            line = f"| {scenario} | *paper* | *Random (Table 5)* | {length} | {speed} | {reward} | — |"
            print(line + (" — |" if args.paper_protocol else ""))


if __name__ == "__main__":
    main()
