"""The comparison runner on a tiny scenario: CSV, Markdown table, PNG; finished runs are skipped."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import torch

from sb3_mqlc.experiments import runner as runner_module
from sb3_mqlc.experiments.plots import plot_urgency, urgency_fractions
from sb3_mqlc.experiments.runner import Experiment, RunSpec, comparison, format_ci, mean_ci
from tests.helpers import TINY

COMMON = dict(scenario="sparse", joint_steps=12, eval_episodes=2, eval_points=2, curve_episodes=1, config=TINY)
SMALL_DQN = {"learning_starts": 4, "batch_size": 4, "buffer_size": 100}


def test_runner_writes_csv_table_png_and_skips_finished_runs(tmp_path, monkeypatch):
    runs = comparison(["random", "dqn"], seeds=[0], hyperparams=[{}, SMALL_DQN], **COMMON)
    exp = Experiment(runs, tmp_path, title="tiny", command="sb3-mqlc compare ...").run()
    assert not exp.failures
    with open(tmp_path / "episodes.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 and {r["row"] for r in rows} == {"Random", "DQN"}
    assert all(1 <= int(r["length"]) <= 4 for r in rows)
    table = (tmp_path / "table.md").read_text()
    assert "| Method | Length | Speed | Reward |" in table and "| DQN |" in table and "| Random |" in table
    assert "sb3-mqlc compare ..." in table
    assert (tmp_path / "curves.png").stat().st_size > 1000
    result = json.loads((runs[1].run_dir(tmp_path) / "result.json").read_text())
    assert [p["joint_steps"] for p in result["curve"]] == [0, 6, 12]
    assert result["curve_seeds"] == [1_500_000] and result["final"]["joint_steps"] == 12
    assert (runs[1].run_dir(tmp_path) / "model.zip").exists()
    # a seed repeats on one CPU only, so the result says which one made it
    assert result["machine"]["torch"] == torch.__version__ and result["machine"]["cores"] >= 1
    assert result["machine"]["cpu_capability"] == torch.backends.cpu.get_cpu_capability() and result["machine"]["cpu"]

    def fail(*args, **kwargs):
        raise AssertionError("a finished run was redone")

    monkeypatch.setattr(runner_module, "run_one", fail)
    again = Experiment(runs, tmp_path, title="tiny").run()
    assert not again.failures and len(again.results) == 2
    assert again.pending() == []


def test_changed_settings_are_not_silently_reused(tmp_path):
    spec = RunSpec(algo="random", seed=0, **COMMON)
    Experiment([spec], tmp_path).run()
    other = RunSpec(algo="random", seed=0, **{**COMMON, "eval_episodes": 3})
    with pytest.raises(ValueError, match="other settings"):
        Experiment([other], tmp_path).pending()


def test_failed_run_is_reported_and_others_finish(tmp_path):
    runs = [
        RunSpec(algo="random", seed=0, **COMMON),
        RunSpec(algo="dqn", seed=0, hyperparams={"not_a_dqn_kwarg": 1}, **COMMON),
    ]
    exp = Experiment(runs, tmp_path).run()
    assert len(exp.results) == 1 and len(exp.failures) == 1
    assert "failed" in (tmp_path / "table.md").read_text()


def test_confidence_interval_is_the_t_interval():
    mean, half = mean_ci([1.0, 2.0, 3.0])  # re-exported from sb3_mqlc.experiments.stats
    assert mean == pytest.approx(2.0)
    # t_{0.975, df=2} in closed form: (2p - 1) / sqrt(2 p (1 - p)) = 4.3027
    assert half == pytest.approx(0.95 / np.sqrt(2 * 0.975 * 0.025) / np.sqrt(3))
    assert format_ci([5.0]) == "5.00"


def test_urgency_fractions_and_figure(tmp_path):
    values = np.array([0.1, 0.2, 0.7, 1.2, 2.0])
    fractions = urgency_fractions(values)
    assert list(fractions.values()) == pytest.approx([0.4, 0.2, 0.2, 0.2])
    assert plot_urgency(values, tmp_path / "u.png").stat().st_size > 1000


def test_combined_table_puts_scenarios_side_by_side(tmp_path):
    from sb3_mqlc.experiments.runner import combined_table, load_experiment

    Experiment([RunSpec(algo="random", seed=0, **COMMON), RunSpec(algo="random", seed=1, **COMMON)], tmp_path).run()
    assert len(load_experiment(tmp_path)) == 2
    table = combined_table([tmp_path, tmp_path])
    assert table.count("Length") == 2 and "| Random |" in table and " ± " in table


def test_constant_rows_equal_the_constant_policy_on_the_same_seeds(tmp_path):
    import gymnasium as gym

    from sb3_mqlc.experiments.metrics import evaluate
    from sb3_mqlc.experiments.protocol import eval_seeds

    runs = comparison(["const-faster", "const-slower"], seeds=[0], **{**COMMON, "eval_points": 0})
    exp = Experiment(runs, tmp_path).run()
    assert [s.row for s in exp.results] == ["all FASTER", "all SLOWER"]
    env = gym.make("MultiAgentHighway-v0", scenario="sparse", config=TINY)
    for spec, action in zip(runs, (3, 4)):
        expected = evaluate(lambda obs, a=action: np.full(2, a), env, eval_seeds(2))
        assert exp.results[spec]["episodes"] == [e.as_dict() for e in expected]


def test_constant_agent_interface_and_errors(tmp_path):
    from sb3_mqlc.baselines import ConstantAgent

    agent = ConstantAgent(3, action=4)
    assert agent.predict(np.zeros((3, 5, 5)))[0].tolist() == [4, 4, 4]
    assert agent.predict(np.zeros((2, 3, 5, 5)))[0].shape == (2, 3)
    agent.save(tmp_path / "c.json")
    assert ConstantAgent.load(tmp_path / "c.json").predict(np.zeros((3, 5, 5)))[0].tolist() == [4, 4, 4]
    with pytest.raises(ValueError, match=r"action must be an integer in \[0, 5\), got 5"):
        ConstantAgent(3, action=5)
