"""A tiny XML tree that remembers the line of every element, so file errors can name it.

ElementTree drops line numbers; expat has them. Used by the seed XML skeleton and X3D readers.
"""
from __future__ import annotations

import os
import re
import xml.parsers.expat
from dataclasses import dataclass, field

from .errors import MAX_DEPTH, RigError, check_depth, check_numbers, decode_text, read_file, to_number

#: elements may nest this much deeper than the joints they hold (X3D, Scene, Transform and Group wrappers)
WRAPPER_DEPTH = 32
_DECLARED = re.compile(rb"""^\s*<\?xml[^>]*encoding\s*=\s*["']([A-Za-z0-9._-]+)["']""")


@dataclass
class Node:
    tag: str
    attrib: dict
    line: int
    children: list["Node"] = field(default_factory=list)

    def iter(self, tag: str | None = None):
        """This element and every one below it, in document order (a stack, not recursion)."""
        stack = [self]
        while stack:
            node = stack.pop()
            if tag is None or node.tag == tag:
                yield node
            stack.extend(reversed(node.children))


def parse_xml(path: str | os.PathLike) -> Node:
    """Parse a file into :class:`Node` s; a missing file or malformed XML is a RigError with file and line."""
    data = read_file(path, "file", binary=True)
    declared = _DECLARED.match(data)
    if (declared is None or declared.group(1).lower() in (b"utf-8", b"utf8")) and not data.startswith(
            (b"\xff\xfe", b"\xfe\xff")):
        decode_text(data, path)  # expat's "not well-formed" would not say that the byte is the problem
    parser = xml.parsers.expat.ParserCreate()
    stack: list[Node] = []
    root: list[Node] = []

    def start(tag, attrib):
        node = Node(tag, dict(attrib), parser.CurrentLineNumber)
        check_depth(len(stack) + 1, f"<{tag}>", path, node.line, MAX_DEPTH + WRAPPER_DEPTH)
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
    except LookupError as e:  # expat asks Python for a declared encoding it does not know itself
        raise RigError(f"the XML declaration names an encoding there is no decoder for ({e})", path, 1) from None
    if not root:
        raise RigError("no XML element found", path, 1)
    return root[0]


def floats(node: Node, attr: str, count: int | None, path, default=None) -> list[float] | None:
    """Parse a whitespace/comma separated number list attribute; errors name the element's line."""
    raw = node.attrib.get(attr)
    if raw is None:
        return default
    try:
        vals = [to_number(v) for v in raw.replace(",", " ").split()]
    except ValueError:
        raise RigError(f"<{node.tag}> {attr}={_short(raw)!r} is not a list of numbers", path, node.line) from None
    check_numbers(vals, f"<{node.tag}> {attr}", path, node.line)
    if count is not None and len(vals) != count:
        raise RigError(f"<{node.tag}> {attr} needs {count} numbers, got {len(vals)}", path, node.line)
    return vals


def _short(raw: str) -> str:
    """An attribute as an error quotes it: a skin's point list is megabytes, the message stays one short line."""
    return raw if len(raw) <= 60 else raw[:57] + "..."


#: what XML 1.0 cannot hold even escaped: C0 controls other than tab/newline/CR, lone surrogates, U+FFFE/U+FFFF
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def escape(s: str) -> str:
    """``s`` for an attribute value; a RigError when XML cannot hold it (the file written would not read back)."""
    bad = _NOT_XML.search(s)
    if bad:
        raise RigError(f"name {s!r} holds {bad.group()!r}, which an XML file cannot store")
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
