"""The USD side of the Blender interchange: what :mod:`.usdies_blender` needs, read with pxr.

Blender's USD importer turns a stage processed with ``usdies process --target cycles`` into
Blender lights of the right type, energy, colour, exposure and transform, but it ignores
``inputs:shaping:ies:file``: the lights come in isotropic. :func:`blender_manifest` lists
every processed photometric light of such a stage as plain JSON (prim path and name, light
type, the absolute path of the renderer-facing IES file, inputs:intensity, exposure, colour,
radius or size, the Blender energy they imply and where the light sits in Blender's frame);
:mod:`usdies.adapters.blender.usdies_blender`, running inside Blender, reads that manifest after
``bpy.ops.wm.usd_import`` and gives each imported light its IES Texture node.

:func:`build_blend` does both steps from the project's Python: it writes the manifest and runs
Blender's Python (the ``bpy`` module, or Blender itself) as a subprocess that imports the
stage, applies the photometry and saves a ``.blend`` (``usdies blender STAGE -o OUT.blend``).

Conventions (measured with Blender 5.0.1; see :data:`usdies.usd.interop.TARGETS` and
``tests/blender``): the importer makes a sphere light a point light and a disk or rect light
an area light of energy ``pi x inputs:intensity`` (Blender's exposure and colour carry the
USD ones; inputs:normalize is on), which is UsdLux's units one to one (a plain sphere light
of 1,000 cd by UsdLux's rules is a point light of 1,000 W/sr). With an IES Texture node of
Strength 177.83 (Cycles' own lm/W, by which it divides the file's candela) feeding the
emission strength, Cycles emits ``energy x 2^exposure x cd`` W/sr for a point light (area:
``4 x ... x cos``): one candela is one Blender W/sr for photometric and plain lights alike,
and render irradiance reads as lux.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import tempfile
from pathlib import Path
from typing import Any

from ..._version import __version__
from ...errors import UsdiesError

__all__ = ["FORMAT", "LUMENS_PER_WATT", "MANIFEST_VERSION", "blender_manifest", "bpy_python",
           "build_blend", "to_blender_matrix", "write_manifest"]

FORMAT = "usdies-blender-manifest"
"""The manifest's ``format`` field."""
MANIFEST_VERSION = 1
"""The manifest's ``version`` field (bumped when a field changes meaning)."""
LUMENS_PER_WATT = 177.83
"""Cycles' constant: its IES reader divides candela by it. usdies_blender sets the IES node's
Strength to it, so that one candela of the file is one Blender W/sr (the importer's 1:1)."""

_BLENDER_TYPES = {"SphereLight": ("POINT", None), "DiskLight": ("AREA", "DISK"),
                  "RectLight": ("AREA", "RECTANGLE")}
"""USD light type -> (Blender light type, area shape), as Blender's USD importer maps them
(a sphere light with a cone becomes a spot light there; usdies_blender makes it a point light
again, the IES file being the distribution)."""


def to_blender_matrix(up_axis: str, meters_per_unit: float) -> list[list[float]]:
    """The 4x4 matrix (column vectors, Blender's convention) that Blender's USD importer puts
    between a stage's world frame and Blender's: +90 degrees about X for a Y-up stage (USD
    (x, y, z) -> Blender (x, -z, y)) and a uniform scale of metersPerUnit (Blender units are
    metres), with the operator's own ``scale`` at 1."""
    s = float(meters_per_unit)
    if up_axis == "Z":
        rows = [[s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, s]]
    else:
        rows = [[s, 0.0, 0.0], [0.0, 0.0, -s], [0.0, s, 0.0]]
    return [[*r, 0.0] for r in rows] + [[0.0, 0.0, 0.0, 1.0]]


def _matmul(a: list[list[float]], b: list[list[float]]) -> list[list[float]]:
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def _reprocess_hint(stage: Any, stage_path: str) -> str:
    """`usdies process SOURCE -o DIR --target cycles`: for a processed stage (a root layer
    sublayering NAME.photometric.usda and its input) the input and the stage's own folder,
    else the stage itself and a placeholder folder (never the stage's own: the output's
    NAME.usda would be the input)."""
    layer = stage.GetRootLayer()
    subs = list(layer.subLayerPaths)
    if len(subs) == 2 and subs[0].endswith(".photometric.usda"):
        source = os.path.normpath(os.path.join(os.path.dirname(layer.realPath or stage_path),
                                               subs[1]))
        out = os.path.dirname(os.path.abspath(stage_path)) or "."
        return f"usdies process {source} -o {out} --target cycles"
    return (f"usdies process {stage_path} -o OUTDIR --target cycles, then use "
            f"OUTDIR/{os.path.basename(stage_path)}")


