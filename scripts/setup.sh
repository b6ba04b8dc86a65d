#!/usr/bin/env bash
# Create .venv (if missing) and install sb3-mqlc with its dev extra into it.
# torch is pinned to 2.13.0 here only because a CPU build of that release is on this project's
# machines; the package itself accepts torch >=2.1,<3. Set SB3_MQLC_TORCH="" to skip the pin.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON="${PYTHON:-python3}"
echo "setup: .venv and pip"
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip >/dev/null 2>&1 || true
TORCH_SPEC="${SB3_MQLC_TORCH-torch==2.13.0}"
if [ -n "$TORCH_SPEC" ] && ! .venv/bin/python -c "import torch" >/dev/null 2>&1; then
  echo "setup: $TORCH_SPEC (the largest download, a minute or more)"
  .venv/bin/python -m pip install -q "$TORCH_SPEC"
fi
echo "setup: sb3-mqlc and its dev extra (pip install -e .[dev])"
.venv/bin/python -m pip install -q -e ".[dev]"
# compile the Numba kernels of the default simulation once (~10-30 s), cached on disk for every later run
echo "setup: compiling the simulation core (Numba, cached on disk)"
.venv/bin/python -c "from sb3_mqlc.envs.batched import warm_up; warm_up()"
.venv/bin/python -c "import sb3_mqlc, torch, stable_baselines3, highway_env; print('sb3_mqlc', sb3_mqlc.__version__, '| torch', torch.__version__, '| SB3', stable_baselines3.__version__, '| highway-env', highway_env.__version__)"
