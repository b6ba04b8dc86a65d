"""The repository's layout: scripts/ is the product's tooling only, the one-off studies live in studies/.

A new one-off script goes into ``studies/<name>/`` (with a README saying what it measured, which
results page holds its figures and the commands that made them); what is product becomes an
``sb3-mqlc`` command (as ``report`` and ``curve-average`` did).
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = {"setup.sh", "test.sh", "start_postgres.sh", "start_slurm.sh"}


def test_scripts_holds_only_setup_test_and_the_servers():
    found = {p.name for p in (ROOT / "scripts").iterdir() if p.name != "__pycache__"}
    assert found == SCRIPTS, f"scripts/ holds {sorted(found - SCRIPTS)}: put one-off studies in studies/<name>/"


def test_every_study_has_a_readme_listed_in_studies_readme():
    index = (ROOT / "studies" / "README.md").read_text()
    studies = sorted(p for p in (ROOT / "studies").iterdir() if p.is_dir() and p.name != "__pycache__")
    assert studies, "studies/ has no study"
    for study in studies:
        assert (study / "README.md").is_file(), f"{study.relative_to(ROOT)} has no README.md"
        assert f"]({study.name}/README.md)" in index, f"studies/README.md does not list {study.name}/"
