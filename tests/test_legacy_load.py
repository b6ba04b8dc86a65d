"""Models saved by the code before the joint off-policy base class still load, act and train as saved.

The zips in ``tests/data/legacy_models`` were written by ``make_legacy_models.py`` at commit f95b1cb;
``expected.npz`` holds what those models predicted then.
"""

from __future__ import annotations

import pathlib

import numpy as np
import pytest
import torch as th

from sb3_mqlc import MQLC, QMIX, VDN
from tests.helpers import make_tiny_env

DATA = pathlib.Path(__file__).parent / "data" / "legacy_models"
ALGOS = {"mqlc": MQLC, "vdn": VDN, "qmix": QMIX}


@pytest.mark.parametrize("name", sorted(ALGOS))
def test_legacy_model_loads_with_the_saved_predictions(name):
    expected = np.load(DATA / "expected.npz")
    model = ALGOS[name].load(DATA / f"{name}.zip", env=make_tiny_env(), device="cpu")
    assert model.num_timesteps == int(expected[f"{name}_num_timesteps"])
    obs = expected["obs"]
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], expected[f"{name}_actions"])
    with th.no_grad():
        q_values = model.policy.individual_q_values(th.as_tensor(obs)).numpy()
    # not bit-equal across machines: the saved values came from another CPU, and torch's float32
    # matmul kernels (AVX2 or AVX-512, their accumulation order) differ in the last bit (seen: 3e-8);
    # a parameter loaded into the wrong place moves them by orders of magnitude more
    np.testing.assert_allclose(q_values, expected[f"{name}_q"], rtol=1e-5, atol=1e-6)
    model.learn(10, reset_num_timesteps=False)  # the optimiser state and schedules restored too
    assert model.num_timesteps >= int(expected[f"{name}_num_timesteps"]) + 10
