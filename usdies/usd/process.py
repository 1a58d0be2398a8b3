"""The batch: stages in, processed stages out, a report of every light and stage.

For a stage ``NAME.usd*`` it writes, into the output folder:

* ``NAME.photometric.usda``: an override layer with every light's baked results (and the
  UsdLux interop inputs), authored with Sdf inside one ``Sdf.ChangeBlock``;
* ``NAME.usda``: a root layer that sublayers ``[NAME.photometric.usda, the input]`` and carries
  the input root layer's stage metadata (defaultPrim, upAxis, metersPerUnit...);
* ``textures/<hash>.png|.exr``: one texture per distinct profile content and bake settings.

Input layers are never written. Every output is written atomically and only when its bytes
change, so a second run on unchanged inputs changes no byte. A light with bad input (missing or
unreadable profile, mask mode without a positive desired flux, the API on a non-light) is
reported with its prim path and file, and every other light and stage is still processed.

The processor's rooms, in the order data flows through them: :mod:`.controls` (a light's
settings and inputs hash), :mod:`.assets` (profiles through Ar, allowed roots), :mod:`.store`
(the content-addressed texture store), :mod:`.results` (the numbers a light gets),
:mod:`.author` (the override and root layers, Sdf) and this module (stages, workers, reports).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, NamedTuple

from ..errors import UsdiesError
from ..formats.ies import tilt_file
from . import schema
from .assets import allowed_roots
from .author import describe_scene, export_if_changed, override_layer, root_layer, wrapper_layer
from .controls import (
    LightError,
    LightSettings,
    check_controls,
    read_light,
    read_timeline,
    stage_is_animated,
    unreadable_light,
)
from .instances import InstanceRef, instance_ref, wrapper_name
from .interop import DEFAULT_TARGET, TARGETS
from .layers import open_stage
from .ledger import NotOurs, check_ours, claim
from .results import LightResult, Timeline, compute_result
from .schema import API_NAME, FILE
from .state import save_record, unchanged_report
from .store import TextureStore, prepare_output
from .values import reason
from .variants import Selection, light_variant_sets, variant_path, walk_variants

__all__ = ["LightReport", "Progress", "StageReport", "process", "process_stage",
           "shard_of"]

Progress = Callable[[str, str, int, int], None]
"""``progress(stage, phase, done, total)``: how far a stage is, in lights. `phase` is
``"reading"`` (the lights' controls; `total` 0 while they are still being found),
``"computing"`` (results per light), ``"authoring"`` (the override layer) or ``"writing"``
(the layers, `done` 0 until written). Called at each phase's start and end and every
:data:`PROGRESS_EVERY` lights."""

PROGRESS_EVERY = 1000
"""Lights between two progress calls."""


def _no_progress(_stage: str, _phase: str, _done: int, _total: int) -> None:
    return None


@dataclass
class LightReport:
    """What happened to one photometric light."""

    path: str
    """Prim path (an instance-proxy path for lights inside instances)."""
    file: str | None
    """The profile as authored (asset path), or None if not authored."""
    status: str
    """``"baked"`` (results authored) or ``"error"``."""
    message: str = ""
    """For errors: what is wrong and what was expected."""
    texture: str | None = None
    """Texture path relative to the output folder."""
    intensity: float | None = None
    """photometric:baked:intensity, candela."""
    warnings: list[str] = field(default_factory=list)
    """What the results cannot do or what the processor changed (processed all the same)."""
    animated: list[str] = field(default_factory=list)
    """The controls that are time-sampled (their results are authored as time samples)."""
    samples: int = 0
    """The number of times the results are authored at (0: not animated)."""


@dataclass
class StageReport:
    """What happened to one stage."""

    stage: str
    """The input stage's path."""
    output: str | None
    """The output root layer written, or None when the stage could not be processed."""
    lights: list[LightReport] = field(default_factory=list)
    """One entry per photometric light found."""
    profiles_baked: int = 0
    """Textures baked in this run (a texture already in the output folder is not re-baked)."""
    profiles_distinct: int = 0
    """Distinct (profile content, bake settings) pairs among the stage's lights."""
    error: str | None = None
    """A stage-level error that stopped processing (cannot open, cannot write), or None."""
    problems: list[str] = field(default_factory=list)
    """Stage-level problems that did not stop it (e.g. references that do not resolve)."""
    layers: list[str] = field(default_factory=list)
    """Real paths of every layer the input stage uses (the run never writes over one)."""
    variant_switches: int = 0
    """Variant selections switched to read lights in every variant (each recomposes only the
    switched prim's subtree)."""
    instances_kept: int = 0
    """Instances holding photometric lights that stay instanced (through a wrapper of their
    asset that carries the results)."""
    instances_deinstanced: int = 0
    """Instances made non-instanceable to author their lights' results (their results differ
    from the other instances' of the same asset, or they are nested or made otherwise)."""
    unchanged: bool = False
    """Nothing the stage's last clean run depended on has changed and its outputs are as it
    wrote them (:mod:`.state`): they were kept, not computed again."""
    notes: list[str] = field(default_factory=list)
    """What the run did with the stage that is no problem (the same stage given twice,
    processed once)."""

    @property
    def ok(self) -> bool:
        """True when the stage and every light in it were processed without a problem."""
        return (self.error is None and not self.problems
                and all(lr.status != "error" for lr in self.lights))

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (for ``usdies process --report``)."""
        d = asdict(self)
        d["ok"] = self.ok
        d["errors"] = [{"path": lr.path, "file": lr.file, "message": lr.message}
                       for lr in self.lights if lr.status == "error"]
        d["errors"] += [{"path": None, "file": self.stage, "message": m} for m in self.problems]
        d["warnings"] = [{"path": lr.path, "file": lr.file, "message": m}
                         for lr in self.lights for m in lr.warnings]
        return d


_BAD_NAME_CHARACTERS = set('@[]<>{}"|?*') | {chr(c) for c in range(32)} | {chr(127)}
"""Characters that an output layer's name cannot hold: asset-path and package-path syntax
(@, [ ]), variant syntax, shell wildcards, and control characters such as a newline."""


LAYER_FORMATS = ("auto", "usda", "usdc")
"""Formats of the override layer: ``auto`` writes it in the input's format (usdc for a binary
input, usda for a text one), ``usda`` and ``usdc`` force one. The root layer is always a small
usda."""


def layer_format_of(stage_path: str, layer_format: str = "auto") -> str:
    """``usda`` or ``usdc``: the override layer's format for a stage (see LAYER_FORMATS)."""
    if layer_format in ("usda", "usdc"):
        return layer_format
    if layer_format != "auto":
        raise UsdiesError(f"layer format must be one of {', '.join(LAYER_FORMATS)}, not "
                          f"{layer_format!r}")
    ext = os.path.splitext(stage_path)[1].lower()
    if ext in (".usdc", ".usdz"):
        return "usdc"
    if ext == ".usd":
        try:
            with open(stage_path, "rb") as f:
                return "usdc" if f.read(8) == b"PXR-USDC" else "usda"
        except OSError:
            return "usda"
    return "usda"


