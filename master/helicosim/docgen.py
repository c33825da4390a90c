"""Generated tables in the documentation: a block between the markers
`<!-- BEGIN generated: python -m MODULE -->` and `<!-- END generated -->` is written by MODULE
(`python -m MODULE --update DOC`), and a test checks that it is up to date. The tables come
from the code's own definitions (the key schema, the junction contract), so the
documentation cannot drift from them."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Callable

END_MARK = "<!-- END generated -->"


def begin_mark(module: str) -> str:
    return f"<!-- BEGIN generated: python -m {module} -->\n"


def update(doc_path, module: str, table: str) -> None:
    """Rewrite MODULE's generated block in a Markdown file."""
    doc_path = Path(doc_path)
    text = doc_path.read_text(encoding="utf-8")
    i = text.index(begin_mark(module)) + len(begin_mark(module))
    j = text.index(END_MARK, i)
    doc_path.write_text(text[:i] + table + text[j:], encoding="utf-8")


def main(module: str, table: Callable[[], str], argv=None) -> None:
    """`python -m MODULE` prints the table; `--update DOC` rewrites it in DOC."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) == 2 and argv[0] == "--update":
        update(argv[1], module, table())
    else:
        print(table(), end="")
