"""The local backend: a trained run gives the same result whichever process runs it.

The rerun's grids are run as several ``--workers 1`` commands on one ``--out`` (each command's
runs one after another in its own process) instead of the plan's one ``--workers 2`` command
(each run in a spawned worker); docs/results/rerun-grid3.md says both give the same files. That holds
only if a run depends on its seed alone, not on what the process ran before it.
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


def _children(pid: int) -> list[int]:
    """Live processes whose parent is ``pid`` (from /proc)."""
    from pathlib import Path

    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            found.append(int(stat.parent.name))
    return found


def _alive(pid: int) -> bool:
    from pathlib import Path

    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_workers_end_with_a_sigtermed_parent(tmp_path):
    # `kill <pid>` of a `compare --workers 2` used to leave both workers training, orphaned
    import json
    import os
    import signal
    import subprocess
    import sys
    import time

    cmd = [
        sys.executable, "-m", "sb3_mqlc.cli", "compare", "--algos", "qcombo", "--seeds", "2", "--workers", "2",
        "--scenario", "sparse", "--config", json.dumps(TINY), "--timesteps", "200000", "--eval-points", "0",
        "--eval-episodes", "1", "--out", str(tmp_path / "out"),
    ]  # fmt: skip
    parent = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env={**os.environ, "OMP_NUM_THREADS": "1"}
    )
    try:
        deadline = time.time() + 120
        workers: list[int] = []
        while len(workers) < 2 and time.time() < deadline:  # the pool's workers (the resource tracker aside)
            workers = [p for p in _children(parent.pid) if "spawn_main" in open(f"/proc/{p}/cmdline").read()]
            time.sleep(0.2)
        assert len(workers) == 2, "the two workers never started"
        time.sleep(3)  # both training
        parent.send_signal(signal.SIGTERM)
        parent.wait(timeout=30)
        deadline = time.time() + 10
        while any(_alive(p) for p in workers) and time.time() < deadline:
            time.sleep(0.2)
        survivors = [p for p in workers if _alive(p)]
        assert not survivors, f"workers {survivors} outlived their parent"
    finally:
        for p in _children(parent.pid) + ([parent.pid] if parent.poll() is None else []):
            os.kill(p, signal.SIGKILL)
