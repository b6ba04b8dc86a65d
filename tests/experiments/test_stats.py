"""Statistics of a comparison: t-intervals, IQM, stratified bootstrap, probability of improvement."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sb3_mqlc.experiments.report import row_stats, stats_markdown, write_report
from sb3_mqlc.experiments.stats import (
    iqm,
    iqm_ci,
    mean_ci,
    probability_of_improvement,
    probability_of_improvement_ci,
    stratified_bootstrap_ci,
)


def test_t_interval_uses_the_exact_quantile():
    # df = 1: t_{0.975} = tan(pi * (0.975 - 1/2)) = 12.7062; values 0, 2: sd sqrt(2), n 2
    mean, half = mean_ci([0.0, 2.0])
    assert mean == 1.0 and half == pytest.approx(math.tan(math.pi * 0.475) * math.sqrt(2) / math.sqrt(2))
    # df = 4 (scipy) against the tabulated 2.776
    assert mean_ci([1, 2, 3, 4, 5])[1] == pytest.approx(2.776 * math.sqrt(2.5) / math.sqrt(5), rel=1e-3)
    assert math.isnan(mean_ci([3.0])[1])
    with pytest.raises(ValueError, match="empty"):
        mean_ci([])


def test_iqm_is_the_mean_of_the_middle_half():
    assert iqm([1, 2, 3, 4, 5, 6, 7, 8]) == pytest.approx(4.5)  # mean of 3, 4, 5, 6
    assert iqm([100, 1, 2, 3]) == pytest.approx(2.5)  # the outliers 1 and 100 are cut
    assert iqm([7.0]) == 7.0


def test_probability_of_improvement_counts_wins_and_half_ties():
    assert probability_of_improvement([3, 4], [1, 2]) == 1.0
    assert probability_of_improvement([1, 2], [3, 4]) == 0.0
    # pairs (x, y): (1,1) tie, (1,3) loss, (3,1) win, (3,3) tie -> (1 + 0.5 + 0.5) / 4
    assert probability_of_improvement([1, 3], [1, 3]) == pytest.approx(0.5)
    # 3 wins out of 4 pairs: x = [2, 5], y = [1, 3] -> (2>1, 2<3, 5>1, 5>3)
    assert probability_of_improvement([2, 5], [1, 3]) == pytest.approx(0.75)
    assert probability_of_improvement([4, 4], [4, 4]) == 0.5
    # averaged over scenarios: 1.0 on the first, 0.0 on the second
    assert probability_of_improvement([[3, 4], [0, 0.5]], [[1, 2], [1, 2]]) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="scenarios"):
        probability_of_improvement([[1, 2], [3, 4]], [1, 2])


def test_stratified_bootstrap_resamples_each_stratum_on_its_own():
    # two strata of constant scores: every resample gives the same statistic
    def mean_difference(a, b, axis=-1):
        return a.mean(axis=axis) - b.mean(axis=axis)

    def mean(a, axis=-1):
        return a.mean(axis=axis)

    low, high = stratified_bootstrap_ci(mean_difference, [[5, 5, 5], [2, 2, 2]])
    assert low == high == 3.0
    # strata resampled independently: [0, 10] against a constant 0 gives means 0, 5, 10 apart
    low, high = stratified_bootstrap_ci(mean_difference, [[0.0, 10.0], [0.0, 0.0]])
    assert (low, high) == (0.0, 10.0)
    # the CI of the mean lies within the data's range and contains the mean; one seed, one answer
    data = [1.0, 2.0, 4.0, 8.0, 16.0]
    first = stratified_bootstrap_ci(mean, [data], seed=3)
    assert first == stratified_bootstrap_ci(mean, [data], seed=3)
    assert 1.0 <= first[0] < np.mean(data) < first[1] <= 16.0
    assert all(math.isnan(v) for v in stratified_bootstrap_ci(mean, [[1.0]]))


def test_iqm_and_improvement_cis():
    value, low, high = iqm_ci([1, 2, 3, 4, 5])
    assert value == pytest.approx(3.0) and 1.0 <= low <= 3.0 <= high <= 5.0
    # X always ahead: P = 1 in every resample
    assert probability_of_improvement_ci([10, 11, 12], [1, 2, 3]) == (1.0, 1.0, 1.0)
    p, low, high = probability_of_improvement_ci([1, 5, 9], [2, 4, 6])
    assert p == pytest.approx(5 / 9) and 0.0 <= low <= p <= high <= 1.0


class _Spec:
    def __init__(self, row: str, seed: int) -> None:
        self.row, self.seed, self.algo, self.scenario = row, seed, row.lower(), "normal"
        self.joint_steps, self.eval_episodes, self.config = 10, 2, {}


def _result(rewards: list[float]) -> dict:
    episodes = [{"seed": i, "length": 5, "speed": 20.0, "reward": r, "crashed": False} for i, r in enumerate(rewards)]
    return {"episodes": episodes, "curve": [], "train_seconds": 6.0}


def test_report_writes_table_and_stats_with_hand_computed_values(tmp_path):
    # per-seed mean rewards: MQLC 3, 5, 7; DQN 1, 2, 3
    results = {
        _Spec("MQLC", 0): _result([2, 4]),
        _Spec("MQLC", 1): _result([5, 5]),
        _Spec("MQLC", 2): _result([7, 7]),
        _Spec("DQN", 0): _result([1, 1]),
        _Spec("DQN", 1): _result([2, 2]),
        _Spec("DQN", 2): _result([3, 3]),
    }
    stats = row_stats(results, ["DQN", "MQLC"])
    assert stats["MQLC"]["reward"]["per_seed"] == [3.0, 5.0, 7.0]
    assert stats["MQLC"]["reward"]["iqm"]["value"] == pytest.approx(5.0)
    # P(MQLC > DQN): (3>1, 3>2, 3=3 half, 5>*, 7>*) = 8.5 / 9
    assert stats["DQN"]["reward"]["p_mqlc_better"]["value"] == pytest.approx(8.5 / 9)
    assert "p_mqlc_better" not in stats["MQLC"]["reward"]
    table = write_report(results, ["DQN", "MQLC", "Random"], tmp_path, title="t")
    assert "| Reward IQM [95 % CI] | P(MQLC >) [95 % CI] |" in table
    dqn_line = next(line for line in table.splitlines() if line.startswith("| DQN |"))
    assert "2.00 ± 2.48" in dqn_line and "0.94 [" in dqn_line
    assert "| Random | not run |" in table
    assert all(line.count("|") == table.splitlines()[-1].count("|") for line in table.splitlines() if "| " in line[:2])
    saved = json.loads((tmp_path / "stats.json").read_text())
    assert saved["DQN"]["reward"]["mean"] == 2.0 and saved["MQLC"]["length"]["t_half_width"] == 0.0
    assert "| DQN | reward | 1.00, 2.00, 3.00 |" in (tmp_path / "stats.md").read_text()
    assert stats_markdown(saved).count("\n") == 1 + 1 + 2 * 3


def test_a_grid_of_variants_compares_against_its_mqlc_variant(tmp_path):
    """A grid whose rows all share a setting ("MQLC (authors' schedule)", ...) has no row named MQLC:
    P is computed for its one MQLC variant, under the same stats.json key; two variants mean none."""
    from sb3_mqlc.experiments.report import resolve_reference

    assert resolve_reference(["QCOMBO (x)", "MQLC (x)"]) == "MQLC (x)"
    assert resolve_reference(["MQLC", "MQLC (x)"]) == "MQLC"
    assert resolve_reference(["MQLC (x)", "MQLC (y)"]) == "MQLC"  # ambiguous: no column
    assert resolve_reference(["MQLCish", "DQN"]) == "MQLC"
    results = {_Spec("MQLC (x)", s): _result([r, r]) for s, r in enumerate((3, 5, 7))}
    results |= {_Spec("DQN (x)", s): _result([r, r]) for s, r in enumerate((1, 2, 3))}
    stats = row_stats(results, ["MQLC (x)", "DQN (x)"])
    assert stats["DQN (x)"]["reward"]["p_mqlc_better"]["value"] == pytest.approx(8.5 / 9)
    table = write_report(results, ["MQLC (x)", "DQN (x)"], tmp_path, title="t")
    assert "| P(MQLC (x) >) [95 % CI] |" in table
    assert "P(MQLC (x) >) [95 % CI] |" in (tmp_path / "stats.md").read_text()


def test_stats_command_reads_episodes_csv(tmp_path, capsys):
    from sb3_mqlc.cli import main

    lines = ["row,algo,scenario,train_seed,episode_seed,length,speed,reward,crashed"]
    for row, rewards in (("MQLC", (3, 5, 7)), ("DQN", (1, 2, 3))):
        for seed, reward in enumerate(rewards):
            lines += [f"{row},{row.lower()},normal,{seed},{1_000_000 + k},5,20.0,{reward},0" for k in range(2)]
    (tmp_path / "episodes.csv").write_text("\n".join(lines) + "\n")
    main(["stats", str(tmp_path)])
    saved = json.loads((tmp_path / "stats.json").read_text())
    assert saved["MQLC"]["reward"]["per_seed"] == [3.0, 5.0, 7.0] and saved["MQLC"]["seeds"] == 3
    assert saved["DQN"]["reward"]["p_mqlc_better"]["value"] == pytest.approx(8.5 / 9)
    assert "| DQN | reward | 1.00, 2.00, 3.00 |" in capsys.readouterr().out
