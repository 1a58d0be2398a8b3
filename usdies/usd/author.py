"""Authoring: the override layer with every light's results, the root layer, atomic exports.

Everything here is Sdf: the processed stage is a new root layer that sublayers
``[NAME.photometric.usda, the input]``; the override layer holds the results, authored inside
one ``Sdf.ChangeBlock`` by copying one template prim spec per distinct :class:`LightResult`
(``Sdf.CopySpec``: one call per light instead of one per attribute, with the same bytes).

Instances: a light inside an instance cannot be overridden at its instance-proxy path, so the
instances (and nested instances) that hold photometric lights are made non-instanceable in the
override layer; everything else stays instanced.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

from .._atomic import publish, temporary_beside
from .._version import __version__
from .assets import relative_asset
from .controls import SHAPING_NEUTRAL
from .results import LightResult, Timeline
from .schema import BAKED

__all__ = ["SCENE_METADATA", "copy_metadata", "describe_scene", "export_if_changed",
           "override_layer", "root_layer", "wrapper_layer"]

HASH = BAKED["inputs_hash"]
_TYPES = {"texture": "Asset", "layout": "Token", "inputs_hash": "String", "target": "Token"}
"""Sdf value type of each baked result (Float for the rest)."""


def _items(result: LightResult) -> list[tuple[str, str, Any]]:
    """The attributes to author on a light, as (name, Sdf type name, value)."""
    from pxr import Sdf

    items: list[tuple[str, str, Any]] = []
    values = result.baked_attributes()
    for key, name in BAKED.items():
        v = values[name]
        if v is not None:
            items.append((name, _TYPES.get(key, "Float"),
                          Sdf.AssetPath(v) if key == "texture" else v))
    items.append(("inputs:shaping:ies:file", "Asset", Sdf.AssetPath(result.ies_file)))
    items.append(("inputs:shaping:ies:normalize", "Bool", False))
    # the profile is the distribution: no cone, focus or angle scale on top of it
    items.extend((name, "Float", value) for name, value in SHAPING_NEUTRAL.items())
    if result.usdlux_intensity is not None:
        items.append(("inputs:normalize", "Bool", True))
        items.append(("inputs:intensity", "Float", result.usdlux_intensity))
    return items


def _same(a: Any, b: Any) -> bool:
    return type(a) is type(b) and (a == b or (a != a and b != b))


def _author(layer: Any, path: str, timeline: Timeline) -> None:
    """Author a light's results: defaults, and time samples for the outputs that vary over
    the authored times (floats then interpolate linearly between them as USD does; tokens,
    strings and assets are held)."""
    from pxr import Sdf

    spec = Sdf.CreatePrimInLayer(layer, Sdf.Path(path))
    spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["ShapingAPI"]))
    default = {n: (ty, v) for n, ty, v in _items(timeline.default)}
    per_time = [(t, {n: v for n, _ty, v in _items(r)}) for t, r in timeline.samples]
    types = {n: ty for _t, r in timeline.samples for n, ty, _v in _items(r)}
    types.update((n, ty) for n, (ty, _v) in default.items())
    vt = Sdf.ValueTypeNames
    # every output any time has (one may exist only at some times: an intensity once a black
    # colour brightens, a declared flux once the profile is relative)
    for name, type_name in types.items():
        attr = Sdf.AttributeSpec(spec, name, getattr(vt, type_name))
        value = default[name][1] if name in default else None
        if value is not None:
            attr.default = value
        values = [(t, vals.get(name)) for t, vals in per_time]
        # the inputs hash is sampled at every authored time (validate checks each one)
        if values and (name == HASH or not all(_same(v, value) for _t, v in values)):
            for t, v in values:
                if v is not None:
                    layer.SetTimeSample(attr.path, t, v)


def override_layer(lights: Sequence[tuple[str, Timeline, tuple[str, ...]]],
                   source_name: str, retarget: dict[str, Any] | None = None, *,
                   tick: Callable[[int], None] | None = None, every: int = 1000) -> Any:
    """An anonymous layer with every light's results: `lights` are (spec path, timeline,
    instances above the light); the spec path may hold variant selections
    (``/Set{look=warm}Lamp``: the results go inside that variant). Lights sharing one
    timeline object share one template spec. `retarget`: instance path -> the Sdf.Reference
    (to a wrapper of its asset) that replaces its references, keeping it instanced.
    `tick(n)`: called with the lights authored so far, every `every` lights."""
    from pxr import Sdf

    layer = Sdf.Layer.CreateAnonymous(".usda")
    with Sdf.ChangeBlock():
        for path in sorted({i for _p, _r, instances in lights for i in instances}):
            Sdf.CreatePrimInLayer(layer, Sdf.Path(path)).instanceable = False
        for path, reference in sorted((retarget or {}).items()):
            # an explicit list in this stronger layer replaces the input's references
            Sdf.CreatePrimInLayer(layer, Sdf.Path(path)).referenceList.explicitItems = \
                [reference]
        templates = Sdf.Layer.CreateAnonymous(".usda")
        made: dict[int, str] = {}
        parents: set[str] = set()
        for n, (path, result, _i) in enumerate(sorted(lights, key=lambda r: r[0])):
            if tick is not None and n % every == 0:
                tick(n)
            if id(result) not in made:
                made[id(result)] = f"/T{len(made)}"
                _author(templates, made[id(result)], result)
            spec_path = Sdf.Path(path)
            parent = str(spec_path.GetParentPath())
            if parent != "/" and parent not in parents:
                Sdf.CreatePrimInLayer(layer, Sdf.Path(parent))
                parents.add(parent)
            if spec_path.IsPrimVariantSelectionPath():
                # the light's own variant (/World/Lamp{look=warm}): its variant set and
                # variant specs made first (CopySpec into it needs them: it raised)
                Sdf.CreatePrimInLayer(layer, spec_path)
            if layer.GetPrimAtPath(spec_path):  # already there (an ancestor of another light)
                _author(layer, path, result)
            else:
                Sdf.CopySpec(templates, made[id(result)], layer, spec_path)
    if tick is not None:
        tick(len(lights))
    layer.documentation = (f"Photometric results baked by usdies {__version__} from "
                           f"{source_name}. Generated: do not edit.")
    return layer


def wrapper_layer(asset: str, prim_path: str, lights: Sequence[tuple[str, Timeline]],
                  folder: str, authored: str = "") -> Any:
    """A layer that stands in for `asset`'s `prim_path` with the results of the lights under
    it: an ``over`` at that path referencing the asset, and each light's results at its path
    relative to it (time samples in the asset's own time). Written in `folder`, beside the
    override layer, so that the results' asset paths hold as they are. The asset is
    referenced by its `authored` path when it is given (a search-path path: it stays one),
    else by a path relative to `folder`."""
    from pxr import Sdf

    layer = Sdf.Layer.CreateAnonymous(".usda")
    with Sdf.ChangeBlock():
        top = Sdf.CreatePrimInLayer(layer, Sdf.Path(prim_path))
        top.specifier = Sdf.SpecifierOver
        path = authored or relative_asset(asset, folder)
        top.referenceList.explicitItems = [Sdf.Reference(path, prim_path)]
        for rel, timeline in lights:
            _author(layer, str(Sdf.Path(prim_path).AppendPath(Sdf.Path(rel))), timeline)
    layer.documentation = (f"usdies: {asset} ({prim_path}) with the photometric results of "
                           "its lights, for its instances to reference. Generated: do not "
                           "edit.")
    return layer


def root_layer(source_root: Any, stage_path: str, override_path: str, outdir: str,
               problems: list[str] | None = None) -> Any:
    """The processed stage's root layer: the input root layer's stage metadata (defaultPrim,
    upAxis, metersPerUnit...) and the sublayers ``[override, input]``. Metadata holding a
    number that is not finite (``metersPerUnit = nan``) is not carried over (nothing
    non-finite is authored): a line naming it is added to `problems`."""
    from pxr import Sdf

    root = Sdf.Layer.CreateAnonymous(".usda")
    copy_metadata(source_root, root, stage_path, problems)
    root.documentation = f"usdies output for {os.path.basename(stage_path)}"
    root.subLayerPaths.append("./" + os.path.basename(override_path))
    root.subLayerPaths.append(input_asset_path(
        os.path.abspath(source_root.realPath or stage_path), outdir))
    return root


SCENE_METADATA = ("defaultPrim", "upAxis", "metersPerUnit")
"""What an output layer that is no stage's root (the override layer, read alone by a
validator) carries of the input's metadata: what a layer's scene description means, without
a key that would change how it composes (timeCodesPerSecond would rescale its samples)."""


def copy_metadata(source: Any, layer: Any, stage_path: str, problems: list[str] | None = None,
                  keys: tuple[str, ...] | None = None) -> None:
    """Copy the layer metadata of `source` (the input's root layer) onto `layer`: every key
    but the sublayers and documentation, or only `keys`. A value holding a number that is not
    finite (``metersPerUnit = nan``) is not copied (nothing non-finite is authored): a line
    naming it is added to `problems`."""
    from .values import all_finite

    for key in source.pseudoRoot.ListInfoKeys():
        if key in ("subLayers", "subLayerOffsets", "documentation") or \
                (keys is not None and key not in keys):
            continue
        value = source.pseudoRoot.GetInfo(key)
        if not all_finite(value):
            if problems is not None:
                problems.append(f"{stage_path}: the root layer's {key} is {value!r}; expected "
                                "finite numbers (not carried into the output, where USD's "
                                "fallback applies)")
            continue
        layer.pseudoRoot.SetInfo(key, value)


def describe_scene(layer: Any, stage: Any) -> None:
    """Give the override `layer` of `stage` what a validator reading it alone asks of a file:
    the input's :data:`SCENE_METADATA`, and its default prim's spec the type the prim
    composes to (what its opinion already is, so nothing composes otherwise)."""
    copy_metadata(stage.GetRootLayer(), layer, "", keys=SCENE_METADATA)
    top = layer.GetPrimAtPath(f"/{layer.defaultPrim}") if layer.defaultPrim else None
    composed = stage.GetPrimAtPath(top.path) if top is not None else None
    if top is not None and not top.typeName and composed:
        top.typeName = composed.GetTypeName()


def input_asset_path(stage_file: str, outdir: str) -> str:
    """How the processed stage names its input: by the search-path form Ar resolves when the
    input lies under a folder of Ar's default search path (``PXR_AR_DEFAULT_SEARCH_PATH``;
    ``shots/shot010.usda``), so that a published output folder finds it wherever that search
    path points; else relative to the output folder (``../shot010.usda``)."""
    from pxr import Ar

    real = os.path.realpath(stage_file)
    for folder in os.environ.get("PXR_AR_DEFAULT_SEARCH_PATH", "").split(os.pathsep):
        if not folder:
            continue
        root = os.path.realpath(folder)
        if not real.startswith(root.rstrip(os.sep) + os.sep):
            continue
        candidate = os.path.relpath(real, root).replace(os.sep, "/")
        if os.path.exists(os.path.join(outdir, candidate)):
            continue   # it would be found beside the output first
        resolved = str(Ar.GetResolver().Resolve(candidate))
        if resolved and os.path.realpath(resolved) == real:
            return candidate
    return relative_asset(stage_file, outdir)


def export_if_changed(layer: Any, path: str) -> None:
    """Export a layer atomically (a temporary file, then a rename), keeping the existing file
    untouched when its bytes are the same."""
    with temporary_beside(path, os.path.splitext(path)[1] or ".usda") as tmp:
        if not layer.Export(tmp):   # the suffix chooses the format (usda text, usdc crate)
            raise OSError(f"cannot export {path}")
        if os.path.isfile(path) and os.path.getsize(path) == os.path.getsize(tmp):
            with open(path, "rb") as a, open(tmp, "rb") as b:
                if a.read() == b.read():
                    return
        publish(tmp, path)
