"""The ``naodyn`` command.

Every subcommand prints what it did and where it wrote its files. Bad input (an unknown model or option value)
prints one line, ``naodyn: error: ...``, and exits with status 2 — never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import pinocchio as pin

from naodyn import __version__, validation
from naodyn.errors import NaodynError, OutOfRange
from naodyn.io.export import add_export_parser
from naodyn.models import robots as model
from naodyn.models.urdfgen import OPERATIONAL_LINKS


def body_masses(m: pin.Model) -> list[tuple[str, str, float]]:
    """(joint name, URDF links merged into its body, mass in kg) for every joint of a model, the fixed base included."""
    rows = []
    for jid in range(m.njoints):
        links = [
            f.name
            for f in m.frames
            if f.type == pin.FrameType.BODY and f.parentJoint == jid and f.name not in OPERATIONAL_LINKS
        ]
        rows.append((m.names[jid], "+".join(links), float(m.inertias[jid].mass)))
    return rows


def model_info(name: str, support: str) -> dict[str, object]:
    """What ``naodyn info`` reports for one model and support side."""
    robot = model.load(name, support)
    m = robot.model
    bodies = body_masses(m)
    return {
        "model": name,
        "support": support if name != "nao-h25" else None,
        "urdf": str(model.urdf_path(name, support)),
        "nq": m.nq,
        "nv": m.nv,
        "joints": [m.names[j] for j in range(1, m.njoints)],
        "total_mass_kg": sum(b[2] for b in bodies),
        "moving_mass_kg": float(pin.computeTotalMass(m)),
        "bodies": [{"joint": j, "links": links, "mass_kg": mass} for j, links, mass in bodies if mass > 0],
    }


def _info(args: argparse.Namespace) -> int:
    names = [args.model] if args.model else list(model.MODELS)
    reports = []
    for name in names:
        sides = ["right"] if name == "nao-h25" else ([args.support] if args.support else list(validation.SUPPORTS))
        reports.extend(model_info(name, side) for side in sides)
    if args.json:
        print(json.dumps(reports, indent=2))
        return 0
    print(f"naodyn {__version__}, Pinocchio {pin.__version__}")
    for r in reports:
        side = f", {r['support']} support" if r["support"] else ", free-flyer base"
        print(
            f"\n{r['model']}{side}: nq = {r['nq']}, nv = {r['nv']}, total mass {r['total_mass_kg']:.5f} kg "
            f"(moving {r['moving_mass_kg']:.5f} kg)"
        )
        print(f"  URDF: {r['urdf']}")
        for b in r["bodies"]:
            print(f"  {b['joint']:>14s}  {b['mass_kg']:8.5f} kg  {b['links']}")
    return 0


def _check(args: argparse.Namespace) -> int:
    from naodyn.dynamics.symbolic import (
        crosscheck,  # the symbolic engine is only imported when asked for
        lagrange,
    )

    sides = [args.support] if args.support else list(validation.SUPPORTS)
    if args.states < 1:
        raise OutOfRange("--states", args.states, "an integer >= 1")
    reports = []
    for side in sides:
        print(
            f"{args.model}, {side} support: symbolic Euler-Lagrange model vs Pinocchio at {args.states} random states "
            f"(seed {args.seed}) ...",
            flush=True,
        )
        report = crosscheck.check(
            args.model,
            side,
            seed=args.seed,
            tolerance=args.tolerance,
            errata=not args.no_errata,
            walk=not args.no_walk,
            count=args.states,
        )
        reports.append(report)
        how = "loaded from the cache" if report.loaded_from_cache else f"derived in {report.build_seconds:.1f} s"
        print(f"  symbolic model {how}; relative error = max |difference| / max |Pinocchio value| over the states")
        print(f"  {'joint':>7s} " + " ".join(f"{q + ' abs':>10s} {q + ' rel':>10s}" for q in crosscheck.QUANTITIES))
        names = [f"theta{j + 1}" for j in range(len(report.errors["tau"].absolute))]  # the chains' joint names
        for i, joint in enumerate(names):
            cells = " ".join(
                f"{report.errors[q].absolute[i]:10.2e} {report.errors[q].relative[i]:10.2e}"
                for q in crosscheck.QUANTITIES
            )
            print(f"  {joint:>7s} {cells}")
        worst = max(e.worst_relative for e in report.errors.values())
        print(f"  random states: worst relative error {worst:.2e}")
        if report.walk:
            along = " ".join(f"{q} {e.worst_relative:.1e}" for q, e in report.walk.items())
            print(
                f"  along the Table 6.1 walk ({report.walk_states} {side}-support reference states): worst relative {along}"
            )
        verdict = "PASS" if report.passed else "FAIL"
        print(f"  {verdict} (tolerance {args.tolerance:.0e})")
        if report.errata:
            print(
                "  errata of the printed thesis, each alone, vs the same Pinocchio model (max |delta tau| N*m by joint):"
            )
            for switch, errors in report.errata.items():
                tag = lagrange.ERRATA[switch][0]
                taus = " ".join(f"{x:8.1e}" for x in errors["tau"].absolute)
                print(f"  {tag:>5s} {switch:22s} rel {errors['tau'].worst_relative:8.1e} | {taus}")
    if args.json:
        args.json.write_text(json.dumps([r.to_dict() for r in reports], indent=2))
        print(f"wrote {args.json}")
    return 0 if all(r.passed for r in reports) else 1


def _walk(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from naodyn.studies import walk

    settings = walk.WalkSettings(
        args.gait,
        args.model,
        args.controller,
        args.integrator,
        args.dt,
        args.steps,
        args.saturate,
        args.perturb,
        args.seed,
        args.pattern,
    )
    refs = walk.references(settings)  # validates the gait, dt and steps before anything is shown
    print(
        f"naodyn walk: {settings.gait} gait ({settings.pattern} pattern), {settings.model}, {settings.controller} controller, dt = {settings.dt:g} s"
    )
    with tqdm(total=1, unit="step", unit_scale=True, desc="simulating", leave=False) as bar:

        def progress(done: int, total: int) -> None:
            bar.total = total
            bar.update(done - bar.n)

        report, written = walk.run(
            settings, args.out, html=not args.no_html, progress=progress, refs=refs, compare=args.compare
        )
    if "comparison" in report:
        from naodyn.studies.balance import table

        print("balance comparison (cycloidal Tables 6.1 / 7.1 against preview control; three mass models):")
        print(table(report["comparison"]))
    if settings.model == "nao-h25":
        return _walk_wholebody_report(report, written)
    print(f"{'joint':>8s} {'max |err| mrad':>15s} {'rms mrad':>9s} {'peak |tau| N m':>15s} {'/ limit':>8s}")
    for j in report["joints"]:
        print(
            f"{j['joint']:>8s} {1e3 * j['max_abs_error_rad']:15.3f} {1e3 * j['rms_error_rad']:9.3f} "
            f"{j['peak_abs_tau_Nm']:15.3f} {j['peak_tau_to_limit']:8.2f}"
        )
    z = report["zmp"]
    print(f"hip yaw-pitch defect max |theta6 + theta7| = {report['hip_yaw_pitch_max_defect_rad']:.2e} rad")
    print(
        f"ZMP margin to the sole edge: min {z['min_margin_mm']:.1f} mm, mean {z['mean_margin_mm']:.1f} mm, "
        f"inside the sole {100 * z['fraction_inside_sole']:.0f} % of the time"
    )
    print(
        f"simulated {report['duration_s']:.2f} s in {report['wall_time_s']:.2f} s (real-time factor {report['real_time_factor']:.1f})"
    )
    b = report["balance"]
    print(
        f"balance: ZMP margin to the support polygon min {b['zmp_min_margin_mm']:.1f} mm, contact admissible: "
        f"{'yes' if b['admissible'] else 'no, first at ' + b['first_failure']}"
    )
    for name, path in written.items():
        print(f"wrote {path}")
    return 0


def _walk_wholebody_report(report: dict, written: dict) -> int:
    """Print the whole-body (nao-h25) summary of ``naodyn walk``."""
    print(f"{'motor':>14s} {'peak |tau| N m':>15s} {'/ limit':>8s}")
    for m in report["motors"]:
        print(f"{m['motor']:>14s} {m['peak_abs_tau_Nm']:15.3f} {m['peak_tau_to_limit']:8.2f}")
    worst = max(j["max_abs_error_rad"] for j in report["joints"])
    z, first = report["zmp"], report["first_inadmissible"]
    print(
        f"max |tracking error| {1e3 * worst:.2f} mrad; hip yaw-pitch defect {report['hip_yaw_pitch_max_defect_rad']:.1e} rad"
    )
    print(f"ZMP margin to the support polygon: min {z['min_margin_mm']:.1f} mm, mean {z['mean_margin_mm']:.1f} mm")
    print("contacts admissible throughout" if first is None else f"first inadmissible contact: {first['text']}")
    print(
        f"simulated {report['duration_s']:.2f} s in {report['wall_time_s']:.2f} s (real-time factor {report['real_time_factor']:.1f})"
    )
    for path in written.values():
        print(f"wrote {path}")
    return 0


def _view(args: argparse.Namespace) -> int:
    """``naodyn view``: write the recording (``--html``), or serve the live viewer until Ctrl-C."""
    import contextlib
    import time

    from naodyn import viz  # meshcat (and IPython) load only for this command
    from naodyn.io.result import Result

    if args.fps is None:
        args.fps = viz.FPS
    result = Result.load(args.result)
    if args.html is not None:
        start = time.perf_counter()
        path = viz.record_html(result, args.html, fps=args.fps)
        size = path.stat().st_size / 1e6
        print(
            f"wrote {path} ({size:.1f} MB, {len(viz.frame_rows(result.t, args.fps))} frames at {args.fps:g} fps, "
            f"{time.perf_counter() - start:.1f} s)"
        )
        return 0
    with viz.show(result, fps=args.fps) as session:
        print(f"meshcat viewer of {args.result}: {session.url}", flush=True)
        print("press Ctrl-C to stop", flush=True)
        with contextlib.suppress(KeyboardInterrupt):
            while True:
                time.sleep(3600)
    print("viewer stopped")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="naodyn", description="Rigid-body dynamics of the NAO legs (Pinocchio).")
    parser.add_argument("--version", action="version", version=f"naodyn {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    info = sub.add_parser("info", help="list the models: joints, masses, URDF paths")
    info.add_argument("--model", help=f"one model ({', '.join(model.MODELS)}); default: all")
    info.add_argument("--support", help="right or left; default: both")
    info.add_argument("--json", action="store_true", help="print JSON instead of a table")
    info.set_defaults(run=_info)
    check = sub.add_parser("check", help="cross-check the thesis' symbolic Euler-Lagrange model against Pinocchio")
    check.add_argument("--model", default="thesis-legs", help="thesis-legs (default) or nao-h25-legs")
    check.add_argument("--support", help="right or left; default: both")
    check.add_argument("--states", type=int, default=1000, help="number of random states (default 1000)")
    check.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    check.add_argument("--tolerance", type=float, default=1e-9, help="relative tolerance (default 1e-9)")
    check.add_argument("--no-errata", action="store_true", help="skip the errata of the printed thesis")
    check.add_argument("--no-walk", action="store_true", help="skip the states along the default walk")
    check.add_argument("--json", type=Path, help="also write the report as JSON to this file")
    check.set_defaults(run=_check)
    walk = sub.add_parser("walk", help="simulate the thesis walk in closed loop (the main job)")
    walk.add_argument("--gait", default="table6.1", help="table6.1 (default), table7.1 or a FILE.toml")
    walk.add_argument(
        "--model",
        default="thesis-legs",
        help="thesis-legs (default), nao-h25-legs or nao-h25 (whole robot on its soles)",
    )
    walk.add_argument(
        "--pattern",
        default="cycloidal",
        help="cycloidal (default, thesis ch. 4) or preview (Kajita ZMP preview control)",
    )
    walk.add_argument("--controller", default="pid", help="pid (default, thesis gains), pd-gravity or computed-torque")
    walk.add_argument(
        "--integrator", default="auto", help="auto (default), implicit-pd, semi-implicit, explicit-euler or rk4"
    )
    walk.add_argument("--dt", type=float, default=1e-3, help="time step in s (default 0.001)")
    walk.add_argument("--steps", type=int, help="number of steps (default: the gait's)")
    walk.add_argument("--saturate", action="store_true", help="clip torques at the NAO effort limits")
    walk.add_argument("--perturb", type=float, default=0.0, help="random initial-posture offset, rad (default 0)")
    walk.add_argument("--seed", type=int, default=0, help="seed of --perturb (default 0)")
    walk.add_argument("--out", type=Path, default=Path("naodyn-walk"), help="output folder (default ./naodyn-walk/)")
    walk.add_argument("--no-html", action="store_true", help="skip the Meshcat HTML recording")
    walk.add_argument(
        "--compare",
        action="store_true",
        help="also run the balance comparison (cycloidal vs preview, three mass models) into the summary",
    )
    walk.set_defaults(run=_walk)
    view = sub.add_parser("view", help="show a saved walk in a live meshcat viewer, or write its HTML recording")
    view.add_argument("result", type=Path, help="a walk result (.npz) written by naodyn walk")
    view.add_argument(
        "--html", type=Path, metavar="FILE", help="write the offline HTML recording instead of serving it"
    )
    view.add_argument("--fps", type=float, help="frame rate of the animation (default 30)")
    view.set_defaults(run=_view)
    add_export_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if getattr(args, "model", None) is not None:
            valid = ("thesis-legs", "nao-h25-legs") if args.command == "check" else model.MODELS
            validation.choice("model", args.model, valid)
        if args.command == "walk":
            from naodyn.sim import chain as sim

            validation.choice("controller", args.controller, sim.control.CONTROLLERS)
            validation.choice("integrator", args.integrator, ("auto",) + sim.INTEGRATORS)
            validation.choice("pattern", args.pattern, ("cycloidal", "preview"))
        if getattr(args, "support", None) is not None:
            validation.support(args.support)
        return args.run(args)
    except (NaodynError, OSError) as exc:  # bad input, or a file that cannot be read or written: one line, no traceback
        print(f"naodyn: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
