"""The generated blocks of the documentation pages: the Markdown between two markers,

    <!-- report:NAME -->
    ... (generated: do not edit by hand) ...
    <!-- /report:NAME -->

in exactly one page of the documentation folder (docs/, the MkDocs site).  A block is found by
its name, whatever page holds it, so a section moves between pages with its markers alone.
gptc report (gptc_studies/report.py) computes the blocks; ``gptc global --domain --docs`` and
``gptc guarantee --docs`` write theirs through :func:`write`.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Dict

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


def page_of(name: str, docs: Path = DOCS) -> Path:
    """The page (a ``*.md`` file anywhere under ``docs``) holding the block ``name``.  Raises
    KeyError when no page or more than one holds its opening marker.

    name: the block's name; docs: the documentation folder."""
    marker = f"<!-- report:{name} -->"
    pages = sorted(p for p in docs.rglob("*.md") if marker in p.read_text())
    if len(pages) != 1:
        where = ", ".join(str(p) for p in pages) or "none"
        raise KeyError(f"{docs}: expected one page with '{marker}', found {len(pages)} ({where})")
    return pages[0]


def write(blocks: Dict[str, str], docs: Path = DOCS) -> Dict[str, Path]:
    """Write each block of ``blocks`` (name -> Markdown) into its page, each page atomically
    (a temporary file, then a rename) and only when its text changes; the text outside the
    markers stays as it is.  Returns the page of each name.

    blocks: the new Markdown of each block; docs: the documentation folder."""
    pages = {name: page_of(name, docs) for name in blocks}
    for page in set(pages.values()):
        text = page.read_text()
        new = text
        for name, markdown in blocks.items():
            if pages[name] == page:
                new = replace(new, name, markdown)
        if new != text:
            tmp = page.with_name(page.name + ".tmp")
            tmp.write_text(new)
            os.replace(tmp, page)
    return pages
