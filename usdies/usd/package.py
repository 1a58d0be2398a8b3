"""Package a processed stage into a .usdz: what its consumers need, in a form USD accepts.

A package emits what its stage emits. Its lights are read two ways: renderers that read
UsdLux (Karma, RenderMan, hdEmbree, Cycles) take ``inputs:intensity`` times the raw candela of
the renderer-facing IES file ``inputs:shaping:ies:file``; real-time engines and previews take
the baked results (``photometric:baked:texture`` x ``photometric:baked:intensity``). What goes
in (:data:`CONTENTS`):

* ``renderer`` (the default): the layers, the baked textures and the renderer-facing IES files
  the lights name, so that every consumer reads every light as the processed stage has it.
  The source profiles (``photometric:file``) are left out and their paths emptied: the
  processor's inputs, not what any consumer reads. USD's usdz file-type rule reports the
  ``.ies`` files: the one documented exception (UsdLux itself names IES files).
* ``profiles``: the source profiles too, so that usdies can process the package again (an IES
  profile that names a tilt file, ``TILT=<file>``, which no asset path names and UsdUtils
  would leave behind, goes in with the tilt data inlined:
  :func:`usdies.formats.ies.inline_tilt`).
* ``baked``: the layers and the baked textures only, for engines that read the baked results
  and nothing else. No IES file goes in, so a UsdLux renderer could not shape the lights: their
  ``inputs:intensity`` is authored 0 in the package (a renderer that cannot read the baked
  results shows them off, never as a bare sphere of a few candela), with a warning.

The root layer of a package records its contents in its customLayerData
(:data:`PACKAGE_KEY`); without the source profiles, usdies' validators then check the baked
results without asking for them.

Either way the stage is localised by UsdUtils.LocalizeAsset into a folder, what the
localisation loses is mended there (:func:`_repair_localised`: sublayer offsets inside the
input, layers and profiles reached by two asset paths), and the folder is zipped as it is
(Sdf.ZipFileWriter, root layer first): packaging it again with CreateNewUsdzPackage would
localise it a second time, and a localised layer in a subfolder names its dependencies by
package-root paths that resolve only inside a package. The package is then held to the stage
(:func:`_check_package`: the same prims, nothing named that it does not hold) before it is
published.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable
from typing import Any

from .._atomic import publish, temporary_beside
from .._zip import mark_utf8_names
from ..errors import UsdiesError
from ..formats import FORMATS, format_for_path
from ..formats.ies import inline_tilt
from .assets import relative_asset, split_package
from .schema import ensure_registered

__all__ = ["CONTENTS", "PACKAGE_KEY", "PROFILE_SUFFIXES", "is_baked_package",
           "package"]

CONTENTS = ("renderer", "profiles", "baked")
"""What a package can carry (see the module notes); the first is the default."""
PACKAGE_KEY = "usdies:package"
"""customLayerData key of the root layer of every package usdies writes: its contents (one of
:data:`CONTENTS`)."""
PROFILE_SUFFIXES = tuple(sorted({s for f in FORMATS.values() for s in f.suffixes}))
"""File endings of photometric profiles (those USD's file-extension validator refuses)."""


def package(stage_path: str, output: str, *, contents: str = "renderer",
            overwrite: bool = False) -> list[str]:
    """Write `output` (.usdz) holding `stage_path` and what it depends on, atomically; the
    warnings about it (what a consumer of the package will miss), one line each.

    The stage's layers, value clips and the assets that go in are checked first (each a
    regular file: :func:`~.layers.open_layers`, UsdUtils.ComputeAllDependencies). The layers
    are localised (UsdUtils.LocalizeAsset: every asset path followed and rewritten
    package-relative) into a temporary folder; there, what `contents` (:data:`CONTENTS`)
    leaves out is removed and the asset paths to it emptied, the root layer is marked with
    :data:`PACKAGE_KEY` (its contents), what the localisation
    loses is mended, and the folder is zipped as it is (:func:`_zip_folder`) and checked
    against the stage (see the module notes). A file already at `output` is replaced only
    when it is a package usdies wrote (its root layer carries :data:`PACKAGE_KEY`), or with
    `overwrite`.

    Raises:
        UsdiesError: `contents` is not one of :data:`CONTENTS`, `output` is not a .usdz
            path, a layer, clip or asset is not a regular file (a FIFO, a device), the
            stage cannot be localised or zipped, or the package would not compose what the
            stage does (naming the prims it would lose).
    """
    from pxr import Sdf, UsdUtils

    from .layers import check_regular, open_layers

    ensure_registered()
    if contents not in CONTENTS:
        raise UsdiesError(f"package contents must be one of {', '.join(CONTENTS)}, not "
                          f"{contents!r}")
    profiles = contents == "profiles"
    if not output.lower().endswith(".usdz"):
        raise UsdiesError(f"{output}: the package must be a .usdz file")
    if not overwrite and os.path.lexists(output) and not _is_our_package(output):
        raise UsdiesError(f"{output}: a file usdies did not write is there; it is never "
                          "replaced: name another package, or give --overwrite")
    source = os.path.abspath(stage_path)
    if not os.path.isfile(source):
        raise UsdiesError(f"{stage_path}: no such stage")
    try:   # every layer and value clip a regular file before UsdUtils reads any
        held = open_layers(source)
    except UsdiesError as exc:
        raise UsdiesError(f"{stage_path}: cannot package the stage: {exc}") from None
    # what UsdUtils copies into the package: a FIFO or a device among the assets (a profile,
    # a texture) would block it for good
    _layers, assets, _unresolved = UsdUtils.ComputeAllDependencies(Sdf.AssetPath(source))
    try:
        for asset in assets:
            path = split_package(str(asset))[0]
            check_regular(path, "a file to package")   # (UsdUtils copies each)
    except UsdiesError as exc:
        raise UsdiesError(f"{stage_path}: cannot package the stage: {exc}") from None

    stage = _open(source)   # (once: its prims and its lights)
    want, (unprocessed, photometric, plain) = _prims(stage), _lights(stage)
    del stage
    if unprocessed:
        more = f" and {len(unprocessed) - 3} more" if len(unprocessed) > 3 else ""
        raise UsdiesError(f"{stage_path}: cannot package the stage: {len(unprocessed)} "
                          f"photometric light(s) carry no baked results "
                          f"({', '.join(unprocessed[:3])}{more}); package the output of "
                          "usdies process (its lights that failed say why in its report)")
    notes = []
    if contents == "baked" and photometric:
        notes.append(
            f"{len(photometric)} photometric light(s) carry only their baked results in this "
            "package: renderers that read UsdLux's inputs (Karma, RenderMan, hdEmbree, "
            "Cycles) cannot shape them, so their inputs:intensity is 0 there and they show "
            "off; package without --baked-only for those renderers")
    if contents == "baked" and plain:
        notes.append(
            f"{len(plain)} UsdLux light(s) shaped by an IES file and not photometric lights "
            f"({', '.join(plain[:3])}{' and more' if len(plain) > 3 else ''}) lose it in the "
            "baked-only package, which leaves IES files out: they emit unshaped there (adopt "
            "them with usdies adopt and process them, or package without --baked-only)")
    os.makedirs(os.path.dirname(os.path.abspath(output)), exist_ok=True)
    inlined = _inlined_tilts([split_package(str(a))[0] for a in assets]) if profiles else {}
    # localised into a folder, changed there, and the folder zipped as it is (re-packaging
    # it with CreateNewUsdzPackage localises it again, and that breaks: a localised layer in
    # a subfolder names its dependencies by package-root paths, which only resolve inside a
    # package; the rest of a layered stage was left out, the package held no prim)
    with tempfile.TemporaryDirectory(prefix="usdies-package-") as folder:
        try:   # (no processing callback: with one, USD tries to edit the layers of a
            # referenced .usdz and raises; the profiles are left out below instead)
            done = UsdUtils.LocalizeAsset(Sdf.AssetPath(source), folder, False)
        except Exception as exc:   # USD's own errors (Tf.ErrorException): said in one line
            why = " ".join(str(exc).split())
            raise UsdiesError(f"{stage_path}: cannot gather the stage's dependencies: "
                              f"{why}") from None
        if not done:
            raise UsdiesError(f"{stage_path}: cannot gather the stage's dependencies")
        root_name = os.path.basename(source)
        _repair_localised(source, folder, root_name)
        if profiles:
            _write_inlined(folder, inlined)
        else:
            _leave_out(folder, keep_ies=contents == "renderer")
        root = Sdf.Layer.FindOrOpen(os.path.join(folder, root_name))
        if root is None:
            raise UsdiesError(f"{stage_path}: the localised root layer is missing")
        data = dict(root.customLayerData)
        data[PACKAGE_KEY] = contents   # (what it holds, and that usdies wrote it)
        root.customLayerData = data
        if not root.Save():
            raise UsdiesError(f"{stage_path}: cannot write the localised root layer")
        with temporary_beside(output, ".usdz") as tmp:
            _zip_folder(folder, root_name, tmp, f"{stage_path}: cannot package the stage into "
                                                f"{output}")
            mark_utf8_names(tmp)
            _check_package(want, tmp, stage_path)
            publish(tmp, output)
    del held
    return notes


def _arcs(layer: Any) -> list[tuple[Any, str, int]]:
    """Every layer-naming arc of `layer`: (prim spec path or None for the layer, list op field
    or "subLayers", index) of each sublayer, reference and payload asset path, in a stable order
    (specs by path, items in their list op's order, explicit then prepended then appended)."""
    from pxr import Sdf

    out: list[tuple[Any, str, int]] = [(None, "subLayers", i)
                                       for i in range(len(layer.subLayerPaths))]
    specs: list[Any] = []
    layer.Traverse(Sdf.Path.absoluteRootPath, lambda path: specs.append(path)
                   if path.IsPrimPath() or path.IsPrimVariantSelectionPath() else None)
    for path in sorted(specs, key=str):
        spec = layer.GetPrimAtPath(path)
        if spec is None:   # a variant set's own path ({set=}): no spec of a prim
            continue
        for field in ("referenceList", "payloadList"):
            op = getattr(spec, field)
            for kind in ("explicitItems", "prependedItems", "appendedItems"):
                for i, item in enumerate(getattr(op, kind)):
                    if item.assetPath:
                        out.append((path, f"{field}.{kind}", i))
    return out


def _arc_path(layer: Any, arc: tuple[Any, str, int]) -> str:
    path, field, i = arc
    if path is None:
        return str(layer.subLayerPaths[i])
    name, kind = field.split(".")
    return str(getattr(getattr(layer.GetPrimAtPath(path), name), kind)[i].assetPath)


def _repair_localised(source: str, folder: str, root_name: str) -> None:
    """Mend, in the localised `folder` (UsdUtils.LocalizeAsset's copy of the stage `source`),
    what the localisation loses (usd-core 26.11), by walking the original layers and their
    copies side by side, arc by arc:

    * the layer offset and scale of a sublayer of any layer but the root (a processed stage
      always sublayers its input: an input's own offset sublayers lost theirs, and their
      animation moved against the baked samples);
    * an arc naming a copy that was never written: one layer reached by two asset paths
      (``../lib/lamp.usda`` from the shot, ``./lamp.usda`` beside it; an instance wrapper
      and the input naming one asset) is written once, under one name, and the other name
      points nowhere. Such an arc is pointed at the copy that was written.
    """
    from pxr import Sdf, UsdUtils

    def local(layer_path: str, asset: str) -> str | None:
        """The localised file an asset path in the localised layer names, if written: beside
        the layer, and for a search path (no ./ or ../, as UsdUtils writes them) at the
        package root too, where a package resolves it next."""
        bases = [os.path.dirname(layer_path)]
        if not asset.startswith(("./", "../")):
            bases.append(folder)
        for base in bases:
            candidate = os.path.normpath(os.path.join(base, asset))
            if os.path.isfile(candidate):
                return os.path.realpath(candidate)
        return None

    def original(layer: Any, asset: str) -> Any:
        identifier = Sdf.ComputeAssetPathRelativeToLayer(layer, asset)
        return Sdf.Layer.FindOrOpen(identifier) if identifier else None

    by_content: dict[str, str] | None = None

    def copies(real: str) -> str | None:
        """The copy in the folder of the file at `real` (by SHA-256; hashed once)."""
        nonlocal by_content
        if by_content is None:
            by_content = {}
            for top, _dirs, files in os.walk(folder):
                for name in sorted(files):
                    path = os.path.realpath(os.path.join(top, name))
                    with open(path, "rb") as fh:
                        by_content.setdefault(hashlib.sha256(fh.read()).hexdigest(), path)
        try:
            with open(real, "rb") as fh:
                return by_content.get(hashlib.sha256(fh.read()).hexdigest())
        except OSError:
            return None

    seen: set[tuple[str, str]] = set()  # (original layer, a copy of it) walked
    copy_of: dict[str, str] = {}        # original layer identifier -> its copy's real path
    broken: list[tuple[str, tuple[Any, str, int], str]] = []
    todo = [(Sdf.Layer.FindOrOpen(source), os.path.realpath(os.path.join(folder, root_name)))]
    while todo:
        o_layer, l_path = todo.pop()
        if o_layer is None or (_key(o_layer), l_path) in seen:
            continue   # (one layer may have two copies: each is walked)
        seen.add((_key(o_layer), l_path))
        copy_of.setdefault(_key(o_layer), l_path)
        l_layer = Sdf.Layer.FindOrOpen(l_path)
        if l_layer is None:
            continue
        dirty = False
        o_arcs, l_arcs = _arcs(o_layer), _arcs(l_layer)
        if len(o_arcs) != len(l_arcs):
            continue   # not the same structure: left as UsdUtils wrote it (checked after)
        for o_arc, l_arc in zip(o_arcs, l_arcs, strict=True):
            if o_arc[0] is None and o_layer.subLayerOffsets[o_arc[2]] != \
                    l_layer.subLayerOffsets[l_arc[2]]:
                l_layer.subLayerOffsets[l_arc[2]] = o_layer.subLayerOffsets[o_arc[2]]
                dirty = True
            target = original(o_layer, _arc_path(o_layer, o_arc))
            found = local(l_path, _arc_path(l_layer, l_arc))
            if target is None:
                continue
            if found is None:
                broken.append((_key(target), l_arc, l_path))
            else:
                todo.append((target, found))
        if _repair_asset_values(o_layer, l_layer, l_path, local, copies):
            dirty = True
        if dirty:
            l_layer.Save()
    # each layer mended once, however many arcs name the copy that is not there: the same
    # asset path in one layer names one asset, so USD's own walk over every asset path of
    # the layer (sublayers, references, payloads) replaces it wherever it is
    fixes: dict[str, dict[str, str]] = {}
    for identifier, l_arc, l_path in broken:
        copy = copy_of.get(identifier)
        l_layer = Sdf.Layer.FindOrOpen(l_path)
        if copy is None or l_layer is None:
            continue   # no copy of it at all: the check after packaging says so
        fixes.setdefault(l_path, {})[_arc_path(l_layer, l_arc)] = \
            relative_asset(copy, os.path.dirname(l_path))
    for l_path, mapping in fixes.items():
        l_layer = Sdf.Layer.FindOrOpen(l_path)
        UsdUtils.ModifyAssetPaths(l_layer, lambda asset, m=mapping: m.get(asset, asset))
        l_layer.Save()


def _property_paths(layer: Any) -> list[Any]:
    """The paths of every property spec of `layer` (variants' included)."""
    from pxr import Sdf

    paths: list[Any] = []
    layer.Traverse(Sdf.Path.absoluteRootPath,
                   lambda path: paths.append(path) if path.IsPropertyPath() else None)
    return paths


def _repair_asset_values(o_layer: Any, l_layer: Any, l_path: str,
                         local: Callable[[str, str], str | None],
                         copies: Callable[[str], str | None]) -> bool:
    """Point each asset value of the localised `l_layer` that names a file the folder does not
    hold at the copy of the file its original in `o_layer` names (found by content: `copies`
    maps a real path to the copy of it in the folder). True when something changed."""
    from pxr import Ar, Sdf

    def fixed(o_value: Any, l_value: Any) -> Any:
        if not isinstance(l_value, Sdf.AssetPath) or not isinstance(o_value, Sdf.AssetPath):
            return l_value
        if not l_value.path or local(l_path, l_value.path) is not None or not o_value.path:
            return l_value
        resolved = str(Ar.GetResolver().Resolve(
            Sdf.ComputeAssetPathRelativeToLayer(o_layer, o_value.path)))
        copy = copies(resolved) if resolved else None
        if copy is None:
            return l_value
        return Sdf.AssetPath(relative_asset(copy, os.path.dirname(l_path)))

    dirty = False
    for path in _property_paths(l_layer):
        spec, o_spec = l_layer.GetAttributeAtPath(path), o_layer.GetAttributeAtPath(path)
        if spec is None or o_spec is None or spec.typeName != Sdf.ValueTypeNames.Asset:
            continue
        if spec.HasDefaultValue() and o_spec.HasDefaultValue():
            new = fixed(o_spec.default, spec.default)
            if new != spec.default:
                spec.default, dirty = new, True
        for t in l_layer.ListTimeSamplesForPath(path):
            value = l_layer.QueryTimeSample(path, t)
            o_value = o_layer.QueryTimeSample(path, t)
            new = fixed(o_value, value)
            if new != value:
                l_layer.SetTimeSample(path, t, new)
                dirty = True
    return dirty


def _leave_out(folder: str, *, keep_ies: bool) -> None:
    """In the localised layers of `folder`, empty every asset path that names a profile (the
    default and every time sample of each asset attribute), but with `keep_ies` those of
    ``inputs:shaping:ies:file`` (the files renderers read); then remove the profile files no
    path names any more. Without `keep_ies`, every photometric light's ``inputs:intensity``
    is 0 where its results are authored (no IES file shapes it: see the module notes). (The
    localisation runs without a processing callback, which cannot leave them out: with
    one, USD edits the layers of a referenced .usdz, and raises.)"""
    from pxr import Sdf

    from .schema import BAKED

    kept: set[str] = set()

    def emptied(value: Any, name: str, layer_path: str) -> Any:
        if isinstance(value, Sdf.AssetPath):
            if not value.path.lower().endswith(PROFILE_SUFFIXES):
                return value
            if keep_ies and name == "inputs:shaping:ies:file":
                base = os.path.dirname(layer_path) if value.path.startswith(("./", "../")) \
                    else folder   # (a search path: from the package root)
                kept.add(os.path.realpath(os.path.join(base, value.path)))
                return value
            return Sdf.AssetPath("")
        if isinstance(value, (list, tuple)) or type(value).__name__ == "AssetPathArray":
            return type(value)([emptied(v, name, layer_path) for v in value]) \
                if len(value) else value
        return value

    vt = Sdf.ValueTypeNames
    for top, _dirs, files in os.walk(folder):
        for file_name in files:
            if not file_name.lower().endswith((".usd", ".usda", ".usdc")):
                continue
            layer_path = os.path.join(top, file_name)
            layer = Sdf.Layer.FindOrOpen(layer_path)
            if layer is None:
                continue
            dirty = False
            for path in _property_paths(layer):
                spec = layer.GetAttributeAtPath(path)
                if spec is None:
                    continue
                if not keep_ies and spec.name == BAKED["intensity"]:
                    prim = spec.owner
                    power = prim.attributes.get("inputs:intensity") or \
                        Sdf.AttributeSpec(prim, "inputs:intensity", vt.Float)
                    for t in layer.ListTimeSamplesForPath(power.path):
                        layer.EraseTimeSample(power.path, t)
                    power.default = 0.0
                    dirty = True
                if spec.typeName not in (vt.Asset, vt.AssetArray):
                    continue
                if spec.HasDefaultValue():
                    new = emptied(spec.default, spec.name, layer_path)
                    if new != spec.default:
                        spec.default = new
                        dirty = True
                for t in layer.ListTimeSamplesForPath(path):
                    value = layer.QueryTimeSample(path, t)
                    new = emptied(value, spec.name, layer_path)
                    if new != value:
                        layer.SetTimeSample(path, t, new)
                        dirty = True
            if dirty:
                layer.Save()
    # (a referenced .usdz goes in whole, as it is)
    for top, _dirs, files in os.walk(folder):
        for file_name in files:
            path = os.path.join(top, file_name)
            if file_name.lower().endswith(PROFILE_SUFFIXES) and os.path.realpath(path) not in kept:
                os.remove(path)


def _key(layer: Any) -> str:
    """One layer whatever asset path reached it: its real path (its identifier when it has
    none, an anonymous or packaged layer)."""
    return os.path.realpath(layer.realPath) if layer.realPath else str(layer.identifier)


def _open(path: str) -> Any:
    """The stage at `path`, every payload loaded."""
    from pxr import Usd

    return Usd.Stage.Open(path, Usd.Stage.LoadAll)


def _prims(stage: Any) -> dict[str, str]:
    """Every prim of `stage` by path: its type name."""
    return {str(p.GetPath()): str(p.GetTypeName()) for p in stage.TraverseAll()}


def _lights(stage: Any) -> tuple[list[str], list[str], list[str]]:
    """Of `stage` (instance proxies included): the photometric lights that carry no baked
    results (a stage that was not processed, or whose lights failed), those that do, and the
    plain UsdLux lights (no PhotometricLightAPI) shaped by an IES file."""
    from pxr import Usd, UsdLux

    from .schema import API_NAME, BAKED

    unprocessed: list[str] = []
    photometric: list[str] = []
    plain: list[str] = []
    for prim in Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies(
            Usd.PrimAllPrimsPredicate)):
        if prim.HasAPI(API_NAME):
            attr = prim.GetAttribute(BAKED["intensity"])
            done = attr and attr.HasAuthoredValue()
            (photometric if done else unprocessed).append(str(prim.GetPath()))
        elif prim.HasAPI(UsdLux.LightAPI):
            ies = prim.GetAttribute("inputs:shaping:ies:file")
            value = ies.Get() if ies else None
            if value is not None and value.path:
                plain.append(str(prim.GetPath()))
    return unprocessed, photometric, plain


