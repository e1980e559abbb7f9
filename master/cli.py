"""Command-line conventions shared by the scripts (master/*.py, benchmarks/*.py).

``--help`` shows the script's module docstring whole, as plain text: the reST markup of the
docstrings (````code````, ``:func:`name```) is removed and the line breaks are kept.  Every option
states its default in its own help text.
"""

from __future__ import annotations

import argparse
import re


def plain(doc: str) -> str:
    """A docstring as plain text: ``:role:`target``` -> target, ````code```` -> code.

    doc: the docstring (``None`` gives "")."""
    text = re.sub(r":[a-z]+:`~?([^`]+)`", r"\1", doc or "")
    return re.sub(r"``([^`]+)``", r"\1", text).strip()


def parser(doc: str, **kwargs) -> argparse.ArgumentParser:
    """An ArgumentParser whose description is the whole docstring ``doc`` (see :func:`plain`),
    printed with its line breaks.

    doc: the module docstring; kwargs: passed on to argparse.ArgumentParser (e.g. ``prog``)."""
    return argparse.ArgumentParser(description=plain(doc),
                                   formatter_class=argparse.RawDescriptionHelpFormatter,
                                   **kwargs)
