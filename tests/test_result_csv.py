"""A walk result's CSV table (:meth:`naodyn.sim.result.Result.to_csv`) read back with the standard ``csv`` module and
compared with the Result's arrays column by column, and two checks of a saved result (``Result.load``) that name
their field: t not sampled every dt, a step index that is not an integer.

The result is the references of Table 6.1's walk tracked exactly (``Result.from_references``, one step, 10 ms), with
distinct random torques so that no column can stand in for another. Tolerances: the CSV writes t with 6 decimals
(±5e-7 s) and every other number with 9 significant digits (relative ±5e-9).
"""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from naodyn import gait
from naodyn.fileio.files import read_arrays
from naodyn.sim.result import InvalidResultFile, Result

N_JOINTS = 12


@pytest.fixture(scope="module")
def result() -> Result:
    r = Result.from_references(gait.references(replace(gait.TABLE_6_1, steps=1), 0.01))
    rng = np.random.default_rng(7)
    return replace(r, tau=rng.uniform(-3.0, 3.0, r.tau.shape), q=r.q + 1e-3 * rng.standard_normal(r.q.shape))


def test_the_csv_columns_are_the_result_arrays_under_their_headers(result, tmp_path):
    path = result.to_csv(tmp_path / "walk.csv")
    with path.open(newline="", encoding="utf-8") as f:
        header, *rows = list(csv.reader(f))
    joints = range(1, N_JOINTS + 1)
    assert header == [
        "t [s]",
        "step",
        "support",
        "support_ankle_x [m]",
        "support_ankle_y [m]",
        "support_ankle_z [m]",
        *(f"theta{j} [rad]" for j in joints),
        *(f"theta{j}_ref [rad]" for j in joints),
        *(f"tau{j} [N m]" for j in joints),
        "zmp_x [m]",
        "zmp_y [m]",
        "zmp_margin [m]",
    ]
    assert len(rows) == len(result.t) and {len(row) for row in rows} == {len(header)}
    table = dict(zip(header, zip(*rows)))
    assert np.abs(np.array(table["t [s]"], dtype=float) - result.t).max() <= 5e-7
    assert [int(k) for k in table["step"]] == list(result.step)
    assert list(table["support"]) == list(result.support)

    def column(name: str) -> np.ndarray:
        return np.array(table[name], dtype=float)

    expected = {f"support_ankle_{x} [m]": result.support_ankle[:, i] for i, x in enumerate("xyz")}
    for j in joints:
        expected[f"theta{j} [rad]"] = result.q[:, j - 1]
        expected[f"theta{j}_ref [rad]"] = result.q_ref[:, j - 1]
        expected[f"tau{j} [N m]"] = result.tau[:, j - 1]
    expected |= {"zmp_x [m]": result.zmp[:, 0], "zmp_y [m]": result.zmp[:, 1], "zmp_margin [m]": result.zmp_margin}
    for name, values in expected.items():
        assert np.abs(column(name) - values).max() <= 5e-9 * np.abs(values).max(), name


def _resaved(result: Result, tmp_path: Path, **changes: np.ndarray) -> Path:
    src = result.save(tmp_path / "walk.npz")
    arrays = dict(read_arrays(src, InvalidResultFile)) | changes
    dst = tmp_path / "bad.npz"
    with dst.open("wb") as f:
        np.savez(f, **arrays)
    return dst


def test_a_result_whose_times_are_not_every_dt_is_refused_naming_dt(result, tmp_path):
    t = result.t.copy()
    t[5] += 0.3 * result.dt  # still increasing, but t[5] - t[4] = 1.3 dt
    with pytest.raises(InvalidResultFile, match=r"field 'dt' = 0\.01 s is not the sampling step of t: t\[5\] - t\[4\]"):
        Result.load(_resaved(result, tmp_path, t=t))


def test_a_result_whose_step_is_not_integer_is_refused_naming_step(result, tmp_path):
    with pytest.raises(InvalidResultFile, match=r"field 'step' must hold integers"):
        Result.load(_resaved(result, tmp_path, step=result.step.astype(float)))
