"""Photometric file formats: one module per format, the registry that chooses among them, and
what every reader shares.

:mod:`.registry` holds the list of formats (:data:`FORMATS`) and reads and writes through it
(:func:`read_profile`, :func:`write_profile`); each format module registers its
:class:`Format` when it is imported (:func:`register_format`): usdies' own, :mod:`.ies` and
:mod:`.eulumdat`, here, in the order they are sniffed; a studio's, through an entry point of
the group ``usdies.formats``, on the first lookup of a format (docs/adding-a-format.md).
What the readers share is one module per job: :mod:`.source` (a file's bytes, confined),
:mod:`.text` (line ends and encodings), :mod:`.report` (diagnostics and errors),
:mod:`.tokens` (the tokeniser), :mod:`.numbers` (number conversion), :mod:`.checks` (angles,
finite and subnormal values), :mod:`.candela` (the candela table every reader ends with) and
:mod:`.limits`.
"""

from __future__ import annotations

from .registry import (
    ENTRY_POINT_GROUP,
    FORMATS,
    Format,
    detect_format,
    format_for_path,
    format_names,
    get_format,
    read_profile,
    register_format,
    unregister_format,
    write_profile,
)
from .source import Source

# isort: split
# usdies' own formats register themselves as they are imported: IES first, sniffed first
from . import ies

# isort: split
from . import eulumdat

# isort: split
from . import tm33

# isort: split
from .eulumdat import write_ldt
from .ies import write_ies

__all__ = [
    "ENTRY_POINT_GROUP",
    "FORMATS",
    "Format",
    "Source",
    "detect_format",
    "eulumdat",
    "format_for_path",
    "format_names",
    "get_format",
    "ies",
    "read_profile",
    "register_format",
    "tm33",
    "unregister_format",
    "write_ies",
    "write_ldt",
    "write_profile",
]
