"""``naodyn sweep``: run a parameter sweep of the chain walk (a SPEC.toml) and print its summary."""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any

from naodyn.cli import options
from naodyn.errors import OutOfRange, UsageError
from naodyn.sweeps import security

#: What ``--scheduler`` says in the help.
SCHEDULER_HELP = (
    "where the chunks run: local (default: a Dask cluster of this machine's cores, on 127.0.0.1 with TLS "
    "certificates of its own, so no other worker can join it), inline (in this process, no Dask) or the address of "
    "a running dask scheduler: tls://HOST:8786 (with --security FILE or Dask's TLS configuration) or tcp://HOST:8786 "
    f"(warned about: {security.PLAIN_RISK})"
)
#: What ``--security`` says in the help.
SECURITY_HELP = (
    "the certificates for a tls:// scheduler: a TOML file of ca_file, cert and key (PEM files, paths relative to "
    "it); default: Dask's configuration (distributed.comm.tls.ca-file, distributed.comm.tls.client.cert and .key)"
)
#: What ``--dashboard`` says in the help.
DASHBOARD_HELP = (
    "serve the local cluster's Dask dashboard on HOST:PORT (an IP address or localhost; port 0: a free one), e.g. "
    f"127.0.0.1:8787; default: no dashboard ({security.DASHBOARD_RISK}; an address off this machine is warned about)"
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
    p.add_argument("--security", type=Path, metavar="FILE", help=SECURITY_HELP)
    p.add_argument("--dashboard", metavar="ADDRESS", help=DASHBOARD_HELP)
    workers = "worker processes of the local cluster, an integer from 1 to this machine's cores (default: cores)"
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
    scheduler = _scheduler(args.scheduler)
    workers = None if args.workers is None else _workers(args.workers)
    chunk = None if args.chunk is None else options.integer("--chunk", args.chunk, low=1, high=spec.MAX_WALKS)
    if workers is not None and scheduler not in cluster.LOCAL:
        raise UsageError(f"--workers {workers} is for the local cluster; omit it with --scheduler {scheduler}")
    if args.security is not None and not scheduler.startswith("tls://"):
        raise UsageError(f"--security is for a tls:// scheduler; omit it with --scheduler {scheduler}")
    if args.dashboard is not None and scheduler != "local":
        raise UsageError(f"--dashboard is for the local cluster; omit it with --scheduler {scheduler}")
    dashboard = None if args.dashboard is None else _dashboard(args.dashboard)
    certificates = None if args.security is None else security.load(args.security)
    s = spec.load(args.spec)
    w = s.walk
    print(
        f"naodyn sweep: {args.spec}: {s.count:,} walks ({s.samples.method}) of the {w.gait} gait ({w.pattern}), "
        f"{w.model}, {w.controller}, dt = {w.dt:g} s; scheduler {scheduler}"
    )
    with tqdm(total=s.count, unit="walk", desc="sweeping", leave=False, disable=None) as bar:

        def progress(done: int, total: int) -> None:
            bar.update(done - bar.n)

        with warnings.catch_warnings():  # said once, on one line, below
            warnings.simplefilter("ignore", security.PlainScheduler)
            if scheduler.startswith("tcp://"):
                print(f"naodyn: warning: {scheduler}: {security.PLAIN_RISK}", file=sys.stderr, flush=True)
            report, written = sweep.run(s, args.out, scheduler, workers, chunk, progress, certificates, dashboard)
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


def _scheduler(text: str) -> str:
    """``--scheduler``: inline, local, or a tls:// or tcp:// address (:func:`naodyn.sweeps.cluster.check_scheduler`)."""
    from naodyn.sweeps import cluster

    try:
        return cluster.check_scheduler(text)
    except OutOfRange as exc:
        raise UsageError(f"--scheduler {text!r} is not a scheduler; valid: {exc.valid}") from None


def _workers(text: str) -> int:
    """``--workers``: an integer from 1 to this machine's cores (more processes would only share them, each with
    the memory of a naodyn)."""
    from naodyn.sweeps import cluster

    n = options.integer("--workers", text, low=1)
    high = cluster.max_workers()
    if n > high:
        raise OutOfRange("--workers", n, f"an integer in [1, {high}] (this machine's cores)")
    return n


def _dashboard(text: str) -> str:
    """``--dashboard HOST:PORT``: the host checked as the viewer's ``--host`` is
    (:func:`naodyn.viz.server.check_host`), the port in [0, 65535]; an address off this machine is warned about."""
    from naodyn.viz import server

    host, colon, port = text.rpartition(":")
    if not colon:
        raise UsageError(f"--dashboard {text!r} is not HOST:PORT; valid: e.g. 127.0.0.1:8787 (port 0: a free one)")
    host = server.check_host(host.strip().removeprefix("[").removesuffix("]"))
    number = options.integer("--dashboard port", port, low=0, high=65535)
    if not server.is_loopback(host):
        warning = f"naodyn: warning: the Dask dashboard listens on {host}; {security.DASHBOARD_RISK}"
        print(warning, file=sys.stderr, flush=True)
    return f"[{host}]:{number}" if ":" in host else f"{host}:{number}"
