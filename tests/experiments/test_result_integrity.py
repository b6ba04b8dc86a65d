"""Results whose labels and seeds cannot be wrong: seed order, stale errors, misspelt row names."""

from __future__ import annotations

import pytest
import yaml

from sb3_mqlc.cli import main
from sb3_mqlc.experiments.report import row_stats
from sb3_mqlc.experiments.runner import ERROR_FILE, RESULT_FILE, RunSpec, run_one
from tests.helpers import TINY


def fake_result(reward: float) -> dict:
    return {"episodes": [{"reward": reward, "length": 10, "speed": 20.0, "crashed": False}], "train_seconds": 60.0}


def test_train_seeds_are_listed_in_the_order_of_per_seed():
    specs = [RunSpec(algo="dqn", seed=s) for s in (4, 0, 2)]  # finished in this order
    results = {spec: fake_result(10.0 * spec.seed) for spec in specs}
    entry = row_stats(results, ["DQN"], reference="MQLC")["DQN"]
    assert entry["train_seeds"] == [0, 2, 4]
    assert entry["reward"]["per_seed"] == [0.0, 20.0, 40.0]


def test_a_run_that_succeeds_after_a_failure_drops_the_stale_error(tmp_path):
    spec = RunSpec(algo="const-idle", seed=0, scenario="sparse", eval_episodes=1, eval_points=0, config=TINY)
    run_dir = spec.run_dir(tmp_path)
    run_dir.mkdir(parents=True)
    (run_dir / ERROR_FILE).write_text("Traceback ... (an earlier attempt)")
    run_one(spec, tmp_path)
    assert (run_dir / RESULT_FILE).exists() and not (run_dir / ERROR_FILE).exists()


def test_an_unknown_row_name_in_hyperparams_is_refused(tmp_path, capsys):
    hp = tmp_path / "hp.yml"
    hp.write_text(yaml.safe_dump({"qcmbo": {"learning_rate": 1e-3}}))
    with pytest.raises(SystemExit) as exit_info:
        main(["compare", "--algos", "qcombo", "--hyperparams", str(hp), "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "unknown algorithm name(s) ['qcmbo']" in err and "'qcombo'" in err


def test_a_run_seed_whose_envs_reach_the_evaluation_seeds_is_refused(tmp_path):
    from sb3_mqlc.experiments.protocol import check_run_seed

    assert check_run_seed(999) == 999
    with pytest.raises(ValueError, match=r"training seed must lie in \[0, 999\]"):
        run_one(RunSpec(algo="const-idle", seed=1000, scenario="sparse", eval_points=0, config=TINY), tmp_path)
    with pytest.raises(ValueError, match="with 1001 envs"):
        check_run_seed(0, n_envs=1001)


def test_one_seed_reports_no_interval_and_no_probability():
    from sb3_mqlc.experiments.report import markdown_table, stats_markdown

    results = {RunSpec(algo="mqlc", seed=0): fake_result(60.0)}
    results.update({RunSpec(algo="dqn", seed=s): fake_result(50.0 + s) for s in (0, 1)})
    row = {line.split(" | ")[0]: line for line in markdown_table(results, ["DQN", "MQLC"]).splitlines()}
    assert row["| DQN"].count("n/a (1 seed)") == 1  # P(MQLC >) rests on one MQLC run; DQN's IQM has 2
    assert row["| MQLC"].count("n/a (1 seed)") == 1  # its IQM
    assert "1.00" not in row["| DQN"].split(" | ")[5]
    stats = stats_markdown(row_stats(results, ["DQN", "MQLC"]))
    assert "n/a (1 seed)" in stats and "[" not in stats.split("| DQN | reward |")[1].split("\n")[0].split(" | ")[-1]
