"""Discounted returns of a policy (sb3_mqlc.experiments.discount), against hand-computed values and
against the evaluation metric they must agree with at gamma = 1."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sb3_mqlc.baselines.constant_agent import META_ACTIONS, ConstantAgent
from sb3_mqlc.cli import main
from sb3_mqlc.experiments.discount import agent_rewards_trace, discounted_returns, policy_values
from sb3_mqlc.experiments.metrics import as_policy, run_episode
from sb3_mqlc.experiments.protocol import eval_seeds
from tests.helpers import TINY_JSON, make_tiny_env


def test_discounted_returns_by_hand() -> None:
    # G_2 = 3, G_1 = 2 + 0.5 * 3 = 3.5, G_0 = 1 + 0.5 * 3.5 = 2.75
    np.testing.assert_allclose(discounted_returns(np.array([1.0, 2.0, 3.0]), 0.5), [2.75, 3.5, 3.0])
    two_agents = discounted_returns(np.array([[1.0, 0.0], [1.0, 2.0]]), 0.8)
    np.testing.assert_allclose(two_agents, [[1.8, 1.6], [1.0, 2.0]])
    np.testing.assert_allclose(discounted_returns(np.ones(4), 1.0), [4.0, 3.0, 2.0, 1.0])
    np.testing.assert_allclose(discounted_returns(np.array([5.0, 7.0]), 0.0), [5.0, 7.0])


@pytest.mark.parametrize("gamma", [-0.1, 1.5, float("nan")])
def test_bad_gamma_is_refused(gamma: float) -> None:
    with pytest.raises(ValueError, match="gamma must lie in"):
        discounted_returns(np.ones(3), gamma)


def test_empty_or_badly_shaped_rewards_are_refused() -> None:
    with pytest.raises(ValueError, match="non-empty"):
        discounted_returns(np.zeros(0), 0.9)
    with pytest.raises(ValueError, match="non-empty"):
        discounted_returns(np.zeros((2, 2, 2)), 0.9)


def test_undiscounted_value_is_the_evaluation_reward() -> None:
    env = make_tiny_env()
    policy = as_policy(ConstantAgent(2, 3))
    seeds = [1_000_000, 1_000_001, 1_000_002]
    values = policy_values(env, policy, seeds, [0.8, 1.0])
    rewards = [run_episode(env, policy, seed).reward for seed in seeds]
    np.testing.assert_allclose(values[1.0].reshape(3, 2).sum(axis=1), rewards, rtol=1e-12)
    assert values[0.8].shape == (6,) and np.all(values[0.8] < values[1.0])
    trace = agent_rewards_trace(env, policy, seeds[0])
    assert trace.shape[1] == 2 and np.isclose(trace.sum(), rewards[0])


def test_no_seeds_is_refused() -> None:
    with pytest.raises(ValueError, match="seeds is empty"):
        policy_values(make_tiny_env(), as_policy(ConstantAgent(2, 1)), [], [0.9])


def _script(name: str, *args: str) -> subprocess.CompletedProcess[str]:
    script = Path(__file__).resolve().parents[2] / "studies" / "why_fast" / name
    return subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, timeout=300)


def test_discount_control_ranks_the_constant_policies_and_a_saved_model(tmp_path: Path) -> None:
    main(["compare", "--scenario", "sparse", "--algos", "dqn", "--timesteps", "8", "--seeds", "1"]
         + ["--eval-episodes", "1", "--eval-points", "0", "--config", TINY_JSON, "--out", str(tmp_path)])  # fmt: skip
    model = tmp_path / "runs" / "dqn" / "seed0" / "model.zip"
    done = _script("discount_control.py", "--scenario", "sparse", "--preset", "default", "--config", TINY_JSON,
                   "--episodes", "2", "--gammas", "0.8", "1", "--model", f"DQN=dqn:{model}")  # fmt: skip
    assert done.returncode == 0, done.stderr
    rows = [line for line in done.stdout.splitlines() if line.startswith("| all ") or line.startswith("| DQN")]
    assert len(rows) == 6 and all(line.count("(") == 2 for line in rows)  # two gammas, a rank each
    # gamma = 1 is the evaluation reward over the agents: the same episodes as the runner's
    slower = next(line for line in rows if line.startswith("| all SLOWER"))
    env = make_tiny_env()
    slower_policy = as_policy(ConstantAgent(2, META_ACTIONS.index("SLOWER")))
    rewards = [run_episode(env, slower_policy, seed).reward for seed in eval_seeds(2)]
    assert f"{np.mean(rewards) / 2:.2f} ±" in slower.split("|")[3]
    bad = _script("discount_control.py", "--config", TINY_JSON, "--model", "no-separator")
    assert bad.returncode != 0 and "LABEL=ALGO:PATH" in bad.stderr


def test_controls_table_takes_the_given_seeds(tmp_path: Path) -> None:
    main(["compare", "--scenario", "sparse", "--algos", "random", "--timesteps", "1", "--seeds", "2"]
         + ["--eval-episodes", "2", "--eval-points", "0", "--config", TINY_JSON, "--out", str(tmp_path)])  # fmt: skip
    done = _script("controls_table.py", f"={tmp_path}:random", "--seeds", "0", "1")
    assert done.returncode != 0 and "LABEL=FOLDER:ALGO" in done.stderr  # the label may not be empty
    done = _script("controls_table.py", f"R={tmp_path}:random", "--seeds", "0", "1")
    assert done.returncode == 0, done.stderr
    row = done.stdout.splitlines()[-1]
    assert row.startswith("| R |") and row.count(",") == 1  # two per-seed rewards
    missing = _script("controls_table.py", f"R={tmp_path}:random", "--seeds", "0", "5")
    assert missing.returncode != 0 and "seeds [5]" in missing.stderr
