"""naodyn.io: NAOqi / Webots / CSV / NPZ round trips, key thinning, NAO's limits, sign map, the NAO script, CLI.

Tolerances: NAOqi JSON stores floats exactly (round trip to 0); Webots and CSV write angles to 1e-9 rad and
times to 1 ms / 1 µs; thinned keys must reproduce the dense motion within the export tolerance (0.5 mrad) under
the piecewise-linear model, checked at the reference's own samples.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import re
import sys
import types
from dataclasses import replace

import numpy as np
import pytest
from conftest import REPO
from numpy.typing import ArrayLike

from naodyn import errors, gait
from naodyn import io as export  # the export API (naodyn.io re-exports it)
from naodyn.cli import export as export_command
from naodyn.models import nao_h25
from naodyn.models.nao_h25 import LEG_JOINTS
from naodyn.sim.result import Result

TOL = export.DEFAULT_TOLERANCE


@pytest.fixture(scope="module")
def refs71() -> gait.References:
    return gait.references(gait.TABLE_7_1, 0.004)  # 4 ms keeps the test fast; the playback grid is 1 ms


@pytest.fixture(scope="module")
def refs61() -> gait.References:
    return gait.references(gait.TABLE_6_1, 0.001)


@pytest.fixture(scope="module")
def walk71(refs71, tmp_path_factory):
    """Table 7.1 exported once to NAOqi and Webots: (motion, playback, naoqi path + report, webots path + report)."""
    motion = export.Motion.from_references(refs71, "table 7.1")
    out = tmp_path_factory.mktemp("walk71")
    naoqi = export.export_naoqi(motion, out / "walk.json")
    webots = export.export_webots(motion, out / "walk.motion")
    return motion, export.play(motion), naoqi, webots


def make_result(t: np.ndarray, theta: np.ndarray, support: ArrayLike) -> Result:
    n = len(t)

    def z(*shape: int) -> np.ndarray:
        return np.zeros((n, *shape))

    return Result(
        model="thesis-legs",
        controller="test",
        dt=float(t[1] - t[0]),
        t=t,
        step=np.zeros(n, dtype=int),
        support=np.broadcast_to(np.asarray(support), (n,)).copy(),
        support_ankle=z(3),
        q=theta,
        v=z(12),
        a=z(12),
        tau=z(12),
        q_ref=theta,
        v_ref=z(12),
        pelvis_ref=z(3),
        foot_ref=z(3),
        wrench=z(6),
        zmp=z(3),
        zmp_margin=z(),
    )


def motion_from_result(result: Result) -> export.Motion:
    return export.Motion.from_result(result, "q", "test result")


def reference_playback_times(motion: export.Motion, lead_in: float, scale: float) -> np.ndarray:
    """Played times (s after the call) of the motion's own samples."""
    return lead_in + scale * (motion.t - motion.t[0])


# --------------------------------------------------------------------------------------------------------------
# Round trips and thinning
# --------------------------------------------------------------------------------------------------------------


def test_naoqi_round_trip(walk71):
    motion, pb, report, _ = walk71
    keys = export.read_naoqi(report.path)
    doc = export.naoqi_document(pb)
    assert keys.names == nao_h25.MOTORS and "RHipYawPitch" not in keys.names
    assert keys.is_absolute and keys.meta["isAbsolute"] is True
    for name, t, a, t_doc, a_doc in zip(keys.names, keys.times, keys.angles, doc["timeLists"], doc["angleLists"]):
        assert np.array_equal(t, t_doc) and np.array_equal(a, a_doc), name  # JSON floats round-trip exactly
        assert t[0] == pytest.approx(report.lead_in) and np.all(np.diff(t) > 0)
        assert a[0] == motion.joint(name)[0]  # first key: the walk's initial posture, at the lead-in
        assert report.key_counts[name] == len(t)
    assert keys.meta["start_posture"] == "StandZero" and keys.meta["lead_in_s"] == report.lead_in
    assert keys.meta["time_scale"] == 1.0 and keys.meta["tolerance_rad"] == TOL


