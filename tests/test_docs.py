"""docs/ keeps its promises: every Pinocchio reproduction still reproduces, every anchor cited exists.

Each script under ``docs/pinocchio/`` (files starting with ``_`` are helpers) builds a tiny model in code, shows one
Pinocchio 4.1 behaviour naodyn works around and exits 0 while the behaviour is as docs/pinocchio.md describes. A
Pinocchio upgrade that fixes or changes one fails here: revisit the workaround the script names.
"""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
from conftest import REPO

DOCS = REPO / "docs"
SCRIPTS = sorted(p for p in (DOCS / "pinocchio").glob("*.py") if not p.name.startswith("_"))

#: Where the repository may cite a docs anchor: code, tests, notebooks, README, benchmarks, examples, URDFs, docs.
CITING = ("naodyn", "tests", "notebooks", "benchmarks", "examples", "urdf", "docs")


def anchors(page: str) -> set[str]:
    return set(re.findall(r'<a id="([^"]+)"></a>', (DOCS / page).read_text(encoding="utf-8")))


def test_there_are_reproductions():
    assert len(SCRIPTS) >= 8, SCRIPTS


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_pinocchio_behaviour_still_reproduces(script):
    run = subprocess.run(
        [sys.executable, str(script)], cwd=script.parent, capture_output=True, text=True, timeout=60, check=False
    )
    assert run.returncode == 0, f"{script.name} no longer reproduces:\n{run.stdout}\n{run.stderr}"


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_every_reproduction_is_documented(script):
    text = (DOCS / "pinocchio.md").read_text(encoding="utf-8")
    assert f"pinocchio/{script.name}" in text
    tag = re.search(r"P-\d+[a-z]?", script.read_text(encoding="utf-8")).group(0)
    assert tag in anchors("pinocchio.md")


def _cited_files():
    for top in CITING:
        base = REPO / top
        paths = [base] if base.is_file() else base.rglob("*")
        yield from (p for p in paths if p.suffix in {".py", ".md", ".ipynb", ".urdf", ".toml"} and p.is_file())
    yield REPO / "README.md"


def test_every_docs_link_resolves():
    pages = {p.name: anchors(p.name) for p in DOCS.glob("*.md")}
    broken = []
    for path in _cited_files():
        for page, anchor in re.findall(r"docs/([a-z]+\.md)#([A-Za-z0-9.-]+)", path.read_text(encoding="utf-8")):
            if anchor not in pages.get(page, set()):
                broken.append(f"{path.relative_to(REPO)}: docs/{page}#{anchor}")
    assert not broken, broken


def test_every_erratum_tag_has_an_entry():
    documented = anchors("errata.md")
    tags = set()
    for path in _cited_files():
        tags |= set(re.findall(r"\bE-\d+\b", path.read_text(encoding="utf-8")))
    assert tags, "no erratum tag found"
    assert tags <= documented, sorted(tags - documented)


def test_links_inside_docs_resolve():
    pages = {p.name: anchors(p.name) for p in DOCS.glob("*.md")}
    broken = []
    for page in pages:
        text = (DOCS / page).read_text(encoding="utf-8")
        for target, anchor in re.findall(r"\]\(([a-z]*\.md)?#([A-Za-z0-9.-]+)\)", text):
            if anchor not in pages.get(target or page, set()):
                broken.append(f"{page}: {target}#{anchor}")
        for link in re.findall(r"\]\(([^)#]+)\)", text):
            if not link.startswith("http") and not (DOCS / link).exists():
                broken.append(f"{page}: {link}")
    assert not broken, broken
