"""``naodyn export naoqi|webots|csv|npz``: a gait's references or a simulated walk, written for the real NAO
(NAOqi JSON), Webots (``.motion``) or as a table (:mod:`naodyn.io`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from naodyn import gait, validation
from naodyn.errors import OutOfRange
from naodyn.io import (
    DEFAULT_TOLERANCE,
    FORMATS,
    Motion,
    Result,
    check_time_scale,
    check_tolerance,
    export_csv,
    export_naoqi,
    export_npz,
    export_webots,
    outputs,
)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``export FORMAT [--gait SPEC | --result FILE] --out FILE [--time-scale auto|FACTOR]
    [--tolerance RAD] [--dt S] [--signal q|q_ref]``; the parsed arguments run :func:`run` (``args.run(args)``)."""
    p = subparsers.add_parser(
        "export",
        help="write a walk for the real NAO (NAOqi JSON), Webots (.motion), or as a CSV/NPZ table",
        description="Export a walk, checked against NAO's joint and velocity limits (naoqi, webots).",
    )
    p.add_argument("format", metavar="FORMAT", help=f"one of {', '.join(FORMATS)}")
    p.add_argument(
        "--gait",
        help="table6.1, table7.1 or FILE.toml: export the gait's joint references "
        "(default table7.1, the thesis' robot experiment)",
    )
    p.add_argument("--result", help="RESULT.npz: export a simulated walk instead (see --signal)")
    p.add_argument("--signal", help="with --result: q (simulated positions, default) or q_ref (its references)")
    p.add_argument("--out", required=True, type=Path, help="output file")
    p.add_argument(
        "--time-scale",
        help="naoqi/webots: slow-down factor > 0, or auto (smallest that fits the velocity limits); default 1",
    )
    p.add_argument("--tolerance", help=f"naoqi/webots: key thinning tolerance in rad (default {DEFAULT_TOLERANCE})")
    p.add_argument("--dt", help="with --gait: sampling period of the references in s (default 0.001)")
    p.set_defaults(run=run)
    return p


def _number(text: str) -> float | str:
    """The number an option's text spells, or the text itself (which the scalar checks then refuse by name)."""
    try:
        return float(text)
    except ValueError:
        return text


def _motion(args: argparse.Namespace) -> Motion:
    """The motion to export: ``--result`` (its ``--signal``), else the references of ``--gait`` every ``--dt``."""
    if args.result is not None:
        if args.gait is not None:
            raise OutOfRange("--gait", args.gait, "omitted when --result is given (one source per export)")
        if args.dt is not None:
            raise OutOfRange("--dt", args.dt, "omitted with --result (a result has its own sampling)")
        signal = "q" if args.signal is None else args.signal
        return Motion.from_result(Result.load(args.result), signal, source=f"result {args.result}")
    if args.signal is not None:
        raise OutOfRange("--signal", args.signal, "omitted with --gait (it selects a --result signal)")
    spec = "table7.1" if args.gait is None else args.gait
    dt = 0.001 if args.dt is None else validation.real("--dt", _number(args.dt), low=0, low_open=True, unit="s")
    refs = gait.references(gait.parameters(spec), dt)
    return Motion.from_references(refs, source=f"gait {spec}, references every {dt:g} s ({refs.model})")


def run(args: argparse.Namespace) -> int:
    """Build the motion, export it, print what was written (and the time scale when it is ``auto``)."""
    validation.choice("export format", args.format, FORMATS)
    if args.format in ("csv", "npz") and (args.time_scale is not None or args.tolerance is not None):
        option = "--time-scale" if args.time_scale is not None else "--tolerance"
        raise OutOfRange(option, args.time_scale or args.tolerance, "omitted for csv/npz (they write the dense motion)")
    time_scale = 1.0 if args.time_scale is None else check_time_scale(_number(args.time_scale), "--time-scale")
    tolerance = DEFAULT_TOLERANCE if args.tolerance is None else check_tolerance(_number(args.tolerance), "--tolerance")
    outputs.check_file(args.out, "--out")  # before the motion is built; the writers replace the file atomically
    motion = _motion(args)
    if args.format == "csv":
        report = export_csv(motion, args.out)
    elif args.format == "npz":
        report = export_npz(motion, args.out)
    else:
        writer = export_naoqi if args.format == "naoqi" else export_webots
        report = writer(motion, args.out, time_scale=time_scale, tolerance=tolerance)
        if report.time_scale_mode == "auto":
            print(f"time scale {report.time_scale:g} (auto: the walk slowed uniformly to fit NAO's velocity limits)")
    for line in report.summary():
        print(line)
    return 0