def test_naoqi_keys_reproduce_the_reference(walk71):
    """Piecewise-linear playback of the parsed keys vs the reference at its own samples: within 0.5 mrad."""
    motion, _, report, _ = walk71
    keys = export.read_naoqi(report.path)
    tau = reference_playback_times(motion, report.lead_in, 1.0)
    played = keys.sample(tau)
    for j, name in enumerate(keys.names):
        assert np.max(np.abs(played[:, j] - motion.joint(name))) <= TOL + 1e-12, name
    assert report.max_error <= TOL
    counts = np.array(list(report.key_counts.values()))
    print(f"Table 7.1 NAOqi keys: {counts.sum()} from {report.samples} samples, per joint {dict(report.key_counts)}")
    assert counts.min() >= 2 and counts.sum() < 0.03 * report.samples  # thinning removes > 97 % of the samples
    assert report.key_counts["LHipYawPitch"] == 2  # it stays at 0: lead-in key and final key


def test_webots_round_trip(walk71):
    motion, pb, _, report = walk71
    text = report.path.read_text().splitlines()
    assert text[0] == "#WEBOTS_MOTION,V1.0," + ",".join(LEG_JOINTS)
    assert all(re.fullmatch(r"\d{2}:\d{2}:\d{3},[^,]+(,-?\d+\.\d{9}){12}", row) for row in text[1:])
    wb = export.read_webots(report.path)
    assert wb.names == LEG_JOINTS and len(wb.times) == report.key_counts["all"]
    assert wb.times[0] == 0 and np.all(wb.values[0] == 0) and np.all(np.diff(wb.times) > 0)
    assert wb.pose_names[list(wb.times).index(report.lead_in)] == "WalkStart"
    assert wb.meta == {"time_scale": 1.0, "lead_in_s": report.lead_in, "tolerance_rad": TOL}
    rows = np.round(wb.times * 1000).astype(int)
    assert np.max(np.abs(wb.values - pb.commanded()[rows])) <= 5e-10  # 9 decimals
    hyp = [LEG_JOINTS.index(n) for n in ("LHipYawPitch", "RHipYawPitch")]
    assert np.array_equal(wb.values[:, hyp[0]], wb.values[:, hyp[1]])
    played = wb.sample(reference_playback_times(motion, report.lead_in, 1.0))
    assert np.max(np.abs(played - motion.angles)) <= TOL + 1e-9
    print(f"Table 7.1 Webots poses: {len(wb.times)} from {report.samples} samples")


@pytest.mark.parametrize("fmt", ["csv", "npz"])
def test_table_round_trip(refs61, tmp_path, fmt):
    motion = export.Motion.from_references(refs61, "table 6.1")
    writer, reader = {"csv": (export.export_csv, export.read_csv), "npz": (export.export_npz, export.read_npz)}[fmt]
    report = writer(motion, tmp_path / f"walk.{fmt}")
    assert report.path == tmp_path / f"walk.{fmt}" and report.samples == len(refs61.t)
    back = reader(report.path)
    precision = {"csv": (1e-6, 1e-9), "npz": (0.0, 0.0)}[fmt]
    assert np.max(np.abs(back.t - motion.t)) <= precision[0]
    assert np.max(np.abs(back.angles - motion.angles)) <= precision[1]
    assert list(back.support) == list(refs61.support) and back.source == "table 6.1"
    if fmt == "csv":
        header = next(ln for ln in report.path.read_text().splitlines() if not ln.startswith("#"))
        assert header.startswith("t [s],support,LHipYawPitch [rad],")


def test_thin_meets_the_tolerance_with_few_keys():
    t = np.linspace(0.0, 2.0, 2001)
    y = np.stack([0.3 * np.sin(2 * np.pi * t), 0.1 * t], axis=1)
    for tol in (1e-3, 5e-4, 1e-4):
        idx = export.thin(t, y, tol)
        assert idx[0] == 0 and idx[-1] == len(t) - 1 and np.all(np.diff(idx) > 0)
        assert max(export.interpolation_error(t[idx], y[idx, j], t, y[:, j]) for j in range(2)) <= tol
    # a sine of amplitude A needs about sqrt(A / (8 tol)) chords per radian of phase: 4π rad here
    assert len(export.thin(t, y, 1e-4)) <= 2 * 4 * np.pi * np.sqrt(0.3 / 8e-4)
    assert list(export.thin(t, y[:, 1], 1e-9)) == [0, len(t) - 1]  # a straight line: its two ends
    assert 700 in export.thin(t, y[:, 1], 1e-3, breaks=(700,))
    with pytest.raises(errors.OutOfRange, match="tolerance"):
        export.thin(t, y, 0.0)


