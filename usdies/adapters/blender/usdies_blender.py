"""Inside Blender: give the lights of an imported usdies stage their IES photometry.

This module runs in Blender's own Python (Blender's Text Editor, ``blender --python``, or the
``bpy`` module). It imports only the standard library, and ``bpy`` inside the functions that
need it: no numpy, no pxr, no other usdies module. Copy the file anywhere Blender can load it.

Blender's USD importer brings a stage processed with ``usdies process --target cycles`` in
with the right light types, energies (pi x inputs:intensity), colours, exposures and
transforms, but it ignores ``inputs:shaping:ies:file``: every light comes in isotropic. The
manifest (:func:`usdies.adapters.blender.manifest.blender_manifest`, written by
``usdies blender``) lists the processed lights; :func:`apply_photometry` finds each one's
imported object and gives it what Cycles needs::

    IES Texture (the renderer IES file, Strength 177.83) -> Emission.Strength -> Light Output

with the manifest's energy, exposure and colour, a point light for a sphere light (the
importer makes a spot light of any ShapingAPI cone opinion, a ValueBlock included, which cuts
everything above the light's horizon) and an area light for a disk or rect light.

Units: Blender's importer maps UsdLux's units one to one (a plain sphere light of 1,000 cd
by UsdLux's rules comes in as a point light of 1,000 W/sr, a disk light likewise on its
axis), while Cycles' IES Texture node divides the file's candela by its own 177.83 lm/W. The
node's Strength (:data:`IES_STRENGTH`) multiplies that back, so a photometric light emits
energy x 2^exposure x cd W/sr (area lights: 4 x ... x cos) and one candela is one Blender
W/sr, as for every light the importer brought in beside it: a scene that mixes photometric
and plain lights keeps its balance, and render irradiance in W/m2 reads as lux. The IES file's
C0 lands on the light's -Y, which is where the renderer file was laid out to put usdies' C0
(the processor mirrors it for Cycles).

Three ways to run it (the manifest comes from ``usdies blender``, which also does all of
this for you, or from :func:`usdies.adapters.blender.manifest.write_manifest`):

* from a shell, Blender itself::

      blender --background --python usdies/adapters/blender/usdies_blender.py -- /out/gallery.usda \
          --manifest /out/gallery.usdies.json --save /out/gallery.blend

* inside Blender: open this file in the Text Editor (Text > Open), then in the Python
  Console::

      ub = bpy.data.texts["usdies_blender.py"].as_module()
      ub.import_stage("/out/gallery.usda", "/out/gallery.usdies.json")

  (``ub.apply_photometry(manifest)`` alone, after an import made with File > Import >
  Universal Scene Description; running it again on the same objects is harmless);
* any Python with the ``bpy`` module: load the file by its path with
  ``importlib.util.spec_from_file_location`` (not by putting its folder on ``sys.path``: the
  folder holds usdies modules named like standard-library ones).

How imported objects are found: Blender names an object after its prim and keeps the prim
hierarchy as the object hierarchy (adding ``.001``-style suffixes to make names unique; a USD
prim name never holds a dot, so they strip off cleanly). A light is matched when its chain
of object names is the prim path (or ends with it), else, for an object that was renamed or
re-parented, when exactly one light object sits at the manifest's transform. Every match is
checked against the manifest's world matrix (position and axes) and reported; manifest
lights without an object are listed in ``unmatched``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from collections.abc import Iterable, Sequence
from typing import Any

__all__ = ["FORMAT", "IES_STRENGTH", "PhotometryError", "apply_photometry", "clean_name",
           "import_stage", "load_manifest", "main", "match_objects", "object_path",
           "transform_error"]

FORMAT = "usdies-blender-manifest"
"""The manifest's ``format`` field (usdies.adapters.blender.manifest.FORMAT)."""
VERSIONS = (1,)
"""Manifest versions this module reads."""
POSITION_TOLERANCE = 1e-4
"""Metres per metre of distance from the origin (plus 1e-4 m) an imported light may be off."""
AXIS_TOLERANCE = 0.01
"""Degrees an imported light's axes may be off."""
IES_STRENGTH = 177.83
"""The IES Texture node's Strength: Cycles' own luminous efficacy (lm/W), by which its IES
reader divides the file's candela. Multiplying it back makes one candela one Blender W/sr,
the scale Blender's USD importer gives UsdLux's plain lights (1:1), so photometric and plain
lights of equal candela render equally bright."""

