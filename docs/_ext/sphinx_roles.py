"""A griffe extension: the docstrings' Sphinx roles become the site's cross-references.

The docstrings of ``rrc`` write references as Sphinx roles (``:func:`best_query```,
``:class:`rrc.feedback.Feedback```, ``:meth:`GridBelief.condition```). Markdown would print the
role and the name as code; this extension rewrites each role, before the docstring is parsed,
into a mkdocs-autorefs reference ``[`best_query`][rrc.selection.best.best_query]``.

A name is resolved as Python would in the scope of the object that the docstring documents (its
members, its module's names and imports), a dotted name by its first part, and a name
re-exported elsewhere (``rrc.QueryBatch``) to where it is defined. A name of another importable
package (``itertools.permutations``, ``numpy.linspace``) stays code: the site links only to its
own pages. In the type of a parameter, attribute or return value (shown as plain text) a role
becomes its bare name. Any other target stays a reference to the name as written, so autorefs
reports it and the strict build fails: every reference to the documented package must reach a
documented object.
"""

from __future__ import annotations

import importlib.util
import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|class|meth|mod|data|attr|exc|obj):`(?P<text>[^`]+)`")
EXPLICIT_TITLE = re.compile(r"^(?P<title>.+?)\s*<(?P<target>[^>]+)>$")
# numpy sections whose unindented lines are "name : type" (or a bare type): the type is shown
# as plain text, not Markdown, so a role there becomes its bare name
TYPED_SECTIONS = {"Parameters", "Other Parameters", "Returns", "Yields", "Receives", "Raises",
                  "Warns", "Attributes"}


def resolve(obj: griffe.Object, target: str) -> str:
    """The canonical path of ``target`` in ``obj``'s scope (as written if it is not found)."""
    head, _, rest = target.partition(".")
    try:
        path = obj.resolve(head)
    except griffe.NameResolutionError:
        path = head  # absolute already (``rrc.x.y``), another package's, or unknown
    path = f"{path}.{rest}" if rest else path
    try:  # through re-exports: rrc.selection.QueryBatch.comparisons is defined in batch.py
        return obj.modules_collection.get_member(path).canonical_path
    except (KeyError, ValueError, griffe.AliasResolutionError, griffe.CyclicAliasError):
        return path


def is_external(path: str, package: str) -> bool:
    top = path.split(".", 1)[0]
    return top != package and importlib.util.find_spec(top) is not None


def title_and_target(match: re.Match[str]) -> tuple[str, str]:
    text = match["text"].strip()
    explicit = EXPLICIT_TITLE.match(text)
    title, target = (explicit["title"], explicit["target"]) if explicit else (text, text)
    if target.startswith("~"):
        target = target[1:]
        title = target.rsplit(".", 1)[-1]
    return title, target


def reference(obj: griffe.Object, match: re.Match[str]) -> str:
    title, target = title_and_target(match)
    path = resolve(obj, target)
    if is_external(path, obj.package.name):
        return f"`{title}`"
    return f"[`{title}`][{path}]"


def rewrite(obj: griffe.Object, docstring: str) -> str:
    lines = docstring.split("\n")
    typed = False
    for index, line in enumerate(lines):
        underline = index + 1 < len(lines) and re.fullmatch(r"-{3,}", lines[index + 1].strip())
        if underline:
            typed = line.strip() in TYPED_SECTIONS
        elif typed and line[:1].strip():  # an item's "name : type" line
            lines[index] = ROLE.sub(lambda match: title_and_target(match)[0], line)
            continue
        lines[index] = ROLE.sub(lambda match: reference(obj, match), line)
    return "\n".join(lines)


class SphinxRoles(griffe.Extension):
    """Rewrite the Sphinx roles of every docstring of a package once it is loaded."""

    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:
        self._rewrite(pkg)

    def _rewrite(self, obj: griffe.Object) -> None:
        if obj.docstring is not None:
            obj.docstring.value = rewrite(obj, obj.docstring.value)
        for member in obj.members.values():
            if not member.is_alias:
                self._rewrite(member)
