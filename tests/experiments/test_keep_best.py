"""``keep_best``: each run's best curve point, chosen on the curve seeds, evaluated on the final seeds."""

from __future__ import annotations

import copy
import csv
import json
import sys

import gymnasium as gym
import pytest
import torch as th

from sb3_mqlc.cli import build_parser
from sb3_mqlc.common.checkpoint import CHECKPOINT_DIR
from sb3_mqlc.envs import make_joint_vec_env
from sb3_mqlc.experiments.algos import ALGOS, get_algo
from sb3_mqlc.experiments.metrics import evaluate
from sb3_mqlc.experiments.protocol import eval_seeds
from sb3_mqlc.experiments.run import BestModel, _evaluate_best, _resume_best, _summary_point
from sb3_mqlc.experiments.runner import RESULT_FILE, Experiment, RunSpec, curve_seeds, run_one
from sb3_mqlc.mqlc import QCOMBO
from tests.helpers import TINY
from tests.test_resume import HYPERPARAMS, kill_after_first_checkpoint

SPEC = RunSpec(
    algo="qcombo",
    seed=0,
    scenario="sparse",
    joint_steps=240,
    eval_episodes=2,
    eval_points=4,
    curve_episodes=2,
    config=TINY,
    hyperparams=HYPERPARAMS,
)

KEY = "individual_q.q_net.1.weight"
"""A weight every gradient step changes."""


def first_best(curve: list[dict[str, float]]) -> dict[str, float]:
    """The trained curve point with the highest reward, the first one on a tie (what keep_best keeps)."""
    return max((p for p in curve if p["joint_steps"] > 0), key=lambda p: (p["reward"], -p["joint_steps"]))


def test_keep_best_keeps_the_best_curve_point_and_leaves_the_final_model_alone(tmp_path):
    plain = run_one(SPEC, tmp_path / "plain")
    kept = run_one(SPEC, tmp_path / "kept", keep_best=True)
    assert "best" not in plain
    assert kept["curve"] == plain["curve"] and kept["episodes"] == plain["episodes"]  # same training, same final
    best = kept["best"]
    assert kept["curve"][0]["joint_steps"] == 0 and best["joint_steps"] > 0  # the untrained model never competes
    chosen = first_best(kept["curve"])
    assert best["joint_steps"] == chosen["joint_steps"] and best["curve_reward"] == chosen["reward"]
    assert len(best["episodes"]) == SPEC.eval_episodes
    assert [e["seed"] for e in best["episodes"]] == eval_seeds(SPEC.eval_episodes)
    # best_model.zip is the model of that curve point: it repeats the point on the curve seeds and
    # its recorded final-seed episodes
    model = QCOMBO.load(SPEC.run_dir(tmp_path / "kept") / "best_model.zip", device="cpu")
    env = gym.make("MultiAgentHighway-v0", scenario=SPEC.scenario, config=SPEC.env_config())
    assert _summary_point(0, evaluate(model, env, curve_seeds(SPEC)))["reward"] == best["curve_reward"]
    assert [e.as_dict() for e in evaluate(model, env, eval_seeds(SPEC.eval_episodes))] == best["episodes"]


def test_an_earlier_best_point_is_restored_and_evaluated_on_the_final_seeds(tmp_path):
    """The branch where the final model loses: the kept parameters replace it before the evaluation."""
    spec = RunSpec(**{**SPEC.settings(), "joint_steps": 120})
    env = gym.make("MultiAgentHighway-v0", scenario=spec.scenario, config=spec.env_config())
    algo = get_algo("qcombo")
    model = algo.build(make_joint_vec_env(spec.scenario, seed=0, config=spec.env_config()), 0, dict(spec.hyperparams))
    untrained = copy.deepcopy(model.get_parameters())
    untrained_episodes = [e.as_dict() for e in evaluate(model, env, eval_seeds(spec.eval_episodes))]
    best = BestModel()
    best.offer(model, {"joint_steps": 0, "reward": 1e9})  # the untrained model's point is the best
    model.learn(algo.timesteps(spec.joint_steps, 2))
    assert not th.equal(model.get_parameters()["policy"][KEY], untrained["policy"][KEY])  # it learned
    final = evaluate(model, env, eval_seeds(spec.eval_episodes))
    entry = _evaluate_best(model, env, spec, best, {"joint_steps": 120, "reward": 0.0}, final, tmp_path, True)
    assert entry["joint_steps"] == 0 and entry["curve_reward"] == 1e9
    for key, value in untrained["policy"].items():  # every network's parameters are the kept ones
        assert th.equal(model.get_parameters()["policy"][key], value), key
    assert entry["episodes"] == untrained_episodes
    assert (tmp_path / "best_model.zip").exists()


