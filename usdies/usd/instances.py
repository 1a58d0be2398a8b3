"""Instances: lights inside instanceable prims stay instanced where their results agree.

A light inside an instance is an instance proxy: it cannot be overridden at its proxy path.
Making every instance non-instanceable (to author the results on each light) would undo the
instancing a DCC set up. Instead, for instances that bring their contents in through one
reference to an asset on disk, the processor writes a *wrapper* of that asset, once: a layer
holding an ``over`` of the referenced prim that references the asset and carries the results
of the lights inside it (their time samples in the asset's own time), and retargets each such
instance's reference to the wrapper, with the instance's own layer offset. All the instances
then share one prototype again, and keep it.

Instances of one asset whose results differ (another variant selection on the instance, a
different time offset of an animated rig) cannot share the wrapper: the most common results
get it, and the other instances are made non-instanceable and get results on their lights,
as do lights in nested instances or instances made otherwise (several references, payloads).
The report counts both.
"""

from __future__ import annotations

import hashlib
import json
import os
from typing import TYPE_CHECKING, Any, NamedTuple

if TYPE_CHECKING:
    from .reading import LightRecord
    from .results import Timeline

__all__ = ["InstanceRef", "instance_ref", "is_search_path", "wrapper_name"]


class InstanceRef(NamedTuple):
    """How a light inside an instance reaches its asset."""

    instance: str
    """The instance prim's path."""
    relative: str
    """The light's path relative to the instance (``Lamp/Bulb``)."""
    asset: str
    """The real path of the asset layer the instance references."""
    prim_path: str
    """The prim of that layer it references."""
    offset: float
    """The reference's time offset to the stage (stage time = offset + scale x asset time)."""
    scale: float
    """The reference's time scale to the stage."""
    authored: str = ""
    """The reference's asset path as authored (a search-path path is kept as it is in the
    wrapper, so an output folder published elsewhere still resolves it)."""

    def to_asset_time(self, t: float) -> float:
        """A stage time as the asset's own time."""
        return (t - self.offset) / self.scale


def instance_ref(inst: Any) -> InstanceRef | None:
    """The one reference an instance prim is made of (`relative` left empty: each light fills
    in its own); None when the instance is made otherwise (several or no references,
    payloads, an asset not on disk). Lights in nested instances are not the caller's to ask
    about: they are de-instanced."""
    from pxr import Usd

    if inst.HasAuthoredPayloads():
        return None
    arcs = Usd.PrimCompositionQuery.GetDirectReferences(inst).GetCompositionArcs()
    if len(arcs) != 1:
        return None
    arc = arcs[0]
    layer = arc.GetTargetLayer()
    if layer is None or not layer.realPath or layer.anonymous:
        return None
    offset = arc.GetTargetNode().mapToRoot.Evaluate().timeOffset
    if offset.scale == 0:
        return None
    _editor, item = arc.GetIntroducingListEditor()
    authored = str(getattr(item, "assetPath", "") or "")
    intro = arc.GetIntroducingLayer()
    if not is_search_path(authored) or (intro is not None and intro.realPath and os.path.exists(
            os.path.join(os.path.dirname(intro.realPath), authored))):
        authored = ""     # anchored to its layer (or found beside it): rewritten relative
    return InstanceRef(str(inst.GetPath()), "", str(layer.realPath),
                       str(arc.GetTargetPrimPath()), float(offset.offset), float(offset.scale),
                       authored)


def is_search_path(asset_path: str) -> bool:
    """True for an asset path Ar resolves through its search path (not anchored: neither
    ``./``, ``../`` nor absolute, and no URI scheme)."""
    import re

    return bool(asset_path) and not asset_path.startswith(("./", "../", "/", "\\")) \
        and not os.path.isabs(asset_path) and re.match(r"^[A-Za-z][A-Za-z0-9+.-]*:", asset_path) \
        is None


def wrapper_name(asset: str, prim_path: str, content: list[tuple[str, Any]]) -> str:
    """A content-addressed file name for the wrapper of `asset`'s `prim_path` holding the
    results `content` ((relative light path, timeline in asset time))."""
    key = json.dumps({"asset": asset, "prim": prim_path, "lights": [
        [rel, tl.default.inputs_hash, [[t, r.inputs_hash] for t, r in tl.samples]]
        for rel, tl in content]}, sort_keys=True)
    stem = os.path.splitext(os.path.basename(asset))[0]
    return f"{stem}.{hashlib.sha256(key.encode()).hexdigest()[:12]}.photometric.usda"


def plan_instances(instanced: dict[str, list[tuple[LightRecord, Timeline]]], outdir: str
                    ) -> tuple[dict[str, Any], dict[str, Any],
                               dict[str, list[tuple[LightRecord, Timeline]]]]:
    """Which instances keep their instancing: per referenced asset prim, the instances whose
    lights have the most common results (in the asset's own time) share one wrapper; the
    others are de-instanced. Returns (wrapper file name -> layer, instance path ->
    the Sdf.Reference to author on it, de-instanced instance path -> its lights)."""
    from collections import Counter

    from pxr import Sdf

    from .author import wrapper_layer
    from .results import Timeline

    by_asset: dict[tuple[str, str], dict[str, tuple[Any, ...]]] = {}
    for inst, recs in instanced.items():
        ref = recs[0][0].instance
        assert ref is not None
        # one instance: one time mapping for all its lights
        content = tuple(sorted(
            (rec.instance.relative if rec.instance else "", Timeline(tl.default, tuple(
                (ref.to_asset_time(t), r) for t, r in tl.samples), tl.animated))
            for rec, tl in recs))
        by_asset.setdefault((ref.asset, ref.prim_path), {})[inst] = content
    wrappers: dict[str, Any] = {}
    retarget: dict[str, Any] = {}
    deinstanced: dict[str, list[tuple[LightRecord, Timeline]]] = {}
    for (asset, prim_path), contents in by_asset.items():
        common, _n = Counter(contents.values()).most_common(1)[0]
        name = wrapper_name(asset, prim_path, list(common))
        first = next(iter(contents))
        authored = instanced[first][0][0].instance.authored  # type: ignore[union-attr]
        wrappers[name] = wrapper_layer(asset, prim_path, list(common), outdir, authored)
        for inst, content in contents.items():
            if content == common:
                ref = instanced[inst][0][0].instance
                assert ref is not None
                retarget[inst] = Sdf.Reference(f"./{name}", prim_path,
                                               Sdf.LayerOffset(ref.offset, ref.scale))
            else:
                deinstanced[inst] = instanced[inst]
    return wrappers, retarget, deinstanced
