"""A run killed with SIGKILL resumes from its last checkpoint with the same command, exactly."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch as th
import yaml

from sb3_mqlc.cli import build_parser, main
from sb3_mqlc.common.checkpoint import CHECKPOINT_DIR, list_checkpoints
from sb3_mqlc.experiments.algos import get_algo
from sb3_mqlc.experiments.runner import RESULT_FILE, RunSpec, run_one
from sb3_mqlc.mqlc import QCOMBO

ROOT = Path(__file__).resolve().parents[1]
TINY = {"controlled_vehicles": 2, "vehicles_count": 3, "duration": 6}
HYPERPARAMS = {
    "learning_starts": 10,
    "buffer_size": 500,
    "target_update_interval": 20,
    "policy_kwargs": {"features_extractor_kwargs": {"net_arch": [16, 16]}},
}


def train_args(out: Path, hyperparams: Path, joint_steps: int, algo: str = "qcombo") -> list[str]:
    return [
        "train",
        "--algo",
        algo,
        "--scenario",
        "sparse",
        "--config",
        json.dumps(TINY),
        "--hyperparams",
        str(hyperparams),
        "--timesteps",
        str(joint_steps),
        "--checkpoint-every",
        "40",
        "--seed",
        "3",
        "--out",
        str(out),
    ]


def kill_after_first_checkpoint(cmd: list[str], checkpoints: Path, timeout: float = 240.0) -> None:
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + timeout
    while not list_checkpoints(checkpoints):
        assert proc.poll() is None, f"the run ended before its first checkpoint: {proc.stderr.read().decode()}"
        assert time.time() < deadline, "no checkpoint appeared"
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL


DQN_HYPERPARAMS = {**HYPERPARAMS, "policy_kwargs": {"net_arch": [16, 16]}}
MQLC_HYPERPARAMS = {k: v for k, v in HYPERPARAMS.items() if k != "policy_kwargs"}  # the paper's GCN network


# ``mqlc`` observes intention (gcn_gru) as its row of every grid does: its histories must survive
# the restore (they were keyed by id(vehicle) and lost, so 56 of 56 tensors differed after a resume)
@pytest.mark.parametrize(
    ("algo", "hyperparams"),
    [
        ("qcombo", HYPERPARAMS),
        ("mqlc", MQLC_HYPERPARAMS),
        ("vdn", HYPERPARAMS),
        ("qmix", HYPERPARAMS),
        ("dqn", DQN_HYPERPARAMS),
    ],
)
def test_sigkilled_train_resumes_to_the_uninterrupted_parameters(tmp_path, algo, hyperparams):
    hyperparams_file = tmp_path / "hp.yaml"
    hyperparams_file.write_text(yaml.safe_dump(hyperparams))
    joint_steps = 320
    main(train_args(tmp_path / "straight", hyperparams_file, joint_steps, algo))
    killed = tmp_path / "killed"
    cmd = [sys.executable, "-m", "sb3_mqlc.cli", *train_args(killed, hyperparams_file, joint_steps, algo)]
    kill_after_first_checkpoint(cmd, killed / CHECKPOINT_DIR)
    assert not (killed / "model.zip").exists()
    saved = list_checkpoints(killed / CHECKPOINT_DIR)
    assert 1 <= len(saved) <= 2
    main(train_args(killed, hyperparams_file, joint_steps, algo))  # the same command again
    assert not (killed / CHECKPOINT_DIR).exists()  # removed once the model is saved
    model_class = get_algo(algo).model_class
    a = model_class.load(tmp_path / "straight" / "model.zip", device="cpu")
    b = model_class.load(killed / "model.zip", device="cpu")
    assert a.num_timesteps == b.num_timesteps
    assert a._episode_num == b._episode_num
    for key, value in a.policy.state_dict().items():
        assert th.equal(value, b.policy.state_dict()[key]), key


@pytest.mark.parametrize("algo", ["qcombo", "mqlc"])
def test_runner_resumes_a_killed_run_with_its_curve(tmp_path, algo):
    spec = RunSpec(
        algo=algo,
        seed=0,
        scenario="sparse",
        joint_steps=240,
        eval_episodes=1,
        eval_points=4,
        curve_episodes=1,
        config=TINY,
        hyperparams=MQLC_HYPERPARAMS if algo == "mqlc" else HYPERPARAMS,
    )
    straight = run_one(spec, tmp_path / "straight", checkpoint_every=40)
    script = (
        "import json, sys; from sb3_mqlc.experiments.runner import RunSpec, run_one; "
        "run_one(RunSpec(**json.loads(sys.argv[1])), sys.argv[2], checkpoint_every=40)"
    )
    killed = tmp_path / "killed"
    cmd = [sys.executable, "-c", script, json.dumps(spec.settings()), str(killed)]
    kill_after_first_checkpoint(cmd, spec.run_dir(killed) / CHECKPOINT_DIR)
    assert not (spec.run_dir(killed) / RESULT_FILE).exists()
    resumed = run_one(spec, killed, checkpoint_every=40)
    assert [p["joint_steps"] for p in resumed["curve"]] == [p["joint_steps"] for p in straight["curve"]]
    assert resumed["curve"] == straight["curve"]
    assert resumed["episodes"] == straight["episodes"]
    model_class = get_algo(algo).model_class
    a = model_class.load(spec.run_dir(tmp_path / "straight") / "model.zip", device="cpu")
    b = model_class.load(spec.run_dir(killed) / "model.zip", device="cpu")
    assert a._episode_num == b._episode_num
    for key, value in a.policy.state_dict().items():
        assert th.equal(value, b.policy.state_dict()[key]), key
    assert not (spec.run_dir(killed) / CHECKPOINT_DIR).exists()


@pytest.mark.parametrize(
    "command",
    [
        ["train", "--out", "x"],
        ["compare", "--out", "x"],
        ["ablate", "--out", "x"],
        ["sweep", "--param", "reg_coef", "--values", "0.1", "--out", "x"],
        ["predictors", "--out", "x"],
        ["tune"],
    ],
)
def test_every_training_command_takes_checkpoint_every(command, capsys):
    assert build_parser().parse_args([*command, "--checkpoint-every", "500"]).checkpoint_every == 500
    assert build_parser().parse_args(command).checkpoint_every is None
    with pytest.raises(SystemExit):
        build_parser().parse_args([*command, "--checkpoint-every", "0"])
    assert "--checkpoint-every: must be >= 1, got 0" in capsys.readouterr().err


def test_sigtermed_train_checkpoints_exits_143_and_resumes_exactly(tmp_path):
    # SIGTERM (a scheduler's preemption, `kill`, `timeout`) used to kill the run mid-step: the work
    # since the last periodic checkpoint was lost; now the run checkpoints at the next rollout start
    hyperparams_file = tmp_path / "hp.yaml"
    hyperparams_file.write_text(yaml.safe_dump(HYPERPARAMS))
    joint_steps = 1200
    args = train_args(tmp_path / "straight", hyperparams_file, joint_steps)
    args[args.index("--checkpoint-every") + 1] = "200"
    main(args)
    stopped = tmp_path / "stopped"
    args = train_args(stopped, hyperparams_file, joint_steps)
    args[args.index("--checkpoint-every") + 1] = "200"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "sb3_mqlc.cli", *args],
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    deadline = time.time() + 240
    while not list_checkpoints(stopped / CHECKPOINT_DIR):
        assert proc.poll() is None, f"the run ended before its first checkpoint: {proc.stderr.read().decode()}"
        assert time.time() < deadline, "no checkpoint appeared"
        time.sleep(0.02)
    first = list_checkpoints(stopped / CHECKPOINT_DIR)[-1]
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 143, proc.stderr.read().decode()
    proc.stderr.close()
    last = list_checkpoints(stopped / CHECKPOINT_DIR)[-1]
    assert not (stopped / "model.zip").exists() and int(last.name.split("_")[-1]) >= int(first.name.split("_")[-1])
    main(args)  # the same command resumes from the SIGTERM checkpoint
    a = QCOMBO.load(tmp_path / "straight" / "model.zip", device="cpu")
    b = QCOMBO.load(stopped / "model.zip", device="cpu")
    assert a.num_timesteps == b.num_timesteps == joint_steps and a._episode_num == b._episode_num
    for key, value in a.policy.state_dict().items():
        assert th.equal(value, b.policy.state_dict()[key]), key
