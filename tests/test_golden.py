"""Results do not drift: the default walk's summary, the whole-body preview walk's summary and the check's error
tables equal the reference files in ``tests/golden/``, each to what rounding moves it by on another CPU or build.

The reference files were written by naodyn 0.1.0 before the package was reorganised into sub-packages; a change
that moves code must leave every number as it was. Wall times and file lists are not results and are left out.
When a change is meant to change a result, regenerate the files with ``python tests/golden/regenerate.py`` and say
why in the commit message.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from conftest import REPO

GOLDEN = REPO / "tests" / "golden"
sys.path.insert(0, str(GOLDEN))
from regenerate import CASES, deviations, produce  # noqa: E402

#: The largest deviation |x - x_ref| / max(1, |x_ref|) a number of each case may show (per case: every number of a
#: run shares the run's amplification of rounding errors). ``python tests/golden/spread.py`` measures it: each case
#: rerun with a 1e-15 rad offset of the initial posture (4 seeds; walks only), with NumPy's SIMD kernels off
#: (NPY_DISABLE_CPU_FEATURES: X86_V3 here) and on 1 and 2 OpenMP/OpenBLAS threads (2-core AMD EPYC, Debian, the versions
#: of constraints.txt but MuJoCo, which these cases do not use). The tolerance is ten times the largest deviation
#: measured: the offset stands in for rounding differences that another CPU makes at every step, not only the
#: first, and 4 seeds sample the spread's tail only thinly. The fresh machine of issue 18 (another CPU, the newest
#: releases) moved the whole-body walk by 2.2e-12 (zmp_min_margin_mm), inside the 3.3e-12 measured here.
TOLERANCE = {
    # measured 3.3e-12 (balance.zmp_min_margin_mm, seed 4; the peak motor torques 1.5e-12); unperturbed, every SIMD
    # and thread path gives 2.2e-12, the fresh machine's value to the last bit
    "walk_table6.1_nao-h25_preview": 3.3e-11,
    # measured 1.25e-13 (joints[2].peak_abs_tau_Nm, seed 3); the other SIMD and thread paths 9.2e-14
    "walk_table6.1_thesis-legs_pid": 1.3e-12,
    # measured 1.3e-14 (walk.C.relative[0], left support; no offset: the check has no initial state). Its error
    # tables are rounding noise, at most 8.1e-14 (that entry), which another CPU may make anything from 0 to about
    # twice that; the errata's effects are differences of two smooth models. 1e-12 is ten times the noise's own size
    # and 75 times the spread measured
    "check_thesis-legs": 1e-12,
}


def differences(new: object, ref: object, tolerance: float) -> list[str]:
    """Every place where ``new`` and ``ref`` differ by more than ``tolerance`` (see :data:`TOLERANCE`)."""
    return [how for _, gap, how in deviations(new, ref) if gap > tolerance]


def test_differences_finds_a_changed_number():
    ref = {"a": [1.0, {"b": 2.0}], "c": "x", "d": 0.5}
    assert differences(ref, ref, 0.0) == []
    assert differences({"a": [1.0, {"b": 2.0 + 1e-9}], "c": "x", "d": 0.5}, ref, 1e-10) == [
        ".a[1].b: 2.000000001 != 2.0"
    ]
    assert differences({"a": [1.0, {"b": 2.0 + 1e-9}], "c": "x", "d": 0.5}, ref, 1e-9) == []  # 5e-10 relative
    assert differences({**ref, "d": 0.5 + 2e-10}, ref, 1e-10) == [".d: 0.5000000002 != 0.5"]  # absolute below 1
    assert differences({**ref, "d": float("nan")}, ref, 1e-10) == [".d: nan != 0.5"]
    assert differences({"a": [1.0], "c": "x", "d": 0.5}, ref, 1.0) == [".a: length 1 != 2"]
    assert differences({**ref, "c": "y"}, ref, 1.0) == [".c: 'y' != 'x'"]
    assert differences({**ref, "e": 1}, ref, 1.0) == [": keys ['e'] differ"]
    assert differences({**ref, "d": True}, ref, 1.0) == [".d: True != 0.5"]


@pytest.mark.parametrize("name", sorted(CASES))
def test_results_equal_the_reference(name: str, tmp_path: Path):
    reference = json.loads((GOLDEN / f"{name}.json").read_text(encoding="utf-8"))
    found = differences(produce(name, tmp_path), reference, TOLERANCE[name])
    assert not found, "\n".join(found[:20])
