"""Whole-body contacts, preview control, the balance comparison and the cycloidal search (issue 8)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from naodyn import gait
from naodyn.dynamics import contact, floating_base
from naodyn.errors import InvalidChoice, NaodynError, OutOfRange
from naodyn.gait import patterns, preview
from naodyn.models import nao_h25
from naodyn.sim import simulate, wholebody
from naodyn.studies import balance


@pytest.fixture(scope="module")
def short_walk() -> gait.References:
    return gait.references(replace(gait.TABLE_6_1, steps=1), 1e-3, "nao-h25-legs")


def _standing(sides: tuple[str, ...]) -> tuple[floating_base.WholeBody, np.ndarray, np.ndarray, float, np.ndarray]:
    refs = gait.references(replace(gait.TABLE_6_1, steps=1), 0.5, "nao-h25-legs")
    body = floating_base.WholeBody()
    legs = wholebody.naoqi_references(refs)[0][0]
    q = body.configuration(legs, "right", pin.SE3(np.eye(3), np.array([0.0, -0.05, -nao_h25.FOOT_HEIGHT])))
    body.set_contacts(q, sides)
    a, f, lam = body.dynamics(q, np.zeros(body.model.nv), body.standing_torques(q, sides))
    placements = np.array([body.sole_placement(q, s).homogeneous for s in sides])
    total = contact.world_wrench(f, placements).sum(axis=0)
    zmp = contact.zmp_on_plane(total, -nao_h25.FOOT_HEIGHT)
    com = pin.centerOfMass(body.model, body.data, q)
    return body, a, total, lam, zmp[:2] - com[:2]


@pytest.mark.parametrize("sides", [("right",), ("right", "left")])
def test_standing_robot_weight_cop_and_rest(sides):
    body, a, total, lam, cop_minus_com = _standing(sides)
    weight = body.mass * 9.81
    assert body.mass == pytest.approx(nao_h25.PUBLISHED_TOTAL_MASS, abs=1e-9)
    assert abs(total[2] - weight) <= 1e-9 * weight
    assert np.abs(total[:2]).max() <= 1e-9 * weight
    assert np.abs(cop_minus_com).max() <= 1e-9
    assert np.abs(a).max() <= 1e-9
    assert abs(lam) <= 1e-9


@pytest.mark.slow
def test_coupling_holds_and_initial_state_matches_references(short_walk):
    result = simulate(short_walk, model="nao-h25")
    assert np.abs(result.hip_yaw_pitch_defect).max() <= 1e-12
    assert np.abs(result.error_naoqi).max() < 5e-3
    in_contact = result.contact[:, 0]
    assert np.ptp(result.sole[in_contact, 0, 2, 3]) < 1e-3  # the right sole stays on the ground while it supports
    uncoupled = simulate(short_walk, model="nao-h25", coupled=False)
    assert np.abs(uncoupled.hip_yaw_pitch_defect).max() > 1e-6  # without the constraint the two joints drift apart


@pytest.mark.slow
def test_chain_zmp_agrees_with_whole_body(short_walk):
    # Same masses, same references, same PID: the fixed-base chain and the floating robot on a rigid sole are the
    # same mechanism in single support. They differ just after each switch (the chain changes support by IK, the
    # robot lands its foot with a small velocity that the Baumgarte term absorbs) and by the hip yaw-pitch
    # coupling (the chain keeps θ6, θ7 independent): outside 20 ms after a switch they agree within 1 mm.
    chain = simulate(short_walk, "pid")
    body = simulate(short_walk, model="nao-h25")
    since = (
        np.asarray(short_walk.t)
        - np.asarray(short_walk.t)[
            np.r_[0, short_walk.switches][
                np.searchsorted(np.r_[0, short_walk.switches], np.arange(len(short_walk.t)), side="right") - 1
            ]
        ]
    )
    rows = (since > 0.02) & ~gait.double_support(short_walk)
    assert np.abs(chain.zmp[rows, :2] - body.zmp[rows, :2]).max() < 1e-3


@pytest.mark.slow
def test_unbalanced_walk_detected_at_the_start_on_the_support_foot():
    # the smallest lateral shift the gait accepts (12.1 mm: the pelvis just reaches the inner sole edge at mid-step)
    refs = gait.references(replace(gait.TABLE_6_1, steps=1, f_c=0.0121), 1e-3, "nao-h25-legs")
    result = simulate(refs, model="nao-h25")
    failure = result.failure
    assert failure is not None and not result.admissible.all()
    # Single support on the right sole from t = 0 with the CoM midway between the feet: the CoP sits at the CoM
    # projection, ~12 mm (inner sole edge) + δ_y inside the gap between the feet.
    assert failure.time < 0.01 and failure.step == 0 and failure.foot == "right"
    assert failure.condition == "centre of pressure"
    assert 0.005 < failure.excess < 0.025


def test_preview_lipm_tracks_zmp_reference_within_5_mm():
    pat = preview.pattern(gait.TABLE_6_1, 1e-3, "nao-h25-legs")
    assert np.abs(pat.zmp_lipm - pat.zmp_ref).max() < 5e-3
    refs = gait.joint_references(pat.pattern, "nao-h25-legs")
    zmp = np.c_[pat.zmp_ref, np.zeros(len(pat.pattern.t))]
    margin = contact.support_polygon_margin(zmp, refs.support, refs.support_ankle, refs.foot, gait.double_support(refs))
    assert margin.min() > 0.03  # the reference itself stays well inside the support polygon


@pytest.mark.slow
def test_preview_walk_is_admissible_on_the_whole_robot():
    refs = preview.references(replace(gait.TABLE_6_1, steps=1), 1e-3, "nao-h25-legs")
    result = simulate(refs, model="nao-h25")
    assert result.failure is None and result.admissible.all()
    assert np.nanmin(result.zmp_margin) > 0.01


@pytest.mark.slow
def test_comparison_end_to_end():
    rows = balance.compare(
        cases=(("table6.1", "cycloidal"), ("table6.1", "preview")), models=("nao-h25-legs", "nao-h25"), steps=1
    )
    assert [(r.pattern, r.model) for r in rows] == [
        ("cycloidal", "nao-h25-legs"),
        ("cycloidal", "nao-h25"),
        ("preview", "nao-h25-legs"),
        ("preview", "nao-h25"),
    ]
    cyc, pre = rows[1], rows[3]
    assert not cyc.admissible and pre.admissible and pre.zmp_min_margin > cyc.zmp_min_margin
    assert "preview" in balance.table(rows)


@pytest.mark.slow
def test_search_grid_and_start_margin():
    result = balance.search(f_c=np.linspace(0.0121, 0.05, 4), T1=np.array([0.8, 1.2]), processes=1)
    assert result.score.shape == (4, 2) and np.isfinite(result.best_score)
    assert result.best_score == np.nanmax(result.score)
    assert (
        np.nanmax(result.start_margin) - np.nanmin(result.start_margin) < 1e-9
    )  # the start does not depend on (f_c, T1)


def test_bad_inputs_raise_naodyn_errors(short_walk):
    with pytest.raises(InvalidChoice):
        patterns.references("table6.1", "zigzag", "nao-h25")
    with pytest.raises(InvalidChoice):
        patterns.references("table6.1", "preview", "nao-h26")
    with pytest.raises(OutOfRange):
        preview.PreviewSettings(horizon=-1.0)
    with pytest.raises(OutOfRange):
        preview.pattern(replace(gait.TABLE_6_1, h_c=0.01), 1e-3)
    with pytest.raises(OutOfRange):
        preview.gains(-0.2)
    with pytest.raises(NaodynError):
        floating_base.WholeBody().dynamics(np.zeros(19), np.zeros(18), np.zeros(12))
    with pytest.raises(NaodynError):
        simulate(short_walk, controller="bang-bang", model="nao-h25")


@pytest.mark.slow
def test_cli_walk_whole_body_preview(tmp_path, capsys):
    from naodyn import cli

    assert cli.main(["walk", "--model", "nao-h25", "--pattern", "preview", "--steps", "1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "contacts admissible throughout" in out and (tmp_path / "summary.json").exists()
    import json

    report = json.loads((tmp_path / "summary.json").read_text())
    assert report["balance"]["admissible"] and report["hip_yaw_pitch_max_defect_rad"] < 1e-12


def test_search_scores_values_no_gait_can_hold_as_rejected():
    """Candidates the gait rejects, also those beyond any gait's range (T1 = 0, f_c = 5 m), score NaN, as
    SearchResult says; a grid without any accepted candidate is a clear error."""
    s = balance.search(f_c=np.array([0.0121, 5.0]), T1=np.array([0.0, 1.0]), processes=1)
    assert np.isnan(s.score[:, 0]).all() and np.isnan(s.score[1]).all() and np.isfinite(s.score[0, 1])
    assert (s.best.f_c, s.best.T1) == (0.0121, 1.0)
    with pytest.raises(OutOfRange, match="search grid = '1 x 1 candidates' is out of range; valid: at least one"):
        balance.search(f_c=np.array([5.0]), T1=np.array([1.0]), processes=1)
