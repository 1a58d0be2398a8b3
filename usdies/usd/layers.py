"""The stage's layers, checked before USD opens them.

USD opens a stage's sublayers, references and payloads wherever their asset paths lead, and
blocks on a FIFO (or a device) for as long as the other end stays open. :func:`open_layers`
walks the layer graph with Sdf first, from the root layer through every composition arc any
layer authors (in every variant), and refuses a layer that is not a regular file before
anything reads it; the layers it opened stay open while the caller holds them, so opening the
stage afterwards reads nothing twice. Value clips are no composition arc, yet USD opens their
layers as it composes the stage (every clip of a set without a manifest, to make one): the
clips every layer authors (``clips`` metadata: asset paths, manifests, templates, in every
clip set, active or not) are checked alike, a template's frames looked for where USD looks
(beside the layer, and on the search path for a search-path template). USD reads a clip's
own opinions only, but UsdUtils (usdies package, and USD's validators behind usdies validate)
follows every layer any asset path names, a clip layer's arcs and clips and an asset-valued
attribute naming a layer included: a clip layer that may name others (text holding an ``@``
or the word "clip", or any binary one) is opened and walked like a layer, and so is a layer
file an asset value names (found in a text layer's bytes, in C, or by
UsdUtils.ExtractExternalReferences in a binary one).
"""

from __future__ import annotations

import glob
import os
import re
import stat
from collections.abc import Iterator
from typing import Any

from ..errors import UsdiesError
from .assets import split_package
from .values import reason

__all__ = ["check_regular", "open_layers", "open_stage"]


def check_regular(path: str, expected: str) -> None:
    """Raise a UsdiesError when `path` is a directory, a FIFO, a socket or a device (`expected`
    says what it should have been: "a layer (named by ...)"), without opening it: opening a
    FIFO blocks for as long as its other end stays open. A path not on disk passes (a URI, or
    missing: whoever opens it reports that)."""
    try:
        st = os.stat(path)
    except OSError:
        return
    if stat.S_ISDIR(st.st_mode):
        raise UsdiesError(f"{path}: is a directory, expected {expected}")
    if not stat.S_ISREG(st.st_mode):
        raise UsdiesError(f"{path}: is not a regular file (a FIFO, socket or device), "
                          f"expected {expected}")


def open_layers(stage_path: str, search_assets: list[tuple[str, str]] | None = None
                ) -> list[Any]:
    """Every layer the stage's composition arcs name, opened with Sdf after checking that
    each is a regular file (a directory, a FIFO, a socket or a device is refused). Keep the
    list while opening the stage. `search_assets`, when given, receives (authored asset path,
    resolved path) of every arc named by a search-path asset path (what a file appearing
    beside the layer that names it, or earlier on the search path, would replace).

    Raises:
        UsdiesError: a layer that is not a regular file, naming it and the layer that names
            it.
    """
    from pxr import Ar, Sdf

    check_regular(stage_path, "a layer (the stage)")
    try:
        root = Sdf.Layer.FindOrOpen(stage_path)
    except Exception as exc:   # (a Tf error: the layer does not parse)
        raise UsdiesError(reason(exc)) from None
    if root is None:
        return []
    opened = [root]
    found_at: dict[str, Any] = {root.identifier: root}   # resolved path -> layer (or None)
    resolver = Ar.GetResolver()
    # Expression variables as USD composes them: a layer stack's come from its root layer
    # (a sublayer's own are ignored), and a referenced or payloaded layer roots a stack of its
    # own, whose variables those of the stack referencing it override. A layer is walked once
    # for each set of variables it is reached with (its arcs may name other layers then).
    queue = [(root, dict(root.expressionVariables))]
    walked = {(root.identifier, _variables_key(queue[0][1]))}
    while queue:
        layer, variables = queue.pop()
        sublayers = set(layer.subLayerPaths)
        for authored in layer.GetCompositionAssetDependencies():
            asset = evaluated(authored, variables) if authored.startswith("`") else authored
            if not asset:
                continue
            identifier = layer.ComputeAbsolutePath(asset)
            resolved = str(resolver.Resolve(identifier)) if identifier else ""
            if search_assets is not None and resolved and not asset.startswith(("./", "../")) \
                    and not os.path.isabs(asset) and "://" not in asset:
                search_assets.append((asset, resolved))
            if not resolved:
                continue
            if resolved not in found_at:
                check_regular(split_package(resolved)[0],
                              f"a layer (named by {layer.identifier} as {asset})")
                try:
                    found_at[resolved] = Sdf.Layer.FindOrOpen(resolved)
                except Exception:   # (Tf errors: USD reports it when it composes the stage)
                    found_at[resolved] = None
                if found_at[resolved] is not None:
                    opened.append(found_at[resolved])
            found = found_at[resolved]
            if found is None:
                continue
            inner = variables if authored in sublayers else \
                {**dict(found.expressionVariables), **variables}
            key = (resolved, _variables_key(inner))
            if key not in walked:
                walked.add(key)
                queue.append((found, inner))
        data = _text_bytes(layer)
        named = [(a, f"a layer (a value clip named by {layer.identifier} as {a})", True)
                 for a in _clip_assets(layer, variables, data)]
        named += [(a, f"a layer (an asset path in {layer.identifier}: {a})", False)
                  for a in _layer_asset_paths(layer, variables, data)]
        for asset, expected, clip in named:
            if clip and "#" in asset:
                paths = _template_matches(layer, asset)
            else:
                paths = [layer.ComputeAbsolutePath(asset)]
            for path in paths:
                resolved = str(resolver.Resolve(path)) if path else ""
                if not resolved or resolved in found_at:
                    continue
                check_regular(split_package(resolved)[0], expected)
                found = None
                if _may_name_assets(resolved):   # (else it names no layer: left to USD)
                    try:
                        found = Sdf.Layer.FindOrOpen(resolved)
                    except Exception:   # (Tf errors: USD reports it, if it reads it)
                        found = None
                found_at[resolved] = found
                if found is None:
                    continue
                opened.append(found)
                inner = {**dict(found.expressionVariables), **variables}
                key = (resolved, _variables_key(inner))
                if key not in walked:
                    walked.add(key)
                    queue.append((found, inner))
    return opened


