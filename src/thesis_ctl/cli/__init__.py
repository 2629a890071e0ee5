"""``thesis-ctl``: list the laws and arms, run one simulation, compare laws, reproduce the
thesis's tables, sweep a grid, cross-check regressors.

One module per command family (:mod:`~thesis_ctl.cli.run`: list and run;
:mod:`~thesis_ctl.cli.compare`: compare and reproduce; :mod:`~thesis_ctl.cli.sweep`;
:mod:`~thesis_ctl.cli.crosscheck`; :mod:`~thesis_ctl.cli.gains`), sharing
:mod:`~thesis_ctl.cli.common` (the parser class, argument types, the output-folder check,
tables). A family adds its sub-commands with
``add_parsers(sub)`` and lists itself in :data:`COMMAND_MODULES`.

Exit codes (:mod:`thesis_ctl.errors`): 0 success; 1 an unexpected internal error (or a run that
raised); 2 bad input — every error of ours (bad robot, law, gain, trajectory, number, output
folder) and every argument error prints one line ``thesis-ctl: error: ...`` (``--debug`` shows
the traceback instead); 3 a run diverged (``run``; ``compare``/``sweep`` when any run did;
``reproduce`` only for a divergence not documented as expected).
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Sequence

from thesis_ctl.cli.common import CliParser, UsageError, parse_set
from thesis_ctl.errors import EXIT_BAD_INPUT, ThesisCtlError

__all__ = ["COMMAND_MODULES", "build_parser", "main", "parse_set"]

EXIT_USAGE = EXIT_BAD_INPUT

#: The modules whose ``add_parsers(sub)`` add sub-commands, in the order --help lists them.
COMMAND_MODULES = (
    "thesis_ctl.cli.run",
    "thesis_ctl.cli.compare",
    "thesis_ctl.cli.crosscheck",
    "thesis_ctl.cli.sweep",
    "thesis_ctl.cli.gains",
)


def build_parser() -> CliParser:
    """The ``thesis-ctl`` argument parser with every sub-command (the docs' CLI reference)."""
    from thesis_ctl import __version__

    parser = CliParser(
        prog="thesis-ctl",
        description="Model-based adaptive and sliding-observer-aided control of robot "
        "manipulators (a 1996 thesis, on Pinocchio). Exit codes: 0 success, 1 internal error, "
        "2 bad input, 3 a run diverged.",
    )
    parser.add_argument("--version", action="version", version=f"thesis-ctl {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(name).add_parsers(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``thesis-ctl`` with ``argv`` (default ``sys.argv[1:]``); return the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:
        print(f"thesis-ctl: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    try:
        return int(args.func(args) or 0)
    except ThesisCtlError as exc:
        if args.debug:
            raise
        print(f"thesis-ctl: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("thesis-ctl: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `thesis-ctl list | head`: the reader left; exit quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
