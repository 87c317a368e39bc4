"""``naodyn view``: a saved walk in a live meshcat viewer (until Ctrl-C), or its offline HTML recording."""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from pathlib import Path
from typing import Any

from naodyn.cli import options
from naodyn.fileio import outputs
from naodyn.sim.result import Result


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``view RESULT [--html FILE] [--fps FPS] [--host ADDRESS] [--max-samples N]``."""
    p = subparsers.add_parser("view", help="show a saved walk in a live meshcat viewer, or write its HTML recording")
    p.add_argument("result", type=Path, help="a walk result (.npz) written by naodyn walk")
    p.add_argument("--html", type=Path, metavar="FILE", help="write the offline HTML recording instead of serving it")
    p.add_argument("--fps", help="frame rate of the animation, > 0 and at most the result's sample rate (default 30)")
    p.add_argument(
        "--host",
        metavar="ADDRESS",
        help="IP address (or localhost) the live viewer is served on (default 127.0.0.1: this machine only). "
        "RISK: meshcat has no authentication; with another address, e.g. 0.0.0.0 (every interface), anyone who can "
        "reach it can open and drive the viewer. Not used by --html",
    )
    options.add_max_samples(p)
    p.set_defaults(run=options.capped(run))
    return p


def run(args: argparse.Namespace) -> int:
    """Write the recording (``--html``), or serve the live viewer until Ctrl-C.

    ``--fps`` is checked by the viewer, before anything is drawn or served: a finite rate in (0, the result's
    sample rate], and the number of frames against the sample cap (``--max-samples``); ``--host`` must be an IP
    literal or ``localhost`` (checked before the result is read), and one that is not a loopback address is warned
    about."""
    from naodyn import viz  # meshcat (and IPython) load only for this command
    from naodyn.viz import server

    host = server.DEFAULT_HOST if args.host is None else server.check_host(args.host)
    fps = viz.FPS if args.fps is None else options.number(args.fps)
    if args.html is not None:
        outputs.check_file(args.html, "--html")  # before the result is read and the scene built
    result = Result.load(args.result)
    if args.html is not None:
        start = time.perf_counter()
        path = viz.record_html(result, args.html, fps=fps)
        size = path.stat().st_size / 1e6
        print(
            f"wrote {path} ({size:.1f} MB, {len(viz.frame_rows(result.t, fps))} frames at {fps:g} fps, "
            f"{time.perf_counter() - start:.1f} s)"
        )
        return 0
    with viz.show(result, fps=fps, host=host) as session:
        if not server.is_loopback(host):
            print(f"naodyn: warning: the viewer listens on {host}; {server.HOST_RISK}", file=sys.stderr, flush=True)
        print(f"meshcat viewer of {args.result}: {session.url}", flush=True)
        print("press Ctrl-C to stop", flush=True)
        with contextlib.suppress(KeyboardInterrupt):
            while True:
                time.sleep(3600)
    print("viewer stopped")
    return 0
