"""``sb3-mqlc paper-eval``: the paper's protocol (first-AV termination, best 90 of 100) on saved models."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

from sb3_mqlc.cli import main
from sb3_mqlc.experiments.metrics import evaluate
from sb3_mqlc.experiments.paper_protocol import (
    PAPER_TABLE5,
    PROTOCOL_FILE,
    best_mean,
    evaluate_experiment,
    paper_row,
)
from sb3_mqlc.experiments.protocol import eval_seeds
from sb3_mqlc.experiments.runner import Experiment, comparison, load_experiment
from sb3_mqlc.mqlc import QCOMBO
from tests.helpers import TINY
from tests.test_resume import HYPERPARAMS


def test_best_mean_keeps_the_highest_rewards_by_hand():
    assert best_mean([1.0, 5.0, 3.0, 4.0], [1.0, 5.0, 3.0, 4.0], 2) == 4.5
    # lengths averaged over the episodes the reward keeps; a tie at the cut goes to the earlier episode
    assert best_mean([10, 20, 30, 40], [2.0, 1.0, 2.0, 0.0], 2) == 20.0
    assert best_mean([7.0, 9.0], [0.0, 1.0], 2) == 8.0
    with pytest.raises(ValueError, match="keep"):
        best_mean([1.0, 2.0], [1.0, 2.0], 3)


def test_paper_row_names_the_papers_row():
    assert paper_row("MQLC (authors' schedule)") == "MQLC"
    assert PAPER_TABLE5["normal"][paper_row("MQLC")] == (34.89, 24.94, 71.52)


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    runs = comparison(
        ["qcombo", "const-idle"],
        [0, 1],
        scenario="sparse",
        joint_steps=120,
        eval_episodes=2,
        eval_points=2,
        curve_episodes=1,
        config=TINY,
        hyperparams=[HYPERPARAMS, {}],
    )
    Experiment(runs, out, keep_best=True).run()
    return out


def test_paper_eval_replays_the_saved_models_with_first_av_termination(experiment):
    text = evaluate_experiment(experiment, episodes=5, keep=3, progress=False)
    results = load_experiment(experiment)
    spec = next(s for s in results if s.algo == "qcombo" and s.seed == 1)
    saved = json.loads((spec.run_dir(experiment) / PROTOCOL_FILE).read_text())
    assert set(saved) == {"settings", "final", "best"}
    assert saved["settings"]["termination"] == "first" and saved["settings"]["keep"] == 3
    # the same episodes as the model itself played on the evaluation seeds, only the first AV's crash ending one
    env = gym.make("MultiAgentHighway-v0", scenario="sparse", config={**spec.env_config(), "termination": "first"})
    model = QCOMBO.load(spec.run_dir(experiment) / "model.zip", device="cpu")
    rewards = [e.reward for e in evaluate(model, env, eval_seeds(5))]
    assert [e["reward"] for e in saved["final"]["per_episode"]] == rewards
    assert saved["final"]["reward_all"] == pytest.approx(np.mean(rewards))
    assert saved["final"]["reward_best"] == pytest.approx(np.mean(sorted(rewards)[-3:]))
    assert saved["final"]["reward_best"] >= saved["final"]["reward_all"]
    # the table: every row, the paper's number for QCOMBO on sparse, and both models' columns
    assert "| QCOMBO | 34.11 |" in text and "| all IDLE | — |" in text
    assert "best point, first-AV: best 3" in text
    assert (experiment / "paper_protocol.md").read_text() == text


def test_paper_eval_reuses_its_results_and_refuses_bad_input(experiment, capsys):
    evaluate_experiment(experiment, episodes=5, keep=3, progress=False)
    paths = sorted(experiment.glob(f"runs/*/seed*/{PROTOCOL_FILE}"))
    before = [p.stat().st_mtime_ns for p in paths]
    main(["paper-eval", str(experiment), "--eval-episodes", "5", "--keep", "3"])
    assert [p.stat().st_mtime_ns for p in paths] == before  # nothing replayed
    with pytest.raises(SystemExit) as exit_info:
        main(["paper-eval", str(experiment), "--eval-episodes", "5", "--keep", "6"])
    assert exit_info.value.code == 2 and "--keep must lie in [1, --eval-episodes]" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        main(["paper-eval", str(experiment / "nope")])
    assert exit_info.value.code == 2 and "no such folder" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["paper-eval", str(experiment), "--rows", "MQLC"])
    assert "no finished runs of ['MQLC']" in capsys.readouterr().err