def output_names(stage_path: str, outdir: str,
                 layer_format: str = "usda") -> tuple[str, str]:
    """The root layer and the override layer written for a stage: the input's whole name with
    its USD suffix replaced (``shot010.v002.usdc`` -> ``shot010.v002.usda`` and
    ``shot010.v002.photometric.usdc`` with `layer_format` usdc).

    Raises:
        UsdiesError: the name leaves nothing to call the output (``.usda``) or holds
            characters a layer cannot be named with (a newline, ``@``, brackets...).
    """
    base = os.path.basename(stage_path)
    stem, ext = os.path.splitext(base)
    if ext.lower() not in (".usd", ".usda", ".usdc", ".usdz"):
        stem = base if not ext else stem
    bad = sorted(set(stem) & _BAD_NAME_CHARACTERS)
    if not stem or stem.startswith(".") or bad:
        what = (f"holds {', '.join(repr(c) for c in bad)}" if bad else
                "leaves no name for the output once its suffix is taken off")
        raise UsdiesError(f"{stage_path!r}: the stage's file name {what}; rename the stage "
                          "(outputs are named after it)")
    return (os.path.join(outdir, f"{stem}.usda"),
            os.path.join(outdir, f"{stem}.photometric.{layer_format}"))


def process_stage(stage_path: str, outdir: str, *, store: TextureStore | None = None,
                  allow_roots: tuple[str, ...] = (),
                  target: str = DEFAULT_TARGET,
                  batch_outputs: frozenset[str] = frozenset(),
                  layer_format: str = "auto",
                  progress: Progress | None = None, strict: bool = False,
                  overwrite: bool = False) -> StageReport:
    """Process one stage into `outdir` (see the module notes). Never raises for bad input:
    problems are in the report.

    Args:
        allow_roots: folders profiles may also be read from, besides those of the stage's own
            layers (a profile anywhere else is an error for its lights).
        target: the renderers the UsdLux inputs are authored for (a name of
            :data:`usdies.usd.interop.TARGETS`).
        batch_outputs: real paths of the files the rest of the batch writes: a stage any of
            whose layers is one of them (or one of its own outputs) is refused.
        layer_format: the override layer's format (:data:`LAYER_FORMATS`): ``auto`` (the
            input's: usdc for a binary stage, whose results are usually many), ``usda``,
            ``usdc``.
        progress: called as the stage's lights are read, computed and authored
            (:data:`Progress`), for a per-light progress bar on long stages.
        strict: a profile whose claims its data contradict (:mod:`usdies.claims`: a
            declared flux, a pole, a downward fraction) fails its lights instead of being
            reported as a warning.
        overwrite: replace files in the way of the outputs that usdies did not write
            (:mod:`.ledger`); without it such a file refuses the stage (a layer) or the
            lights that would write it (a texture, a renderer-facing profile).

    Raises:
        UsdiesError: `target` is not a known target (a usage error, not bad input).
    """
    from pxr import Tf

    schema.ensure_registered()
    if target not in TARGETS:
        raise UsdiesError(f"unknown target {target!r}; known targets: {', '.join(TARGETS)}")
    renderers = TARGETS[target]
    outdir = os.path.abspath(outdir)
    report = StageReport(stage=stage_path, output=None)
    try:
        root_out, photo_out = output_names(stage_path, outdir,
                                           layer_format_of(stage_path, layer_format))
    except UsdiesError as exc:
        report.error = str(exc)
        return report
    run_settings = {"stage": os.path.realpath(stage_path), "target": target, "strict": strict,
                    "layer_format": layer_format, "outputs": [root_out, photo_out],
                    "allow_roots": sorted(os.path.realpath(r) for r in allow_roots)}
    recorded = unchanged_report(outdir, root_out, run_settings)
    if recorded is not None:
        kept = _report_from(recorded, stage_path, root_out)
        writes = {os.path.realpath(p) for p in (root_out, photo_out)} | set(batch_outputs)
        if not writes & set(kept.layers):
            return kept
    arcs: list[tuple[str, str]] = []
    try:
        stage = open_stage(stage_path, arcs)   # no layer that is not a file reaches USD
    except UsdiesError as exc:
        report.error = str(exc)
        return report
    report.layers = sorted({os.path.realpath(layer.realPath) for layer in stage.GetUsedLayers()
                            if layer.realPath})
    clip_layers = set(report.layers) - {os.path.realpath(layer.realPath) for layer in
                                        stage.GetUsedLayers(includeClipLayers=False)
                                        if layer.realPath}
    writes = {os.path.realpath(p) for p in (root_out, photo_out)} | set(batch_outputs)
    clash = sorted(writes & set(report.layers))
    if clash:   # real paths: an output folder or an input given through a symlink included
        report.error = (f"{stage_path}: the run would write over {clash[0]}, a layer of the "
                        "input; choose another output folder")
        return report
    for err in stage.GetCompositionErrors():
        report.problems.append(f"{stage_path}: {err}")
    try:
        prepare_output(outdir)
    except (OSError, UsdiesError) as exc:
        report.error = str(exc) if isinstance(exc, UsdiesError) else \
            f"{outdir}: cannot use the output folder: {exc.strerror or exc}"
        return report
    try:   # (before anything is computed: a stage refused here writes nothing)
        for path in (root_out, photo_out):
            check_ours(outdir, path, overwrite=overwrite)
    except NotOurs as exc:
        report.error = f"{stage_path}: {exc}"
        return report
    store = store or TextureStore(outdir)
    store.overwrite = overwrite
    try:
        store.roots = allowed_roots(stage, allow_roots)
    except UsdiesError as exc:   # e.g. a configuration file that does not read
        report.error = str(exc)
        return report
    before = store.baked
    # pass 1: read every light's controls, at the default time and at every time one of
    # them is authored at, in every variant that holds photometric lights; each distinct set
    # of controls has its profile read and baked (once per content and settings) when first
    # seen
    tick = progress or _no_progress
    records, report.variant_switches = _read_lights(
        stage, lambda n: tick(stage_path, "reading", n, 0))
    total = len(records)
    tick(stage_path, "reading", total, total)
    shas: dict[LightSettings, str | LightError] = {}
    for rec in records:
        for s in (rec.key.default, *(st for _t, st in rec.key.samples)):
            if s not in shas:
                try:
                    shas[s] = _bake(s, store)
                except LightError as exc:
                    shas[s] = exc
                except Exception as exc:   # a bug: it costs this light, not the stage
                    shas[s] = internal_error(exc, s.file)
    # pass 2: results per distinct controls, then per distinct timeline, then per light
    computed: dict[LightSettings, LightResult | LightError] = {}
    for s, sha in shas.items():
        if isinstance(sha, LightError):
            computed[s] = sha
            continue
        try:
            computed[s] = compute_result(s, sha, store, outdir, photo_out, renderers,
                                         strict=strict)
        except LightError as exc:
            computed[s] = exc
        except Exception as exc:
            computed[s] = internal_error(exc, s.file)
    timelines: dict[LightKey, Timeline | LightError] = {}
    lights: list[tuple[str, Timeline, tuple[str, ...]]] = []
    distinct: set[tuple[str, str, float]] = set()
    seen: dict[int, list[str]] = {}
    instanced: dict[str, list[tuple[LightRecord, Timeline]]] = {}
    for done, rec in enumerate(records):
        if done % PROGRESS_EVERY == 0:
            tick(stage_path, "computing", done, total)
        path, key = rec.spec_path, rec.key
        if key not in timelines:
            try:
                timelines[key] = _timeline(key, computed)
            except Exception as exc:
                timelines[key] = internal_error(exc, key.default.file)
        timeline = timelines[key]
        if isinstance(timeline, LightError):
            report.lights.append(LightReport(path, key.default.file or _first_file(key),
                                             "error", timeline.for_light(path)))
            continue
        if id(timeline) not in seen:   # once per distinct timeline, not per light
            results = timeline.results()
            seen[id(timeline)] = list(dict.fromkeys(w for r in results for w in r.warnings))
            distinct.update((r.profile_sha256, key.default.layout, key.default.tolerance)
                            for r in results)
        if rec.instance is not None:
            instanced.setdefault(rec.instance.instance, []).append((rec, timeline))
        else:
            lights.append((path, timeline, rec.instances))
        warnings = list(seen[id(timeline)])
        if rec.intensity_samples:
            warnings.append(f"inputs:intensity is animated in the input "
                            f"({rec.intensity_samples} samples); the photometric "
                            "result replaces it (animate photometric:multiplier instead)")
        report.lights.append(LightReport(
            path, key.default.file or _first_file(key), "baked",
            texture=timeline.default.store_path,
            intensity=timeline.default.intensity, warnings=warnings,
            animated=list(timeline.animated), samples=len(timeline.samples)))
    report.profiles_baked = store.baked - before
    report.profiles_distinct = len(distinct)
    wrappers, retarget, deinstanced = _plan_instances(instanced, outdir)
    for recs in deinstanced.values():
        lights.extend((rec.spec_path, timeline, rec.instances) for rec, timeline in recs)
    report.instances_kept = len(retarget)
    report.instances_deinstanced = len(deinstanced) + len(
        {i for _p, _t, inst in lights for i in inst} - set(deinstanced))
    tick(stage_path, "computing", total, total)
    layer = override_layer(lights, os.path.basename(stage_path), retarget,
                           tick=lambda n: tick(stage_path, "authoring", n, len(lights)),
                           every=PROGRESS_EVERY)
    describe_scene(layer, stage)
    root = root_layer(stage.GetRootLayer(), stage_path, photo_out, outdir, report.problems)
    tick(stage_path, "writing", 0, total)
    try:
        written = [(os.path.join(outdir, name), wrapper) for name, wrapper in wrappers.items()]
        written += [(photo_out, layer), (root_out, root)]
        claim(outdir, *(path for path, _layer in written), overwrite=overwrite)
        for path, out_layer in written:
            export_if_changed(out_layer, path)
    except NotOurs as exc:
        report.error = f"{stage_path}: {exc}"
        return report
    except OSError as exc:
        report.error = (f"{stage_path}: cannot write the output {root_out}: "
                        f"{exc.strerror or exc}")
        return report
    except UsdiesError as exc:   # a temporary file that cannot be made: a read-only folder
        report.error = f"{stage_path}: cannot write the output {root_out}: {exc}"
        return report
    except Tf.ErrorException as exc:  # USD's writer: e.g. the disk is full
        why = "No space left on device" if "No space left" in str(exc) else reason(exc)
        report.error = f"{stage_path}: cannot write the output {root_out}: {why}"
        return report
    tick(stage_path, "writing", total, total)
    report.output = root_out
    if report.ok:
        _save_record(report, run_settings, outdir, root_out, photo_out,
                     [os.path.join(outdir, name) for name in wrappers], shas, computed, store,
                     arcs, clip_layers)
    return report


