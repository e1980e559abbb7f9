"""The generated blocks of the documentation pages: the Markdown between two markers,

    <!-- report:NAME -->
    ... (generated: do not edit by hand) ...
    <!-- /report:NAME -->

in exactly one page of the documentation folder (docs/, the MkDocs site).  A block is found by
its name, whatever page holds it, so a section moves between pages with its markers alone.
gptc report (gptc_studies/report.py) computes the blocks; ``gptc global --domain --docs`` and
``gptc guarantee --docs`` write theirs through :func:`write`.  A page that cannot be read (not
a regular file, larger than 16 MiB, not UTF-8) is a ProblemsError naming it.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Dict, List, Tuple

from master import outputs
from master.archive import read_bounded
from master.errors import ProblemsError

MAX_PAGE_BYTES = 16 * 2 ** 20

#: the documentation folder of the project (mkdocs.yml's docs_dir)
DOCS = Path(__file__).resolve().parent.parent / "docs"


def _pattern(name: str) -> re.Pattern:
    return re.compile(rf"(<!-- report:{name} -->\n)(.*?)(<!-- /report:{name} -->)", re.S)


def extract(text: str, name: str) -> str:
    """The Markdown between the markers of block ``name`` in ``text`` (without the blank lines
    around it).  Raises KeyError when the markers are missing or appear more than once.

    text: a page's text; name: the block's name."""
    found = _pattern(name).findall(text)
    if len(found) != 1:
        raise KeyError(f"expected one '<!-- report:{name} -->' ... '<!-- /report:{name} -->' "
                       f"block, found {len(found)}")
    return found[0][1].strip("\n")


def replace(text: str, name: str, markdown: str) -> str:
    """``text`` with the block ``name`` replaced by ``markdown``, set off from the markers by
    blank lines (so that a table ends before the closing marker).

    text: a page's text; name: the block's name; markdown: the new content."""
    extract(text, name)  # exactly one block
    body = "\n" + markdown.strip("\n") + "\n\n"
    return _pattern(name).sub(lambda m: m.group(1) + body + m.group(3), text)


def text_of(page: Path) -> str:
    """The text of a documentation page; ProblemsError (one line naming it) when it cannot be
    read.  page: the file."""
    try:
        raw = read_bounded(page, MAX_PAGE_BYTES)
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProblemsError([f"{page}: not UTF-8 text (byte {raw[exc.start]:#04x} at offset "
                             f"{exc.start})"]) from None
    except OSError as exc:
        raise ProblemsError([f"{page}: cannot read it: {exc.strerror or exc}"]) from None
    except ValueError as exc:  # not a regular file, too large
        raise ProblemsError([f"{page}: cannot read it: {exc}"]) from None


def page_of(name: str, docs: Path = DOCS) -> Path:
    """The page (a ``*.md`` file anywhere under ``docs``) holding the block ``name``.  Raises
    KeyError when no page or more than one holds its opening marker, ProblemsError when a page
    cannot be read (:func:`text_of`).

    name: the block's name; docs: the documentation folder."""
    marker = f"<!-- report:{name} -->"
    pages = sorted(p for p in docs.rglob("*.md") if marker in text_of(p))
    if len(pages) != 1:
        where = ", ".join(str(p) for p in pages) or "none"
        raise KeyError(f"{docs}: expected one page with '{marker}', found {len(pages)} ({where})")
    return pages[0]


def write(blocks: Dict[str, str], docs: Path = DOCS) -> Tuple[Dict[str, Path], List[str]]:
    """Write each block of ``blocks`` (name -> Markdown) into its page, each page atomically
    and only when its text changes (master.outputs.write_all: a page that cannot be written
    goes to a fallback file); the text outside the markers stays as it is.  Returns the page
    of each name and one line per page not written where asked.

    blocks: the new Markdown of each block; docs: the documentation folder."""
    pages = {name: page_of(name, docs) for name in blocks}
    files = {}
    for page in sorted(set(pages.values())):
        text = text_of(page)
        new = text
        for name, markdown in blocks.items():
            if pages[name] == page:
                new = replace(new, name, markdown)
        if new != text:
            files[page] = (lambda f, new=new: f.write(new), False)
    return pages, outputs.write_all(files)[1]
