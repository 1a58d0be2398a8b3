"""What a clean run of a stage depended on, kept beside its outputs: a no-change rerun proves
nothing changed from the files' own modification data and skips the work.

After a stage is processed without a problem, ``OUT/.usdies/NAME.usda.json`` records:

* every layer the stage used (sublayers, references, payloads, value clips): real path, size
  and modification time in nanoseconds; the same of every profile (and TILT file) its lights
  read;
* for every profile and composition arc named by a search-path asset path, where it
  resolved: resolving it again must give the same file, and a file of that name beside any
  of the stage's layers (which Ar would now find first) counts as a change (a file that
  appears elsewhere changes nothing: an anchored path names one file, and one that did not
  resolve made the last run fail, which keeps no record);
* the modification time of the folders of value-clip layers (a new clip file there may
  join the stage);
* the run's settings (target, layer format, allowed roots, the environment variables and the
  configuration file usdies and Ar read) and the usdies version;
* every file the run wrote for the stage (its layers, wrappers, textures and renderer files):
  path relative to the output folder, size and sha256;
* the stage's report.

A rerun whose stage's record holds in every line (each checked with one ``stat``, the
outputs by their hash) returns the recorded report marked ``unchanged`` without opening the
stage; anything else, or no record, or a record that does not read, processes the stage.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from collections.abc import Iterable
from dataclasses import asdict
from typing import TYPE_CHECKING, Any

from .._atomic import atomic_write_bytes
from .._version import __version__
from ..errors import UsdiesError

if TYPE_CHECKING:
    from .controls import LightError, LightSettings
    from .reports import StageReport
    from .results import LightResult
    from .store import TextureStore

__all__ = ["ENVIRONMENT", "record_path", "report_from_record", "save_record",
           "save_run_record", "unchanged_report"]

ENVIRONMENT = ("USDIES_ALLOWED_ROOTS", "USDIES_CONFIG", "PXR_AR_DEFAULT_SEARCH_PATH",
               "PXR_PLUGINPATH_NAME")
"""Environment variables that change what a run reads or how Ar resolves."""

FOLDER = ".usdies"
"""The output folder's subfolder of run records."""


def record_path(outdir: str, root_out: str) -> str:
    """Where the record of the stage written to `root_out` lives."""
    return os.path.join(outdir, FOLDER, os.path.basename(root_out) + ".json")


def _stat(path: str) -> list[int] | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return [st.st_size, st.st_mtime_ns]


def _sha(path: str) -> str | None:
    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
    except OSError:
        return None
    return h.hexdigest()


def _settings(settings: dict[str, Any]) -> dict[str, Any]:
    from .assets import CONFIG_FILE, CONFIG_VARIABLE

    config = os.path.expanduser(os.environ.get(CONFIG_VARIABLE) or CONFIG_FILE)
    return {**settings, "usdies": __version__,
            "environment": {k: os.environ.get(k) for k in ENVIRONMENT},
            "config": [config, _stat(config)]}


def save_record(outdir: str, root_out: str, *, settings: dict[str, Any],
                layers: Iterable[str], profiles: Iterable[str],
                search_assets: Iterable[tuple[str, str]], outputs: Iterable[str],
                report: dict[str, Any], watched_folders: Iterable[str] = ()) -> None:
    """Write the record of a clean run (see the module notes). `profiles`: the files the
    lights' profiles were read from (the package for a profile inside one); `search_assets`:
    (authored search-path asset path, resolved path) of profiles and composition arcs;
    `outputs`: absolute paths of the files the run wrote for the stage; `watched_folders`:
    folders in which any new file counts as a change (those of value-clip layers)."""
    layers = list(layers)
    files = sorted(set(layers) | set(profiles))
    folders = sorted(set(watched_folders))
    written = sorted(set(outputs))
    doc = {"settings": _settings(settings),
           "files": [[f, _stat(f)] for f in files],
           "folders": [[d, _stat(d)] for d in folders],
           "layer_folders": sorted({os.path.dirname(f) for f in layers}),
           "search_assets": sorted(set(search_assets)),
           "outputs": [[os.path.relpath(f, outdir), os.path.getsize(f), _sha(f)]
                       for f in written],
           "report": report}
    data = (json.dumps(doc, sort_keys=True, indent=1, allow_nan=False) + "\n").encode()
    path = record_path(outdir, root_out)
    try:
        with open(path, "rb") as f:
            if f.read() == data:
                return
    except OSError:
        pass
    os.makedirs(os.path.dirname(path), exist_ok=True)
    atomic_write_bytes(path, data)


