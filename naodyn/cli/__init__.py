"""The ``naodyn`` command: one module per subcommand (``info``, ``check``, ``walk``, ``view``, ``export``).

Every subcommand prints what it did and where it wrote its files. Bad input (an unknown model or option value)
prints one line, ``naodyn: error: ...``, and exits with status 2 — never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from naodyn import __version__
from naodyn.cli import check, export, info, view, walk
from naodyn.errors import NaodynError


def build_parser() -> argparse.ArgumentParser:
    """The parser of every subcommand; the parsed arguments run their command (``args.run(args)``)."""
    parser = argparse.ArgumentParser(prog="naodyn", description="Rigid-body dynamics of the NAO legs (Pinocchio).")
    parser.add_argument("--version", action="version", version=f"naodyn {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in (info, check, walk, view, export):
        command.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``naodyn`` with ``argv`` (default: the command line); returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (NaodynError, OSError) as exc:  # bad input, or a file that cannot be read or written: one line, no traceback
        print(f"naodyn: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