def _report_from(recorded: dict[str, Any], stage_path: str, output: str) -> StageReport:
    """A recorded report (``asdict`` of a StageReport), for the stage as named now."""
    d = dict(recorded)
    lights = [LightReport(**lr) for lr in d.pop("lights")]
    d.update(stage=stage_path, output=output, profiles_baked=0, unchanged=True)
    return StageReport(lights=lights, **d)


def _save_record(report: StageReport, settings: dict[str, Any], outdir: str, root_out: str,
                 photo_out: str, wrappers: list[str],
                 shas: dict[LightSettings, str | LightError],
                 computed: dict[LightSettings, LightResult | LightError],
                 store: TextureStore, arcs: list[tuple[str, str]], clip_layers: set[str]
                 ) -> None:
    """Keep what this clean run depended on and wrote (see :mod:`.state`); a record that
    cannot be written only costs the next run its shortcut."""
    from ..formats._common import real_path
    from .assets import split_package
    from .instances import is_search_path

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


class _Bars:
    """The progress bars on a terminal: stages done, and the lights of the stage under way
    (shown for stages of more than :data:`PROGRESS_EVERY` lights)."""

    def __init__(self, stages: int) -> None:
        import sys

        from tqdm import tqdm

        self._tqdm = tqdm
        self.stages = tqdm(total=stages, unit="stage", file=sys.stderr, position=0)
        self.bar: Any = None
        self.desc = ""

    def lights(self, stage: str, phase: str, done: int, total: int) -> None:
        import sys

        if max(done, total) < PROGRESS_EVERY:
            return
        if self.bar is None:
            self.bar = self._tqdm(unit="light", file=sys.stderr, position=1, leave=False)
        desc = f"{os.path.basename(stage)}: {phase}"
        if desc != self.desc:
            self.desc = desc
            self.bar.reset(total=total or None)
            self.bar.set_description(desc, refresh=False)
        self.bar.n = done
        self.bar.refresh()

    def stage_done(self) -> None:
        self.stages.update()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        self.stages.close()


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