def _clip_specs(spec: Any) -> Iterator[Any]:
    """The prim specs under `spec` (a layer's pseudo-root), those in variants too, that author
    value clips (about 5 microseconds a prim)."""
    todo = [spec]
    while todo:
        s = todo.pop()
        if s.HasInfo("clips"):
            yield s
        todo.extend(s.nameChildren.values())
        vsets = s.variantSets
        if vsets:
            for vset in vsets.values():
                todo.extend(v.primSpec for v in vset.variants.values())


def _variables_key(variables: dict[str, Any]) -> str:
    """A set of expression variables as a key (their values may be lists: not hashable)."""
    return repr(sorted(variables.items()))


def evaluated(expression: str, variables: dict[str, Any]) -> str:
    """The asset path a variable expression (```"./${SHOT}.usda"```) names, with the
    expression variables in force for the layer stack it is authored in, or "" when it names
    none (USD then reports why)."""
    from pxr import Sdf

    try:
        value = Sdf.VariableExpression(expression).Evaluate(variables).value
    except Exception:   # (a malformed expression: USD reports it as it composes)
        return ""
    return value if isinstance(value, str) else ""


def authors_clips(layer: Any) -> bool:
    """True when `layer` authors value clips (``clips`` metadata on any prim spec, variants
    included)."""
    data = _text_bytes(layer)
    return (data is None or b"clip" in data) and \
        next(_clip_specs(layer.pseudoRoot), None) is not None


def _text_bytes(layer: Any) -> bytes | None:
    """The bytes of a text layer on disk (``.usda``, not in a package), else None (a binary
    layer, or one not read from a file: its specs must be walked)."""
    path = layer.realPath
    if path and path.endswith(".usda") and "[" not in layer.identifier:
        try:
            with open(path, "rb") as f:   # a regular file: checked before Sdf opened it
                return f.read()
        except OSError:
            return b""
    return None


def _may_name_assets(path: str) -> bool:
    """False for a text layer file (``.usda``) whose bytes hold neither an ``@`` nor the word
    "clip" (looked for in C): it names no asset, no sublayer, no clip (a template's path is a
    string, in ``clips``), so it need not be opened to be walked. A layer file of another kind
    (binary, or of another format) may name some."""
    if not path.endswith(".usda") or "[" in path:
        return True
    try:
        with open(path, "rb") as f:   # a regular file: checked just before
            data = f.read()
    except OSError:
        return False
    return b"@" in data or b"clip" in data


def _clip_assets(layer: Any, variables: dict[str, Any], data: bytes | None = None
                 ) -> list[str]:
    """The asset paths of the value clips `layer` authors: every clip set's clips, manifest and
    template (a template with its ``#`` frame digits, as authored). A text layer that does not
    hold the word "clip" authors none (looked for in its bytes, `data`, in C); any other is
    walked prim by prim."""
    if data is not None and b"clip" not in data:
        return []
    out: list[str] = []
    for spec in _clip_specs(layer.pseudoRoot):
        for clip_set in dict(spec.GetInfo("clips")).values():
            if not isinstance(clip_set, dict):
                continue
            assets = list(clip_set.get("assetPaths") or [])
            for key in ("manifestAssetPath", "templateAssetPath"):
                if clip_set.get(key):
                    assets.append(clip_set[key])
            out.extend(a if isinstance(a, str) else a.path for a in assets)
    return [evaluated(a, variables) if a.startswith("`") else a for a in out if a]


_LAYER_EXTENSIONS: list[bytes] = []   # made once


def _layer_extensions() -> tuple[bytes, ...]:
    """The extensions of the file formats Sdf reads (b".usda", b".usdc", ...), lower case."""
    if not _LAYER_EXTENSIONS:
        from pxr import Sdf

        _LAYER_EXTENSIONS.extend(sorted(
            ("." + e.lower()).encode() for e in Sdf.FileFormat.FindAllFileFormatExtensions()))
    return tuple(_LAYER_EXTENSIONS)


