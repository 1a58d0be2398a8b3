"""Every limit a reader enforces, in one place: beyond one, the read fails with a
:class:`~usdies.LimitError` saying which (docs/profiles.md states them), so that no file,
however built, costs more time or memory than its candela data.
"""

from __future__ import annotations

__all__ = [
    "MAX_ANGLES",
    "MAX_CANDELA",
    "MAX_DIAGNOSTICS_PER_CODE",
    "MAX_FILE_BYTES",
    "MAX_LINE_CHARS",
    "MAX_VALUES",
]

MAX_FILE_BYTES = 64 * 1024 * 1024
"""Largest photometric file read, bytes (real files are under 1 MiB)."""
MAX_ANGLES = 100_000
"""Most angles on either axis (real files have at most a few thousand)."""
MAX_VALUES = 10_000_000
"""Most candela values in one table (horizontal x vertical)."""
MAX_LINE_CHARS = 1_000_000
"""Longest header line, characters."""
MAX_CANDELA = 1e15
"""Largest intensity, candela, after every multiplier (and times any TILT factor). The
brightest searchlights reach about 4e10 cd; the limit keeps every integral, square and
float32 attribute downstream far from overflow."""
MAX_DIAGNOSTICS_PER_CODE = 100
"""Diagnostics of one code a file keeps (then one saying more follow; not an error)."""
