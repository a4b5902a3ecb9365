"""Autodoc for docstrings written in Markdown: the environments' (Gymnasium's format: ``## Action Space``, tables).

autodoc reads every docstring as reStructuredText.  A docstring with a Markdown heading
(a line starting ``## ``) is instead handed whole to the ``markdown`` directive defined
here, which parses it with MyST: its headings become rubrics (a section cannot sit
inside an object's description) and its Sphinx roles (``:class:`X```) MyST roles.
"""

from __future__ import annotations

import re

from docutils import nodes
from docutils.parsers.rst import Directive
from docutils.utils import new_document

#: A Sphinx role in reStructuredText form, ``:class:`X``` or ``:py:func:`f```.
ROLE = re.compile(r"(?<![\w`{]):((?:[a-z]+:)?[a-z]+):`([^`]+)`")
HEADING = re.compile(r"^(#{1,6}) +(.+?) *$")
FENCE = re.compile(r"^\s*(```|~~~)")


def myst_roles(text: str) -> str:
    """``:class:`X``` -> ``{class}`X``` outside code fences (MyST's form of a role)."""
    out, fenced = [], False
    for line in text.splitlines():
        if FENCE.match(line):
            fenced = not fenced
        out.append(line if fenced else ROLE.sub(r"{\1}`\2`", line))
    return "\n".join(out)


def headings_as_rubrics(text: str) -> str:
    """Markdown headings -> MyST ``rubric`` directives, outside code fences."""
    out, fenced = [], False
    for line in text.splitlines():
        if FENCE.match(line):
            fenced = not fenced
        m = None if fenced else HEADING.match(line)
        out.append(f"```{{rubric}} {m.group(2)}\n```" if m else line)
    return "\n".join(out)


def is_markdown(lines: list[str]) -> bool:
    """Whether a docstring is Markdown: it has a ``## `` heading outside a code fence."""
    fenced = False
    for line in lines:
        if FENCE.match(line):
            fenced = not fenced
        elif not fenced and line.startswith("## "):
            return True
    return False


class MarkdownDirective(Directive):
    """``.. markdown::`` with Markdown content: parsed by MyST into the current document."""

    has_content = True

    def run(self):
        from myst_parser.parsers.sphinx_ import MystParser

        text = headings_as_rubrics(myst_roles("\n".join(self.content)))
        settings = self.state.document.settings
        doc = new_document(self.state.document["source"], settings)
        doc.reporter = self.state.document.reporter
        MystParser().parse(text, doc)
        container = nodes.container(classes=["markdown-docstring"])
        container.extend(doc.children)
        return [container]


def _process_docstring(app, what, name, obj, options, lines):
    if lines and is_markdown(lines):
        body = ["   " + line if line.strip() else "" for line in lines]
        lines[:] = [".. markdown::", "", *body, ""]


def setup(app):
    app.add_directive("markdown", MarkdownDirective)
    app.connect("autodoc-process-docstring", _process_docstring)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "version": "1"}