def test_tighter_tolerance_gives_more_keys(refs61, tmp_path):
    motion = export.Motion.from_references(refs61)
    loose = export.export_naoqi(motion, tmp_path / "loose.json", tolerance=1e-3)
    tight = export.export_naoqi(motion, tmp_path / "tight.json", tolerance=1e-4)
    assert sum(tight.key_counts.values()) > sum(loose.key_counts.values())
    assert tight.max_error <= 1e-4 and loose.max_error <= 1e-3


# --------------------------------------------------------------------------------------------------------------
# Names, signs and ordering: hand-checked postures of reading R-5 (docs/errata.md#R-5)
# --------------------------------------------------------------------------------------------------------------

A, B = 0.4, 0.08
CROUCH = np.array([0, -A, 2 * A, -A, 0, 0, 0, 0, -A, 2 * A, -A, 0])
SWAY = np.array([B, 0, 0, 0, B, 0, 0, B, 0, 0, 0, -B])
POSTURES = [
    ("right", CROUCH, {"AnklePitch": -A, "KneePitch": 2 * A, "HipPitch": -A}),
    ("left", CROUCH, {"AnklePitch": -A, "KneePitch": 2 * A, "HipPitch": -A}),
    ("right", SWAY, {"RAnkleRoll": -B, "RHipRoll": B, "LHipRoll": B, "LAnkleRoll": -B}),
    # left support: the mirror of the right (L and R swapped, roll angles negated, docs/conventions.md#left-support)
    ("left", SWAY, {"LAnkleRoll": B, "LHipRoll": -B, "RHipRoll": -B, "RAnkleRoll": B}),
]


def expected_angles(wanted: dict[str, float]) -> dict[str, float]:
    """Every leg joint: the hand-checked value (by full name, or by joint type on both legs), else 0."""
    return {n: wanted.get(n, wanted.get(n[1:], 0.0)) for n in LEG_JOINTS}


@pytest.mark.parametrize(("support", "theta", "wanted"), POSTURES)
def test_naoqi_names_and_signs(tmp_path, support, theta, wanted):
    t = np.array([0.0, 0.5, 1.0])
    motion = motion_from_result(make_result(t, np.tile(theta, (3, 1)), support))
    keys = export.read_naoqi(export.export_naoqi(motion, tmp_path / "pose.json").path)
    expected = expected_angles(wanted)
    assert keys.names == tuple(n for n in LEG_JOINTS if n != "RHipYawPitch")
    for name, angles in zip(keys.names, keys.angles):
        assert angles[0] == pytest.approx(expected[name], abs=1e-15), name
    wb = export.read_webots(export.export_webots(motion, tmp_path / "pose.motion").path)
    walk_start = wb.values[wb.pose_names.index("WalkStart")]
    assert dict(zip(wb.names, walk_start)) == pytest.approx(expected, abs=1e-9)


def test_support_switch_uses_each_rows_map(tmp_path):
    """One file, both supports: each sample is mapped with its own support's names and signs."""
    t = np.linspace(0.0, 2.0, 5)
    theta = np.tile(SWAY, (5, 1))
    motion = motion_from_result(make_result(t, theta, ["right", "right", "left", "left", "left"]))
    assert motion.joint("RAnkleRoll")[0] == -B and motion.joint("RAnkleRoll")[-1] == B
    assert motion.joint("LAnkleRoll")[0] == -B and motion.joint("LAnkleRoll")[-1] == B


# --------------------------------------------------------------------------------------------------------------
# Limits
# --------------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("writer", [export.export_naoqi, export.export_webots])
def test_joint_limit_violation(refs61, tmp_path, writer):
    theta = np.array(refs61.q_ref)
    theta[2000:2100, 2] += 2.0  # θ3, the support knee (right support in step 0–1 of Table 6.1)
    motion = motion_from_result(make_result(refs61.t, theta, refs61.support))
    with pytest.raises(errors.JointLimitViolation) as info:
        writer(motion, tmp_path / "out")
    e = info.value
    side = refs61.support[2000][0].upper()
    assert e.joint == f"{side}KneePitch" and e.time == pytest.approx(refs61.t[2000])
    assert e.value == pytest.approx(theta[2000, 2]) and e.limit == e.valid[1] == export.UPPER[LEG_JOINTS.index(e.joint)]
    assert f"{e.joint} = {e.value:.6f} rad at t = {e.time:.3f} s" in str(e) and f"{e.valid[1]:.6f}]" in str(e)
    assert not (tmp_path / "out").exists()


