"""A griffe extension for the API reference (mkdocs.yml): the docstrings' Sphinx roles as Markdown code.

The docstrings cross-reference in reST (``:class:`~mitlnav.errors.MitlError```, ``:func:`plan```),
which mkdocstrings shows verbatim. This rewrites each role to a code span of what Sphinx would
print: the last component with ``~``, else the name as written. Nothing else is touched.
"""

from __future__ import annotations

import re
from typing import Any

from griffe import Extension, Object

_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|data|attr|exc|obj|const|term):`(~?)([^`]+)`")


def _plain(match: re.Match[str]) -> str:
    short, name = match[1], match[2]
    return f"`{name.rsplit('.', 1)[-1] if short else name}`"


class SphinxRoles(Extension):
    """Rewrite the Sphinx roles of every docstring griffe loads."""

    def on_instance(self, *, node: Any, obj: Object, agent: Any, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = _ROLE.sub(_plain, obj.docstring.value)