_SIZE_OWNER = {"inputs:radius": "SphereLight", "inputs:width": "RectLight",
               "inputs:height": "RectLight"}
"""For a size the light's type does not have (a sphere's width), the manifest lists UsdLux's
fallback on a type that has it."""


def _get(prim: Any, name: str, code: Any, default: Any = None) -> Any:
    """The attribute's value at `code` as it is (:mod:`.values` checks it), `default` where
    it is not authored."""
    from ...usd.values import get

    attr = prim.GetAttribute(name)
    if not attr or not attr.HasAuthoredValue():
        return default
    v = get(attr, code)
    return default if v is None else v


_ANIMATABLE = ("inputs:intensity", "inputs:exposure", "inputs:color",
               "inputs:enableColorTemperature", "inputs:colorTemperature",
               "inputs:shaping:ies:file", "inputs:radius", "inputs:width", "inputs:height")
"""A light's attributes whose time samples the manifest (one time) cannot carry."""


def blender_manifest(stage_path: str | os.PathLike[str],
                     time: float | None = None) -> dict[str, Any]:
    """Every processed photometric light of a stage processed for the ``cycles`` target, as
    JSON-ready data for :func:`usdies.adapters.blender.usdies_blender.apply_photometry`.

    Per light (``lights``, in stage order): ``path`` and ``name`` of the prim, ``usd_type``,
    ``blender_type`` (``POINT`` or ``AREA``) and ``shape`` (``DISK``/``RECTANGLE`` for area
    lights), ``ies_file`` (absolute path of the renderer-facing IES file; it must exist),
    ``intensity`` (inputs:intensity), ``exposure``, ``color`` (the emitted colour:
    inputs:color times UsdLux's blackbody colour when inputs:enableColorTemperature is on,
    which Blender's importer does not read; ``usd_color`` and ``color_temperature`` as
    authored), ``normalize``, ``radius``, ``treat_as_point``, ``width``/``height`` (rect
    lights), ``size`` (Blender's area size in stage units, as the importer sets it: the
    object scale carries metersPerUnit), ``energy`` (Blender's Power, W: pi x intensity,
    what the importer sets), ``effective_energy`` (energy x 2^exposure),
    ``candela_per_file_candela`` (the candela Cycles emits per candela of the file, on the
    axis for an area light: energy x 2^exposure x Y for a point light, 4 x that for an area
    light, Y the colour's luminance; it equals photometric:baked:multiplier),
    ``matrix_world`` (4x4, Blender's frame and convention: the light's world matrix as the
    importer should produce it), ``multiplier``, ``mode`` and ``animated`` (the light's
    attributes that have time samples: the manifest holds their values at `time` only).
    Photometric lights without results or without inputs:intensity (no single factor for the
    type) are listed in ``skipped`` with the reason.

    Stage-level: ``stage`` (absolute path), ``up_axis``, ``meters_per_unit``,
    ``to_blender`` (:func:`to_blender_matrix`), ``camera`` (path of the first camera, the one
    usdies renders from, or None), ``target`` (``cycles``), ``lumens_per_watt``, ``time``
    (the stage time every value is read at: None is the default time) and ``notes`` (what
    Blender will not reproduce: units other than metres, animation).

    Raises:
        UsdiesError: the stage cannot be opened, has no photometric lights, was not processed
            (no photometric:baked:target) or was processed for another target; each message
            names the stage and says how to reprocess it.
    """
    from pxr import Usd, UsdGeom

    from ...usd import schema as S
    from ...usd import values as V
    from ...usd.controls import read_light
    from ...usd.interop import luminance, usdlux_fallback

    path = os.path.abspath(os.fspath(stage_path))
    S.ensure_registered()
    from ...usd.layers import open_stage

    stage = open_stage(path)
    photometric = [p for p in Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies())
                   if p.HasAPI(S.API_NAME)]
    if not photometric:
        raise UsdiesError(f"{path}: the stage has no photometric lights (PhotometricLightAPI)")
    hint = _reprocess_hint(stage, path)
    targets = {str(p.GetPath()): S.baked(p).target for p in photometric}
    if all(t is None for t in targets.values()):
        raise UsdiesError(
            f"{path}: not processed (no photometric:baked:target on any of its "
            f"{len(targets)} photometric light(s)); process it for Blender first: {hint}")
    other = sorted({t for t in targets.values() if t is not None and t != "cycles"})
    if other:
        raise UsdiesError(
            f"{path}: processed for target {', '.join(map(str, other))}, not cycles: Blender "
            f"needs the IES files and intensities written for Cycles; reprocess it: {hint}")

    up = str(UsdGeom.GetStageUpAxis(stage))
    mpu = float(UsdGeom.GetStageMetersPerUnit(stage))
    if not (math.isfinite(mpu) and mpu > 0):
        raise UsdiesError(f"{path}: metersPerUnit is {mpu:g}; expected a finite number > 0 "
                          "(Blender scales the stage into metres by it)")
    to_blender = to_blender_matrix(up, mpu)
    camera = next((str(p.GetPath()) for p in stage.Traverse() if p.IsA(UsdGeom.Camera)), None)
    code = Usd.TimeCode.Default() if time is None else Usd.TimeCode(time)
    lights: list[dict[str, Any]] = []
    animated_any = False
    skipped: list[dict[str, str]] = []
    for prim in photometric:
        s = read_light(prim, time)
        prim_path = str(prim.GetPath())
        b = S.baked(prim, time)
        if b.target is None:
            skipped.append({"path": prim_path, "usd_type": s.prim_type,
                            "reason": "not processed (no baked results: the processor "
                                      "reported an error for this light)"})
            continue
        problems = list(s.problems)
        intensity = V.number(problems, "inputs:intensity", _get(prim, "inputs:intensity", code),
                             math.nan, minimum=-V.FLOAT_MAX, maximum=V.FLOAT_MAX)
        kind = _BLENDER_TYPES.get(s.prim_type)
        if kind is None or _get(prim, "inputs:intensity", code) is None:
            skipped.append({"path": prim_path, "usd_type": s.prim_type,
                            "reason": f"a {s.prim_type or 'typeless'} light has no single "
                                      "intensity factor for Cycles (the processor authored no "
                                      "inputs:intensity): its photometry is not applied"})
            continue
        ies = V.asset(problems, "inputs:shaping:ies:file",
                      _get(prim, "inputs:shaping:ies:file", code))
        normalize = V.flag(problems, "inputs:normalize", _get(prim, "inputs:normalize", code),
                           False)
        # (only the sizes of its type: the others are not read by anyone)
        sizes = ("inputs:width", "inputs:height") if s.prim_type == "RectLight" \
            else ("inputs:radius",)
        radius, width, height = (
            V.number(problems, name, _get(prim, name, code), fallback, minimum=0.0,
                     maximum=V.FLOAT_MAX) if name in sizes else fallback
            for name, fallback in (
                (n, float(usdlux_fallback(s.prim_type, n)  # type: ignore[arg-type]
                          or usdlux_fallback(_SIZE_OWNER[n], n)))
                for n in ("inputs:radius", "inputs:width", "inputs:height")))
        treat = V.flag(problems, "treatAsPoint", _get(prim, "treatAsPoint", code), False) \
            if s.prim_type == "SphereLight" else False
        xformable = UsdGeom.Xformable(prim)
        try:
            m = xformable.ComputeLocalToWorldTransform(code)
            usd_cols = [[float(m[j][i]) for j in range(4)] for i in range(4)]   # rows -> cols
        except Exception as exc:   # an xformOp of a type USD cannot compose
            problems.append(f"its transform does not compose ({V.reason(exc)})")
            usd_cols = []
        if usd_cols and not all(map(math.isfinite, (x for col in usd_cols for x in col))):
            problems.append("its world transform is not finite (an xformOp on it or above "
                            "it is not)")
        if problems:
            skipped.append({"path": prim_path, "usd_type": s.prim_type,
                            "reason": "; ".join(problems)})
            continue
        ies_path = (ies.resolvedPath or "") if ies is not None else ""
        if not ies_path or not os.path.isfile(ies_path):
            raise UsdiesError(f"{path}: {prim_path}: the renderer IES file "
                              f"{ies.path if ies is not None else '(not authored)'} does not "
                              f"resolve to a file; reprocess the stage: {hint}")
        if not normalize:
            raise UsdiesError(f"{path}: {prim_path}: inputs:normalize is off, which usdies "
                              f"process --target cycles turns on; reprocess it: {hint}")
        energy = math.pi * intensity
        effective = energy * 2.0 ** s.exposure
        c = s.emitted_color()
        emitted = (float(c[0]), float(c[1]), float(c[2]))
        y = luminance(emitted, s.color_space)
        animated = [n for n in _ANIMATABLE
                    if prim.GetAttribute(n) and prim.GetAttribute(n).GetNumTimeSamples()]
        if xformable.TransformMightBeTimeVarying() or any(
                UsdGeom.Xformable(a).TransformMightBeTimeVarying()
                for a in _ancestors(prim) if a.IsA(UsdGeom.Xformable)):
            animated.append("transform")
        animated_any = animated_any or bool(animated)
        per_cd = effective * y * (4.0 if kind[0] == "AREA" else 1.0)
        entry: dict[str, Any] = {
            "path": prim_path, "name": prim.GetName(), "usd_type": s.prim_type,
            "blender_type": kind[0], "shape": kind[1], "ies_file": os.path.abspath(ies_path),
            "intensity": intensity, "exposure": s.exposure, "color": list(emitted),
            "usd_color": list(s.color), "color_temperature": s.color_temperature,
            "color_space": s.color_space, "normalize": normalize,
            "radius": radius if s.prim_type in ("SphereLight", "DiskLight") else None,
            "treat_as_point": treat,
            "width": width if s.prim_type == "RectLight" else None,
            "height": height if s.prim_type == "RectLight" else None,
            "size": ([2.0 * radius, 2.0 * radius] if s.prim_type == "DiskLight"
                     else [width, height] if s.prim_type == "RectLight" else None),
            "energy": energy, "effective_energy": effective,
            "candela_per_file_candela": per_cd,
            "matrix_world": _matmul(to_blender, usd_cols),
            "mode": s.mode, "multiplier": b.multiplier, "animated": animated,
        }
        lights.append(entry)
    notes = []
    if mpu != 1.0:
        notes.append(f"metersPerUnit is {mpu:g}: Blender's importer scales the stage into "
                     "metres, so Cycles' illuminance is for distances in metres; usdies' own "
                     "renderer (usdies render stage) takes stage units as metres")
    if animated_any:
        notes.append("animated lights: the manifest holds their values at one time "
                     f"({'the default time' if time is None else f'time {time:g}'}); "
                     "usdies_blender applies them as constants")
    return {
        "format": FORMAT, "version": MANIFEST_VERSION, "usdies": __version__, "notes": notes,
        "stage": path, "target": "cycles", "up_axis": up, "meters_per_unit": mpu,
        "to_blender": to_blender, "camera": camera, "lumens_per_watt": LUMENS_PER_WATT,
        "time": time,
        "lights": lights, "skipped": skipped,
    }


