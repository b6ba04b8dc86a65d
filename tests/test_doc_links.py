"""Every relative link of README.md, docs/ and studies/ points at a file that exists, and at a heading of it.

Anchors follow GitHub's rule for heading ids: lower case, punctuation but ``-`` and ``_`` dropped,
spaces to ``-``.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md")), *sorted((ROOT / "studies").rglob("*.md"))]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
FENCED = re.compile(r"```.*?```", re.DOTALL)
CODE = re.compile(r"```.*?```|`[^`\n]*`", re.DOTALL)


def anchors(page: Path) -> set[str]:
    out = set()
    for line in FENCED.sub("", page.read_text()).splitlines():
        if line.startswith("#"):
            text = line.lstrip("#").strip().lower().replace("`", "")
            out.add(re.sub(r"[^\w\- ]", "", text).replace(" ", "-"))
    return out


def links(page: Path) -> list[str]:
    text = CODE.sub("", page.read_text())
    return [t for t in LINK.findall(text) if not re.match(r"^[a-z]+:", t)]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_internal_links_resolve(page):
    broken = []
    for target in links(page):
        path, _, anchor = target.partition("#")
        resolved = (page.parent / path).resolve() if path else page
        if not resolved.exists():
            broken.append(f"{target}: no such file")
        elif anchor and resolved.suffix == ".md" and anchor not in anchors(resolved):
            broken.append(f"{target}: no heading #{anchor} in {resolved.relative_to(ROOT)}")
    assert not broken, broken


# Pages directly under docs/ and docs/results/ are read as pages, so each stays short; the generated files
# deeper in docs/results/<grid>/ (table.md, stats.md, ...) are not pages and are not counted.
MAX_LINES = 300
TOP_PAGES = sorted([*(ROOT / "docs").glob("*.md"), *(ROOT / "docs" / "results").glob("*.md")])
LONG_PAGES = {
    # page: why it may be longer (each is one reference page, not part of the results split of issue 25)
    "docs/experiments.md": "the reference of every experiment command and option, one section each",
    "docs/mqlc.md": "the algorithm's reference page (parameters checked against the signature by test_docs.py)",
}


def rel(page: Path) -> str:
    return str(page.relative_to(ROOT))


@pytest.mark.parametrize("page", TOP_PAGES, ids=rel)
def test_pages_are_short(page):
    if rel(page) in LONG_PAGES:
        pytest.skip(f"listed as long: {LONG_PAGES[rel(page)]}")
    n = len(page.read_text().splitlines())
    assert n < MAX_LINES, f"{rel(page)} has {n} lines: split it into pages of under {MAX_LINES}"


def test_long_pages_are_still_long():
    """An exception that no longer applies is removed, so the list cannot hide a page that grows again."""
    for name in LONG_PAGES:
        page = ROOT / name
        assert page.exists(), f"{name} is listed in LONG_PAGES but does not exist"
        assert len(page.read_text().splitlines()) >= MAX_LINES, f"{name} is under {MAX_LINES} lines now: unlist it"


def test_results_is_pages_not_one_page():
    """docs/results.md was split into docs/results/*.md (issue 25); it must not come back."""
    assert not (ROOT / "docs" / "results.md").exists()
    assert (ROOT / "docs" / "results" / "README.md").exists()


def test_every_page_is_reachable_from_the_docs_index():
    """docs/README.md says where a newcomer starts: every page of docs/ and docs/results/ is a link path from it."""
    start = ROOT / "docs" / "README.md"
    seen, todo = {start}, [start]
    while todo:
        page = todo.pop()
        for target in links(page):
            path = target.partition("#")[0]
            if not path.endswith(".md"):
                continue
            found = (page.parent / path).resolve()
            if found.exists() and found not in seen:
                seen.add(found)
                todo.append(found)
    unreachable = [rel(p) for p in TOP_PAGES if p.resolve() not in seen]
    assert not unreachable, f"not reachable by links from docs/README.md: {unreachable}"
