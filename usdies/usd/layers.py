"""The stage's layers, checked before USD opens them.

USD opens a stage's sublayers, references and payloads wherever their asset paths lead, and
blocks on a FIFO (or a device) for as long as the other end stays open. :func:`open_layers`
walks the layer graph with Sdf first, from the root layer through every composition arc any
layer authors (in every variant), and refuses a layer that is not a regular file before
anything reads it; the layers it opened stay open while the caller holds them, so opening the
stage afterwards reads nothing twice.
"""

from __future__ import annotations

import os
import stat
from typing import Any

from ..errors import UsdiesError
from .assets import split_package

__all__ = ["open_layers", "open_stage"]


def _check_file(path: str, what: str) -> None:
    try:
        st = os.stat(path)
    except OSError:
        return   # not on disk (a URI, or missing: USD reports what it cannot open)
    if stat.S_ISDIR(st.st_mode):
        raise UsdiesError(f"{path}: is a directory, expected a layer ({what})")
    if not stat.S_ISREG(st.st_mode):
        raise UsdiesError(f"{path}: is not a regular file (a FIFO, socket or device), "
                          f"expected a layer ({what})")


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

    _check_file(stage_path, "the stage")
    root = Sdf.Layer.FindOrOpen(stage_path)
    if root is None:
        return []
    opened = [root]
    seen = {root.identifier}
    resolver = Ar.GetResolver()
    queue = [root]
    while queue:
        layer = queue.pop()
        for asset in layer.GetCompositionAssetDependencies():
            if not asset or asset.startswith("`"):   # an expression: USD evaluates it
                continue
            identifier = layer.ComputeAbsolutePath(asset)
            resolved = str(resolver.Resolve(identifier)) if identifier else ""
            if search_assets is not None and resolved and not asset.startswith(("./", "../")) \
                    and not os.path.isabs(asset) and "://" not in asset:
                search_assets.append((asset, resolved))
            if not resolved or resolved in seen:
                continue
            seen.add(resolved)
            _check_file(split_package(resolved)[0], f"named by {layer.identifier} as {asset}")
            try:
                found = Sdf.Layer.FindOrOpen(resolved)
            except Exception:   # (Tf errors: USD reports it when it composes the stage)
                found = None
            if found is not None:
                opened.append(found)
                queue.append(found)
    return opened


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
        lines = str(exc).strip().splitlines()
        raise UsdiesError(f"{stage_path}: cannot open the stage: "
                          f"{lines[-1] if lines else type(exc).__name__}") from None
    del held
    if stage is None:
        raise UsdiesError(f"{stage_path}: cannot open the stage")
    return stage