def _ancestors(prim: Any) -> list[Any]:
    out = []
    p = prim.GetParent()
    while p and not p.IsPseudoRoot():
        out.append(p)
        p = p.GetParent()
    return out


def write_manifest(stage_path: str | os.PathLike[str], out: str | os.PathLike[str],
                   time: float | None = None) -> dict[str, Any]:
    """Write :func:`blender_manifest` of `stage_path` (at `time`) as JSON to `out`
    (atomically); return it."""
    from ..._atomic import atomic_write_bytes

    manifest = blender_manifest(stage_path, time)
    atomic_write_bytes(os.fspath(out), (json.dumps(manifest, indent=1) + "\n").encode())
    return manifest


# -- running Blender -----------------------------------------------------------------------------
_CHECKOUT_BPY = Path(__file__).resolve().parents[2] / ".venv-bpy" / "bin" / "python"
"""The bpy venv of a source checkout (``make bpy``)."""

_DRIVER = (
    "import importlib.util, sys\n"
    "spec = importlib.util.spec_from_file_location('usdies_blender', sys.argv[1])\n"
    "module = importlib.util.module_from_spec(spec)\n"
    "spec.loader.exec_module(module)\n"
    "raise SystemExit(module.main(sys.argv[2:]))\n"
)
"""Loads usdies_blender.py by its path in Blender's Python (which has no usdies) and runs its
``main``: by path, not as a script, so that usdies' own module names (profile.py...) never
shadow the standard library there."""


