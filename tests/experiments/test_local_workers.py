"""The local backend: a trained run gives the same result whichever process runs it.

The rerun's grids are run as several ``--workers 1`` commands on one ``--out`` (each command's
runs one after another in its own process) instead of the plan's one ``--workers 2`` command
(each run in a spawned worker); docs/results.md says both give the same files. That holds only if
a run depends on its seed alone, not on what the process ran before it.
"""

from __future__ import annotations

from sb3_mqlc.experiments.runner import Experiment, RunSpec
from tests.helpers import SMALL_NETS, TINY
from tests.test_resume import HYPERPARAMS

MQLC_HYPERPARAMS = {
    **{k: v for k, v in HYPERPARAMS.items() if k != "policy_kwargs"},
    "policy_kwargs": {"features_extractor_kwargs": SMALL_NETS["MultiAgentHighway"]["features_extractor_kwargs"]},
}
COMMON = dict(scenario="sparse", joint_steps=120, eval_episodes=2, eval_points=2, curve_episodes=1, config=TINY)
SPECS = [
    RunSpec(algo="mqlc", seed=0, hyperparams=MQLC_HYPERPARAMS, **COMMON),
    RunSpec(algo="mqlc", seed=1, hyperparams=MQLC_HYPERPARAMS, **COMMON),
]


def test_a_run_is_the_same_after_other_runs_in_this_process_and_in_a_spawned_worker(tmp_path):
    # workers=1: the two runs one after another in this process (what each lane of a grid does);
    # workers=2: each run in a fresh spawned process (tests/test_resume.py covers QCOMBO across
    # processes)
    inline = Experiment(SPECS, tmp_path / "inline").run(workers=1)
    spawned = Experiment(SPECS, tmp_path / "spawned").run(workers=2)
    assert not inline.failures and not spawned.failures
    for spec in SPECS:
        assert inline.results[spec]["curve"] == spawned.results[spec]["curve"], spec.row
        assert inline.results[spec]["episodes"] == spawned.results[spec]["episodes"], spec.row
    # not a vacuous comparison: the two seeds end with different policies
    first, second = (inline.results[s]["episodes"] for s in SPECS)
    assert first != second
