"""The layers contract of pyproject.toml ([tool.importlinter], the README's "What is here"): ``lint-imports`` keeps it
on this tree, and breaks it — naming the import — on a copy of the package with one planted upward import.

Each run analyses the tree it is pointed at, not the installed naodyn: the working directory holds that tree's
pyproject.toml and PYTHONPATH puts that tree's ``naodyn`` first (the copy's failure naming the planted line shows it).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def lint_imports(tree: Path) -> subprocess.CompletedProcess[str]:
    """``lint-imports`` (the test extra's, beside this Python) on the package under ``tree``."""
    exe = Path(sys.executable).with_name("lint-imports")
    command = (
        [str(exe)]
        if exe.is_file()
        else [sys.executable, "-c", "from importlinter.cli import lint_imports_command as c; c()"]
    )
    env = {**os.environ, "PYTHONPATH": str(tree)}
    return subprocess.run(
        [*command, "--no-cache"], cwd=tree, env=env, capture_output=True, text=True, timeout=300, check=False
    )


def test_the_tree_keeps_its_layers():
    run = lint_imports(ROOT)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "1 kept, 0 broken" in run.stdout, run.stdout
    analysed = sum(1 for _ in (ROOT / "naodyn").rglob("*.py"))
    assert f"Analyzed {analysed} files" in run.stdout, run.stdout  # this tree's package, every module of it


#: Upward imports to plant (module file, line appended, the import lint-imports must name): a lower layer importing a
#: higher one at the top, one inside a function (a local import dodges no contract), and a sibling importing its
#: sibling (io and viz are independent).
PLANTED = [
    ("models/params.py", "import naodyn.cli\n", "naodyn.models.params -> naodyn.cli"),
    ("gait/laws.py", "\n\ndef _planted():\n    from naodyn.sim import chain\n", "naodyn.gait.laws -> naodyn.sim.chain"),
    ("io/tables.py", "from naodyn.viz import plots\n", "naodyn.io.tables -> naodyn.viz.plots"),
    ("errors.py", "import naodyn.validation\n", "naodyn.errors -> naodyn.validation"),
]


@pytest.fixture(scope="module")
def copy(tmp_path_factory) -> Path:
    """A copy of the package and of pyproject.toml, to plant imports into."""
    tree = tmp_path_factory.mktemp("tree")
    shutil.copytree(ROOT / "naodyn", tree / "naodyn", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tree / "pyproject.toml")
    return tree


@pytest.mark.parametrize(("module", "line", "named"), PLANTED, ids=[p[2] for p in PLANTED])
def test_an_upward_import_breaks_the_contract(copy, module, line, named):
    path = copy / "naodyn" / module
    text = path.read_text(encoding="utf-8")
    path.write_text(text + line, encoding="utf-8")
    try:
        run = lint_imports(copy)
    finally:
        path.write_text(text, encoding="utf-8")
    assert run.returncode == 1, run.stdout + run.stderr
    assert "0 kept, 1 broken" in run.stdout and named in run.stdout, run.stdout


def test_the_copy_keeps_its_layers_without_the_plant(copy):
    """The other direction: the same copy, nothing planted, passes — the failures above are the planted lines'."""
    run = lint_imports(copy)
    assert run.returncode == 0, run.stdout + run.stderr