def test_a_killed_keep_best_run_resumes_with_its_best_point(tmp_path):
    straight = run_one(SPEC, tmp_path / "straight", checkpoint_every=40, keep_best=True)
    script = (
        "import json, sys; from sb3_mqlc.experiments.runner import RunSpec, run_one; "
        "run_one(RunSpec(**json.loads(sys.argv[1])), sys.argv[2], checkpoint_every=40, keep_best=True)"
    )
    killed = tmp_path / "killed"
    cmd = [sys.executable, "-c", script, json.dumps(SPEC.settings()), str(killed)]
    kill_after_first_checkpoint(cmd, SPEC.run_dir(killed) / CHECKPOINT_DIR)
    resumed = run_one(SPEC, killed, checkpoint_every=40, keep_best=True)
    assert resumed["curve"] == straight["curve"] and resumed["episodes"] == straight["episodes"]
    assert resumed["best"] == straight["best"]


def test_a_checkpoint_without_the_best_point_is_not_resumed_with_keep_best(tmp_path):
    with pytest.raises(ValueError, match="written without keep_best"):
        _resume_best(BestModel(), {"curve": [], "next_eval": 0, "train_seconds": 1.0}, tmp_path)


def test_keep_best_table_files_and_constant_rows(tmp_path):
    runs = [
        RunSpec(**{**SPEC.settings(), "joint_steps": 40}),
        RunSpec(**{**SPEC.settings(), "algo": "const-slower", "hyperparams": {}}),
    ]
    exp = Experiment(runs, tmp_path, title="tiny", keep_best=True).run()
    assert not exp.failures
    table = (tmp_path / "table.md").read_text()
    assert "### tiny: best curve point" in table and table == exp.markdown()
    best_part = table.split("### tiny: best curve point")[1]
    assert "| QCOMBO |" in best_part and "| all SLOWER |" in best_part
    chosen = json.loads((runs[0].run_dir(tmp_path) / RESULT_FILE).read_text())["best"]["joint_steps"]
    assert f"QCOMBO {chosen}" in best_part
    constant = json.loads((runs[1].run_dir(tmp_path) / RESULT_FILE).read_text())
    assert constant["best"]["episodes"] == constant["episodes"]  # a constant policy's best is itself
    with open(tmp_path / "episodes_best.csv") as fh:
        assert len(list(csv.DictReader(fh))) == 2 * SPEC.eval_episodes
    assert (tmp_path / "stats_best.md").exists() and (tmp_path / "stats_best.json").exists()


def test_keep_best_refuses_what_it_cannot_honour(tmp_path):
    no_curve = RunSpec(**{**SPEC.settings(), "eval_points": 0})
    with pytest.raises(ValueError, match="needs eval_points >= 1, got 0"):
        run_one(no_curve, tmp_path, keep_best=True)
    old = RunSpec(**{**SPEC.settings(), "algo": "random", "hyperparams": {}})
    Experiment([old], tmp_path).run()  # finished without keep_best
    with pytest.raises(ValueError, match="finished without keep_best"):
        Experiment([old], tmp_path, keep_best=True).run()


def test_keep_best_option_of_the_experiment_commands():
    for command in (["compare"], ["ablate"], ["sweep", "--param", "reg_coef", "--values", "0.1"], ["predictors"]):
        assert build_parser().parse_args([*command, "--out", "x", "--keep-best"]).keep_best is True
        assert build_parser().parse_args([*command, "--out", "x"]).keep_best is False


@pytest.mark.parametrize("name", sorted(n for n in ALGOS if get_algo(n).trainable))
def test_every_trainable_row_restores_its_kept_parameters(name):
    """What keep_best does to every learned row: ``get_parameters`` kept, ``set_parameters`` exact."""
    algo = get_algo(name)
    config = algo.make_env_config(dict(TINY))
    model = algo.build(make_joint_vec_env("sparse", seed=0, config=config), 0, {})
    best = BestModel()
    best.offer(model, {"joint_steps": 0, "reward": 0.0})
    policy = {k: v.clone() for k, v in model.policy.state_dict().items()}
    with th.no_grad():
        for parameter in model.policy.parameters():
            parameter.add_(1.0)
    model.set_parameters(best.parameters, exact_match=True, device=model.device)
    for key, value in model.policy.state_dict().items():
        assert th.equal(value, policy[key]), key