def test_crouch_beyond_the_knee_range_names_the_joint(tmp_path):
    t = np.array([0.0, 1.0])
    motion = motion_from_result(make_result(t, np.tile(CROUCH * 1.1 / A, (2, 1)), "right"))  # knees 2.2 rad
    with pytest.raises(errors.JointLimitViolation, match=r"LKneePitch = 2\.200000 rad at t = 0\.000 s .*2\.112528\]"):
        export.export_naoqi(motion, tmp_path / "x.json")


def test_table_6_1_fits_and_auto_does_not_speed_it_up(refs61, tmp_path):
    motion = export.Motion.from_references(refs61)
    assert export.required_time_scale(motion) < 0.3  # T1 = 1 s reaches ~21 % of the velocity limits
    report = export.export_naoqi(motion, tmp_path / "w.json", time_scale="auto")
    assert report.time_scale == 1.0 and export.read_naoqi(report.path).meta["time_scale_mode"] == "auto"


def test_velocity_violation_and_auto_time_scale(refs61, tmp_path):
    motion = export.Motion.from_references(refs61)
    with pytest.raises(errors.VelocityLimitViolation) as info:  # Table 6.1 played 5 times faster
        export.export_naoqi(motion, tmp_path / "fast.json", time_scale=0.2)
    e = info.value
    assert e.value > e.limit and e.needed_scale == pytest.approx(0.2 * e.value / e.limit)
    assert f"{e.joint} would move at" in str(e) and "time scale 'auto'" in str(e)
    export.export_naoqi(motion, tmp_path / "ok.json", time_scale=e.needed_scale * 1.001)


def test_fast_gait_needs_auto_time_scale(tmp_path):
    fast = export.Motion.from_references(gait.references(replace(gait.TABLE_6_1, T1=0.15), 0.001))
    needed = export.required_time_scale(fast)
    assert needed > 1
    with pytest.raises(errors.VelocityLimitViolation):
        export.export_webots(fast, tmp_path / "fast.motion")
    report = export.export_naoqi(fast, tmp_path / "auto.json", time_scale="auto")
    assert needed <= report.time_scale <= needed + 1e-3
    keys = export.read_naoqi(report.path)
    assert keys.meta["time_scale"] == report.time_scale and keys.meta["time_scale_mode"] == "auto"
    for name, t, a in zip(keys.names, keys.times, keys.angles):
        chord = np.abs(np.diff([0.0, *a])) / np.diff([0.0, *t])  # piecewise-linear playback, from StandZero
        assert chord.max() <= export.VELOCITY[LEG_JOINTS.index(name)] * (1 + 1e-9), name
    tau = reference_playback_times(fast, report.lead_in, report.time_scale)
    assert np.max(np.abs(keys.sample(tau) - fast.angles[:, [LEG_JOINTS.index(n) for n in keys.names]])) <= TOL + 1e-9
    wb = export.read_webots(export.export_webots(fast, tmp_path / "auto.motion", time_scale="auto").path)
    assert wb.meta["time_scale"] == report.time_scale


def test_hip_yaw_pitch_conflict(refs61, tmp_path):
    theta = np.array(refs61.q_ref)
    theta[3000:, 6] += 0.01  # θ7 → LHipYawPitch (right support) or RHipYawPitch (left): the motor disagrees
    motion = motion_from_result(make_result(refs61.t, theta, refs61.support))
    with pytest.raises(errors.HipYawPitchConflict) as info:
        export.export_naoqi(motion, tmp_path / "x.json")
    e = info.value
    assert e.time == pytest.approx(refs61.t[3000]) and abs(e.left - e.right) == pytest.approx(0.01)
    assert f"t = {e.time:.3f} s" in str(e) and f"{e.left:.6f}" in str(e) and f"{e.right:.6f}" in str(e)


def test_small_hip_yaw_pitch_difference_sends_the_left_value(tmp_path):
    t = np.array([0.0, 1.0])
    theta = np.tile(CROUCH, (2, 1))
    theta[:, 5] = -0.0105  # θ6 → RHipYawPitch = +0.0105 rad (sign −1, right support)
    theta[:, 6] = 0.0100  # θ7 → LHipYawPitch = 0.0100 rad
    keys = export.read_naoqi(
        export.export_naoqi(motion_from_result(make_result(t, theta, "right")), tmp_path / "h.json").path
    )
    assert keys.angles[keys.names.index("LHipYawPitch")][0] == pytest.approx(0.0100)


