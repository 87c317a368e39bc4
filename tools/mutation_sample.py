"""The seeded mutation sample of docs/mutation.md, and its score: ``python tools/mutation_sample.py names`` prints
the sample's mutant names (20 per ``only_mutate`` glob of pyproject.toml's ``[tool.mutmut]``, drawn with
``random.Random(18)``) for ``mutmut run --max-children 2 $(…)``; ``python tools/mutation_sample.py score`` prints the
verdict table of that same sample (Markdown) and every mutant of it not killed, from what mutmut wrote in
``mutants/`` (its ``*.py.meta`` files: one exit code per mutant, read with mutmut's own ``status_by_exit_code``).

The sample is a function of the mutant names only: the same tree gives the same sample on any machine. The score
is the share of the mutants run (killed, survived, timeout, no tests, suspicious, segfault) that are killed; a
timeout is reported apart and not counted as killed.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import random
import tomllib
from collections import Counter
from pathlib import Path

#: Mutants drawn per ``only_mutate`` glob, and the seed (issue 18).
PER_GLOB = 20
SEED = 18
#: The verdict columns of the table, in order; "not checked" is a mutant of the sample mutmut has not run yet.
COLUMNS = ("killed", "timeout", "survived", "no tests", "suspicious", "segfault", "not checked")


def mutants(mutants_dir: Path) -> dict[str, dict[str, int | None]]:
    """Each mutated module's mutants and their exit codes, keyed by the module's path (``naodyn/sim/run.py``)."""
    out = {}
    for meta in sorted(mutants_dir.glob("naodyn/**/*.py.meta")):
        module = meta.relative_to(mutants_dir).as_posix().removesuffix(".meta")
        codes = json.loads(meta.read_text(encoding="utf-8"))["exit_code_by_key"]
        out[module] = {str(k): v for k, v in codes.items()}
    return out


def sample(globs: list[str], by_module: dict[str, dict[str, int | None]]) -> dict[str, list[str]]:
    """The seeded sample, glob by glob (one generator for all globs, in their pyproject order)."""
    rng = random.Random(SEED)
    out = {}
    for pattern in globs:
        modules = [module for module in sorted(by_module) if fnmatch.fnmatch(module, pattern)]
        names = [name for module in modules for name in sorted(by_module[module])]
        out[pattern] = rng.sample(names, min(PER_GLOB, len(names)))
    return out


def verdicts(drawn: dict[str, list[str]], by_module: dict[str, dict[str, int | None]]) -> dict[str, dict[str, str]]:
    """Each sampled mutant's mutmut status, glob by glob."""
    from mutmut.stats import status_by_exit_code

    codes = {name: code for module in by_module.values() for name, code in module.items()}
    return {pattern: {name: status_by_exit_code[codes[name]] for name in names} for pattern, names in drawn.items()}


def table(status: dict[str, dict[str, str]]) -> str:
    """The Markdown table of docs/mutation.md and the score line."""
    rows = ["| glob | sampled | " + " | ".join(COLUMNS) + " |", "|---" * (len(COLUMNS) + 2) + "|"]
    total: Counter[str] = Counter()
    for pattern, by_name in status.items():
        count = Counter(by_name.values())
        total.update(count)
        rows.append(f"| `{pattern}` | {len(by_name)} | " + " | ".join(str(count[c]) for c in COLUMNS) + " |")
    rows.append(f"| **all** | **{sum(total.values())}** | " + " | ".join(f"**{total[c]}**" for c in COLUMNS) + " |")
    run = sum(total.values()) - total["not checked"]
    share = 100.0 * total["killed"] / run if run else 0.0
    rows.append(f"\nScore: **{total['killed']} of {run} run killed, {share:.1f} %** ({total['timeout']} timeouts).")
    return "\n".join(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("what", choices=("names", "score"))
    parser.add_argument("--root", type=Path, default=Path.cwd(), help="the clone (pyproject.toml, mutants/)")
    args = parser.parse_args()
    with (args.root / "pyproject.toml").open("rb") as f:
        globs = tomllib.load(f)["tool"]["mutmut"]["only_mutate"]
    by_module = mutants(args.root / "mutants")
    if not by_module:
        parser.error(f"no mutants under {args.root / 'mutants'}: run `mutmut run` once first (docs/mutation.md)")
    drawn = sample(globs, by_module)
    if args.what == "names":
        print(*(name for names in drawn.values() for name in names))
        return
    status = verdicts(drawn, by_module)
    print(table(status))
    for by_name in status.values():
        for name, verdict in by_name.items():
            if verdict != "killed":
                print(f"- `{name}`: {verdict}")


if __name__ == "__main__":
    main()
