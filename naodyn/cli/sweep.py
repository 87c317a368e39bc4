"""``naodyn sweep``: run a parameter sweep of the chain walk (a SPEC.toml) and print its summary."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from naodyn.cli import options
from naodyn.errors import UsageError

#: What ``--scheduler`` says in the help.
SCHEDULER_HELP = (
    "where the chunks run: local (default: a Dask cluster of this machine's cores), inline (in this process, no "
    "Dask) or the address of a running dask scheduler, e.g. tcp://HOST:8786"
)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``sweep SPEC.toml [--out DIR] [--scheduler ADDRESS] [--workers N] [--chunk N] [--max-samples N]``."""
    p = subparsers.add_parser("sweep", help="run many walks over varied parameters (a SPEC.toml), resumably")
    p.add_argument("spec", type=Path, metavar="SPEC.toml", help="the sweep: walk, samples and [vary] tables")
    p.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        default=Path("naodyn-sweep"),
        help="output folder (default ./naodyn-sweep/); rerun into it to resume an interrupted sweep",
    )
    p.add_argument("--scheduler", default="local", metavar="ADDRESS", help=SCHEDULER_HELP)
    workers = "worker processes of the local cluster, an integer in [1, 1024] (default: cores)"
    p.add_argument("--workers", metavar="N", help=workers)
    chunk = "walks per task, an integer >= 1 (default: the walks shared evenly by the workers, at most 64)"
    p.add_argument("--chunk", metavar="N", help=chunk)
    options.add_max_samples(p)
    p.set_defaults(run=options.capped(run))
    return p


def run(args: argparse.Namespace) -> int:
    """Check the spec and ``--out``, run the sweep with a progress bar (on a terminal), print its summary."""
    from tqdm import tqdm

    # Dask and the simulators load only for this command: the CLI starts fast
    from naodyn.fileio import outputs
    from naodyn.sweeps import cluster, lock, spec
    from naodyn.sweeps import run as sweep

    outputs.check_folder(args.out, "--out", marker=sweep.MARKER, ignore=(lock.LOCK,))  # at once, before the spec
    workers = None if args.workers is None else options.integer("--workers", args.workers, low=1, high=1024)
    chunk = None if args.chunk is None else options.integer("--chunk", args.chunk, low=1, high=spec.MAX_WALKS)
    if workers is not None and args.scheduler not in cluster.LOCAL:
        raise UsageError(f"--workers {workers} is for the local cluster; omit it with --scheduler {args.scheduler}")
    s = spec.load(args.spec)
    w = s.walk
    print(
        f"naodyn sweep: {args.spec}: {s.count:,} walks ({s.samples.method}) of the {w.gait} gait ({w.pattern}), "
        f"{w.model}, {w.controller}, dt = {w.dt:g} s; scheduler {args.scheduler}"
    )
    with tqdm(total=s.count, unit="walk", desc="sweeping", leave=False, disable=None) as bar:

        def progress(done: int, total: int) -> None:
            bar.update(done - bar.n)

        report, written = sweep.run(s, args.out, args.scheduler, workers, chunk, progress)
    print(
        f"{report['walks']:,} walks: {report['walks_run']:,} run now, {report['walks_reused']:,} from earlier chunks; "
        f"{report['diverged']:,} diverged, {report['rejected']:,} rejected by the gait, "
        f"{report['admissible']:,} admissible throughout"
    )
    damaged = report["chunks_damaged"]
    if damaged:
        print(f"{len(damaged):,} damaged chunk files removed and their walks run again: {'; '.join(damaged.values())}")
    for which in ("best", "worst"):
        b = report[which]
        if b is not None:
            values = ", ".join(f"{k} = {v}" for k, v in b.items() if k not in ("sample", "max_abs_error_rad"))
            shown = f" ({values})" if values else ""
            print(f"{which} max |error|: sample {b['sample']}{shown}: {1e3 * b['max_abs_error_rad']:.3f} mrad")
    ranked = [f"{p} {rho:+.2f}" for p, rho in report["influence"] if rho is not None]
    if ranked:
        print(f"influence on max |error| (Spearman rho): {', '.join(ranked)}")
    print(f"wall time {report['wall_time_s']:.1f} s (chunks of {report['chunk']} walks)")
    for path in written.values():
        print(f"wrote {path}")
    return 0