def unchanged_report(outdir: str, root_out: str, settings: dict[str, Any]
                     ) -> dict[str, Any] | None:
    """The recorded report when the record of the stage written to `root_out` holds in
    every line (nothing it depended on changed, every output is as written), else None."""
    try:
        with open(record_path(outdir, root_out), encoding="utf-8") as f:
            doc = json.load(f)
        if doc["settings"] != json.loads(json.dumps(_settings(settings))):
            return None
        for path, st in doc["files"] + doc["folders"]:
            if st is None or _stat(path) != st:
                return None
        from pxr import Ar

        resolver = Ar.GetResolver()
        for authored, resolved in doc["search_assets"]:
            # Ar looks beside the layer that names it first: a file of that name beside a
            # layer is found now (the same file as before: unchanged; another: changed);
            # only one found nowhere beside a layer comes from the search path, resolved
            # again. (Resolving every one unanchored looked in the working folder instead of
            # beside the layer: @profiles/spot.ies@, resolved beside its layer, was "changed"
            # on every rerun from anywhere else.)
            beside = [os.path.realpath(os.path.join(folder, authored))
                      for folder in doc["layer_folders"]
                      if os.path.exists(os.path.join(folder, authored))]
            real = os.path.realpath(resolved)
            if any(b != real for b in beside):
                return None
            if not beside and str(resolver.Resolve(authored)) != resolved:
                return None
        for rel, size, sha in doc["outputs"]:
            path = os.path.join(outdir, rel)
            st = _stat(path)
            if st is None or st[0] != size or _sha(path) != sha:
                return None
        report: dict[str, Any] = doc["report"]
        return report
    except (OSError, ValueError, KeyError, TypeError):
        return None


# -- the record of a run, from and to its report -------------------------------------------
def report_from_record(recorded: dict[str, Any], stage_path: str, output: str) -> StageReport:
    """A recorded report (``asdict`` of a StageReport), for the stage as named now."""
    from .reports import LightReport, StageReport

    d = dict(recorded)
    lights = [LightReport(**lr) for lr in d.pop("lights")]
    d.update(stage=stage_path, output=output, profiles_baked=0, unchanged=True)
    return StageReport(lights=lights, **d)


def save_run_record(report: StageReport, settings: dict[str, Any], outdir: str, root_out: str,
                 photo_out: str, wrappers: list[str],
                 shas: dict[LightSettings, str | LightError],
                 computed: dict[LightSettings, LightResult | LightError],
                 store: TextureStore, arcs: list[tuple[str, str]], clip_layers: set[str]
                 ) -> None:
    """Keep what this clean run depended on and wrote (see :mod:`.state`); a record that
    cannot be written only costs the next run its shortcut."""
    from ..formats.ies import tilt_file
    from ..formats.source import real_path
    from .assets import split_package
    from .controls import LightError
    from .instances import is_search_path
    from .results import LightResult

    profiles: set[str] = set()
    search = set(arcs)
    for s, sha in shas.items():
        if isinstance(sha, LightError) or s.resolved is None:
            continue
        on_disk = split_package(s.resolved)[0]
        try:   # (steady while a library republishes the profile: a symlink swapped in)
            profiles.add(real_path(on_disk))
        except UsdiesError:
            return   # what the run depended on cannot be said: no shortcut next time
        if s.file and is_search_path(s.file):
            search.add((s.file, s.resolved))
        try:
            tilt = store.result(sha, s.layout, s.tolerance)[1].tilt
        except UsdiesError:
            continue
        if tilt is not None and tilt.source != "include":
            # the file the reader read: found case-insensitively, or by the last part of a
            # name with a folder part (joining the name as written watched a file that is
            # not there, and every run then counted as changed)
            read = tilt_file(os.path.dirname(on_disk), tilt.source)[0]
            if read is not None:
                profiles.add(read)
    outputs = {root_out, photo_out, *wrappers}
    for r in computed.values():
        if isinstance(r, LightResult):
            outputs.add(os.path.join(outdir, r.store_path))
            outputs.add(os.path.normpath(os.path.join(outdir, r.ies_file)))
    with contextlib.suppress(OSError, UsdiesError):
        save_record(outdir, root_out, settings=settings, layers=report.layers,
                    profiles=profiles, search_assets=search,
                    watched_folders=sorted({os.path.dirname(c) for c in clip_layers}),
                    outputs=[o for o in outputs if os.path.isfile(o)],
                    report={k: v for k, v in asdict(report).items()
                            if k not in ("stage", "output", "profiles_baked", "notes")})
