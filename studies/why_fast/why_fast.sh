#!/usr/bin/env bash
# The "why driving fast" controls of docs/results/why-fast.md: DQN on normal / paper traffic at the grid's
# budget (100 000 joint steps, 50 evaluation episodes, the same seeds), with one thing changed each:
# the discount (0.95, 0.99 instead of the paper's 0.8), the reward's speed term (high_speed_reward
# 0 instead of 0.4), the blind spot (see_behind); then QCOMBO and VDN at gamma 0.95; beside them, on
# the other core, MQLC at gamma 0.95 and 0.99.
# Usage: bash studies/why_fast/why_fast.sh [out] [lane]   (out: default runs/rerun/why-fast; lane: both
# (default, the two lanes side by side), baselines (the DQN / QCOMBO / VDN lane alone) or mqlc (the
# MQLC lane alone), so that each lane can start when a core frees up). Rerunning skips finished runs;
# never start the same lane twice at once (two processes would train the same run).
set -euo pipefail
cd "$(dirname "$0")/../.."  # the repository root
export OMP_NUM_THREADS=1
OUT=${1:-runs/rerun/why-fast}
LANE=${2:-both}
COMMON=(--scenario normal --preset paper --timesteps 100000 --seeds 3 --eval-episodes 50 --eval-points 10
        --curve-episodes 10 --workers 1 --checkpoint-every 25000)
run() { .venv/bin/sb3-mqlc compare "${COMMON[@]}" "$@"; }
baselines() {
  run --algos dqn --hyperparams studies/why_fast/settings/dqn-gamma0.95.yaml --out "$OUT/dqn-gamma0.95"
  run --algos dqn --hyperparams studies/why_fast/settings/dqn-gamma0.99.yaml --out "$OUT/dqn-gamma0.99"
  run --algos dqn --config '{"high_speed_reward": 0.0}' --out "$OUT/dqn-no-speed-reward"
  run --algos dqn --config '{"see_behind": true}' --out "$OUT/dqn-see-behind"
  run --algos qcombo --hyperparams studies/why_fast/settings/qcombo-gamma0.95.yaml --out "$OUT/qcombo-gamma0.95"
  run --algos vdn --hyperparams studies/why_fast/settings/vdn-gamma0.95.yaml --out "$OUT/vdn-gamma0.95"
}
mqlc() {
  run --algos mqlc --hyperparams studies/why_fast/settings/mqlc-gamma0.95.yaml --out "$OUT/mqlc-gamma0.95"
  run --algos mqlc --hyperparams studies/why_fast/settings/mqlc-gamma0.99.yaml --out "$OUT/mqlc-gamma0.99"
}
case "$LANE" in
  both) baselines & mqlc; wait ;;  # two lanes of one worker each: neither core waits for the other's last run
  baselines) baselines ;;
  mqlc) mqlc ;;
  *) echo "why_fast.sh: lane must be both, baselines or mqlc, not '$LANE'" >&2; exit 2 ;;
esac
