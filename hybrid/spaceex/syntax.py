"""SpaceEx expression text <-> the toolkit grammar, by a token-level translation.

SpaceEx writes ``x' == v & v' == -g`` (flows), ``x <= 0 & v < 0`` (guards) and
``v := -c*v`` (assignments). This module splits such text into tokens, cuts conjunctions
at their top-level ``&``, and rewrites the surface syntax (``&``/``&&`` -> ``and``,
``|``/``||`` -> ``or``, ``!`` -> ``not``, a lone ``=`` -> ``==``) so that the restricted
parser :func:`hybrid.expressions.parse_expr` reads it. Nothing reaches ``eval`` or
``sympify``. :func:`to_spaceex` goes the other way for export.

Example
-------
>>> import sympy as sp
>>> h, v = sp.symbols("h v", real=True)
>>> parse_spaceex("h <= 0 && v < 0", {"h": h, "v": v}, boolean=True, what="guard",
...               source="ball.xml", line=9)
(h <= 0) & (v < 0)
>>> to_spaceex((h <= 0) & (v < -1))
'h <= 0 & v < -1'
"""
from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import sympy as sp

from ..errors import ParseError
from ..expressions import parse_expr, to_text
from .errors import SpaceExError

__all__ = ["Token", "tokenize", "conjuncts", "disjuncts", "parse_spaceex", "parse_tokens", "to_spaceex",
           "tokens_text"]

_TOKEN = re.compile(r"""
    (?P<ws>\s+)
  | (?P<number>(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?)
  | (?P<name>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<prime>')
  | (?P<op>&&|\|\||:=|==|!=|<=|>=|\*\*|[-+*/^()<>,&|!=~])
""", re.VERBOSE)

_TO_TOOLKIT = {"&&": "and", "&": "and", "||": "or", "|": "or", "!": "not", "~": "not",
               "=": "=="}
_FUNCTION_ALIASES = {"abs": "Abs", "min": "Min", "max": "Max"}
_TO_SPACEEX = {"and": "&", "or": "|", "not": "!", "**": "^", "Abs": "abs", "Min": "min",
               "Max": "max"}


@dataclass(frozen=True)
class Token:
    """One token of SpaceEx text: kind (number, name, prime, op), text, 0-based offset."""

    kind: str
    value: str
    pos: int


def tokenize(text: str, *, what: str, source: str, line: int | None) -> list[Token]:
    """Split SpaceEx expression text into tokens; unknown characters are refused."""
    out, pos = [], 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            raise SpaceExError(f"{what}: unexpected character {text[pos]!r} at column "
                               f"{pos + 1} of {_quote(text)}", source=source, line=line)
        if m.lastgroup != "ws":
            out.append(Token(m.lastgroup, m.group(), pos))
        pos = m.end()
    return out


def _depths(tokens: Sequence[Token]):
    """Each token with the parenthesis depth after it."""
    depth = 0
    for tok in tokens:
        if tok.kind == "op" and tok.value == "(":
            depth += 1
        elif tok.kind == "op" and tok.value == ")":
            depth -= 1
        yield tok, depth


def _split(tokens: Sequence[Token], ops: tuple[str, ...]) -> list[list[Token]]:
    parts: list[list[Token]] = [[]]
    for tok, depth in _depths(tokens):
        if depth == 0 and tok.kind == "op" and tok.value in ops:
            parts.append([])
        else:
            parts[-1].append(tok)
    return parts


def conjuncts(tokens: Sequence[Token]) -> list[list[Token]]:
    """Cut a token list at its top-level ``&`` / ``&&`` (outside parentheses)."""
    return _split(tokens, ("&", "&&"))


