#!/usr/bin/env bash
# Set up (scripts/setup.sh), start a loopback PostgreSQL for the shared-study test and a single-node
# SLURM for the cluster backend's test, lint, format and type checks, run the tests.
# Extra arguments go to pytest, e.g. `bash scripts/test.sh -m slow`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# PostgreSQL on 127.0.0.1 for the shared Optuna study test (tests/tuning/test_postgres.py)
if SB3_MQLC_TEST_POSTGRES_URL="$(bash scripts/start_postgres.sh)"; then
  export SB3_MQLC_TEST_POSTGRES_URL
  trap 'bash scripts/start_postgres.sh --stop >/dev/null 2>&1 || true' EXIT
else
  unset SB3_MQLC_TEST_POSTGRES_URL
  echo "PostgreSQL unavailable: tests/tuning/test_postgres.py will report why it skips"
fi
# single-node SLURM (slurmctld + slurmd + munge) on 127.0.0.1 for tests/experiments/test_slurm.py
if SB3_MQLC_TEST_SLURM_CONF="$(bash scripts/start_slurm.sh)"; then
  export SB3_MQLC_TEST_SLURM_CONF SLURM_CONF="$SB3_MQLC_TEST_SLURM_CONF"
  trap 'bash scripts/start_postgres.sh --stop >/dev/null 2>&1 || true; bash scripts/start_slurm.sh --stop >/dev/null 2>&1 || true' EXIT
else
  unset SB3_MQLC_TEST_SLURM_CONF
  echo "SLURM unavailable: tests/experiments/test_slurm.py will report why it skips"
fi
.venv/bin/ruff check .
.venv/bin/ruff format --check .
.venv/bin/mypy  # the package, settings in pyproject.toml [tool.mypy]
.venv/bin/python -m pytest "$@"
