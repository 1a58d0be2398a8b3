"""The diagnostics of one file: recorded where a reader recovered, raised where it cannot.

A :class:`Reporter` holds a file's normalised bytes and turns byte offsets into 1-based line
and column numbers only when a diagnostic or an error is made, so reading a file that has
nothing to say pays nothing for positions. Every reader (and a format plugin's, see
docs/adding-a-format.md) reports through one.
"""

from __future__ import annotations

from typing import NoReturn

from ..errors import LimitError, ParseError
from ..profile import Diagnostic, Severity
from .limits import MAX_DIAGNOSTICS_PER_CODE

__all__ = ["Reporter"]


class Reporter:
    """Collects diagnostics for one file and raises :class:`ParseError` where it must.

    Positions are byte offsets into the normalised data; they become 1-based line and column
    numbers only when a diagnostic or an error is made, so the fast path pays nothing for them.
    """

    def __init__(self, data: bytes, path: str | None, strict: bool) -> None:
        self.data = data
        self.path = path
        self.strict = strict
        self.diagnostics: list[Diagnostic] = []
        self._counts: dict[str, int] = {}
        self._last = (0, 1)   # (offset, its line): lines are counted on from there

    def position(self, offset: int | None) -> tuple[int | None, int | None]:
        """1-based (line, column) of a byte offset into the normalised data."""
        if offset is None:
            return None, None
        # counted in C, on from the last position asked for (diagnostics come in file
        # order): a file with a diagnostic on each of a million lines costs one pass, not a
        # pass per diagnostic
        start, line = self._last if offset >= self._last[0] else (0, 1)
        line += self.data.count(b"\n", start, offset)
        self._last = (offset, line)
        return line, offset - (self.data.rfind(b"\n", 0, offset) + 1) + 1

    def fail(self, message: str, offset: int | None = None, *, code: str = "parse-error",
             line: int | None = None, limit: bool = False) -> NoReturn:
        """Raise a ParseError at a byte offset (or at an explicit line)."""
        col: int | None = None
        if line is None:
            line, col = self.position(offset)
        cls = LimitError if limit else ParseError
        raise cls(message, path=self.path, line=line, column=col, code=code)

    def note(self, code: str, severity: Severity, message: str, offset: int | None = None, *,
             line: int | None = None) -> None:
        """Record a diagnostic; in strict mode a WARNING or ERROR raises instead. Of one code,
        the first :data:`MAX_DIAGNOSTICS_PER_CODE` are kept and one more says that further
        ones are not listed (a file of a million odd lines costs no million objects)."""
        n = self._counts[code] = self._counts.get(code, 0) + 1
        if n > MAX_DIAGNOSTICS_PER_CODE + 1 and not self.strict:
            return
        col: int | None = None
        if line is None:
            line, col = self.position(offset)
        if self.strict and severity is not Severity.INFO:
            raise ParseError(f"{message} (strict mode)", path=self.path, line=line, column=col,
                             code=code)
        if n == MAX_DIAGNOSTICS_PER_CODE + 1:
            message = (f"more {code} diagnostics follow from here; only the first "
                       f"{MAX_DIAGNOSTICS_PER_CODE} of a code are listed")
        self.diagnostics.append(Diagnostic(code, severity, line, col, message))
