"""``naodyn check``: the thesis' symbolic Euler-Lagrange model against Pinocchio (exit 1 when it fails)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from naodyn import validation
from naodyn.cli import options
from naodyn.fileio import outputs
from naodyn.models import CHAIN_MODELS

#: The models the symbolic derivation covers.


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``check [--model NAME] [--support SIDE] [--states N] [--seed N] [--tolerance REL] [--no-errata]
    [--no-walk] [--json FILE] [--max-samples N]``."""
    p = subparsers.add_parser("check", help="cross-check the thesis' symbolic Euler-Lagrange model against Pinocchio")
    p.add_argument("--model", default="thesis-legs", help="thesis-legs (default) or nao-h25-legs")
    p.add_argument("--support", help="right or left; default: both")
    p.add_argument("--states", help="number of random states, an integer >= 1 (default 1000); capped by --max-samples")
    p.add_argument("--seed", help=f"random seed, an integer in [0, {options.MAX_SEED}] (default 0)")
    p.add_argument("--tolerance", help="relative tolerance, in (0, 1] (default 1e-9)")
    p.add_argument("--no-errata", action="store_true", help="skip the errata of the printed thesis")
    p.add_argument("--no-walk", action="store_true", help="skip the states along the default walk")
    p.add_argument("--json", type=Path, help="also write the report as JSON to this file")
    options.add_max_samples(p)
    p.set_defaults(run=options.capped(run))
    return p


def run(args: argparse.Namespace) -> int:
    """Check each support side, print the error tables and the verdict; 0 if every side passes, else 1."""
    validation.choice("model", args.model, CHAIN_MODELS)
    if args.support is not None:
        validation.support(args.support)
    states = options.integer("--states", args.states, default=1000, low=1)
    seed = options.seed(args.seed)
    tolerance = options.real("--tolerance", args.tolerance, default=1e-9, low=0, high=1, low_open=True)
    if args.json is not None:
        outputs.check_file(args.json, "--json")  # before the (long) derivation
    from naodyn import gait  # the gait and the symbolic engine load only when asked for
    from naodyn.dynamics.symbolic import crosscheck, thesis

    crosscheck.state_budget(states)  # the sample cap, before any model is loaded

    sides = [args.support] if args.support else list(validation.SUPPORTS)
    crosscheck.prepare(args.model, sides, errata=not args.no_errata)  # the sides' derivations in parallel
    reports = []
    for side in sides:
        print(
            f"{args.model}, {side} support: symbolic Euler-Lagrange model vs Pinocchio at {states} random states "
            f"(seed {seed}) ...",
            flush=True,
        )
        report = crosscheck.check(
            args.model,
            side,
            seed=seed,
            tolerance=tolerance,
            errata=not args.no_errata,
            along=None if args.no_walk else crosscheck.walk_states(gait.references(gait.TABLE_6_1, dt=1e-3), side),
            count=states,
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
                f"  along the Table 6.1 walk ({report.walk_states} {side}-support reference states): "
                f"worst relative {along}"
            )
        verdict = "PASS" if report.passed else "FAIL"
        print(f"  {verdict} (tolerance {tolerance:.0e})")
        if report.errata:
            print(
                "  errata of the printed thesis, each alone, vs the same Pinocchio model "
                "(max |delta tau| N*m by joint):"
            )
            for switch, errors in report.errata.items():
                tag = thesis.ERRATA[switch][0]
                taus = " ".join(f"{x:8.1e}" for x in errors["tau"].absolute)
                print(f"  {tag:>5s} {switch:22s} rel {errors['tau'].worst_relative:8.1e} | {taus}")
    if args.json:
        outputs.write_text(args.json, json.dumps([r.to_dict() for r in reports], indent=2), "--json")
        print(f"wrote {args.json}")
    return 0 if all(r.passed for r in reports) else 1