def _check_package(want: dict[str, str], usdz: str, stage_path: str) -> None:
    """Raise unless the package `usdz` composes what the stage does (`want`: its prims, see
    :func:`_prims`): the same prims (path and type) and nothing it names unresolved but the
    profile paths a baked package empties. A limit of UsdUtils' localisation that the repairs
    above do not cover is said, rather than a package that lost part of the stage."""
    from pxr import Sdf, UsdUtils

    got = _prims(_open(usdz))
    lost = sorted(p for p in want if got.get(p) != want[p])
    if lost:
        more = f" and {len(lost) - 5} more" if len(lost) > 5 else ""
        raise UsdiesError(f"{stage_path}: cannot package the stage: the package would lose "
                          f"{', '.join(lost[:5])}{more} (UsdUtils' localisation of its layers "
                          "failed there)")
    _layers, _assets, unresolved = UsdUtils.ComputeAllDependencies(Sdf.AssetPath(usdz))
    missing = sorted(str(u) for u in unresolved if str(u))
    if missing:
        raise UsdiesError(f"{stage_path}: cannot package the stage: the package names "
                          f"{', '.join(missing[:5])}, which it does not hold")


def _zip_folder(folder: str, root_name: str, usdz: str, failure: str) -> None:
    """Write the files of `folder` into the new package `usdz` under their paths there, the
    root layer `root_name` first (a usdz's first file is its root layer), the others in
    sorted order (the same package from the same folder), by Sdf.ZipFileWriter (aligned as
    usdz requires: what CreateNewUsdzPackage writes its localised files with)."""
    from pxr import Sdf

    names = sorted(os.path.relpath(os.path.join(top, f), folder).replace(os.sep, "/")
                   for top, _dirs, files in os.walk(folder) for f in files)
    writer = Sdf.ZipFileWriter.CreateNew(usdz)
    for name in [root_name, *(n for n in names if n != root_name)]:
        if not writer.AddFile(os.path.join(folder, name), name):
            writer.Discard()
            raise UsdiesError(f"{failure}: cannot add {name}")
    if not writer.Save():
        raise UsdiesError(failure)


