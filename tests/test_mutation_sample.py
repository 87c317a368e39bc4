"""tools/mutation_sample.py: the seeded sample of docs/mutation.md and its score, on a planted ``mutants/`` tree
(the exit codes are mutmut's: 1 killed, 0 survived, 36 timeout, 33 no tests, None not run yet)."""

from __future__ import annotations

import importlib.util
import json
import random
from pathlib import Path

import pytest

TOOL = Path(__file__).resolve().parent.parent / "tools" / "mutation_sample.py"
_spec = importlib.util.spec_from_file_location("mutation_sample", TOOL)
assert _spec is not None and _spec.loader is not None
tool = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(tool)


def _plant(root: Path, modules: dict[str, dict[str, int | None]]) -> None:
    for module, codes in modules.items():
        meta = root / "mutants" / (module + ".meta")
        meta.parent.mkdir(parents=True, exist_ok=True)
        meta.write_text(json.dumps({"exit_code_by_key": codes}), encoding="utf-8")


def test_the_sample_is_seeded_per_glob_and_the_same_for_any_listing_order(tmp_path):
    a = {f"naodyn.sim.a.x_f__mutmut_{i}": 1 for i in range(30)}
    b = {f"naodyn.sim.b.x_g__mutmut_{i}": 1 for i in range(5)}
    c = {f"naodyn.gait.laws.x_h__mutmut_{i}": 1 for i in range(3)}
    _plant(tmp_path, {"naodyn/sim/a.py": a, "naodyn/sim/b.py": b, "naodyn/gait/laws.py": c})
    by_module = tool.mutants(tmp_path / "mutants")
    drawn = tool.sample(["naodyn/sim/*", "naodyn/gait/laws.py"], by_module)
    assert len(drawn["naodyn/sim/*"]) == tool.PER_GLOB and set(drawn["naodyn/sim/*"]) <= set(a) | set(b)
    assert sorted(drawn["naodyn/gait/laws.py"]) == sorted(c)  # fewer than 20: all of them
    # The oracle: the same draw written out by hand (module paths sorted, each module's names sorted, one generator).
    rng = random.Random(18)
    names = sorted(a) + sorted(b)
    assert drawn["naodyn/sim/*"] == rng.sample(names, 20)
    reversed_modules = dict(reversed(list(by_module.items())))
    assert tool.sample(["naodyn/sim/*", "naodyn/gait/laws.py"], reversed_modules) == drawn


def test_the_score_counts_only_kills_and_leaves_unrun_mutants_out():
    verdicts = ["killed", "survived", "timeout", "no tests", "not checked", "killed"]
    status = {"naodyn/io/motion.py": {f"naodyn.io.motion.x_f__mutmut_{i}": v for i, v in enumerate(verdicts)}}
    text = tool.table(status)
    row = next(line for line in text.splitlines() if line.startswith("| `naodyn/io/motion.py`"))
    assert row == "| `naodyn/io/motion.py` | 6 | 2 | 1 | 1 | 1 | 0 | 0 | 1 |"
    assert "2 of 5 run killed, 40.0 %" in text  # the timeout counts as run, not as killed


def test_the_verdicts_are_mutmuts_own_reading_of_its_exit_codes(tmp_path):
    pytest.importorskip("mutmut")  # the `mutation` extra (docs/mutation.md)
    codes = {"naodyn.io.motion.x_f__mutmut_1": 1, "naodyn.io.motion.x_f__mutmut_2": 0,
             "naodyn.io.motion.x_f__mutmut_3": 36, "naodyn.io.motion.x_f__mutmut_4": 33,
             "naodyn.io.motion.x_f__mutmut_5": None}  # fmt: skip
    _plant(tmp_path, {"naodyn/io/motion.py": codes})
    by_module = tool.mutants(tmp_path / "mutants")
    status = tool.verdicts(tool.sample(["naodyn/io/motion.py"], by_module), by_module)
    assert {name[-1]: verdict for name, verdict in status["naodyn/io/motion.py"].items()} == {
        "1": "killed", "2": "survived", "3": "timeout", "4": "no tests", "5": "not checked"}  # fmt: skip