def bpy_python(explicit: str | None = None) -> str:
    """The Python that runs Blender: `explicit` (``--bpy``), else the checkout's
    ``.venv-bpy/bin/python`` if it exists, else ``$USDIES_BPY_PYTHON``; a UsdiesError naming
    what was tried when there is none. (A ``blender`` executable is not a Python: give the
    Python of a bpy module install.)"""
    if explicit:
        if not os.path.isfile(explicit):
            raise UsdiesError(f"--bpy {explicit}: no such file")
        return explicit
    if _CHECKOUT_BPY.is_file():
        return str(_CHECKOUT_BPY)
    env = os.environ.get("USDIES_BPY_PYTHON")
    if env:
        if not os.path.isfile(env):
            raise UsdiesError(f"USDIES_BPY_PYTHON={env}: no such file")
        return env
    raise UsdiesError(f"no Python with Blender's bpy module: pass --bpy PYTHON, set "
                      f"USDIES_BPY_PYTHON, or build {_CHECKOUT_BPY.parent.parent} with "
                      "`make bpy` in a source checkout")


def build_blend(stage_path: str | os.PathLike[str], output: str | os.PathLike[str], *,
                python: str | None = None, render: str | None = None,
                size: tuple[int, int] | None = None, samples: int | None = None,
                exposure: float | None = None, ies_mode: str = "internal",
                time: float | None = None, timeout: float = 900.0) -> dict[str, Any]:
    """Import a stage processed for Cycles into Blender with its photometry and save a .blend.

    Writes the manifest (at stage time `time`; None: the default time) to ``OUT.usdies.json``
    beside `output` (OUT without ``.blend``), then
    runs :mod:`.usdies_blender` in Blender's Python (:func:`bpy_python`) as a subprocess: it
    imports the stage with ``bpy.ops.wm.usd_import``, applies the photometry, makes the
    stage's camera the scene camera and Cycles the engine, saves `output` and, with `render`,
    renders the stage camera's view to that image (``.exr``: 32-bit float, scene-linear;
    otherwise through Blender's view transform, `exposure` stops on top: the scene is lit in
    physical units, so a street at 20 lux wants about +4).

    Returns the summary :func:`.usdies_blender.apply_photometry` gives, with ``manifest`` (its
    path) and ``blend`` added. Raises UsdiesError naming the stage when the manifest cannot be
    made or Blender fails; lights Blender's importer did not bring in are listed in the
    summary's ``unmatched`` (not an error here).
    """
    stage = os.path.abspath(os.fspath(stage_path))
    out = os.path.abspath(os.fspath(output))
    try:
        exe = bpy_python(python)
    except UsdiesError as exc:
        raise UsdiesError(f"{stage}: {exc}") from None
    base = out[:-6] if out.endswith(".blend") else out
    manifest_path = base + ".usdies.json"
    os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
    try:
        write_manifest(stage, manifest_path, time)
    except UsdiesError:
        raise
    except Exception as exc:  # pxr's errors reading an odd stage
        raise UsdiesError(f"{stage}: cannot read the stage for Blender: {exc}") from None
    script = Path(__file__).resolve().parent / "usdies_blender.py"
    with tempfile.TemporaryDirectory(prefix="usdies_blender_") as tmp:
        summary_path = os.path.join(tmp, "summary.json")
        cmd = [exe, "-c", _DRIVER, str(script), stage, "--manifest", manifest_path,
               "--save", out, "--ies-mode", ies_mode, "--summary", summary_path]
        if render:
            cmd += ["--render", os.path.abspath(render)]
        if size:
            cmd += ["--size", f"{size[0]}x{size[1]}"]
        if samples:
            cmd += ["--samples", str(samples)]
        if exposure is not None:
            cmd += ["--exposure", repr(float(exposure))]
        if time is not None:
            cmd += ["--frame", repr(float(time))]
        try:
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                               env={**os.environ, "PYTHONNOUSERSITE": "1"})
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise UsdiesError(f"{stage}: cannot run Blender's Python {exe}: {exc}") from None
        # exit status 3: done, but some manifest lights were not found (in the summary)
        if r.returncode not in (0, 3) or not os.path.isfile(summary_path):
            tail = "\n".join((r.stderr or r.stdout or "").strip().splitlines()[-12:])
            raise UsdiesError(f"{stage}: Blender ({exe}) failed with exit status "
                              f"{r.returncode}:\n{tail}")
        with open(summary_path) as f:
            summary: dict[str, Any] = json.load(f)
    summary["manifest"] = manifest_path
    summary["blend"] = out
    return summary
