"""Pass 1 of processing a stage: every photometric light's controls, read once.

Every photometric light is found (instance proxies included; the lights under a prim with a
light variant set once per variant combination) and its controls are read at the default
time and at every time one of them is authored at (:class:`LightKey`). What is kept of a
light (:class:`LightRecord`) holds no ``Usd.Prim``: a variant switch expires those.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

from .controls import (
    LightError,
    LightSettings,
    read_light,
    read_timeline,
    stage_is_animated,
    unreadable_light,
)
from .instances import InstanceRef, instance_ref
from .reports import PROGRESS_EVERY
from .schema import API_NAME, FILE
from .values import reason
from .variants import Selection, light_variant_sets, variant_path, walk_variants

__all__ = ["LightKey", "LightRecord", "internal_error", "is_photometric", "read_lights"]


class LightKey(NamedTuple):
    """A light's controls at the default time and at each authored time: lights with equal
    keys get one timeline of results."""

    default: LightSettings
    samples: tuple[tuple[float, LightSettings], ...]
    animated: tuple[str, ...]


class LightRecord(NamedTuple):
    """What pass 1 keeps of a light (no Usd.Prim: a variant switch expires those)."""

    spec_path: str
    """Where its results go in the override layer: its prim path, inside the variants it was
    read in (``/World/Set{look=warm}Lamp``)."""
    key: LightKey
    intensity_samples: int
    """Time samples of the input's own inputs:intensity (replaced by the results)."""
    instances: tuple[str, ...]
    """The instances above it (it is an instance proxy): made non-instanceable unless it
    stays instanced through a wrapper of its asset (`instance`)."""
    instance: InstanceRef | None = None
    """The one instance and reference it lives in, when it may stay instanced."""


def is_photometric(prim: Any) -> bool:
    return bool(prim.HasAPI(API_NAME) or prim.HasAttribute(FILE))


def internal_error(exc: Exception, file: str | None) -> LightError:
    """What a light gets when processing it raised where nothing should: a bug of usdies,
    named with its exception, that costs this light and not the stage's others."""
    return LightError(f"internal error: {type(exc).__name__}: {reason(exc)} (a bug in usdies; "
                      "the light is left unprocessed)", file)


def _record_of(prim: Any, selections: tuple[Selection, ...], timed: bool,
            memo: dict[Any, LightSettings],
            arcs: dict[str, InstanceRef | None]) -> LightRecord:
    """The light's record (see :func:`_read`): one that cannot be read at all (a bug) fails
    that light alone."""
    try:
        return _read(prim, selections, timed, memo, arcs)
    except Exception as exc:
        why = internal_error(exc, None).reason
        return LightRecord(variant_path(str(prim.GetPath()), selections),
                           LightKey(unreadable_light(prim, f"reading its controls: {why}"),
                                    (), ()), 0, ())


def _read(prim: Any, selections: tuple[Selection, ...], timed: bool,
          memo: dict[Any, LightSettings],
          arcs: dict[str, InstanceRef | None]) -> LightRecord:
    if not timed:   # a stage without a single time sample: the default time is all there is
        key = LightKey(read_light(prim, timed=False), (), ())
        intensity = None
    else:
        key = LightKey(*read_timeline(prim, memo))
        intensity = prim.GetAttribute("inputs:intensity")
    found = []
    if prim.IsInstanceProxy():
        p = prim.GetParent()
        while p and not p.IsPseudoRoot():
            if p.IsInstance():
                found.append(p)
            p = p.GetParent()
    ref = None
    if len(found) == 1 and not selections:   # one instance: it may stay instanced
        path = str(found[0].GetPath())
        if path not in arcs:   # one composition query per instance, not per light
            arcs[path] = instance_ref(found[0])
        base = arcs[path]
        if base is not None:
            ref = base._replace(relative=str(prim.GetPath().MakeRelativePath(found[0].GetPath())))
    return LightRecord(variant_path(str(prim.GetPath()), selections), key,
                       intensity.GetNumTimeSamples() if intensity else 0,
                       tuple(variant_path(str(p.GetPath()), selections) for p in found), ref)


def read_lights(stage: Any, tick: Callable[[int], None]
                 ) -> tuple[list[LightRecord], int]:
    """Every photometric light of the stage (instance proxies included), those under a prim
    with a light variant set once per variant combination; and the variant switches made.
    `tick(n)` is called with the lights read so far, every :data:`PROGRESS_EVERY` lights."""
    from pxr import Usd

    predicate = Usd.TraverseInstanceProxies(Usd.PrimAllPrimsPredicate)
    timed = stage_is_animated(stage)
    memo: dict[Any, LightSettings] = {}
    arcs: dict[str, InstanceRef | None] = {}
    records: list[LightRecord] = []
    roots: list[str] = []
    it = iter(Usd.PrimRange.Stage(stage, predicate))
    for prim in it:
        # (inside an instance nothing can be overridden, variants included)
        if not prim.IsInstance() and not prim.IsInstanceProxy() and light_variant_sets(prim):
            roots.append(str(prim.GetPath()))
            it.PruneChildren()   # read below, once per variant (the prim itself included)
            continue
        if is_photometric(prim):
            records.append(_record_of(prim, (), timed, memo, arcs))
            if len(records) % PROGRESS_EVERY == 0:
                tick(len(records))

    def visit(prim: Any, selections: tuple[Selection, ...]) -> None:
        if is_photometric(prim):
            records.append(_record_of(prim, selections, timed, memo, arcs))
            if len(records) % PROGRESS_EVERY == 0:
                tick(len(records))

    switches = sum(walk_variants(stage, stage.GetPrimAtPath(p), visit) for p in roots)
    return records, switches
