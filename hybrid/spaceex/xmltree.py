"""Parse untrusted XML safely into a small tree that remembers line numbers.

The parser is defusedxml's SAX driver with document type declarations, entity
declarations and external references all forbidden, so no entity is ever expanded and no
other file or URL is ever opened. The file size, the nesting depth and the number of
elements are limited before anything is built.

Example
-------
>>> root = parse_xml(b'<a x="1">\\n  <b>text &amp; more</b>\\n</a>', source="demo.xml")
>>> root.tag, root.attrib, root.children[0].text, root.children[0].line
('a', {'x': '1'}, 'text & more', 2)
"""
from __future__ import annotations

import xml.sax
from dataclasses import dataclass, field
from io import BytesIO
from xml.sax.handler import ContentHandler, feature_namespaces

from defusedxml import DTDForbidden, EntitiesForbidden, ExternalReferenceForbidden
from defusedxml.expatreader import create_parser

from .errors import SpaceExError

__all__ = ["Node", "parse_xml", "MAX_BYTES", "MAX_DEPTH", "MAX_ELEMENTS"]

MAX_BYTES = 4 * 1024 * 1024
"""Largest XML file accepted (4 MiB)."""
MAX_DEPTH = 16
"""Deepest element nesting accepted (a SpaceEx model needs 4)."""
MAX_ELEMENTS = 200_000
"""Most elements accepted in one file."""


@dataclass
class Node:
    """One XML element: local tag name, namespace URI, attributes, text, line, children."""

    tag: str
    namespace: str
    attrib: dict[str, str]
    line: int
    text: str = ""
    children: list["Node"] = field(default_factory=list)


class _Stop(Exception):
    """A limit was hit; carries the message and line."""

    def __init__(self, message: str, line: int | None):
        super().__init__(message)
        self.message = message
        self.line = line


class _Builder(ContentHandler):
    def __init__(self):
        super().__init__()
        self.stack: list[Node] = []
        self.texts: list[list[str]] = []
        self.root: Node | None = None
        self.count = 0
        self.locator = None

    def setDocumentLocator(self, locator):
        self.locator = locator

    def line(self) -> int | None:
        return self.locator.getLineNumber() if self.locator is not None else None

    def startElementNS(self, name, qname, attrs):
        self.count += 1
        if self.count > MAX_ELEMENTS:
            raise _Stop(f"more than {MAX_ELEMENTS} elements", self.line())
        if len(self.stack) >= MAX_DEPTH:
            raise _Stop(f"elements nested deeper than {MAX_DEPTH} levels", self.line())
        uri, local = name
        attrib = {}
        for (a_uri, a_local), value in attrs.items():
            attrib[a_local if not a_uri else f"{{{a_uri}}}{a_local}"] = value
        node = Node(local, uri or "", attrib, self.line() or 0)
        if self.stack:
            self.stack[-1].children.append(node)
        else:
            self.root = node
        self.stack.append(node)
        self.texts.append([])

    def endElementNS(self, name, qname):
        node = self.stack.pop()
        node.text = "".join(self.texts.pop())

    def characters(self, content):
        if self.texts:
            self.texts[-1].append(content)


def parse_xml(data: bytes, *, source: str) -> Node:
    """Parse XML bytes into a :class:`Node` tree, refusing anything unsafe.

    Parameters
    ----------
    data : bytes
        The file's content.
    source : str
        The file name used in messages.

    Returns
    -------
    Node
        The root element.

    Raises
    ------
    SpaceExError
        For a file larger than :data:`MAX_BYTES`, malformed XML, a document type
        declaration (which is where entities, the "billion laughs" and external
        references live), too deep a nesting or too many elements; the message names the
        file and the line.
    """
    if len(data) > MAX_BYTES:
        raise SpaceExError(f"file larger than {MAX_BYTES // (1024 * 1024)} MiB", source=source)
    builder = _Builder()
    parser = create_parser(forbid_dtd=True, forbid_entities=True, forbid_external=True)
    parser.setFeature(feature_namespaces, True)
    parser.setContentHandler(builder)
    source_input = xml.sax.InputSource(source)
    source_input.setByteStream(BytesIO(data))
    try:
        parser.parse(source_input)
    except DTDForbidden:
        raise SpaceExError("document type declarations (<!DOCTYPE ...>) are not accepted: "
                           "they can define entities and external references",
                           source=source, line=parser.getLineNumber()) from None
    except EntitiesForbidden as exc:
        raise SpaceExError(f"entity declaration {exc.name!r} is not accepted", source=source,
                           line=parser.getLineNumber()) from None
    except ExternalReferenceForbidden:
        raise SpaceExError("external references are not accepted", source=source,
                           line=parser.getLineNumber()) from None
    except _Stop as exc:
        raise SpaceExError(exc.message, source=source, line=exc.line) from None
    except xml.sax.SAXParseException as exc:
        raise SpaceExError(f"not well-formed XML: {exc.getMessage()}", source=source,
                           line=exc.getLineNumber()) from None
    if builder.root is None:  # pragma: no cover - expat refuses an empty document first
        raise SpaceExError("no XML element", source=source)
    return builder.root
