"""The toolkit's exception tree.

Every exception the toolkit raises on bad input subclasses both :class:`HybridError`
and the matching builtin, so callers can catch either.

Example
-------
>>> try:
...     raise ModelError("edge 'g1': guard is not a Boolean")
... except ValueError as exc:
...     print(exc)
edge 'g1': guard is not a Boolean
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "HybridError",
    "ModelError",
    "ParseError",
    "ModelNotFound",
    "OptionError",
    "Problem",
    "StructureError",
]


class HybridError(Exception):
    """Base class of every error the toolkit raises on purpose."""


class ModelError(HybridError, ValueError):
    """A model (declaration, file or reference) is unusable."""


class ParseError(ModelError):
    """Expression text that the restricted parser refuses.

    Attributes
    ----------
    text : str
        The text that was parsed.
    position : int
        Zero-based offset of the offending character in ``text``.
    """

    def __init__(self, message: str, text: str = "", position: int = 0):
        self.text = text
        self.position = position
        self.reason = message
        if text:
            if position >= len(text):
                message = f"{message} at the end of {text[-30:]!r}"
            else:
                message = f"{message} at column {position + 1}: {text[position:position + 20]!r}"
        super().__init__(message)


class ModelNotFound(HybridError, LookupError):
    """A model reference names no known model, variant or file."""


class OptionError(HybridError, ValueError):
    """An option of a run is invalid: engine name, horizon, tolerance, grid, output file."""


@dataclass(frozen=True)
class Problem:
    """One structural problem of a model: where it is and what is wrong.

    ``where`` names the place (``"mode 'fall'"``, ``"edge 'g3'"``), ``symbol`` the symbol
    concerned when there is one.
    """

    where: str
    message: str
    symbol: str | None = None

    def __str__(self) -> str:
        return f"{self.where}: {self.message}"


MAX_SHOWN = 5
"""Problems a :class:`StructureError`'s one-line message shows (``problems`` has all)."""


class StructureError(ModelError):
    """Every structural problem found while building an automaton, collected at once."""

    def __init__(self, name: str, problems: list[Problem]):
        self.name = name
        self.problems = list(problems)
        shown = [str(p) for p in self.problems[:MAX_SHOWN]]
        if len(self.problems) > MAX_SHOWN:
            shown.append(f"and {len(self.problems) - MAX_SHOWN} more (hybrid check lists "
                         "them all)")
        lines = "; ".join(shown)
        super().__init__(f"model '{name}' has {len(self.problems)} structural "
                         f"problem{'s' if len(self.problems) != 1 else ''}: {lines}")