def disjuncts(tokens: Sequence[Token]) -> list[list[Token]]:
    """Cut a token list at its top-level ``|`` / ``||``; a part wrapped in one pair of
    parentheses loses them (``(a & b) | c`` gives ``a & b`` and ``c``)."""
    out = []
    for part in _split(tokens, ("|", "||")):
        while len(part) >= 2 and part[0].value == "(" and part[-1].value == ")" and all(
                depth > 0 for _, depth in list(_depths(part))[:-1]):
            part = part[1:-1]
        out.append(part)
    return out


def tokens_text(tokens: Sequence[Token], original: str) -> str:
    """The original text a token list spans (for messages)."""
    if not tokens:
        return ""
    last = tokens[-1]
    return original[tokens[0].pos:last.pos + len(last.value)]


def _translate(tokens: Sequence[Token]) -> tuple[str, list[tuple[int, int]]]:
    pieces, offsets, pos = [], [], 0
    for i, tok in enumerate(tokens):
        value = tok.value
        if tok.kind == "op":
            value = _TO_TOOLKIT.get(value, value)
        elif tok.kind == "name" and value in _FUNCTION_ALIASES and i + 1 < len(tokens) \
                and tokens[i + 1].value == "(":
            value = _FUNCTION_ALIASES[value]
        offsets.append((pos, tok.pos))
        pieces.append(value)
        pos += len(value) + 1
    return " ".join(pieces), offsets


def parse_tokens(tokens: Sequence[Token], original: str, names: Mapping[str, sp.Basic], *,
                 boolean: bool | None, what: str, source: str,
                 line: int | None) -> sp.Basic:
    """Parse a token list of SpaceEx text with the toolkit's restricted parser.

    A parse error becomes a :class:`SpaceExError` naming ``what``, the original text and
    the column in it.
    """
    for tok in tokens:
        if tok.kind == "prime":
            raise SpaceExError(f"{what}: a derivative or primed variable is not allowed here "
                               f"(column {tok.pos + 1} of {_quote(original)})",
                               source=source, line=line)
    text, offsets = _translate(tokens)
    if not text:
        raise SpaceExError(f"{what}: empty expression", source=source, line=line)
    try:
        return parse_expr(text, names, boolean=boolean)
    except ParseError as exc:
        column = next((orig for tpos, orig in reversed(offsets) if tpos <= exc.position),
                      tokens[0].pos) + 1
        raise SpaceExError(f"{what}: {exc.reason} at column {column} of {_quote(original)}",
                           source=source, line=line) from None


def parse_spaceex(text: str, names: Mapping[str, sp.Basic], *, boolean: bool | None,
                  what: str, source: str, line: int | None) -> sp.Basic:
    """Parse a whole SpaceEx expression (a guard, an invariant, a value).

    Parameters
    ----------
    text : str
        SpaceEx text such as ``"x >= 0 & x <= 10"``.
    names : mapping of str to sympy objects
        The names the text may use.
    boolean : bool or None
        Require a condition (True) or a number (False).
    what, source, line
        Used in messages: what is parsed (``"guard of transition 1 -> 2"``), the file and
        the line.

    Raises
    ------
    SpaceExError
        For text outside the grammar, naming the file, line and column.
    """
    return parse_tokens(tokenize(text, what=what, source=source, line=line), text, names,
                        boolean=boolean, what=what, source=source, line=line)


def to_spaceex(expr: sp.Basic) -> str:
    """SpaceEx text of a toolkit expression (``&``, ``|``, ``!``, ``^``).

    The result reads back through :func:`parse_spaceex` into the same expression.
    """
    text = to_text(expr)
    out, last = [], 0
    for m in _TOKEN.finditer(text):
        value = m.group()
        if m.lastgroup in ("name", "op") and value in _TO_SPACEEX:
            out.append(text[last:m.start()])
            out.append(_TO_SPACEEX[value])
            last = m.end()
    out.append(text[last:])
    return "".join(out).replace("! ", "!")


def _quote(text: str) -> str:
    short = text if len(text) <= 60 else text[:57] + "..."
    return '"' + " ".join(short.split()) + '"'