def _inlined_tilts(paths: list[str]) -> dict[str, bytes]:
    """For each IES profile among `paths` (files on disk) that names a tilt file found beside
    it (``TILT=<file>``): its SHA-256 -> its bytes with the tilt data inlined
    (:func:`usdies.formats.ies.inline_tilt`). UsdUtils packages only what asset paths name, so
    a tilt file would be left behind, and a profile read from inside a package has no folder
    to look one up in: the re-processed package would light without the tilt."""
    out: dict[str, bytes] = {}
    for path in paths:
        if format_for_path(path) != "ies" or not os.path.isfile(path):
            continue
        new = inline_tilt(path)
        if new is not None:
            with open(path, "rb") as fh:
                out[hashlib.sha256(fh.read()).hexdigest()] = new
    return out


def _write_inlined(folder: str, inlined: dict[str, bytes]) -> None:
    """Replace, in the localised `folder`, each profile copy whose SHA-256 is a key of
    `inlined` with its inlined bytes (the copies are UsdUtils' own, never the stage's)."""
    for top, _dirs, files in os.walk(folder):
        for name in files:
            if not name.lower().endswith(PROFILE_SUFFIXES):
                continue
            path = os.path.join(top, name)
            with open(path, "rb") as fh:
                new = inlined.get(hashlib.sha256(fh.read()).hexdigest())
            if new is not None:
                with open(path, "wb") as fh:
                    fh.write(new)


def _is_our_package(path: str) -> bool:
    """True for a usdz whose root layer says usdies wrote it (:data:`PACKAGE_KEY`)."""
    from pxr import Sdf

    try:
        layer = Sdf.Layer.OpenAsAnonymous(path)
    except Exception:   # not a package USD reads
        return False
    return layer is not None and PACKAGE_KEY in layer.customLayerData


def is_baked_package(stage: Any) -> bool:
    """True for a stage opened from a package that leaves the source profiles out (its
    ``photometric:file`` paths are empty on purpose): ``renderer`` or ``baked`` contents."""
    return stage.GetRootLayer().customLayerData.get(PACKAGE_KEY) in ("renderer", "baked")
