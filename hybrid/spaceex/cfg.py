"""The SpaceEx configuration file (``.cfg``): ``key = value`` settings.

A SpaceEx configuration names the system component (``system = "sys"``), the initial
states (``initially = "loc(ball)==fall & x==1 & v==0"``), the forbidden states and the
analysis options (``scenario``, ``time-horizon``, ...). Values are numbers, bare words or
double-quoted strings that may span several lines; ``#`` and ``//`` start comments outside
quotes. The toolkit reads ``system``, ``initially`` and ``forbidden`` and keeps the others
as text.

Example
-------
>>> cfg = parse_cfg('system = "sys"\\ninitially = "loc(sys)==on & x == 1"\\n# options\\n'
...                 'time-horizon = 10', source="demo.cfg")
>>> cfg.system, cfg.initially.value, cfg.initially.line, cfg.get("time-horizon")
('sys', 'loc(sys)==on & x == 1', 2, '10')
>>> print(format_cfg([("system", "sys"), ("iter-max", 10)]), end="")
system = "sys"
iter-max = 10
"""
from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from .errors import SpaceExError

__all__ = ["Setting", "SpaceExConfig", "parse_cfg", "format_cfg", "MAX_CFG_BYTES"]

MAX_CFG_BYTES = 1024 * 1024
"""Largest configuration file accepted (1 MiB)."""

_KEY = re.compile(r"[A-Za-z][A-Za-z0-9_.-]*")
_SECTION = re.compile(r"\[[A-Za-z0-9_ .-]*\][ \t]*(?=\n|$)")


@dataclass(frozen=True)
class Setting:
    """One ``key = value`` of a configuration: the value text and its line."""

    value: str
    line: int


@dataclass(frozen=True)
class SpaceExConfig:
    """The settings of a SpaceEx configuration file, by key, in file order."""

    source: str
    settings: Mapping[str, Setting] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "settings", MappingProxyType(dict(self.settings)))

    def get(self, key: str) -> str | None:
        """The value text of ``key``, or None."""
        setting = self.settings.get(key)
        return None if setting is None else setting.value

    @property
    def system(self) -> str | None:
        """The component the analysis runs on (``system = ...``)."""
        return self.get("system")

    @property
    def initially(self) -> Setting | None:
        """The initial states (``initially = ...``), with their line."""
        return self.settings.get("initially")

    @property
    def forbidden(self) -> Setting | None:
        """The forbidden states (``forbidden = ...``), with their line."""
        return self.settings.get("forbidden")


_READ = {"system", "initially", "forbidden"}
"""The settings the toolkit reads: each may be given once. The others (analysis options)
may repeat; their values are kept joined by newlines."""


def parse_cfg(text: str, *, source: str) -> SpaceExConfig:
    """Read configuration text; refuses malformed lines and a repeated ``system``,
    ``initially`` or ``forbidden``, naming the line.

    Raises
    ------
    SpaceExError
        For text larger than :data:`MAX_CFG_BYTES`, a line that is not ``key = value``,
        an unterminated quote or a setting the toolkit reads given twice.
    """
    if len(text.encode("utf-8", errors="replace")) > MAX_CFG_BYTES:
        raise SpaceExError(f"configuration larger than {MAX_CFG_BYTES // 1024} KiB",
                           source=source)
    settings: dict[str, Setting] = {}
    pos, line = 0, 1
    while pos < len(text):
        pos, line = _skip_blank(text, pos, line)
        if pos >= len(text):
            break
        section = _SECTION.match(text, pos)
        if section:  # "[nonlinear]": a heading of options the toolkit does not read
            pos = section.end()
            continue
        m = _KEY.match(text, pos)
        eq = re.compile(r"[ \t]*=[ \t]*").match(text, m.end()) if m else None
        if m is None or eq is None:
            snippet = text[pos:].split("\n", 1)[0][:40]
            raise SpaceExError(f"expected 'key = value', got {snippet!r}", source=source,
                               line=line)
        key, start_line = m.group(), line
        value, pos, line = _value(text, eq.end(), line, source)
        if key in settings and key in _READ:
            raise SpaceExError(f"setting {key!r} given twice (first at line "
                               f"{settings[key].line})", source=source, line=start_line)
        if key in settings:  # an analysis option SpaceEx takes several times (directions)
            value = f"{settings[key].value}\n{value}"
            start_line = settings[key].line
        settings[key] = Setting(value, start_line)
    return SpaceExConfig(source, settings)


def _skip_blank(text: str, pos: int, line: int) -> tuple[int, int]:
    """Skip whitespace and comment lines."""
    while pos < len(text):
        if text[pos] == "\n":
            pos, line = pos + 1, line + 1
        elif text[pos] in " \t\r":
            pos += 1
        elif text.startswith("#", pos) or text.startswith("//", pos):
            end = text.find("\n", pos)
            pos = len(text) if end < 0 else end
        else:
            break
    return pos, line


def _value(text: str, pos: int, line: int, source: str) -> tuple[str, int, int]:
    """The value at ``pos``: a quoted string (maybe multi-line) or the rest of the line."""
    if text.startswith('"', pos):
        end = text.find('"', pos + 1)
        if end < 0:
            raise SpaceExError("unterminated quoted value", source=source, line=line)
        value = text[pos + 1:end]
        line += value.count("\n")
        rest = text.find("\n", end)
        tail = text[end + 1:len(text) if rest < 0 else rest]
        if _strip_comment(tail).strip():
            raise SpaceExError(f"unexpected text after the quoted value: {tail.strip()!r}",
                               source=source, line=line)
        return value, len(text) if rest < 0 else rest, line
    end = text.find("\n", pos)
    end = len(text) if end < 0 else end
    return _strip_comment(text[pos:end]).strip(), end, line


def _strip_comment(text: str) -> str:
    for marker in ("#", "//"):
        cut = text.find(marker)
        if cut >= 0:
            text = text[:cut]
    return text


def format_cfg(settings: Iterable[tuple[str, object]], *, comment: str = "") -> str:
    """Configuration text: strings quoted, numbers bare, an optional ``#`` comment header."""
    lines = [f"# {row}".rstrip() for row in comment.splitlines()]
    for key, value in settings:
        if not _KEY.fullmatch(key):
            raise ValueError(f"invalid configuration key {key!r}")
        if isinstance(value, str):
            if '"' in value:
                raise ValueError(f"configuration value of {key!r} contains a double quote")
            lines.append(f'{key} = "{value}"')
        else:
            lines.append(f"{key} = {value}")
    return "\n".join(lines) + "\n"
