#!/usr/bin/env bash
# The calibration measurement of docs/results/calibration.md: Random and the five constant policies on the same
# 50 evaluation episodes (seeds 1 000 000-1 000 049) under each traffic preset. Nothing is trained.
# Usage: bash studies/calibration/calibration.sh [scenario ...]   (default: normal); writes runs/calibration/<scenario>-<preset>/
set -euo pipefail
cd "$(dirname "$0")/../.."  # the repository root
export OMP_NUM_THREADS=1
for scenario in "${@:-normal}"; do
  for preset in default paper paper-literal; do
    .venv/bin/sb3-mqlc compare --scenario "$scenario" --preset "$preset" \
      --algos random const-left const-idle const-right const-faster const-slower \
      --timesteps 1 --seeds 1 --eval-episodes 50 --eval-points 0 --workers 2 \
      --out "runs/calibration/$scenario-$preset"
  done
done
