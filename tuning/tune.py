"""Entry point of the Optuna search: ``python tuning/tune.py ARGS`` = ``sb3-mqlc tune ARGS``.

    python tuning/tune.py --algo mqlc --scenario sparse --n-trials 20 --timesteps 5000
    python tuning/tune.py --algo dqn --scenario normal --storage postgresql://user:pw@host:5432/optuna \\
        --study-name dqn-normal --max-total-trials 40 --seed 1

The search spaces, the objective and the storage handling live in ``sb3_mqlc.tuning``; see
``docs/tuning.md``.
"""

import sys

from sb3_mqlc.cli import main

if __name__ == "__main__":
    main(["tune", *sys.argv[1:]])
