"""torch threads: one by default on import, the user's choice kept, ``--threads`` on every command."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
import torch as th

from sb3_mqlc.cli import _leaf_parsers, build_parser, main
from sb3_mqlc.common.threads import ENV_VARIABLE, set_threads
from tests.helpers import TINY_JSON


def threads_after_import(**env: str) -> str:
    clean = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", ENV_VARIABLE)}
    code = "import sb3_mqlc, torch; print(torch.get_num_threads())"
    done = subprocess.run([sys.executable, "-c", code], env={**clean, **env}, capture_output=True, text=True)
    return done.stdout.strip() or done.stderr.strip().splitlines()[-1]


def test_import_sets_one_thread_unless_the_user_chose():
    assert threads_after_import() == "1"
    assert threads_after_import(**{ENV_VARIABLE: "2"}) == "2"
    assert threads_after_import(OMP_NUM_THREADS="2") == "2"  # torch's own reading of it, left alone
    assert "SB3_MQLC_THREADS must be an integer >= 0" in threads_after_import(**{ENV_VARIABLE: "two"})


def test_every_command_takes_threads_and_the_runs_inherit_it(monkeypatch):
    parser = build_parser()
    assert all(any("--threads" in a.option_strings for a in leaf._actions) for leaf in _leaf_parsers(parser))
    monkeypatch.setenv(ENV_VARIABLE, "1")  # restored (to unset) after the test
    th.set_num_threads(1)
    main(
        [
            "evaluate",
            "--algo",
            "random",
            "--scenario",
            "sparse",
            "--config",
            TINY_JSON,
            "--eval-episodes",
            "1",
            "--threads",
            "2",
        ]
    )
    assert th.get_num_threads() == 2 and os.environ[ENV_VARIABLE] == "2"  # spawned workers read it


def test_set_threads_refuses_nonsense():
    with pytest.raises(ValueError, match="threads must be an integer >= 1"):
        set_threads(-1)
    with pytest.raises(ValueError, match="threads must be an integer >= 1"):
        set_threads(1.5)  # type: ignore[arg-type]
