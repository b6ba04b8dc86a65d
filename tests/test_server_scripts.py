"""The test servers' state is per checkout: two clones on one machine get two ports and two folders."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _settings(tmp_path: Path, clone: str, script: str) -> list[str]:
    (tmp_path / clone / "scripts").mkdir(parents=True, exist_ok=True)
    shutil.copy(ROOT / "scripts" / script, tmp_path / clone / "scripts" / script)
    command = ["bash", str(tmp_path / clone / "scripts" / script), "--settings"]
    return subprocess.run(command, capture_output=True, text=True, check=True).stdout.split()


@pytest.mark.parametrize("script", ["start_postgres.sh", "start_slurm.sh"])
def test_two_checkouts_get_their_own_port_and_folder(tmp_path, script):
    port_a, folder_a = _settings(tmp_path, "clone_a", script)
    assert _settings(tmp_path, "clone_a", script) == [port_a, folder_a]  # one checkout: always the same
    # K takes 500 values: two paths share one with probability 1/500, two other paths too 1/250 000
    others = [_settings(tmp_path, clone, script) for clone in ("clone_b", "clone_c")]
    assert any(port != port_a and folder != folder_a for port, folder in others), others
    assert all(1024 < int(port) < 65535 for port, _ in [[port_a, folder_a], *others])
