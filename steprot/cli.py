"""The ``steprot`` command: one subcommand per job.

Each subcommand lives in its own module exposing ``add_arguments(parser)`` and
``run(args) -> int``; only the module of the subcommand asked for is imported (``steprot
--help`` lists them from :data:`COMMANDS` alone), so a missing optional extra (viewer,
cluster) only affects the subcommand that needs it, and a quick one does not wait for
MuJoCo or the campaign's figures to load.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

from steprot import __version__
from steprot.errors import SteprotError
from steprot.options import OneLineParser

# name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "bench": ("steprot.apps.bench", "time the MPC iteration (build and solve) per QP solver"),
    "walk": (
        "steprot.apps.walk",
        "walk a robot (Talos, G1) through a scenario in MuJoCo (whole-body IK)",
    ),
    "envelope": (
        "steprot.apps.envelope",
        "asked against achieved motion over a grid of constant references: the envelope",
    ),
    "pushes": (
        "steprot.apps.pushes",
        "the push-recovery table: the largest push a robot walks out of, by direction and phase",
    ),
    "executability": (
        "steprot.apps.executability",
        "sweep Δθ and turning/crowd cases on the full robot: which rotations it executes",
    ),
    "experiment": (
        "steprot.campaign.cli",
        "run a crowd scenario's campaign (paper §V, Fig. 4, Fig. 5)",
    ),
    "view": (
        "steprot.viewer.cli",
        "replay a saved run in the browser (viser), or export it as a standalone HTML page",
    ),
    "inspect": (
        "steprot.apps.inspect",
        "the last seconds of walk logs: infeasible QPs, CoM speed, landed steps, stance slip",
    ),
    "pool": (
        "steprot.apps.pool",
        "pool `steprot walk --crowd all --json` outputs into one row of the crowd tables",
    ),
    "report": ("steprot.apps.report", "regenerate docs/results/*.md and the README's results"),
}


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser: every subcommand listed, the options of the one ``argv`` names.

    Args:
        argv: The command line (default: ``sys.argv[1:]``); only the module of the subcommand
            it names is imported, to add that subcommand's options.
    """
    chosen = command_name(sys.argv[1:] if argv is None else argv)
    parser = OneLineParser(
        prog="steprot",
        description="Biped walking MPC with adaptive footstep rotation (Bohórquez & Wieber, "
        "IROS 2018).",
    )
    parser.add_argument("--version", action="version", version=f"steprot {__version__}")
    parser.add_argument(
        "-v", "--verbose", action="count", default=0, help="more log output (-v info, -vv debug)"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    sub.required = True
    for name, (module_name, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == chosen:
            importlib.import_module(module_name).add_arguments(p)
        p.set_defaults(_module=module_name)
    return parser


def command_name(argv: Sequence[str]) -> str | None:
    """The subcommand ``argv`` names: its first word that is not an option (``None``: none).

    The top-level options (``--version``, ``-v``) take no value, so the first other word is
    the subcommand.
    """
    return next((word for word in argv if not word.startswith("-")), None)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``steprot`` console script."""
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    level = logging.WARNING - 10 * min(args.verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    module = importlib.import_module(args._module)
    try:
        return int(module.run(args) or 0)
    except SteprotError as e:
        print(f"steprot {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"steprot {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
