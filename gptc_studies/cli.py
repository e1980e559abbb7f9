"""gptc: FMI 2.0 and 3.0 co-simulation of the adaptive global predefined-time controller (Ding,
Shi & Wei, Aerospace 2025): build the FMUs, run scenarios, and the paper's studies.

Every subcommand is a module that contributes its own parser (``add_arguments``, the pattern of
pythonfmu's ``create_command_parser``) and ``execute`` (master/cli.py); ``gptc SUBCOMMAND
--help`` shows its whole description.  ``python master/run.py`` is the generic master's run on
its own (the same as ``gptc run`` without the paper's plot and --guarantee).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import List, Optional

from master import cli

#: subcommand -> module (imported when the command line is built)
COMMANDS = {
    "build": "gptc_studies.build",
    "run": "gptc_studies.run",
    "ssp": "master.ssp",
    "compare": "gptc_studies.compare",
    "sensitivity": "gptc_studies.sensitivity",
    "sweep": "gptc_studies.sweep.cli",
    "tune": "gptc_studies.tune.cli",
    "guarantee": "gptc_studies.guarantee.cli",
    "global": "gptc_studies.global_study",
    "report": "gptc_studies.report",
    "hosts": "gptc_studies.interop.hosts",
}


def build_parser(only: Optional[str] = None) -> argparse.ArgumentParser:
    """The ``gptc`` command line: one subparser per entry of COMMANDS, built by its module.

    only: build that subcommand's parser alone (the modules of the others are not imported:
    a run imports no more of the project than it needs); default: all of them."""
    parser = cli.parser(__doc__, prog="gptc")
    subs = parser.add_subparsers(dest="command", metavar="SUBCOMMAND", required=True)
    for name, module_name in COMMANDS.items():
        if only is not None and name != only:
            continue
        module = importlib.import_module(module_name)
        sub = subs.add_parser(name, help=cli.summary(module.__doc__),
                              description=cli.plain(module.__doc__),
                              formatter_class=argparse.RawDescriptionHelpFormatter,
                              parents=cli.parents_of(module), allow_abbrev=False)
        module.add_arguments(sub)
        sub.set_defaults(_command=module, _parser=sub)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    """``gptc SUBCOMMAND ...``; returns the subcommand's exit status.  argv: the arguments
    (default: sys.argv[1:])."""
    argv = sys.argv[1:] if argv is None else list(argv)
    only = argv[0] if argv and argv[0] in COMMANDS else None
    args = build_parser(only).parse_args(argv)
    return cli.run_command(args._command, args._parser, args)
