#!/usr/bin/env bash
# Control (d) of docs/results/controls.md: every method tuned with the same budget, then its best
# setting trained with 5 fresh seeds at the grid's protocol. One Optuna study per method on normal /
# paper, all with the same number of trials, the same joint env steps per trial, the same sampler
# seed and tuning seeds (run seeds 500-515: disjoint from the training seeds 0-9 of the grids and,
# like every tuning evaluation, evaluated on validation seeds 2 000 000+, disjoint from the test
# seeds 1 000 000+); then `compare` with each study's best_hyperparams.yml.
# Usage: bash studies/equal_tuning/equal_tuning.sh [out] [phase] [lane]
#   out: default runs/rerun/equal-tuning; phase: tune, train or both (default); lane: both (default,
#   MQLC on one core, QCOMBO / VDN / DQN on the other), mqlc or baselines. Rerunning resumes: the
#   studies keep their trials (a killed trial restarts from its checkpoint, or from the start on a
#   machine without its folder: --requeue-running), compare skips finished runs. Never start the
#   same lane twice at once. A smoke run of the commands:
#   TRIALS=1 TRIAL_STEPS=300 TRAIN_STEPS=300 SEEDS=1 EVAL=2 bash studies/equal_tuning/equal_tuning.sh /tmp/et
set -euo pipefail
cd "$(dirname "$0")/../.."  # the repository root
export OMP_NUM_THREADS=1
OUT=${1:-runs/rerun/equal-tuning}
PHASE=${2:-both}
LANE=${3:-both}
TRIALS=${TRIALS:-16}              # the same number of trials for every method
TRIAL_STEPS=${TRIAL_STEPS:-30000}  # the same budget per trial (joint env steps)
SEED=500                           # sampler seed; trial k trains with run seed 500 + k
TRAIN_STEPS=${TRAIN_STEPS:-100000} # the grids' protocol for the tuned rows (smaller only for a smoke run)
SEEDS=${SEEDS:-5}
EVAL=${EVAL:-50}
tune() {  # tune ALGO
  .venv/bin/sb3-mqlc tune --algo "$1" --scenario normal --config '{"preset": "paper"}' --seed "$SEED" \
    --n-trials "$TRIALS" --max-total-trials "$TRIALS" --timesteps "$TRIAL_STEPS" --n-evaluations 3 \
    --eval-episodes "$(( EVAL < 10 ? EVAL : 10 ))" --sampler tpe --pruner median --checkpoint-every 10000 --requeue-running --no-plots \
    --study-name "$1-normal-paper" --out "$OUT/tune/$1"
}
train() {  # train ALGO: the grid's protocol with the study's best setting
  .venv/bin/sb3-mqlc compare --scenario normal --preset paper --algos "$1" \
    --hyperparams "$OUT/tune/$1/best_hyperparams.yml" --timesteps "$TRAIN_STEPS" --seeds "$SEEDS" --eval-episodes "$EVAL" \
    --eval-points 10 --curve-episodes 10 --workers 1 --checkpoint-every 10000 --keep-best --out "$OUT/tuned"
}
lane() {  # lane ALGO...
  for algo in "$@"; do
    if [[ $PHASE == tune || $PHASE == both ]]; then tune "$algo"; fi
  done
  for algo in "$@"; do
    if [[ $PHASE == train || $PHASE == both ]]; then train "$algo"; fi
  done
}
case "$PHASE" in tune|train|both) ;; *) echo "equal_tuning.sh: phase must be tune, train or both, not '$PHASE'" >&2; exit 2 ;; esac
case "$LANE" in
  both) lane mqlc & lane qcombo vdn dqn; wait ;;  # MQLC's trials cost about the other three together
  mqlc) lane mqlc ;;
  baselines) lane qcombo vdn dqn ;;
  *) echo "equal_tuning.sh: lane must be both, mqlc or baselines, not '$LANE'" >&2; exit 2 ;;
esac
