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

The processor's rooms, in the order data flows through them: :mod:`.reading` (pass 1:
every light's controls, :mod:`.controls` reading one light's settings and inputs hash),
:mod:`.assets` (profiles through Ar, allowed roots), :mod:`.store` (the content-addressed
texture store), :mod:`.results` (the numbers a light gets), :mod:`.instances` (which
instances stay instanced), :mod:`.author` (the override and root layers, Sdf) and
:mod:`.state` (the run record a no-change rerun is proven by). This module plans a batch's
outputs and runs :func:`process_stage`'s phases in order (:mod:`.workers` runs stages in
parallel; :mod:`.reports` is what comes back).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

from ..errors import UsdiesError
from . import schema
from .assets import allowed_roots
from .author import describe_scene, export_if_changed, override_layer, root_layer
from .controls import LightError, LightSettings, check_controls
from .instances import plan_instances
from .interop import DEFAULT_TARGET, TARGETS, Target
from .layers import open_stage
from .ledger import NotOurs, check_ours, claim
from .reading import LightKey, LightRecord, internal_error, read_lights
from .reports import PROGRESS_EVERY, LightReport, Progress, StageReport, no_progress
from .results import LightResult, Timeline, compute_result
from .state import report_from_record, save_run_record, unchanged_report
from .store import TextureStore, prepare_output
from .values import reason
from .workers import Bars, WorkItem, init_worker, process_one, worker_progress, worker_stores

__all__ = ["LAYER_FORMATS", "PROGRESS_EVERY", "LightReport", "Progress", "StageReport",
           "internal_error", "layer_format_of", "output_names", "process", "process_stage",
           "shard_of"]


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
    schema.ensure_registered()
    if target not in TARGETS:
        raise UsdiesError(f"unknown target {target!r}; known targets: {', '.join(TARGETS)}")
    run = _Run(stage_path, os.path.abspath(outdir), TARGETS[target], strict, overwrite,
               progress or no_progress, StageReport(stage=stage_path, output=None))
    try:
        kept = _plan_outputs(run, layer_format, target, allow_roots, batch_outputs)
        if kept is not None:
            return kept
        stage = _open_input(run, batch_outputs)
        run.store = _prepare_output(run, stage, store, allow_roots)
        before = run.store.baked
        records = _read_all(run, stage)
        shas = _bake_profiles(records, run.store)
        computed = _compute_results(run, shas)
        lights, instanced = _collect(run, records, computed)
        run.report.profiles_baked = run.store.baked - before
        wrappers = _author_and_write(run, stage, lights, instanced)
    except _Refused as exc:
        run.report.error = str(exc)
        return run.report
    run.report.output = run.root_out
    if run.report.ok:
        save_run_record(run.report, run.settings, run.outdir, run.root_out, run.photo_out,
                        wrappers, shas, computed, run.store, run.arcs, run.clip_layers)
    return run.report


class _Refused(Exception):
    """A phase of :func:`process_stage` refuses the stage (the message is its report's
    error); nothing is written after it."""


@dataclass
class _Run:
    """One stage under way: what :func:`process_stage`'s phases share."""

    stage_path: str
    outdir: str
    """Absolute."""
    target: Target
    strict: bool
    overwrite: bool
    tick: Progress
    report: StageReport
    root_out: str = ""
    photo_out: str = ""
    settings: dict[str, Any] = field(default_factory=dict)
    """What the run record keeps of the run's settings (:mod:`.state`)."""
    arcs: list[tuple[str, str]] = field(default_factory=list)
    """Search-path composition arcs and where they resolved."""
    clip_layers: set[str] = field(default_factory=set)
    """Real paths of the value-clip layers the stage uses."""
    store: TextureStore = None  # type: ignore[assignment]
    """The output folder's texture store (set once the output folder is ready)."""


def _plan_outputs(run: _Run, layer_format: str, target: str, allow_roots: tuple[str, ...],
                  batch_outputs: frozenset[str]) -> StageReport | None:
    """Name the stage's outputs; the recorded report when nothing the stage's last clean run
    depended on changed (:mod:`.state`), else None."""
    try:
        run.root_out, run.photo_out = output_names(
            run.stage_path, run.outdir, layer_format_of(run.stage_path, layer_format))
    except UsdiesError as exc:
        raise _Refused(str(exc)) from None
    run.settings = {"stage": os.path.realpath(run.stage_path), "target": target,
                    "strict": run.strict, "layer_format": layer_format,
                    "outputs": [run.root_out, run.photo_out],
                    "allow_roots": sorted(os.path.realpath(r) for r in allow_roots)}
    recorded = unchanged_report(run.outdir, run.root_out, run.settings)
    if recorded is not None:
        kept = report_from_record(recorded, run.stage_path, run.root_out)
        writes = {os.path.realpath(p) for p in (run.root_out, run.photo_out)} \
            | set(batch_outputs)
        if not writes & set(kept.layers):
            return kept
    return None


