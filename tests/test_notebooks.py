"""The notebooks under notebooks/ are committed evidence: complete, and still true.

* Complete: every code cell of each committed notebook was executed, in order, without an error output, by the code
  it holds now (``python notebooks/regenerate.py`` records a hash of the code cells' sources).
* Still true: each notebook executes headless top to bottom (nbclient, kernel python3, cwd notebooks/, the function
  ``regenerate.execute`` that writes the committed outputs) and its last cell asserts the figures it states (and the
  README states), so a changed result fails here, with the failing cell's source and error.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

NOTEBOOK_DIR = Path(__file__).resolve().parent.parent / "notebooks"
PROOF_HEADING = "## What this notebook proves"
PROOF_OUTPUT = "all figures of this notebook hold"


def _regenerate_module():
    spec = importlib.util.spec_from_file_location("notebooks_regenerate", NOTEBOOK_DIR / "regenerate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


regenerate = _regenerate_module()
NOTEBOOKS = regenerate.NOTEBOOKS
IDS = [p.name for p in NOTEBOOKS]


def run(nb: nbformat.NotebookNode, cwd: Path, name: str) -> nbformat.NotebookNode:
    """Execute ``nb`` as regenerate.py does; a failing cell fails the calling test with its source and error."""
    try:
        return regenerate.execute(nb, cwd, name)
    except regenerate.NotebookFailed as error:
        pytest.fail(str(error), pytrace=False)


def stdout(cell: nbformat.NotebookNode) -> str:
    return "".join(o.text for o in cell.get("outputs", []) if o.output_type == "stream" and o.name == "stdout")


def proof_cell(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """The code cell that follows the "What this notebook proves" heading (the last two cells of the notebook)."""
    heading, proof = nb.cells[-2], nb.cells[-1]
    assert heading.cell_type == "markdown" and heading.source.startswith(PROOF_HEADING), heading.source[:80]
    assert proof.cell_type == "code" and proof.source.count("assert ") >= 3, proof.source[:200]
    return proof


def test_there_are_the_five_notebooks():
    assert IDS == [
        "01_kinematics_and_gait.ipynb",
        "02_dynamics_crosscheck.ipynb",
        "03_walk_tracking.ipynb",
        "04_balance.ipynb",
        "05_two_engines.ipynb",
    ]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_committed_notebook_holds_its_outputs(path: Path):
    """Every code cell executed in order (1, 2, 3, ...), no error output, outputs made by the current sources, no
    volatile metadata, the proof cell's output present, and the file small enough to keep in git."""
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert [c.execution_count for c in code] == list(range(1, len(code) + 1)), "not executed top to bottom once"
    errors = [
        f"cell {i + 1}: {o.ename}: {o.evalue}"
        for i, c in enumerate(nb.cells)
        if c.cell_type == "code"
        for o in c.outputs
        if o.output_type == "error"
    ]
    assert not errors, errors
    assert nb.metadata.get("naodyn", {}).get("source_sha256") == regenerate.source_hash(nb), (
        f"{path.name}: code changed since its outputs were made; run python notebooks/regenerate.py"
    )
    assert all("execution" not in c.metadata for c in nb.cells), "execution timestamps left in"
    assert PROOF_OUTPUT in stdout(proof_cell(nb))
    assert path.stat().st_size < 1_000_000, f"{path.name}: {path.stat().st_size} bytes"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_proof_cell_asserts_no_figure_by_rounding(path: Path):
    """A figure is asserted within a tolerance derived in the cell (its printed digit's half plus what rounding and
    the supported versions move it by), not as ``round(value, n) == figure``: a value near a rounding edge would
    flip with the last bit of a result on another CPU or version."""
    source = proof_cell(nbformat.read(path, as_version=4)).source
    assert "round(" not in source, f"{path.name}: the proof cell rounds a value to compare it"
    assert "SPREAD" in source, f"{path.name}: the proof cell states no spread"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_notebook_executes_and_its_figures_hold(path: Path):
    nb = run(nbformat.read(path, as_version=4), path.parent, path.name)
    assert PROOF_OUTPUT in stdout(proof_cell(nb))


def test_a_failing_cell_fails_the_check(tmp_path: Path):
    nb = new_notebook(
        cells=[
            new_markdown_cell("# a notebook whose second code cell fails"),
            new_code_cell("x = 1"),
            new_code_cell("y = x + 1\nassert y == 3, f'y = {y}'"),
            new_code_cell("print('never reached')"),
        ]
    )
    with pytest.raises(pytest.fail.Exception) as failure:
        run(nb, tmp_path, "failing.ipynb")
    message = str(failure.value)
    assert message.startswith("failing.ipynb failed in cell 3:\n    y = x + 1\n    assert y == 3"), message
    assert "AssertionError: y = 2" in message, message
    assert nb.cells[3].get("outputs") == [] and nb.cells[3].get("execution_count") is None  # it stopped there
