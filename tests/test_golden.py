"""Results do not drift: the default walk's summary, the whole-body preview walk's summary and the check's error
tables equal the reference files in ``tests/golden/`` to 1e-12.

The reference files were written by naodyn 0.1.0 before the package was reorganised into sub-packages; a change
that moves code must leave every number as it was. Wall times and file lists are not results and are left out.
When a change is meant to change a result, regenerate the files with ``python tests/golden/regenerate.py`` and say
why in the commit message.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest
from conftest import REPO

GOLDEN = REPO / "tests" / "golden"
sys.path.insert(0, str(GOLDEN))
from regenerate import CASES, produce  # noqa: E402

#: Two numbers are equal when they differ by at most this, relative to max(1, |reference|).
TOLERANCE = 1e-12


def differences(new: object, ref: object, where: str = "") -> list[str]:
    """Every place where ``new`` and ``ref`` differ: a key or length missing, another value, a number off."""
    if isinstance(ref, dict) and isinstance(new, dict):
        found = [f"{where}: keys {sorted(set(new) ^ set(ref))} differ"] if set(new) != set(ref) else []
        return found + [d for k in ref.keys() & new.keys() for d in differences(new[k], ref[k], f"{where}.{k}")]
    if isinstance(ref, list) and isinstance(new, list):
        if len(new) != len(ref):
            return [f"{where}: length {len(new)} != {len(ref)}"]
        return [d for i, (a, b) in enumerate(zip(new, ref)) for d in differences(a, b, f"{where}[{i}]")]
    numbers = (int, float)
    if isinstance(ref, numbers) and isinstance(new, numbers) and not isinstance(ref, bool):
        if math.isclose(new, ref, rel_tol=0.0, abs_tol=TOLERANCE * max(1.0, abs(ref))):
            return []
        return [f"{where}: {new!r} != {ref!r}"]
    return [] if new == ref else [f"{where}: {new!r} != {ref!r}"]


def test_differences_finds_a_changed_number():
    ref = {"a": [1.0, {"b": 2.0}], "c": "x"}
    assert differences(ref, ref) == []
    assert differences({"a": [1.0, {"b": 2.0 + 1e-9}], "c": "x"}, ref) == [".a[1].b: 2.000000001 != 2.0"]
    assert differences({"a": [1.0], "c": "x"}, ref) == [".a: length 1 != 2"]
    assert differences({"a": [1.0, {"b": 2.0}], "c": "y"}, ref) == [".c: 'y' != 'x'"]


@pytest.mark.parametrize("name", sorted(CASES))
def test_results_equal_the_reference(name: str, tmp_path: Path):
    reference = json.loads((GOLDEN / f"{name}.json").read_text(encoding="utf-8"))
    found = differences(produce(name, tmp_path), reference)
    assert not found, "\n".join(found[:20])