def test_lead_in_from_standing_zero(walk71):
    motion, pb, report, _ = walk71
    q0 = motion.angles[0]
    fastest = np.max(np.abs(q0) / export.VELOCITY)
    assert report.lead_in == export.lead_in_time(q0) >= max(export.MIN_LEAD_IN, export.LEAD_IN_SAFETY * fastest)
    assert report.lead_in - export.LEAD_IN_SAFETY * fastest < 0.01 + 1e-12  # rounded up to 10 ms only
    assert export.lead_in_time(np.zeros(12)) == export.MIN_LEAD_IN
    lead = pb.angles[: pb.lead_index + 1]
    assert np.max(np.abs(np.diff(lead, axis=0)) / export.GRID / export.VELOCITY) <= 1 / export.LEAD_IN_SAFETY + 1e-9
    with pytest.raises(errors.OutOfRange, match="lead_in"):
        export.play(motion, lead_in=0.01)  # the knees would need > 6.4 rad/s


# --------------------------------------------------------------------------------------------------------------
# examples/play_on_nao.py against a fake qi session
# --------------------------------------------------------------------------------------------------------------


class FakeService:
    """Records every call; ``goToPosture`` answers ``posture_ok`` as NAOqi's ALRobotPosture does (a bool)."""

    def __init__(self, name: str, calls: list, posture_ok: bool = True):
        self.name, self.calls, self.posture_ok = name, calls, posture_ok

    def __getattr__(self, method: str):
        def call(*args):
            self.calls.append((self.name, method, args))
            return self.posture_ok if method == "goToPosture" else None

        return call


class FakeSession:
    def __init__(self, posture_ok: bool = True):
        self.calls: list = []
        self.posture_ok = posture_ok

    def connect(self, url: str) -> None:
        self.calls.append(("session", "connect", (url,)))

    def service(self, name: str) -> FakeService:
        self.calls.append(("session", "service", (name,)))
        return FakeService(name, self.calls, self.posture_ok)


