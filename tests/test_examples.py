"""Every script of examples/ runs as a new user runs it (``python examples/x.py``), on a budget made
tiny by the same switch as the docs' snippets (:mod:`tests.test_readme_snippets`), in a scratch folder."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import pytest

from tests.test_readme_snippets import cap_learn

EXAMPLES = sorted((Path(__file__).resolve().parent.parent / "examples").glob("*.py"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 2


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_an_example_runs_with_its_defaults(script, tmp_path, monkeypatch, capsys):
    cap_learn(monkeypatch)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", [str(script)])
    runpy.run_path(str(script), run_name="__main__")
    assert capsys.readouterr().out.strip(), f"{script.name} printed nothing"
