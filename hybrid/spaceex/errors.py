"""The one exception of the SpaceEx interchange: a refusal that names the file and the line.

Example
-------
>>> err = SpaceExError("non-deterministic flow \\"x' >= 1\\"", source="ball.xml", line=7)
>>> str(err)
'ball.xml:7: non-deterministic flow "x\\' >= 1"'
>>> isinstance(err, ValueError)
True
"""
from __future__ import annotations

from ..errors import ModelError

__all__ = ["SpaceExError"]


class SpaceExError(ModelError):
    """A SpaceEx model or configuration file that the toolkit refuses.

    The message reads ``FILE:LINE: what is wrong``, the form compilers use, so editors can
    jump to the place.

    Attributes
    ----------
    source : str
        The file (or ``"<string>"``).
    line : int or None
        One-based line number of the offending element or setting, when known.
    reason : str
        The message without the file and line.
    """

    def __init__(self, reason: str, *, source: str, line: int | None = None):
        self.source = source
        self.line = line
        self.reason = reason
        where = f"{source}:{line}" if line is not None else source
        super().__init__(f"{where}: {reason}")
