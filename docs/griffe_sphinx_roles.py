"""A Griffe extension: the docstrings' Sphinx roles as Markdown code for mkdocstrings.

The package's numpydoc docstrings cross-reference with Sphinx roles
(``:func:`carving.run_preset```, ``:mod:`~carving.figures.ice```) and end a
paragraph before a literal block with ``::``.  mkdocstrings renders Markdown, so
this turns each role into inline code (``~`` keeps only the last component, as in
Sphinx) and ``::`` into ``:``.  The source is left untouched.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|class|mod|data|attr|meth|exc|obj|const|ref):`(~?)([^`]+)`")
LITERAL = re.compile(r"(\S)::$", re.M)


def _code(match: re.Match[str]) -> str:
    tilde, target = match.groups()
    name = target.rsplit(".", 1)[-1] if tilde else target
    return f"`{name}`"


class SphinxRoles(griffe.Extension):
    """Rewrite Sphinx roles and ``::`` in every docstring."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        doc = obj.docstring
        if doc is not None:
            doc.value = LITERAL.sub(r"\1:", ROLE.sub(_code, doc.value))
