"""naodyn sweep's per-sample settings, the layout of sweep.json's spec and sweep.png's statistics, each against a
value worked out by hand (no walk runs: these are the pieces between the spec and the engine)."""

from __future__ import annotations

import numpy as np
import pytest

import naodyn
from naodyn.studies import walk
from naodyn.sweeps import evaluate, figure, spec


def _spec(vary: dict[str, tuple[float, float]], perturb: float = 0.0) -> spec.Spec:
    return spec.Spec(
        walk.WalkSettings(perturb=perturb, seed=5),
        naodyn.gait.TABLE_6_1,
        spec.Samples("random", 4, 11),
        tuple(spec.Vary(k, v) for k, v in vary.items()),
    )


def test_a_varied_initial_error_reaches_the_walk_of_its_sample_and_a_fixed_one_stays():
    varied = _spec({"gains.kp": (0.5, 2.0), "start.perturb": (0.0, 0.01)})
    for case in varied.cases():
        s = evaluate.settings(varied, case)
        assert (s.perturb, s.seed) == (case.values[1], case.seed)  # the sample's own value and seed
        assert 0.0 < s.perturb <= 0.01  # the spec's walk has none: a zero would be the varied value ignored
    fixed = _spec({"gains.kp": (0.5, 2.0)}, perturb=0.002)
    assert {evaluate.settings(fixed, c).perturb for c in fixed.cases()} == {0.002}  # the spec's walk.perturb


def test_sweep_json_spec_layout():
    """The keys of sweep.json's "spec" (a file format: README "Many walks at once"), the gait's parameters by
    GaitParameters field."""
    d = _spec({"gait.f_c": (0.03, 0.05)}).as_dict()
    assert set(d) == {"format", "walk", "gait_parameters", "samples", "vary"}
    assert d["gait_parameters"]["T1"] == naodyn.gait.TABLE_6_1.T1
    assert d["vary"] == [["gait.f_c", [0.03, 0.05]]]


def test_spearman_rho_of_three_points_by_hand():
    """ρ = 1 − 6 Σd² / (n(n² − 1)): ranks (1, 2, 3) against (1, 3, 2) give Σd² = 2, ρ = 1 − 12/24 = 0.5 exactly
    (three ranks: the correlation of small integers, a few ulp). Two points or a constant column have no ρ."""
    rho = dict(figure.influence({"x": np.array([1.0, 2.0, 3.0]), figure.RANKED_BY: np.array([0.1, 0.3, 0.2])}, ["x"]))
    assert rho["x"] == pytest.approx(0.5, abs=1e-12)
    two = dict(figure.influence({"x": np.array([1.0, 2.0]), figure.RANKED_BY: np.array([0.1, 0.3])}, ["x"]))
    assert np.isnan(two["x"])
    flat = dict(figure.influence({"x": np.ones(3), figure.RANKED_BY: np.array([0.1, 0.3, 0.2])}, ["x"]))
    assert np.isnan(flat["x"])


def test_a_csv_column_of_names_is_ranked_by_its_sorted_codes():
    np.testing.assert_array_equal(figure.numbers(["right", "left", "right"]), [1.0, 0.0, 1.0])
    np.testing.assert_array_equal(figure.numbers(["0.5", "", "2"]), [0.5, np.nan, 2.0])
