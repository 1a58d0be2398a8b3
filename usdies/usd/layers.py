"""The stage's layers, checked before USD opens them.

USD opens a stage's sublayers, references and payloads wherever their asset paths lead, and
blocks on a FIFO (or a device) for as long as the other end stays open. :func:`open_layers`
walks the layer graph with Sdf first, from the root layer through every composition arc any
layer authors (in every variant), and refuses a layer that is not a regular file before
anything reads it; the layers it opened stay open while the caller holds them, so opening the
stage afterwards reads nothing twice. Value clips are no composition arc, yet USD opens their
layers as it composes the stage (every clip of a set without a manifest, to make one): the
clips every layer authors (``clips`` metadata: asset paths, manifests, templates) are checked
alike, though not opened (USD reads a clip's own opinions only, never its arcs).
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
    clips: set[str] = set()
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
        for asset in _clip_assets(layer, variables):
            identifier = layer.ComputeAbsolutePath(asset)
            for path in _template_matches(identifier) if "#" in asset else [identifier]:
                resolved = str(resolver.Resolve(path)) if path else ""
                if resolved and resolved not in found_at and resolved not in clips:
                    clips.add(resolved)   # checked, not opened: USD reads no arc of a clip
                    check_regular(split_package(resolved)[0],
                                  f"a layer (a value clip named by {layer.identifier} as "
                                  f"{asset})")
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
    return _may_author_clips(layer) and next(_clip_specs(layer.pseudoRoot), None) is not None


def _may_author_clips(layer: Any) -> bool:
    """False for a text layer on disk whose bytes do not hold the word "clip" (looked for in
    C, where walking its prims costs microseconds each): it authors no value clips."""
    path = layer.realPath
    if path and path.endswith(".usda") and "[" not in layer.identifier:
        try:
            with open(path, "rb") as f:   # a regular file: checked before Sdf opened it
                return b"clip" in f.read()
        except OSError:
            return False
    return True


def _clip_assets(layer: Any, variables: dict[str, Any]) -> list[str]:
    """The asset paths of the value clips `layer` authors: every clip set's clips, manifest and
    template (a template with its ``#`` frame digits, as authored). A text layer that does not
    hold the word "clip" authors none (looked for in its bytes, in C); any other is walked
    prim by prim."""
    if not _may_author_clips(layer):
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


_FRAME_DIGITS = re.compile(r"#+(?:\.#+)?")


def _template_matches(identifier: str) -> list[str]:
    """The files on disk that a clip template's path (``#`` for each frame digit, ``#.###``
    for subframes) names, whatever their frames: a superset of those the template's times
    select."""
    if "://" in identifier or not os.path.isabs(identifier):
        return []
    pattern = glob.escape(identifier)
    pattern = _FRAME_DIGITS.sub("*", pattern)
    return sorted(glob.glob(pattern))[:100_000]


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
