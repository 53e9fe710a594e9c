"""A tiny XML tree that remembers the line of every element, so file errors can name it.

ElementTree drops line numbers; expat has them. Used by the seed XML skeleton and X3D readers.
"""
from __future__ import annotations

import os
import xml.parsers.expat
from dataclasses import dataclass, field

from .errors import RigError, read_file


@dataclass
class Node:
    tag: str
    attrib: dict
    line: int
    children: list["Node"] = field(default_factory=list)

    def iter(self, tag: str | None = None):
        if tag is None or self.tag == tag:
            yield self
        for c in self.children:
            yield from c.iter(tag)


def parse_xml(path: str | os.PathLike) -> Node:
    """Parse a file into :class:`Node` s; a missing file or malformed XML is a RigError with file and line."""
    data = read_file(path, "file", binary=True)
    parser = xml.parsers.expat.ParserCreate()
    stack: list[Node] = []
    root: list[Node] = []

    def start(tag, attrib):
        node = Node(tag, dict(attrib), parser.CurrentLineNumber)
        (stack[-1].children if stack else root).append(node)
        stack.append(node)

    def end(tag):
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError as e:
        raise RigError(f"malformed XML: {xml.parsers.expat.ErrorString(e.code)}", path, e.lineno) from None
    if not root:
        raise RigError("no XML element found", path, 1)
    return root[0]


def floats(node: Node, attr: str, count: int | None, path, default=None) -> list[float] | None:
    """Parse a whitespace/comma separated number list attribute; errors name the element's line."""
    raw = node.attrib.get(attr)
    if raw is None:
        return default
    try:
        vals = [float(v) for v in raw.replace(",", " ").split()]
    except ValueError:
        raise RigError(f"<{node.tag}> {attr}={raw!r} is not a list of numbers", path, node.line) from None
    if count is not None and len(vals) != count:
        raise RigError(f"<{node.tag}> {attr} needs {count} numbers, got {len(vals)}", path, node.line)
    return vals


def escape(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
