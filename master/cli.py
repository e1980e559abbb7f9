"""Command-line conventions shared by every command (``gptc <subcommand>``, ``python
master/run.py``, benchmarks/*.py).

A command is a module with a docstring (its ``--help`` text, shown whole as plain text: the reST
markup ````code```` and ``:func:`name``` removed, the line breaks kept), ``add_arguments(parser)``
(its options, added to a parser it is given: the pattern of pythonfmu's
``create_command_parser``), ``execute(args) -> int`` (the exit status) and optionally
``PARENTS``, factories of the parent parsers whose shared options it takes (below).  A command
runs either on its own (:func:`command_main`) or as a subcommand of ``gptc``
(gptc_studies/cli.py); both build the same parser.  An invalid combination of options raises
:class:`master.errors.UsageError` in ``execute`` and ends as argparse's usage error (exit 2);
any other problem is one line ``error: <subject>: <problem>`` on stderr (:func:`fail`; the
subject is the scenario or input file), exit 2 for invalid input (nothing run), 1 for a run
or a write that failed.

One name per concept across the commands: ``--output FILE`` a file, ``--output-dir DIR`` a
folder, ``--workers N`` processes, ``--no-progress`` no bar.  Every option states its default.
"""

from __future__ import annotations

import argparse
import re
import sys
from types import ModuleType
from typing import Iterable, List, Optional

from master.errors import UsageError


def plain(doc: str) -> str:
    """A docstring as plain text: ``:role:`target``` -> target, ````code```` -> code.

    doc: the docstring (``None`` gives "")."""
    text = re.sub(r":[a-z]+:`~?([^`]+)`", r"\1", doc or "")
    return re.sub(r"``([^`]+)``", r"\1", text).strip()


def summary(doc: str) -> str:
    """The first sentence of a docstring (a subcommand's line in ``gptc --help``).

    doc: the docstring."""
    first = plain(doc).split("\n\n", 1)[0].replace("\n", " ")
    return first.split(":  ", 1)[0].rstrip(".:")


def parser(doc: str, **kwargs) -> argparse.ArgumentParser:
    """An ArgumentParser whose description is the whole docstring ``doc`` (see :func:`plain`),
    printed with its line breaks.

    doc: the module docstring; kwargs: passed on to argparse.ArgumentParser (e.g. ``prog``);
    abbreviated options are refused unless ``allow_abbrev=True`` is passed."""
    kwargs.setdefault("allow_abbrev", False)  # --out is not silently --output-dir
    return argparse.ArgumentParser(description=plain(doc),
                                   formatter_class=argparse.RawDescriptionHelpFormatter,
                                   **kwargs)


def parents_of(command: ModuleType) -> List[argparse.ArgumentParser]:
    """The parent parsers of a command module (its ``PARENTS`` factories, called).

    command: the module."""
    return [make() for make in getattr(command, "PARENTS", ())]


def command_parser(command: ModuleType, prog: Optional[str] = None) -> argparse.ArgumentParser:
    """The parser of a command module run on its own (see the module docstring).

    command: the module; prog: the program name in the usage line (default: argparse's)."""
    p = parser(command.__doc__, prog=prog, parents=parents_of(command))
    command.add_arguments(p)
    return p


def fail(problems: Iterable[str], subject=None, code: int = 2) -> int:
    """Print each problem as one line ``error: [SUBJECT: ]PROBLEM`` on stderr; returns
    ``code`` (the exit status: 2 invalid input, 1 a failed run or write).

    problems: the lines; subject: what they are about (the scenario file; None: nothing)."""
    head = "error: " if subject is None else f"error: {subject}: "
    for line in problems:
        print(head + line, file=sys.stderr)
    return code


def wrote(paths: Iterable, failed: List[str], subject=None) -> int:
    """Say which files were written ("wrote A, B") and, on stderr, which were not (the lines of
    master.outputs.write_all); returns the exit status: 1 when one was not written where
    asked, else 0.

    paths, failed: what write_all returned; subject: as for :func:`fail`."""
    paths = [str(p) for p in paths]
    if paths:
        print("wrote " + ", ".join(paths))
    return fail(failed, subject, code=1) if failed else 0


def run_command(command: ModuleType, p: argparse.ArgumentParser, args) -> int:
    """``command.execute(args)``, a UsageError turned into ``p``'s usage error (exit 2).

    command: the module; p: the parser that parsed args; args: the parsed arguments."""
    try:
        return command.execute(args)
    except UsageError as exc:
        p.error("; ".join(exc.problems))
    return 2  # not reached: p.error exits


def command_main(command: ModuleType, argv: Optional[List[str]] = None,
                 prog: Optional[str] = None) -> int:
    """Parse ``argv`` with the command's parser and execute it; returns the exit status.

    command: the module; argv: the arguments (default: sys.argv[1:]); prog: the program name
    (default: argparse's)."""
    p = command_parser(command, prog)
    return run_command(command, p, p.parse_args(sys.argv[1:] if argv is None else argv))


# -- parent parsers: the options several commands share ------------------------------------------

def progress_options() -> argparse.ArgumentParser:
    """``--no-progress`` (commands that draw a progress bar on a terminal)."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar even on a terminal (default: a bar on a terminal, "
                        "nothing otherwise)")
    return p


def step_timeout_options() -> argparse.ArgumentParser:
    """``--step-timeout`` (commands that run FMUs isolated, in processes of their own)."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--step-timeout", type=float, metavar="S",
                   help="seconds any one FMI call of an isolated FMU may take before its "
                        "process is killed (default: no limit)")
    return p