def _open_input(run: _Run, batch_outputs: frozenset[str]) -> Any:
    """Open the stage (no layer that is not a file reaches USD), list its layers, and refuse
    it when the run would write over one of them; composition errors are its problems."""
    try:
        stage = open_stage(run.stage_path, run.arcs)
    except UsdiesError as exc:
        raise _Refused(str(exc)) from None
    report = run.report
    report.layers = sorted({os.path.realpath(layer.realPath) for layer in stage.GetUsedLayers()
                            if layer.realPath})
    run.clip_layers = set(report.layers) - {
        os.path.realpath(layer.realPath)
        for layer in stage.GetUsedLayers(includeClipLayers=False) if layer.realPath}
    writes = {os.path.realpath(p) for p in (run.root_out, run.photo_out)} | set(batch_outputs)
    clash = sorted(writes & set(report.layers))
    if clash:   # real paths: an output folder or an input given through a symlink included
        raise _Refused(f"{run.stage_path}: the run would write over {clash[0]}, a layer of "
                       "the input; choose another output folder")
    for err in stage.GetCompositionErrors():
        report.problems.append(f"{run.stage_path}: {err}")
    return stage


def _prepare_output(run: _Run, stage: Any, store: TextureStore | None,
                    allow_roots: tuple[str, ...]) -> TextureStore:
    """Make the output folder ready and check that the stage's layers may be written there
    (before anything is computed: a stage refused here writes nothing); its texture store,
    with the roots profiles may be read from."""
    try:
        prepare_output(run.outdir)
    except (OSError, UsdiesError) as exc:
        raise _Refused(str(exc) if isinstance(exc, UsdiesError) else
                       f"{run.outdir}: cannot use the output folder: {exc.strerror or exc}"
                       ) from None
    try:
        for path in (run.root_out, run.photo_out):
            check_ours(run.outdir, path, overwrite=run.overwrite)
    except NotOurs as exc:
        raise _Refused(f"{run.stage_path}: {exc}") from None
    store = store or TextureStore(run.outdir)
    store.overwrite = run.overwrite
    try:
        store.roots = allowed_roots(stage, allow_roots)
    except UsdiesError as exc:   # e.g. a configuration file that does not read
        raise _Refused(str(exc)) from None
    return store


def _read_all(run: _Run, stage: Any) -> list[LightRecord]:
    """Pass 1 (:mod:`.reading`): every light's controls, at the default time and at every
    time one of them is authored at, in every variant that holds photometric lights."""
    stage_path, tick = run.stage_path, run.tick
    records, run.report.variant_switches = read_lights(
        stage, lambda n: tick(stage_path, "reading", n, 0))
    tick(stage_path, "reading", len(records), len(records))
    return records


def _bake_profiles(records: list[LightRecord], store: TextureStore
                   ) -> dict[LightSettings, str | LightError]:
    """Each distinct set of controls has its profile read and baked (once per content and
    settings, when first seen): the profile's sha256, or why the controls fail."""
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
    return shas


def _compute_results(run: _Run, shas: dict[LightSettings, str | LightError]
                     ) -> dict[LightSettings, LightResult | LightError]:
    """Pass 2: the results of each distinct set of controls (:mod:`.results`)."""
    computed: dict[LightSettings, LightResult | LightError] = {}
    for s, sha in shas.items():
        if isinstance(sha, LightError):
            computed[s] = sha
            continue
        try:
            computed[s] = compute_result(s, sha, run.store, run.outdir, run.photo_out,
                                         run.target, strict=run.strict)
        except LightError as exc:
            computed[s] = exc
        except Exception as exc:
            computed[s] = internal_error(exc, s.file)
    return computed


_Authored = list[tuple[str, Timeline, tuple[str, ...]]]
"""Lights to author on the override layer: (spec path, results, instances above it)."""


