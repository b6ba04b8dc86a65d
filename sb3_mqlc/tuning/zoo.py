"""Plug MQLC (and QCOMBO) into rl-zoo3, the way SBX documents it for its algorithms.

rl-zoo3's ``train`` builds its ``--algo`` choices from ``rl_zoo3.ALGOS`` before it imports the
``--gym-packages``, so a new algorithm has to be registered by a small launcher first:

    python -m sb3_mqlc.tuning.zoo --algo mqlc --env MultiAgentHighway-v0 --gym-packages sb3_mqlc \\
        --conf-file tuning/hyperparams/mqlc.yml
    python -m sb3_mqlc.tuning.zoo --algo mqlc --env MultiAgentHighway-v0 --gym-packages sb3_mqlc \\
        --conf-file tuning/hyperparams/mqlc.yml -optimize --n-trials 20 --sampler tpe --pruner median

take exactly ``python -m rl_zoo3.train``'s arguments (``tuning/zoo_train.py`` is the same as a
script). In your own launcher::

    from sb3_mqlc.tuning.zoo import register_with_rl_zoo3
    register_with_rl_zoo3()
    from rl_zoo3.train import train
    train()

Requires ``pip install rl_zoo3``.
"""

from __future__ import annotations

import sys


def register_with_rl_zoo3() -> None:
    """Add ``mqlc`` and ``qcombo`` to rl-zoo3's ``ALGOS``, ``HYPERPARAMS_SAMPLER`` and
    ``HYPERPARAMS_CONVERTER`` (idempotent), and register ``MultiAgentHighway-v0``."""
    import rl_zoo3
    import rl_zoo3.exp_manager
    import rl_zoo3.hyperparams_opt
    import rl_zoo3.train

    from sb3_mqlc.envs import register_envs
    from sb3_mqlc.mqlc import MQLC, QCOMBO
    from sb3_mqlc.tuning.samplers import (
        convert_mqlc_params,
        sample_mqlc_params,
        sample_qcombo_params,
    )

    register_envs()
    rl_zoo3.ALGOS["mqlc"] = MQLC
    rl_zoo3.ALGOS["qcombo"] = QCOMBO
    rl_zoo3.train.ALGOS = rl_zoo3.ALGOS
    rl_zoo3.exp_manager.ALGOS = rl_zoo3.ALGOS
    rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER["mqlc"] = sample_mqlc_params
    rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER["qcombo"] = sample_qcombo_params
    # rl_zoo3 types its converters with the parameter name sampled_params; it calls them positionally
    rl_zoo3.hyperparams_opt.HYPERPARAMS_CONVERTER["mqlc"] = convert_mqlc_params  # type: ignore[assignment]
    rl_zoo3.hyperparams_opt.HYPERPARAMS_CONVERTER["qcombo"] = convert_mqlc_params  # type: ignore[assignment]


def main(argv: list[str] | None = None) -> None:
    """``rl_zoo3.train`` with MQLC registered; ``argv`` as ``python -m rl_zoo3.train`` takes it."""
    register_with_rl_zoo3()
    from rl_zoo3.train import train

    if argv is not None:
        sys.argv = [sys.argv[0], *argv]
    train()


if __name__ == "__main__":
    main()
