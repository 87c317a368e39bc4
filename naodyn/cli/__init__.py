"""The ``naodyn`` command: one module per subcommand (``info``, ``check``, ``walk``, ``view``, ``export``,
``verify``, ``sweep``).

Every subcommand prints what it did and where it wrote its files. Bad input (an unknown model or option value, an
output that cannot be written) prints one line, ``naodyn: error: ...``, and exits with status 2 — never a
traceback. Ctrl-C prints ``naodyn: interrupted`` and exits with status 130, leaving earlier outputs as they were
(:mod:`naodyn.fileio.outputs`). Any other exception is a bug: it prints one line, ``naodyn: internal error: TYPE:
MESSAGE; rerun with --debug for the traceback``, and exits with status 1; ``--debug`` prints the traceback instead.
naodyn's warnings (the symbolic cache's :class:`~naodyn.errors.UnusableCacheWarning`) print as one line too,
``naodyn: warning: ...``, not in Python's two-line format (file, line, and the source line of the call).
"""

from __future__ import annotations

import argparse
import sys
import traceback
import warnings
from collections.abc import Callable, Sequence
from typing import NoReturn, TextIO

from naodyn.errors import NaodynError, UnusableCacheWarning, UsageError

#: Exit status of an unexpected exception (a bug), of bad input, and of Ctrl-C (128 + SIGINT).
EXIT_INTERNAL, EXIT_ERROR, EXIT_INTERRUPTED = 1, 2, 130


class _Parser(argparse.ArgumentParser):
    """argparse with its errors as :class:`~naodyn.errors.UsageError`: one line like every other bad input (argparse
    itself prints the usage and exits); the subcommands' parsers are of this class too."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see {self.prog} -h)")


#: The warnings naodyn issues on purpose, which the command prints on one line; others (a library's deprecation)
#: are left to Python's filters and printing.
_OWN_WARNINGS = (UnusableCacheWarning,)


def _one_line(show: Callable[..., None]) -> Callable[..., None]:
    """:func:`warnings.showwarning` of the ``naodyn`` command: naodyn's own warnings as ``naodyn: warning: MESSAGE``
    on one line (where it was issued left out, as in the error lines); any other through ``show``."""

    def show_warning(
        message: Warning | str,
        category: type[Warning],
        filename: str,
        lineno: int,
        file: TextIO | None = None,
        line: str | None = None,
    ) -> None:
        if not issubclass(category, _OWN_WARNINGS):
            show(message, category, filename, lineno, file, line)
            return
        text = " ".join(str(message).split())
        print(f"naodyn: warning: {text}", file=sys.stderr if file is None else file, flush=True)

    return show_warning


def build_parser() -> argparse.ArgumentParser:
    """The parser of every subcommand; the parsed arguments run their command (``args.run(args)``)."""
    from naodyn.cli import (
        check,
        export,
        info,
        sweep,
        verify,
        view,
        walk,
    )  # in main's reach: a Ctrl-C while importing is handled
    from naodyn.version import __version__

    parser = _Parser(prog="naodyn", description="Rigid-body dynamics of the NAO legs (Pinocchio).")
    parser.add_argument("--version", action="version", version=f"naodyn {__version__}")
    debug = "on an unexpected error (a bug), print its traceback instead of one line"
    parser.add_argument("--debug", action="store_true", help=debug)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in (info, check, walk, view, export, verify, sweep):
        # also after the command name; SUPPRESS keeps a --debug given before it
        command.add_parser(sub).add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=debug)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``naodyn`` with ``argv`` (default: the command line); returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    with warnings.catch_warnings():  # the filters stay the user's (-W, PYTHONWARNINGS); only the printing is ours
        warnings.showwarning = _one_line(warnings.showwarning)
        return _run(argv)


def _run(argv: list[str]) -> int:
    """Parse ``argv`` and run its command; every outcome as its exit status (the module docstring)."""
    args = None
    try:
        args = build_parser().parse_args(argv)
        return args.run(args)
    except KeyboardInterrupt:  # Ctrl-C: the writers have already put the earlier outputs back
        print("naodyn: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (NaodynError, OSError) as exc:  # bad input, or a file that cannot be read or written: one line, no traceback
        print(f"naodyn: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except Exception as exc:  # a bug: the last resort, after every specific check
        if args.debug if args is not None else "--debug" in argv:
            traceback.print_exc()
        else:
            message = " ".join(str(exc).split())  # one line
            print(
                f"naodyn: internal error: {type(exc).__name__}: {message}; rerun with --debug for the traceback",
                file=sys.stderr,
            )
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
