"""A sweep's walk options and varied gains reach every walk of its batch: each row of ``naodyn.sweep`` is the walk
that ``naodyn.sim.simulate`` gives alone with the same options, its errors recomputed here with NumPy.

Table 6.1's walk, one step at 5 ms, with the motors saturated at their limits (``walk.saturate``): the thesis PID
asks more than the limits there, so a saturated walk tracks far worse than the unsaturated one (radians against
millirad) — a sweep that dropped the option would give the unsaturated rows. The damping and integral factors
(``gains.kv``, ``gains.ki``) vary on a grid, each changing the walk.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import naodyn
from naodyn import sim
from naodyn.sim.settings import WalkSettings, references

SPEC = {
    "walk": {
        "gait": "table6.1",
        "model": "thesis-legs",
        "controller": "pid",
        "steps": 1,
        "dt": 0.005,
        "saturate": True,
    },
    "samples": {"method": "grid"},
    "vary": {"gains.kv": [1.0, 3.0], "gains.ki": [1.0, 0.5]},
}


@pytest.fixture(scope="module")
def rows() -> list[dict]:
    return naodyn.sweep(SPEC)


def _errors(kv: float, ki: float, saturate: bool) -> tuple[float, float]:
    """(largest |θ_d − θ|, largest per-joint RMS error) of the walk run alone, in rad."""
    result = sim.simulate(references(WalkSettings(steps=1, dt=0.005)), "pid", gains=(1.0, kv, ki), saturate=saturate)
    err = result.q_ref - result.q
    return float(np.abs(err).max()), float(np.sqrt((err**2).mean(axis=0)).max())


def test_rows_are_the_saturated_walks_with_their_gains(rows):
    """The batch steps each walk with the single loop's operations (tests/test_batch.py: equal bit for bit), so the
    errors agree to the round-off of the RMS's 401-term mean (401 eps, within 1e-12 relative)."""
    assert [(r["gains.kv [factor]"], r["gains.ki [factor]"]) for r in rows] == [
        (1.0, 1.0),
        (1.0, 0.5),
        (3.0, 1.0),
        (3.0, 0.5),
    ]
    seen = set()
    for row in rows:
        kv, ki = row["gains.kv [factor]"], row["gains.ki [factor]"]
        worst, rms = _errors(kv, ki, saturate=True)
        assert math.isclose(row["max_abs_error_rad"], worst, rel_tol=1e-12), (kv, ki)
        assert math.isclose(row["rms_error_rad"], rms, rel_tol=1e-12), (kv, ki)
        assert row["peak_tau_to_limit"] <= 1.0 + 1e-9  # saturated: no motor beyond its limit
        seen.add(row["max_abs_error_rad"])
    assert len(seen) == 4  # every factor changes the walk: none is ignored


def test_the_other_direction_unsaturated_walks_differ(rows):
    """The unsaturated walk of the first sample tracks within millirad; its saturated row does not."""
    worst, _ = _errors(1.0, 1.0, saturate=False)
    assert worst < 0.01 < rows[0]["max_abs_error_rad"]
