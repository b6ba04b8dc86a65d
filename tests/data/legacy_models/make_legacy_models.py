"""Writes the frozen models of ``tests/test_legacy_load.py`` (run once, with the code whose layout they freeze).

Made at commit f95b1cb (before the joint off-policy base class): ``MQLC``, ``VDN`` and ``QMIX`` with the
small test networks, 40 steps on the tiny env, saved with their replay-free zip; ``expected.npz`` holds
fixed observations and each model's greedy actions and individual Q values on them.

    OMP_NUM_THREADS=1 .venv/bin/python -m tests.data.legacy_models.make_legacy_models
"""

from __future__ import annotations

import pathlib

import numpy as np
import torch as th

from sb3_mqlc import MQLC, QMIX, VDN
from tests.helpers import SMALL_NETS, make_tiny_env

HERE = pathlib.Path(__file__).parent
ALGOS = {"mqlc": MQLC, "vdn": VDN, "qmix": QMIX}
MIXER = {"qmix": {"mixer_kwargs": {"embed_dim": 4, "hypernet_embed": 8}}}  # a small zip


def main() -> None:
    th.set_num_threads(1)
    env = make_tiny_env()
    obs = np.stack([env.reset(seed=s)[0] for s in range(4)]).astype(np.float32)
    expected: dict[str, np.ndarray] = {"obs": obs}
    for name, cls in ALGOS.items():
        model = cls(
            "MlpPolicy",
            env,
            seed=0,
            device="cpu",
            learning_starts=20,
            buffer_size=200,
            policy_kwargs={**SMALL_NETS["MlpPolicy"], **MIXER.get(name, {})},
        )
        model.learn(40)
        model.save(HERE / name)
        expected[f"{name}_actions"] = model.predict(obs, deterministic=True)[0]
        with th.no_grad():
            expected[f"{name}_q"] = model.policy.individual_q_values(th.as_tensor(obs)).numpy()
        expected[f"{name}_num_timesteps"] = np.array(model.num_timesteps)
    np.savez(HERE / "expected.npz", **expected)


if __name__ == "__main__":
    main()