def _text_asset_paths(data: bytes) -> list[str]:
    """The asset paths in a text layer's bytes that end with a layer file's extension (or a
    package's layer, ``x.usdz[y.usda]``), and every variable expression (``@`...`@``): a
    superset, found at each extension (``bytes.find``, in C) back to the ``@`` (or ``@@@``)
    before it on its line, so that an ``@`` in a string elsewhere cannot hide one."""
    exts = _layer_extensions()
    low = data.lower()
    out: list[str] = []
    for prefix in sorted({e for e in exts if not any(o != e and e.startswith(o) for o in exts)}):
        at = low.find(prefix)
        while at >= 0:
            for ext in exts:
                if not low.startswith(ext, at):
                    continue
                end = at + len(ext)
                if low[end:end + 1] == b"[":   # a package's layer
                    close = low.find(b"]", end)
                    end = close + 1 if close >= 0 else end
                line = data.rfind(b"\n", 0, at) + 1
                if data.startswith(b"@@@", end):
                    start = data.rfind(b"@@@", line, at)
                    if start >= 0:
                        out.append(data[start + 3:end].decode("utf-8", "replace"))
                elif data.startswith(b"@", end):
                    start = data.rfind(b"@", line, at)
                    if start >= 0:
                        out.append(data[start + 1:end].decode("utf-8", "replace"))
            at = low.find(prefix, at + 1)
    at = data.find(b"@`")
    while at >= 0:
        end = data.find(b"`@", at + 2)
        if end < 0:
            break
        out.append(data[at + 1:end + 1].decode("utf-8", "replace"))
        at = data.find(b"@`", end + 2)
    return out


def _layer_asset_paths(layer: Any, variables: dict[str, Any], data: bytes | None) -> list[str]:
    """The asset paths `layer` authors (attribute values, metadata, clips, arcs alike) that
    name a layer file (an extension Sdf reads, or a package's layer ``x.usdz[y.usda]``):
    UsdUtils opens each as a layer to follow its own. Found in a text layer's bytes (`data`,
    in C: a superset, the arcs among them walked already); in a binary layer by
    UsdUtils.ExtractExternalReferences (C++, opens nothing)."""
    if data is not None:
        found = _text_asset_paths(data)
    else:
        from pxr import UsdUtils

        try:
            subs, refs, payloads = UsdUtils.ExtractExternalReferences(layer.identifier)
        except Exception:   # (Tf errors: the layer's own arcs are walked regardless)
            return []
        found = [*subs, *refs, *payloads]
    exts = tuple(e.decode() for e in _layer_extensions())
    out = []
    for asset in found:
        asset = evaluated(asset, variables) if asset.startswith("`") else asset
        # a package's file is a layer when the file inside it is (``lib.usdz[a.usda]``);
        # ``lib.usdz[spot.ies]`` is a profile, which the allowed roots judge before any
        # read (the package outside them is never opened)
        name = asset[asset.rfind("[") + 1:-1] if asset.endswith("]") else asset
        if asset and name.lower().endswith(exts):
            out.append(asset)
    return out


_FRAME_DIGITS = re.compile(r"#+(?:\.#+)?")


def _template_matches(layer: Any, template: str) -> list[str]:
    """The files on disk that a clip template's path (``#`` for each frame digit, ``#.###``
    for subframes), authored in `layer`, names, whatever their frames: a superset of those the
    template's times select. Looked for where USD looks for each frame: anchored beside the
    layer and, for a search-path template (no ``./`` or ``../``), in each folder of the
    default search path too (USD anchors a frame that is beside the layer, else searches)."""
    if "://" in template:
        return []
    if os.path.isabs(template):
        bases = [template]
    else:
        bases = []
        real = layer.realPath
        if real and "[" not in layer.identifier:   # (a package's layers: no FIFO inside)
            bases.append(os.path.join(os.path.dirname(real), template))
        if not template.startswith(("./", "../")):
            bases += [os.path.join(folder, template) for folder in
                      os.environ.get("PXR_AR_DEFAULT_SEARCH_PATH", "").split(os.pathsep)
                      if folder]
    out: list[str] = []
    for base in bases:
        pattern = _FRAME_DIGITS.sub("*", glob.escape(os.path.normpath(base)))
        out.extend(sorted(glob.glob(pattern))[:100_000])
    return out


def open_stage(stage_path: str, search_assets: list[tuple[str, str]] | None = None) -> Any:
    """The stage at `stage_path` (every payload loaded), its layers checked first
    (:func:`open_layers`, which fills `search_assets`).

    Raises:
        UsdiesError: a layer is not a regular file, or the stage does not open (naming it
            and USD's reason).
    """
    from pxr import Usd

    try:
        held = open_layers(stage_path, search_assets)
    except UsdiesError as exc:
        raise UsdiesError(f"{stage_path}: cannot open the stage: {exc}") from None
    try:
        stage = Usd.Stage.Open(stage_path, Usd.Stage.LoadAll)
    except Exception as exc:
        raise UsdiesError(f"{stage_path}: cannot open the stage: {reason(exc)}") from None
    del held
    if stage is None:
        raise UsdiesError(f"{stage_path}: cannot open the stage")
    return stage