_SUFFIX = re.compile(r"\.\d{3,}$")


class PhotometryError(RuntimeError):
    """The manifest cannot be used, or Blender refused a step (the message says which)."""


def _bpy() -> Any:
    """Blender's module, imported on first use (so this file also imports without Blender)."""
    import bpy  # type: ignore[import-not-found]

    return bpy


# -- the manifest -------------------------------------------------------------------------------
def load_manifest(manifest: dict[str, Any] | str | os.PathLike[str]) -> dict[str, Any]:
    """The manifest as a dict: `manifest` itself or the JSON file it names, checked."""
    if isinstance(manifest, dict):
        data = manifest
        where = "manifest"
    else:
        where = os.fspath(manifest)
        try:
            with open(where, encoding="utf-8") as f:
                data = json.load(f)
        except (OSError, ValueError) as exc:
            raise PhotometryError(f"{where}: cannot read the usdies manifest: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise PhotometryError(f"{where}: not a usdies Blender manifest (format {FORMAT!r})")
    if data.get("version") not in VERSIONS:
        raise PhotometryError(f"{where}: manifest version {data.get('version')!r}; this module "
                              f"reads {', '.join(map(str, VERSIONS))}")
    if data.get("target") != "cycles":
        raise PhotometryError(f"{where}: made for target {data.get('target')!r}, not cycles")
    return data


# -- matching imported objects to prims (pure Python: testable without Blender) ------------------
def clean_name(name: str) -> str:
    """An object's name without the ``.001``-style suffix Blender adds to keep names unique."""
    return _SUFFIX.sub("", name)


def object_path(obj: Any) -> str:
    """``/A/B/C`` for an object C parented to B parented to A (suffixes stripped)."""
    names = []
    while obj is not None:
        names.append(clean_name(obj.name))
        obj = obj.parent
    return "/" + "/".join(reversed(names))


def _matrix(obj: Any) -> list[list[float]]:
    m = obj.matrix_world
    return [[float(m[i][j]) for j in range(4)] for i in range(4)]


def transform_error(actual: Sequence[Sequence[float]],
                    expected: Sequence[Sequence[float]]) -> dict[str, float]:
    """How far a world matrix (4x4, column vectors) is from another: ``position`` (distance
    between the translations, Blender units), ``axes_deg`` (largest angle between the
    corresponding unit axes) and ``scale`` (ratio of the mean axis lengths)."""
    pos = math.sqrt(sum((actual[i][3] - expected[i][3]) ** 2 for i in range(3)))
    worst = 0.0
    la = le = 0.0
    for j in range(3):
        a = [actual[i][j] for i in range(3)]
        e = [expected[i][j] for i in range(3)]
        na = math.sqrt(sum(x * x for x in a))
        ne = math.sqrt(sum(x * x for x in e))
        la += na
        le += ne
        if na > 0 and ne > 0:
            c = sum(x * y for x, y in zip(a, e, strict=True)) / (na * ne)
            worst = max(worst, math.degrees(math.acos(max(-1.0, min(1.0, c)))))
        else:
            worst = 180.0
    return {"position": pos, "axes_deg": worst, "scale": la / le if le > 0 else 0.0}


def _close(err: dict[str, float], expected: Sequence[Sequence[float]]) -> bool:
    reach = math.sqrt(sum(expected[i][3] ** 2 for i in range(3)))
    return (err["position"] <= POSITION_TOLERANCE * (1.0 + reach)
            and err["axes_deg"] <= AXIS_TOLERANCE)


def _kind_fits(obj: Any, entry: dict[str, Any]) -> bool:
    t = obj.data.type
    return t == "AREA" if entry["blender_type"] == "AREA" else t in ("POINT", "SPOT")


def match_objects(manifest: dict[str, Any], objects: Iterable[Any]) -> dict[str, Any]:
    """Find each manifest light's objects among `objects` (light objects; others ignored).

    Returns ``{"matches": {prim path: [(object, how), ...]}, "unmatched": [{path, reason}],
    "unclaimed": [names of light objects no manifest light took]}``, ``how`` being
    ``property`` (the object's light carries ``usdies:primPath``: photometry was applied to it
    before), ``path`` (its chain of names is the prim path, or ends with it) or
    ``transform`` (it is the one unclaimed light of the right kind at the manifest's
    transform). A light imported twice matches twice.
    """
    lights = [o for o in objects if getattr(o, "type", None) == "LIGHT" and o.data is not None]
    entries = list(manifest["lights"])
    matches: dict[str, list[tuple[Any, str]]] = {e["path"]: [] for e in entries}
    claimed: set[int] = set()
    paths = {o.as_pointer(): object_path(o) for o in lights}
    for entry in entries:
        p = entry["path"]
        for o in lights:
            if o.as_pointer() in claimed or not _kind_fits(o, entry):
                continue
            op = paths[o.as_pointer()]
            how = None
            if o.data.get("usdies:primPath") == p:
                how = "property"
            elif op.endswith(p):               # p starts with "/": whole names only
                how = "path"
            elif (op + "/" + clean_name(o.data.name)).endswith(p) and \
                    clean_name(o.data.name) == entry["name"]:
                how = "path"          # an Xform merged into its only child: the data has the name
            if how:
                matches[p].append((o, how))
                claimed.add(o.as_pointer())
    unmatched = []
    for entry in entries:
        if matches[entry["path"]]:
            continue
        near = [o for o in lights if o.as_pointer() not in claimed and _kind_fits(o, entry)
                and _close(transform_error(_matrix(o), entry["matrix_world"]),
                           entry["matrix_world"])]
        if len(near) == 1:
            matches[entry["path"]].append((near[0], "transform"))
            claimed.add(near[0].as_pointer())
        else:
            unmatched.append({"path": entry["path"], "reason": (
                f"{len(near)} unclaimed light objects sit at its transform" if near else
                "no light object with its name path or at its transform (was the stage "
                "imported with lights on, and is this the stage the manifest was made for?)")})
    unclaimed = sorted(o.name for o in lights if o.as_pointer() not in claimed)
    return {"matches": matches, "unmatched": unmatched, "unclaimed": unclaimed}


# -- applying the photometry ------------------------------------------------------------------
def _ies_text(bpy: Any, path: str, cache: dict[str, Any]) -> Any:
    """One internal text datablock per IES file (reused across calls for the same file)."""
    if path in cache:
        return cache[path]
    for t in bpy.data.texts:
        if t.get("usdies:iesFile") == path:
            cache[path] = t
            return t
    try:
        text = bpy.data.texts.load(path, internal=True)
    except (RuntimeError, OSError) as exc:
        raise PhotometryError(f"{path}: Blender cannot load the IES file: {exc}") from None
    text.name = os.path.basename(path)
    text["usdies:iesFile"] = path
    cache[path] = text
    return text


def _ies_tree(bpy: Any, light: Any, ies_path: str, mode: str, cache: dict[str, Any]) -> None:
    """IES Texture -> Emission.Strength -> Light Output, nothing else in the light's tree."""
    light.use_nodes = True
    nt = light.node_tree
    nt.nodes.clear()
    ies = nt.nodes.new("ShaderNodeTexIES")
    ies.location = (-400.0, 0.0)
    ies.inputs["Strength"].default_value = IES_STRENGTH
    if mode == "internal":
        ies.mode = "INTERNAL"
        ies.ies = _ies_text(bpy, ies_path, cache)
    else:
        ies.mode = "EXTERNAL"
        ies.filepath = ies_path
    emission = nt.nodes.new("ShaderNodeEmission")
    emission.location = (-150.0, 0.0)
    emission.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    out = nt.nodes.new("ShaderNodeOutputLight")
    out.location = (100.0, 0.0)
    nt.links.new(ies.outputs["Fac"], emission.inputs["Strength"])
    nt.links.new(emission.outputs["Emission"], out.inputs["Surface"])


def _configure(bpy: Any, obj: Any, entry: dict[str, Any], *, ies_mode: str,
               shadows: bool | None, cache: dict[str, Any]) -> dict[str, Any]:
    light = obj.data
    imported = {"type": light.type, "energy": float(light.energy),
                "exposure": float(getattr(light, "exposure", 0.0)),
                "color": [float(c) for c in light.color],
                "radius": float(getattr(light, "shadow_soft_size", 0.0))}
    if light.type == "SPOT":
        imported["spot_size_deg"] = math.degrees(light.spot_size)
    if light.type != entry["blender_type"]:
        light.type = entry["blender_type"]
        light = obj.data                       # the RNA type of the datablock changed
    light.energy = float(entry["energy"])
    if hasattr(light, "exposure"):
        light.exposure = float(entry["exposure"])
    else:                                      # no exposure on lights: fold it into the energy
        light.energy = float(entry["effective_energy"])
    light.color = tuple(float(c) for c in entry["color"])
    if hasattr(light, "use_temperature"):
        light.use_temperature = False
    if hasattr(light, "normalize"):
        light.normalize = True                 # inputs:normalize is on (the manifest checks it)
    if entry["blender_type"] == "AREA":
        light.shape = entry["shape"]
        light.size = float(entry["size"][0])
        light.size_y = float(entry["size"][1])
        if hasattr(light, "spread"):
            light.spread = math.pi
    else:
        if entry.get("treat_as_point"):
            light.shadow_soft_size = 0.0
        if hasattr(light, "use_soft_falloff"):
            light.use_soft_falloff = False     # inverse square all the way in, as measured
    if shadows is not None:
        light.use_shadow = bool(shadows)
    _ies_tree(bpy, light, entry["ies_file"], ies_mode, cache)
    light["usdies:primPath"] = entry["path"]
    light["usdies:iesFile"] = entry["ies_file"]
    light["usdies:candelaPerFileCandela"] = float(entry["candela_per_file_candela"])
    err = transform_error(_matrix(obj), entry["matrix_world"])
    return {"object": obj.name, "imported": imported,
            "type": light.type, "energy": float(light.energy),
            "exposure": float(getattr(light, "exposure", 0.0)),
            "radius": float(getattr(light, "shadow_soft_size", 0.0)),
            "transform": err, "transform_ok": _close(err, entry["matrix_world"])}


def apply_photometry(manifest: dict[str, Any] | str | os.PathLike[str], *,
                     objects: Iterable[Any] | None = None, ies_mode: str = "internal",
                     shadows: bool | None = None) -> dict[str, Any]:
    """Give every manifest light's imported object its IES photometry (see the module doc).

    Args:
        manifest: the manifest dict, or the path of its JSON file.
        objects: where to look (default every object in ``bpy.data.objects``); import_stage
            passes the objects the import made.
        ies_mode: ``internal`` (the IES file is loaded into a text datablock, so the .blend
            carries it) or ``external`` (the node points at the file on disk).
        shadows: set every light's shadow casting (``light.use_shadow``) on or off; None
            leaves it as imported (on).

    Returns a JSON-ready summary: ``lights`` (per manifest light: ``path``, ``match``,
    ``objects`` with what the importer had made of each and what it is now, and the
    transform check against the manifest), ``applied`` (objects changed), ``unmatched``,
    ``skipped`` (from the manifest), ``unclaimed`` (light objects not in the manifest) and
    ``transform_mismatches`` (paths whose object is not where the manifest puts it).
    """
    bpy = _bpy()
    if ies_mode not in ("internal", "external"):
        raise PhotometryError(f"ies_mode must be internal or external, not {ies_mode!r}")
    data = load_manifest(manifest)
    pool = list(bpy.data.objects if objects is None else objects)
    found = match_objects(data, pool)
    cache: dict[str, Any] = {}
    out_lights = []
    applied = 0
    mismatched = []
    for entry in data["lights"]:
        done = []
        for obj, how in found["matches"][entry["path"]]:
            if not os.path.isfile(entry["ies_file"]):
                raise PhotometryError(f"{entry['path']}: the IES file {entry['ies_file']} is "
                                      "missing (moved since the manifest was written?)")
            r = _configure(bpy, obj, entry, ies_mode=ies_mode, shadows=shadows, cache=cache)
            r["match"] = how
            done.append(r)
            applied += 1
            if not r["transform_ok"]:
                mismatched.append(entry["path"])
        out_lights.append({"path": entry["path"], "ies_file": entry["ies_file"],
                           "energy": entry["energy"], "exposure": entry["exposure"],
                           "objects": done})
    return {"stage": data["stage"], "ies_mode": ies_mode, "applied": applied,
            "lights": out_lights, "unmatched": found["unmatched"],
            "skipped": list(data.get("skipped", [])), "unclaimed": found["unclaimed"],
            "transform_mismatches": sorted(set(mismatched))}


def _scene_camera(bpy: Any, data: dict[str, Any], pool: list[Any]) -> str | None:
    """Make the stage's first camera (the one usdies renders from) the scene camera."""
    want = data.get("camera")
    if not want:
        return None
    cams = [o for o in pool if o.type == "CAMERA"]
    hit = [o for o in cams if object_path(o).endswith(want)] or cams[:1]
    if hit:
        bpy.context.scene.camera = hit[0]
        return str(hit[0].name)
    return None


def import_stage(stage_usd: str | os.PathLike[str],
                 manifest: dict[str, Any] | str | os.PathLike[str], *,
                 ies_mode: str = "internal", shadows: bool | None = None,
                 setup_scene: bool = True, frame: float | None = None,
                 **import_options: Any) -> dict[str, Any]:
    """Import a processed stage with Blender's own USD importer, then :func:`apply_photometry`
    to the objects it made.

    With `setup_scene` the stage's camera becomes the scene camera and Cycles the render
    engine (the IES Texture node is a Cycles feature; EEVEE ignores it). `import_options`
    go to ``bpy.ops.wm.usd_import`` (its defaults otherwise; keep ``import_lights`` on).
    `frame`: the frame to set before the photometry is applied (an animated stage's manifest
    is made at one time). Returns apply_photometry's summary with ``camera`` added.
    """
    bpy = _bpy()
    data = load_manifest(manifest)
    path = os.path.abspath(os.fspath(stage_usd))
    if not os.path.isfile(path):
        raise PhotometryError(f"{path}: no such stage")
    before = {o.as_pointer() for o in bpy.data.objects}
    result = bpy.ops.wm.usd_import(filepath=path, **import_options)
    if "FINISHED" not in result:
        raise PhotometryError(f"{path}: Blender's USD import did not finish ({result})")
    new = [o for o in bpy.data.objects if o.as_pointer() not in before]
    if frame is not None:
        whole = math.floor(frame)
        bpy.context.scene.frame_set(int(whole), subframe=float(frame - whole))
    summary = apply_photometry(data, objects=new, ies_mode=ies_mode, shadows=shadows)
    summary["imported_objects"] = len(new)
    summary["camera"] = None
    if setup_scene:
        bpy.context.scene.render.engine = "CYCLES"
        summary["camera"] = _scene_camera(bpy, data, new)
    return summary


# -- command line (blender --python this.py -- ..., or a bpy Python) ---------------------------
def _size(text: str) -> tuple[int, int]:
    w, h = (int(x) for x in text.lower().split("x"))
    return w, h


def main(argv: Sequence[str] | None = None) -> int:
    """Import STAGE with its photometry into an empty scene; optionally save and render.
    Returns the exit status (0; 1 on an error; 3 when a manifest light was not found)."""
    if argv is None:
        argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    p = argparse.ArgumentParser(prog="usdies-blender", description=main.__doc__)
    p.add_argument("stage", help="a stage written by usdies process --target cycles")
    p.add_argument("--manifest", required=True, help="its manifest (usdies blender writes it)")
    p.add_argument("--save", metavar="OUT.blend", help="save the scene here")
    p.add_argument("--render", metavar="IMAGE", help="render the camera view (.exr: float)")
    p.add_argument("--size", type=_size, metavar="WxH", help="render resolution")
    p.add_argument("--samples", type=int, help="Cycles samples")
    p.add_argument("--exposure", type=float, help="view exposure, stops")
    p.add_argument("--frame", type=float,
                   help="the frame (stage time) the manifest was made at: the scene is set "
                        "to it before the photometry is applied")
    p.add_argument("--ies-mode", choices=("internal", "external"), default="internal")
    p.add_argument("--no-shadows", action="store_true", help="lights cast no shadows")
    p.add_argument("--keep-scene", action="store_true",
                   help="import into the current scene (default: factory settings, empty)")
    p.add_argument("--summary", metavar="JSON", help="write the summary here")
    a = p.parse_args(list(argv))
    bpy = _bpy()

    try:
        if not a.keep_scene:
            bpy.ops.wm.read_factory_settings(use_empty=True)
        summary = import_stage(a.stage, a.manifest, ies_mode=a.ies_mode,
                               shadows=False if a.no_shadows else None, frame=a.frame)
        scene = bpy.context.scene
        if a.size:
            scene.render.resolution_x, scene.render.resolution_y = a.size
            scene.render.resolution_percentage = 100
        if a.samples:
            scene.cycles.samples = a.samples
        if a.exposure is not None:
            scene.view_settings.exposure = a.exposure
        if a.save:
            os.makedirs(os.path.dirname(os.path.abspath(a.save)) or ".", exist_ok=True)
            bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(a.save), check_existing=False)
            summary["saved"] = os.path.abspath(a.save)
        if a.render:
            if scene.camera is None:
                raise PhotometryError(f"{a.stage}: the stage has no camera to render from")
            r = scene.render
            ext = os.path.splitext(a.render)[1].lower()
            if ext == ".exr":
                r.image_settings.file_format = "OPEN_EXR"
                r.image_settings.color_depth = "32"
            else:
                r.image_settings.file_format = "PNG"
            r.filepath = os.path.abspath(a.render)
            bpy.ops.render.render(write_still=True)
            summary["rendered"] = os.path.abspath(a.render)
    except (PhotometryError, RuntimeError, OSError, ValueError) as exc:
        print(f"usdies-blender: {a.stage}: {exc}", file=sys.stderr)
        return 1
    text = json.dumps(summary, indent=1)
    if a.summary:
        with open(a.summary, "w", encoding="utf-8") as f:
            f.write(text + "\n")
    for miss in summary["unmatched"]:
        print(f"usdies-blender: {miss['path']}: not found: {miss['reason']}", file=sys.stderr)
    print(f"usdies-blender: {a.stage}: IES photometry on {summary['applied']} light "
          f"object(s), {len(summary['unmatched'])} manifest light(s) not found")
    return 3 if summary["unmatched"] else 0


if __name__ == "__main__":
    # a shell run (blender --python this -- ..., or python this.py ...) runs the command
    # line; Run Script in Blender's Text Editor only defines the functions
    if "--" in sys.argv or os.path.basename(sys.argv[0] if sys.argv else "") == "usdies_blender.py":
        raise SystemExit(main())
    print("usdies_blender: import_stage(stage, manifest) and apply_photometry(manifest) are "
          "defined; see bpy.data.texts['blender.py'].as_module()")