def _is_light(prim: Any) -> bool:
    return bool(prim.HasAPI(API_NAME) or prim.HasAttribute(FILE))


def internal_error(exc: Exception, file: str | None) -> LightError:
    """What a light gets when processing it raised where nothing should: a bug of usdies,
    named with its exception, that costs this light and not the stage's others."""
    return LightError(f"internal error: {type(exc).__name__}: {reason(exc)} (a bug in usdies; "
                      "the light is left unprocessed)", file)


def _record(prim: Any, selections: tuple[Selection, ...], timed: bool,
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


def _read_lights(stage: Any, tick: Callable[[int], None]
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
        if _is_light(prim):
            records.append(_record(prim, (), timed, memo, arcs))
            if len(records) % PROGRESS_EVERY == 0:
                tick(len(records))

    def visit(prim: Any, selections: tuple[Selection, ...]) -> None:
        if _is_light(prim):
            records.append(_record(prim, selections, timed, memo, arcs))
            if len(records) % PROGRESS_EVERY == 0:
                tick(len(records))

    switches = sum(walk_variants(stage, stage.GetPrimAtPath(p), visit) for p in roots)
    return records, switches


def _plan_instances(instanced: dict[str, list[tuple[LightRecord, Timeline]]], outdir: str
                    ) -> tuple[dict[str, Any], dict[str, Any],
                               dict[str, list[tuple[LightRecord, Timeline]]]]:
    """Which instances keep their instancing: per referenced asset prim, the instances whose
    lights have the most common results (in the asset's own time) share one wrapper; the
    others are de-instanced. Returns (wrapper file name -> layer, instance path ->
    the Sdf.Reference to author on it, de-instanced instance path -> its lights)."""
    from collections import Counter

    from pxr import Sdf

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


class LightKey(NamedTuple):
    """A light's controls at the default time and at each authored time: lights with equal
    keys get one timeline of results."""

    default: LightSettings
    samples: tuple[tuple[float, LightSettings], ...]
    animated: tuple[str, ...]


def _first_file(key: LightKey) -> str | None:
    return next((s.file for _t, s in key.samples if s.file), None)


def _timeline(key: LightKey, computed: dict[LightSettings, LightResult | LightError]
              ) -> Timeline | LightError:
    """The light's results over time, or the first error (naming the time it happens at)."""
    if not key.samples:
        r = computed[key.default]
        return r if isinstance(r, LightError) else Timeline(r)
    samples = []
    for t, s in key.samples:
        r = computed[s]
        if isinstance(r, LightError):
            animated = ", ".join(key.animated)
            return LightError(f"at time {t:g} (animated: {animated}): {r.reason}", r.file,
                              names_file=r.names_file)
        samples.append((t, r))
    default = computed[key.default]
    if isinstance(default, LightError):   # e.g. authored only as time samples
        default = samples[0][1]
    return Timeline(default, tuple(_with_holds(samples, key.samples)), key.animated)


HOLD = 1e-3
"""Frames before a switch of a held control (the profile, the mode, colour temperature on or
off) at which the previous results are authored once more, so that USD's linear
interpolation of the float results steps there, as the control does, instead of ramping
across the whole interval."""


def _with_holds(samples: list[tuple[float, LightResult]],
                settings: tuple[tuple[float, LightSettings], ...]
                ) -> list[tuple[float, LightResult]]:
    out = [samples[0]]
    for (t0, s0), (t1, s1), (_t, r0), nxt in zip(settings, settings[1:], samples, samples[1:],
                                                 strict=False):
        held0 = (s0.file, s0.resolved, s0.mode, s0.color_temperature is None)
        held1 = (s1.file, s1.resolved, s1.mode, s1.color_temperature is None)
        if held0 != held1 and t1 - t0 > 2 * HOLD:
            out.append((t1 - HOLD, r0))
        out.append(nxt)
    return out


def _bake(s: LightSettings, store: TextureStore) -> str:
    """Check a light's controls, read its profile and bake it (once per distinct content and
    settings); the profile's sha256."""
    check_controls(s)
    assert s.resolved is not None  # checked
    try:
        data, sha = store.profile_bytes(s.resolved)
    except UsdiesError as exc:
        raise LightError(str(exc), s.file) from None
    store.bake(data, sha, s.resolved, s.layout, s.tolerance)
    return sha


_worker_stores: dict[str, TextureStore] = {}


_worker_progress: list[Progress] = []
"""In a worker process: where its stages' progress goes (the parent's queue), if anywhere."""


def _init_worker(queue: Any) -> None:
    _worker_progress[:] = [lambda *event: queue.put(event)] if queue is not None else []
    _end_with_parent()


def _end_with_parent() -> None:
    """Make this worker end when the process that started it ends, killed or not: on Linux
    the kernel sends SIGKILL (prctl PR_SET_PDEATHSIG); everywhere, a thread waits on the
    parent's sentinel (multiprocessing's handle on it) and exits the process."""
    import multiprocessing
    import sys
    import threading

    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL)   # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    parent = multiprocessing.parent_process()
    if parent is None:
        return

    def watch() -> None:
        parent.join()      # returns once the parent has ended
        os._exit(70)

    threading.Thread(target=watch, name="usdies-parent-watch", daemon=True).start()


def _process_one(args: tuple[str, str, tuple[str, ...], str, frozenset[str], str, bool, bool]
                 ) -> StageReport:
    stage_path, outdir, roots, target, outputs, layer_format, strict, overwrite = args
    store = _worker_stores.setdefault(outdir, TextureStore(os.path.abspath(outdir)))
    try:
        return process_stage(stage_path, outdir, store=store, allow_roots=roots, target=target,
                             batch_outputs=outputs, layer_format=layer_format,
                             progress=_worker_progress[0] if _worker_progress else None,
                             strict=strict, overwrite=overwrite)
    except Exception as exc:  # a bug or a USD crash in one stage must not lose the others
        return StageReport(stage=stage_path, output=None,
                           error=f"{stage_path}: internal error: {type(exc).__name__}: {exc}")


def shard_of(stage_path: str, shards: int) -> int:
    """The shard (1 to `shards`) a stage belongs to: from its output's name (the input's whole
    file name), so that it is the same on every machine whatever the folder the stage is
    mounted at, and two stages that would write one output (refused) share a shard."""
    import hashlib

    name = os.path.basename(stage_path)
    return int.from_bytes(hashlib.sha256(name.encode()).digest()[:8], "big") % shards + 1


def process(stages: list[str], outdir: str, *, jobs: int = 1, progress: bool | None = None,
            allow_roots: tuple[str, ...] = (),
            target: str = DEFAULT_TARGET, layer_format: str = "auto",
            shard: tuple[int, int] = (1, 1), strict: bool = False,
            overwrite: bool = False) -> list[StageReport]:
    """Process many stages into `outdir`, in `jobs` parallel processes.

    `allow_roots`: folders profiles may be read from besides the stages' own; `target`: the
    renderers the UsdLux inputs are authored for; `layer_format`: the override layers' format
    (see :func:`process_stage`). `shard` ``(i, n)``: process only the stages of shard `i` of
    `n` (:func:`shard_of`); the outputs are planned over all of `stages` all the same, so
    that shards of one list run on many machines into one folder refuse exactly what one run
    of the whole list would. `strict`, `overwrite`: see :func:`process_stage`.

    A progress bar is shown on a terminal (`progress` None: when stderr is a TTY). Reports
    come back in the order of `stages` (those of the shard); a stage that fails never stops
    the others.

    Raises:
        UsdiesError: a usage error (an unknown target, `jobs` < 1, a shard outside 1..n).
    """
    import sys

    index, shards = shard
    if not (shards >= 1 and 1 <= index <= shards):
        raise UsdiesError(f"shard {index}/{shards}: expected I/N with 1 <= I <= N")
    if jobs < 1:
        raise UsdiesError(f"jobs must be at least 1, not {jobs}")

    show = sys.stderr.isatty() if progress is None else progress
    if target not in TARGETS:
        raise UsdiesError(f"unknown target {target!r}; known targets: {', '.join(TARGETS)}")
    # one stage given twice (the same real path, by two spellings or a symlink) is one stage:
    # processed once, under the first name, with a note
    first: dict[str, str] = {}
    again: dict[str, list[str]] = {}
    for s in stages:
        name = first.setdefault(os.path.realpath(s), s)
        if name is not s:
            again.setdefault(name, []).append(s)
    stages = list(first.values())
    # every stage's outputs, planned before anything is written: two inputs that would write
    # the same output are refused (both), and no stage may write over another's input
    planned: dict[str, list[str]] = {}
    refused: dict[str, str] = {}
    for s in stages:
        try:
            for out in output_names(s, os.path.abspath(outdir),
                                    layer_format_of(s, layer_format)):
                planned.setdefault(os.path.realpath(out), []).append(s)
        except UsdiesError as exc:
            refused[s] = str(exc)
    for out, users in planned.items():
        if len(users) > 1:
            for s in users:
                others = [u for u in users if u != s] or ["the same stage given twice"]
                refused.setdefault(s, f"{s}: its output {out} would also be written for "
                                      f"{', '.join(others)}; give the stages distinct names "
                                      "(or process them into different folders)")
    outputs = frozenset(planned)
    for s in stages:
        if s not in refused and os.path.realpath(s) in outputs:
            refused[s] = (f"{s}: the run would write over this input (another stage's output "
                          "is named after it); choose another output folder")
    mine = [s for s in stages if shards == 1 or shard_of(s, shards) == index]
    work = [(s, outdir, tuple(allow_roots), target, outputs, layer_format, strict, overwrite)
            for s in mine if s not in refused]
    bars = _Bars(len(work)) if show else None
    reports: list[StageReport] = []
    if jobs <= 1 or len(work) <= 1:
        _worker_progress[:] = [bars.lights] if bars is not None else []
        try:
            for item in work:
                reports.append(_process_one(item))
                if bars is not None:
                    bars.stage_done()
        finally:
            _worker_progress.clear()
    else:
        import multiprocessing
        import threading
        from concurrent.futures import ProcessPoolExecutor

        ctx = multiprocessing.get_context("spawn")
        queue = ctx.Queue() if bars is not None else None
        drain = None
        if bars is not None and queue is not None:
            def forward(q: Any = queue, b: _Bars = bars) -> None:
                for event in iter(q.get, None):
                    b.lights(*event)

            drain = threading.Thread(target=forward, daemon=True)
            drain.start()
        with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx,
                                 initializer=_init_worker, initargs=(queue,)) as pool:
            for r in pool.map(_process_one, work):
                reports.append(r)
                if bars is not None:
                    bars.stage_done()
        if queue is not None and drain is not None:
            queue.put(None)
            drain.join(timeout=5)
    if bars is not None:
        bars.close()
    _worker_stores.clear()
    done = iter(reports)
    results = [StageReport(stage=s, output=None, error=refused[s]) if s in refused
               else next(done) for s in mine]
    for r in results:
        if r.stage in again:
            names = ", ".join(again[r.stage])
            r.notes.append(f"{r.stage}: given {len(again[r.stage]) + 1} times (also as "
                           f"{names}); processed once")
    return results
