import numpy as np
import pytest
import torch as th

from sb3_mqlc.common.obs_layout import MAX_SPEED
from sb3_mqlc.common.urgency import UrgencyConfig, high_priority, urgency, urgency_terms

X_HALF, Y_HALF = 5 * MAX_SPEED, 6 * 4.0  # normalisation half-ranges [m] (6 lanes)


def agent_obs(ego_speed, others):
    """A (5, 5) observation: ego row absolute, others (dx [m], dy [m], dv [m/s]) relative; rest absent."""
    obs = np.zeros((5, 5), dtype=np.float32)
    obs[0] = [1.0, 0.3, 0.1, ego_speed / (2 * MAX_SPEED), 0.0]
    for row, (dx, dy, dv) in enumerate(others, start=1):
        obs[row] = [1.0, dx / X_HALF, dy / Y_HALF, dv / (2 * MAX_SPEED), 0.0]
    return obs


def formula(ego_speed, others, config):
    speeds = np.array([ego_speed] + [ego_speed + dv for _, _, dv in others])
    close = sum(np.hypot(dx, dy) < config.density_radius for dx, dy, _ in others)
    return (
        speeds.mean() / config.velocity_scale
        + close / 4 / config.density_scale
        + config.speed_variance_weight * speeds.var() / config.variance_scale
    )


@pytest.mark.parametrize("config", [UrgencyConfig(), UrgencyConfig(2.0, 30.0, 0.5, 50.0, 20.0)])
def test_urgency_equals_formula(config):
    cases = [
        (25.0, []),
        (30.0, [(10.0, 4.0, -5.0)]),
        (22.0, [(10.0, 0.0, 8.0), (-40.0, 4.0, -2.0), (5.0, -4.0, 12.0), (100.0, 8.0, 0.0)]),
    ]
    obs = np.stack([agent_obs(v, o) for v, o in cases])
    expected = np.array([formula(v, o, config) for v, o in cases])
    assert np.allclose(urgency(obs, config), expected, rtol=1e-5)
    assert np.allclose(urgency(th.as_tensor(obs), config).numpy(), expected, rtol=1e-5)


def test_terms_ignore_absent_rows_and_priority():
    obs = agent_obs(25.0, [(10.0, 0.0, 5.0)])
    obs_with_garbage = obs.copy()
    obs_with_garbage[3, 1:] = 0.7  # presence 0: must be ignored
    t1, t2 = urgency_terms(obs), urgency_terms(obs_with_garbage)
    assert all(np.isclose(t1[k], t2[k]) for k in t1)
    assert np.isclose(t1["mean_speed"], 27.5) and np.isclose(t1["speed_variance"], 6.25)
    assert np.isclose(t1["density"], 0.25)
    assert high_priority(np.array([0.5, 1.0, 1.01]), 1.0).tolist() == [False, False, True]


def test_bad_scales_raise():
    with pytest.raises(ValueError, match="variance_scale"):
        UrgencyConfig(variance_scale=0.0)
    with pytest.raises(ValueError, match="alpha"):
        UrgencyConfig(speed_variance_weight=-1.0)
