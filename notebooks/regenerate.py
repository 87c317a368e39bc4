"""Execute the notebooks in place, so that the committed outputs are the evidence a reader sees without running them.

    python notebooks/regenerate.py                # every notebook in notebooks/
    python notebooks/regenerate.py 04_balance     # only the notebooks whose name starts with one of the arguments

Each notebook runs top to bottom with nbclient (kernel python3, working directory notebooks/); a failing cell
stops it with the cell's source and error and leaves the file untouched. The notebooks fix their seeds and print no
wall times, and this script strips what changes from one run to the next (execution timestamps, the kernel's Python
version), so a rerun on the same environment rewrites the same files and a changed result shows as a small diff.
``tests/test_notebooks.py`` executes the notebooks with the same function and checks the committed outputs.
"""

from __future__ import annotations

import argparse
import hashlib
import re
import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

HERE = Path(__file__).resolve().parent
NOTEBOOKS = sorted(HERE.glob("*.ipynb"))
KERNEL = "python3"
TIMEOUT = 600  # seconds per cell
#: The notebook metadata kept: the kernel (to run it) and the language (to highlight it); nothing machine-specific.
KERNELSPEC = {"display_name": "Python 3", "language": "python", "name": KERNEL}


class NotebookFailed(Exception):
    """A cell of the notebook raised; the message names the notebook, the cell's source and the error."""


def source_hash(nb: nbformat.NotebookNode) -> str:
    """SHA-256 of the code cells' sources: the committed outputs belong to exactly this code."""
    sources = "\n\0".join(cell.source for cell in nb.cells if cell.cell_type == "code")
    return hashlib.sha256(sources.encode()).hexdigest()


def execute(nb: nbformat.NotebookNode, cwd: Path, name: str = "notebook") -> nbformat.NotebookNode:
    """Execute ``nb`` in place (kernel python3, working directory ``cwd``) and return it.

    Raises ``NotebookFailed`` with the failing cell's source and a short error (:func:`failure_message`) when a
    cell raises.
    """
    client = NotebookClient(
        nb,
        timeout=TIMEOUT,
        kernel_name=KERNEL,
        record_timing=False,  # no execution timestamps in the cells' metadata
        resources={"metadata": {"path": str(cwd)}},
    )
    try:
        client.execute()
    except CellExecutionError as error:
        raise NotebookFailed(failure_message(nb, name, error)) from None
    return nb


def failure_message(nb: nbformat.NotebookNode, name: str, error: CellExecutionError) -> str:
    """The report of a failing cell: where (cell N, 1-based over all cells as ruff counts them), its source
    indented, the exception, and the lines IPython's traceback marks with an arrow (the failing line of the cell,
    then the calls below it)."""
    for i, cell in enumerate(nb.cells):
        outputs = [o for o in cell.get("outputs", []) if o.output_type == "error"] if cell.cell_type == "code" else []
        if outputs:
            text = re.sub(r"\x1b\[[0-9;]*m", "", "\n".join(outputs[0].get("traceback", [])))
            marked = [line.strip() for line in text.splitlines() if line.lstrip().startswith("---->")]
            return f"{name} failed in cell {i + 1}:\n{_indent(cell.source)}\n{error.ename}: {error.evalue}" + "".join(
                f"\n  at {line}" for line in marked[-4:]
            )
    return f"{name} failed: {error.ename}: {error.evalue}"


def clean(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """Strip what varies between runs: execution metadata, the kernel's language version; record the source hash."""
    for cell in nb.cells:
        cell.metadata.pop("execution", None)
        cell.metadata.pop("ExecuteTime", None)
        if cell.cell_type == "code":
            for output in cell.outputs:
                output.get("metadata", {}).pop("execution", None)
    nb.metadata = nbformat.from_dict(
        {
            "kernelspec": KERNELSPEC,
            "language_info": {"name": "python"},
            "naodyn": {"source_sha256": source_hash(nb)},
        }
    )
    return nb


def regenerate(path: Path) -> float:
    """Execute the notebook at ``path`` and write it back with its outputs; return the wall time in seconds."""
    nb = nbformat.read(path, as_version=4)
    start = time.perf_counter()
    execute(nb, path.parent, path.name)
    seconds = time.perf_counter() - start
    nbformat.validate(clean(nb))
    nbformat.write(nb, path)
    return seconds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="notebook name prefixes (default: every notebook)")
    args = parser.parse_args(argv)
    paths = [p for p in NOTEBOOKS if not args.names or any(p.name.startswith(n) for n in args.names)]
    if not paths:
        parser.error(f"no notebook in {HERE} starts with {' or '.join(args.names)}")
    for path in paths:
        try:
            seconds = regenerate(path)
        except NotebookFailed as error:
            print(error, file=sys.stderr)
            return 1
        print(f"{path.name}: executed in {seconds:.0f} s, {path.stat().st_size / 1024:.0f} KiB")
    return 0


def _indent(text: str) -> str:
    return "\n".join("    " + line for line in text.splitlines())


if __name__ == "__main__":
    sys.exit(main())