@pytest.fixture(scope="module")
def script():
    spec = importlib.util.spec_from_file_location("play_on_nao", REPO / "examples" / "play_on_nao.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_script_plays_the_file_in_order(walk71, script):
    doc = script.load_motion(str(walk71[2].path))
    session = FakeSession()
    script.play(session, doc, 0.3)
    assert [c[:2] for c in session.calls] == [
        ("session", "service"),
        ("session", "service"),
        ("ALMotion", "wakeUp"),
        ("ALRobotPosture", "goToPosture"),
        ("ALMotion", "angleInterpolation"),
        ("ALMotion", "rest"),
    ]
    assert session.calls[3][2] == ("StandZero", 0.3)
    names, angles, times, absolute = session.calls[4][2]
    keys = export.read_naoqi(walk71[2].path)
    assert tuple(names) == keys.names and absolute is True
    assert all(np.array_equal(a, b) for a, b in zip(angles, keys.angles))
    assert all(np.array_equal(a, b) for a, b in zip(times, keys.times))


def test_script_plays_nothing_when_the_start_posture_fails_and_always_rests(walk71, script):
    doc = script.load_motion(str(walk71[2].path))
    session = FakeSession(posture_ok=False)
    with pytest.raises(RuntimeError, match="did not reach the start posture"):
        script.play(session, doc)
    methods = [c[1] for c in session.calls]
    assert "angleInterpolation" not in methods and methods[-1] == "rest"


def test_script_main_connects_with_the_arguments(walk71, script, monkeypatch, capsys):
    session = FakeSession()
    monkeypatch.setitem(sys.modules, "qi", types.SimpleNamespace(Session=lambda: session))
    assert script.main(["--ip", "10.0.0.7", "--port", "9600", str(walk71[2].path)]) == 0
    assert session.calls[0] == ("session", "connect", ("tcp://10.0.0.7:9600",))
    assert session.calls[-1][:2] == ("ALMotion", "rest") and "11 joints" in capsys.readouterr().out


def test_script_rejects_bad_input_before_connecting(walk71, script, monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "qi", types.SimpleNamespace(Session=lambda: pytest.fail("connected")))
    with pytest.raises(ValueError, match="not a naodyn NAOqi export"):
        script.main([str(walk71[3].path)])  # a Webots file
    with pytest.raises(SystemExit) as info:
        script.main(["--posture-speed", "2", str(walk71[2].path)])
    assert info.value.code == 2


# --------------------------------------------------------------------------------------------------------------
# Parsers reject other files; the command line
# --------------------------------------------------------------------------------------------------------------


def test_parsers_reject_other_files(walk71, tmp_path):
    _, _, naoqi, webots = walk71
    with pytest.raises(errors.InvalidExportFile):
        export.read_naoqi(webots.path)
    with pytest.raises(errors.InvalidExportFile, match="WEBOTS_MOTION"):
        export.read_webots(naoqi.path)
    bad = tmp_path / "bad.motion"
    bad.write_text("#WEBOTS_MOTION,V1.0,LKneePitch\n00:01:000,A,0.1\n00:00:500,B,0.2\n")
    with pytest.raises(errors.InvalidExportFile, match="line 3"):
        export.read_webots(bad)
    with pytest.raises(errors.InvalidExportFile):
        export.read_npz(naoqi.path)
    with pytest.raises(errors.InvalidExportFile):
        export.read_csv(webots.path)


def cli(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="naodyn")
    export_command.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.run(args)


def test_cli_exports_a_gait_file_with_auto_time_scale(tmp_path, capsys):
    toml = tmp_path / "fast.toml"
    toml.write_text('base = "table-6.1"\nT1 = 0.15\n')
    out = tmp_path / "fast.json"
    assert cli(["export", "naoqi", "--gait", str(toml), "--out", str(out), "--time-scale", "auto"]) == 0
    printed = capsys.readouterr().out
    scale = export.read_naoqi(out).meta["time_scale"]
    assert scale > 1 and f"time scale {scale:g} (auto" in printed and f"wrote {out}" in printed


def test_cli_exports_a_result(refs61, tmp_path, capsys):
    path = make_result(refs61.t, np.array(refs61.q_ref), refs61.support).save(tmp_path / "walk.npz")
    out = tmp_path / "walk.csv"
    assert cli(["export", "csv", "--result", str(path), "--out", str(out)]) == 0
    assert np.allclose(export.read_csv(out).angles, refs61.q_naoqi, atol=1e-9)
    assert f"wrote {out} (csv): {len(refs61.t)} samples" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("options", "error", "match"),
    [
        (["xml", "--gait", "table6.1"], errors.InvalidChoice, "export format 'xml'"),
        (["naoqi", "--gait", "table9.9"], errors.InvalidChoice, "gait 'table9.9'"),
        (["naoqi", "--gait", "table6.1", "--time-scale", "fast"], errors.OutOfRange, "--time-scale"),
        (["naoqi", "--gait", "table6.1", "--time-scale", "0"], errors.OutOfRange, "--time-scale"),
        (["webots", "--gait", "table6.1", "--tolerance", "-1"], errors.OutOfRange, "--tolerance"),
        (["naoqi", "--gait", "table6.1", "--dt", "nan"], errors.OutOfRange, "--dt"),
        (["csv", "--gait", "table6.1", "--time-scale", "auto"], errors.OutOfRange, "omitted for csv"),
        (["naoqi", "--gait", "table6.1", "--result", "r.npz"], errors.OutOfRange, "omitted when --result"),
        (["naoqi", "--result", "missing.npz"], errors.NaodynError, "missing.npz"),
        (["naoqi", "--gait", "table6.1", "--signal", "q"], errors.OutOfRange, "--signal"),
    ],
)
def test_cli_bad_options(tmp_path, options, error, match):
    with pytest.raises(error, match=re.escape(match)):
        cli(["export", *options, "--out", str(tmp_path / "out")])
    assert not (tmp_path / "out").exists()


def test_unwritable_output_and_malformed_files_are_one_line_errors(tmp_path, capsys):
    from naodyn import cli

    (tmp_path / "file").write_text("a regular file")  # nothing can be written under it, even as root
    out = tmp_path / "file" / "dir" / "x.json"
    assert cli.main(["export", "naoqi", "--gait", "table7.1", "--dt", "0.004", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == f"naodyn: error: cannot write --out {out}: {tmp_path / 'file'} is a file, not a folder\n"
    bad = tmp_path / "bad.json"
    bad.write_text(
        json.dumps(
            {
                "format": export.NAOQI_FORMAT,
                "names": ["LKneePitch"],
                "angleLists": [["a"]],
                "timeLists": [[1.0]],
                "isAbsolute": True,
            }
        )
    )
    with pytest.raises(errors.InvalidExportFile, match="must be numbers"):
        export.read_naoqi(bad)
