"""The ``qfree`` command line: the only reader of ``argparse`` in qfree. One module a command
(:mod:`~sim.cli.plan`, :mod:`~sim.cli.scenes`, :mod:`~sim.cli.cspace`, :mod:`~sim.cli.run`,
:mod:`~sim.cli.check`, :mod:`~sim.cli.compare`, :mod:`~sim.cli.architectures`, :mod:`~sim.cli.benchmark`),
each with ``add(subparsers)`` (its options, each help line naming its default and unit) and ``main(args)``
(the arguments turned into the typed options of the library call it makes, and that call's result
printed); :mod:`~sim.cli.args` holds what they share, and ``__main__`` makes ``python -m sim.cli`` the
``qfree`` command. Each command imports the simulator only when it runs, so ``qfree --version`` and
``qfree plan`` start light.

What this package may import: every room of ``sim/`` and the other interfaces (:mod:`sim.api`,
:mod:`sim.check`).

Exit codes (:mod:`sim.constants`): 0 success; 2 bad input (one line on stderr naming file, field and
problem); 3 no path, an invalid start or goal, or a goal the agent declared unreachable; 4 a run that did not
reach the goal or whose Q_free checks failed; 5 a sweep with episodes that gave no result; 130/143
interrupted; 70 an internal error (``QFREE_DEBUG=1`` adds its traceback).
"""

from __future__ import annotations

import argparse
import os
import sys

from planner import compiled
from planner.errors import QfreeError
from planner.scene import printable
from sim.cli import architectures, benchmark, check, compare, cspace, plan, run, scenes
from sim.cli.args import Parser, Version
from sim.constants import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_SIGINT, EXIT_SIGTERM
from sim.output.files import Terminated, handle_sigterm, unwritable

COMMANDS = (plan, scenes, cspace, run, check, compare, architectures, benchmark)
"""The commands, in the order ``qfree --help`` lists them."""
VALUE_OPTIONS_MAY_START_WITH_DASH = ("--footprint", "--start", "--goal", "--bounds")
"""Options whose value may begin with '-' (a centred footprint starts with a negative x; a map's start,
goal and bounds are often at negative coordinates)."""


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="qfree", description="C-space, visibility graphs, PyBullet runs and Bug agents.")
    parser.add_argument(
        "--version",
        action=Version,
        help="print the version, the git commit (from a checkout) and the source digest, and exit",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS:
        command.add(sub)
    return parser


def _join_dashed_values(argv: list[str]) -> list[str]:
    """``--footprint -0.3,...`` as ``--footprint=-0.3,...``: argparse takes a value starting with '-' for
    an option unless it looks like a plain negative number."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        if argv[i] in VALUE_OPTIONS_MAY_START_WITH_DASH and i + 1 < len(argv):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


RESUMABLE = ("compare", "architectures", "benchmark")
"""Commands whose sweep keeps the episodes it finished when interrupted, for ``--resume``."""


def _stopped(how: str, args) -> str:
    """The line an interrupted command ends with; a sweep's says that ``--resume`` finishes it."""
    line = f"{how}: nothing half-written was left"
    if getattr(args, "command", None) in RESUMABLE:
        line += (
            f"; the episodes finished so far are kept: the same qfree {args.command} command with --resume "
            "runs only the rest"
        )
    return line


def main(argv: list[str] | None = None) -> int:
    args = None
    try:
        handle_sigterm()
        if sys.stderr.isatty():  # a person is watching: say why the first footprint plan takes seconds
            compiled.notice = lambda text: print(f"qfree: {text}", file=sys.stderr, flush=True)
        parser = build_parser()
        words = sys.argv[1:] if argv is None else list(argv)
        if not words:
            parser.print_help(sys.stderr)
            return EXIT_BAD_INPUT
        args = parser.parse_args(_join_dashed_values(words))
        return args.handler(args)
    except QfreeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(_stopped("interrupted (SIGINT)", args), file=sys.stderr)
        return EXIT_SIGINT
    except Terminated:
        print(_stopped("terminated (SIGTERM)", args), file=sys.stderr)
        return EXIT_SIGTERM
    except MemoryError:
        what = f"qfree {args.command}" if getattr(args, "command", None) else "qfree"
        print(
            f"error: {what} ran out of memory: the input is too large for this machine; use fewer or simpler "
            "obstacles (fewer vertices: --tolerance on import), a smaller sweep, or fewer --workers",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    except Exception as exc:
        problem = unwritable(exc) if isinstance(exc, OSError) else None
        if problem is not None:  # an output that could not be written after all: bad input, as before
            print(f"error: {problem}", file=sys.stderr)
            return EXIT_BAD_INPUT
        if os.environ.get("QFREE_DEBUG"):  # the traceback, and the same exit code
            import traceback

            traceback.print_exc()
        print(
            f"error: internal error, please report: {exc.__class__.__name__}: {printable(str(exc), 200)}",
            file=sys.stderr,
        )
        return EXIT_INTERNAL
