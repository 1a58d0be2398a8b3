"""The exception tree of usdies.

Every error usdies raises on purpose is a :class:`UsdiesError`, so a pipeline can catch one class
and carry on with the next light or stage. Errors about a file name the file, and where a position
is known, the line and column, followed by what was expected. One warning class stands beside
them: :class:`FormatPluginWarning`, for a format plugin that cannot be loaded (every other
format still reads).
"""

from __future__ import annotations

import os

__all__ = [
    "FormatError",
    "FormatPluginError",
    "FormatPluginWarning",
    "LimitError",
    "MissingDependencyError",
    "ParseError",
    "UsdiesError",
    "WriteError",
]


class UsdiesError(Exception):
    """Base class of every error raised by usdies on purpose."""


class MissingDependencyError(UsdiesError, ImportError):
    """Something asked for needs a package this Python lacks (numpy alone reads, samples and
    integrates profiles; an install with ``--no-deps``, as into a DCC's Python, leaves the
    others out). An ImportError too, as the failed import it replaces.

    Attributes:
        package: the package to install (its name on PyPI, also its import name).
        purpose: what needed it.
    """

    def __init__(self, package: str, purpose: str) -> None:
        self.package = package
        self.purpose = purpose
        super().__init__(f"{purpose} needs {package}, which this Python lacks: install it "
                         f"(pip install {package}; a plain pip install usdies brings it)",
                         name=package)


class FormatError(UsdiesError):
    """The format of a file could not be determined, or is not one usdies reads."""

    def __init__(self, message: str, path: str | os.PathLike[str] | None = None) -> None:
        self.path = None if path is None else os.fspath(path)
        self.message = message
        super().__init__(f"{self.path}: {message}" if self.path else message)


class FormatPluginError(UsdiesError):
    """A format that a plugin registered (see docs/adding-a-format.md) failed where usdies'
    own formats cannot: its reader or writer raised something other than a
    :class:`UsdiesError`. The message names the format, the plugin and the file; the
    plugin's exception is the ``__cause__``."""


class FormatPluginWarning(UserWarning):
    """A format plugin (an entry point of the ``usdies.formats`` group) could not be loaded,
    or one of its sniffers raised: the message names the plugin and what went wrong; its
    formats are left out (or its sniffer treated as not recognising the file) and every other
    format reads as ever."""


class ParseError(UsdiesError):
    """A photometric file does not follow its format where the data cannot be recovered.

    Attributes:
        path: the file's path, or ``None`` for bytes and file objects without a name.
        line: 1-based line number of the offending token, or ``None`` when not known.
        column: 1-based column of the offending token, or ``None`` when not known.
        message: what was found and what was expected.
        code: a short stable identifier of the problem (the same as a diagnostic's code).
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | None = None,
        line: int | None = None,
        column: int | None = None,
        code: str = "parse-error",
    ) -> None:
        self.path = path
        self.line = line
        self.column = column
        self.message = message
        self.code = code
        where = path or "<data>"
        if line is not None:
            where += f":{line}"
            if column is not None:
                where += f":{column}"
        super().__init__(f"{where}: {message}")


class LimitError(ParseError):
    """A file exceeds one of usdies' documented limits (size, line length, angle count)."""


class WriteError(UsdiesError):
    """A profile cannot be written in the format asked for (e.g. type A/B photometry as
    EULUMDAT, which holds type C only, or cd/klm values without a lamp flux above 0 lm).

    Attributes:
        path: the file that was to be written, or ``None``.
        message: what the profile holds and what the format needs.
    """

    def __init__(self, message: str, path: str | os.PathLike[str] | None = None) -> None:
        self.path = None if path is None else os.fspath(path)
        self.message = message
        super().__init__(f"{self.path}: {message}" if self.path else message)