def _collect(run: _Run, records: list[LightRecord],
             computed: dict[LightSettings, LightResult | LightError]
             ) -> tuple[_Authored, dict[str, list[tuple[LightRecord, Timeline]]]]:
    """Every light's timeline of results (once per distinct key) and its report: the lights
    to author directly, and those inside instances (by instance) that may stay instanced."""
    report, tick, total = run.report, run.tick, len(records)
    timelines: dict[LightKey, Timeline | LightError] = {}
    lights: _Authored = []
    distinct: set[tuple[str, str, float]] = set()
    seen: dict[int, list[str]] = {}
    instanced: dict[str, list[tuple[LightRecord, Timeline]]] = {}
    for done, rec in enumerate(records):
        if done % PROGRESS_EVERY == 0:
            tick(run.stage_path, "computing", done, total)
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
    report.profiles_distinct = len(distinct)
    tick(run.stage_path, "computing", total, total)
    return lights, instanced


def _author_and_write(run: _Run, stage: Any, lights: _Authored,
                      instanced: dict[str, list[tuple[LightRecord, Timeline]]]) -> list[str]:
    """Plan the instances (:func:`.instances.plan_instances`), author the override, wrapper
    and root layers, and write them (claimed in the ledger first, each written atomically
    and only when its bytes change): the wrappers' paths."""
    from pxr import Tf

    report, stage_path, outdir = run.report, run.stage_path, run.outdir
    wrappers, retarget, deinstanced = plan_instances(instanced, outdir)
    for recs in deinstanced.values():
        lights.extend((rec.spec_path, timeline, rec.instances) for rec, timeline in recs)
    report.instances_kept = len(retarget)
    report.instances_deinstanced = len(deinstanced) + len(
        {i for _p, _t, inst in lights for i in inst} - set(deinstanced))
    total = len(report.lights)
    layer = override_layer(lights, os.path.basename(stage_path), retarget,
                           tick=lambda n: run.tick(stage_path, "authoring", n, len(lights)),
                           every=PROGRESS_EVERY)
    describe_scene(layer, stage)
    root = root_layer(stage.GetRootLayer(), stage_path, run.photo_out, outdir, report.problems)
    run.tick(stage_path, "writing", 0, total)
    failed = f"{stage_path}: cannot write the output {run.root_out}"
    try:
        written = [(os.path.join(outdir, name), wrapper) for name, wrapper in wrappers.items()]
        written += [(run.photo_out, layer), (run.root_out, root)]
        claim(outdir, *(path for path, _layer in written), overwrite=run.overwrite)
        for path, out_layer in written:
            export_if_changed(out_layer, path)
    except NotOurs as exc:
        raise _Refused(f"{stage_path}: {exc}") from None
    except OSError as exc:
        raise _Refused(f"{failed}: {exc.strerror or exc}") from None
    except UsdiesError as exc:   # a temporary file that cannot be made: a read-only folder
        raise _Refused(f"{failed}: {exc}") from None
    except Tf.ErrorException as exc:  # USD's writer: e.g. the disk is full
        why = "No space left on device" if "No space left" in str(exc) else reason(exc)
        raise _Refused(f"{failed}: {why}") from None
    run.tick(stage_path, "writing", total, total)
    return [os.path.join(outdir, name) for name in wrappers]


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
    work: list[WorkItem] = [
        (s, outdir, tuple(allow_roots), target, outputs, layer_format, strict, overwrite)
        for s in mine if s not in refused]
    bars = Bars(len(work)) if show else None
    reports: list[StageReport] = []
    if jobs <= 1 or len(work) <= 1:
        worker_progress[:] = [bars.lights] if bars is not None else []
        try:
            for item in work:
                reports.append(process_one(item))
                if bars is not None:
                    bars.stage_done()
        finally:
            worker_progress.clear()
    else:
        import multiprocessing
        import threading
        from concurrent.futures import ProcessPoolExecutor

        ctx = multiprocessing.get_context("spawn")
        queue = ctx.Queue() if bars is not None else None
        drain = None
        if bars is not None and queue is not None:
            def forward(q: Any = queue, b: Bars = bars) -> None:
                for event in iter(q.get, None):
                    b.lights(*event)

            drain = threading.Thread(target=forward, daemon=True)
            drain.start()
        with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx,
                                 initializer=init_worker, initargs=(queue,)) as pool:
            for r in pool.map(process_one, work):
                reports.append(r)
                if bars is not None:
                    bars.stage_done()
        if queue is not None and drain is not None:
            queue.put(None)
            drain.join(timeout=5)
    if bars is not None:
        bars.close()
    worker_stores.clear()
    done = iter(reports)
    results = [StageReport(stage=s, output=None, error=refused[s]) if s in refused
               else next(done) for s in mine]
    for r in results:
        if r.stage in again:
            names = ", ".join(again[r.stage])
            r.notes.append(f"{r.stage}: given {len(again[r.stage]) + 1} times (also as "
                           f"{names}); processed once")
    return results
