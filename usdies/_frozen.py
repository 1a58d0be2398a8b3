"""Giving a frozen dataclass an ``__init__`` that costs a quarter of the generated one's (the
model's records are made for every file read)."""

from __future__ import annotations

from dataclasses import MISSING, fields
from typing import Any, TypeVar

__all__ = ["quick_init"]

_T = TypeVar("_T")


def quick_init(cls: type[_T]) -> type[_T]:
    """Give the frozen dataclass `cls` an ``__init__`` that stores each field straight into
    the new instance's ``__dict__``, with the generated one's parameters, order and defaults.

    The generated ``__init__`` of a frozen dataclass sets each field through
    ``object.__setattr__``, a call per field: 3 microseconds for a profile's 20 fields, which
    every file read pays (with its opening, multipliers and EULUMDAT header: some 10
    microseconds a file, more than converting a small file's numbers). Storing them takes a
    quarter of that. The instance is the same (frozen all the same: assignment still raises).
    The code is made from the field names alone, as :mod:`dataclasses` makes its own; a class
    with ``__post_init__``, fields left out of ``__init__`` or default factories keeps the
    generated one."""
    fs = fields(cls)  # type: ignore[arg-type]
    names = [f.name for f in fs]
    if hasattr(cls, "__post_init__") or "__slots__" in cls.__dict__ or {"self", "d"} & set(
            names) or any(not f.init or f.default_factory is not MISSING for f in fs):
        return cls
    defaults = {f"_default_{f.name}": f.default for f in fs if f.default is not MISSING}
    params = ", ".join(f.name if f.default is MISSING else f"{f.name}=_default_{f.name}"
                       for f in fs)
    body = "".join(f"    d[{name!r}] = {name}\n" for name in names)
    namespace: dict[str, Any] = {}
    exec(f"def __init__(self, {params}):\n    d = self.__dict__\n{body}", defaults, namespace)
    init = namespace["__init__"]
    generated = cls.__init__
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    init.__module__ = cls.__module__
    init.__annotations__ = dict(generated.__annotations__)
    cls.__init__ = init  # type: ignore[method-assign]
    return cls
