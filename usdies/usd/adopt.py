"""Adopting existing IES lights: UsdLux lights with an IES file become photometric lights.

Stages from Houdini, Maya or Omniverse carry ``inputs:shaping:ies:file`` on lights without
PhotometricLightAPI. :func:`adopt_stage` applies the API to each of them in an override layer
(the input is never written), in profile mode, so that after ``usdies process`` (target
``usdlux``) the light emits what it emitted before under UsdLux's definition, as the usdlux
renderers read it (see :mod:`usdies.usd.interop`):

* power: the light emitted ``intensity x 2^exposure x Y(emitted colour) x factor x cd``
  candela (on the axis of a disk or rect light; the emitted colour is inputs:color times the
  blackbody colour of inputs:colorTemperature when inputs:enableColorTemperature is on), with
  factor 1/4 for a sphere light and 1 for a disk or rect light when ``inputs:normalize`` is
  on, and when it is off the emitter's projected area in world space (pi r^2 for a sphere or
  disk, w x h for a rect, times the area scale of the light's transform, as hdEmbree measures
  it); divided by the profile's mean candela when ``inputs:shaping:ies:normalize`` is on
  (over the sphere, or over the hemisphere for files whose vertical angles span at most 90
  degrees + 0.1 rad, as hdEmbree does). That product is the adopted
  ``photometric:multiplier``, at the default time and at every time any of those inputs (or,
  with inputs:normalize off, a size or a transform above the light) is authored at;
* variants: a variant set whose variants set a light's inputs (on the light or above it) is
  walked, and each variant's light is adopted inside that variant of the adoption layer
  (``/World/Lamp{look=flood}``), never over the light itself, where it would beat every
  variant;
* orientation: those renderers put the file's C0 on the light's -X, usdies on +X; the adopted
  ``photometric:file`` is therefore usdies' own rewrite of the file turned 180 degrees about
  the light's axis (written once per profile into ``<output>/profiles/``), so the light keeps
  pointing its distribution where it did.

Lights inside instances cannot be overridden and are reported, not adopted; so are what
cannot be carried over (an IES angle scale, a cone that cut the profile).
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass, field
from typing import Any

from .._version import __version__
from ..errors import UsdiesError
from ..formats import write_ies
from ..photometry import luminous_flux
from . import schema
from . import values as V
from .assets import allowed_roots, parse_profile, read_asset, relative_asset, unresolved_hint
from .author import export_if_changed, root_layer
from .interop import (
    TARGETS,
    emitted_candela,
    emitted_color,
    luminance,
    usdlux_factor,
    usdlux_fallback,
)
from .layers import open_stage
from .renderer_files import renderer_profile
from .variants import Selection, light_variant_sets, variant_path, walk_variants

__all__ = ["AdoptReport", "AdoptedLight", "adopt_stage"]


@dataclass
class AdoptedLight:
    """One light adopted (or not)."""

    path: str
    """Prim path."""
    file: str | None
    """inputs:shaping:ies:file as authored (None: not an asset path)."""
    status: str
    """``"adopted"`` or ``"error"`` or ``"skipped"``."""
    multiplier: float | None = None
    """The photometric:multiplier chosen, dimensionless."""
    message: str = ""
    """Why it was not adopted, or what could not be carried over."""


@dataclass
class AdoptReport:
    """What adopting one stage did."""

    stage: str
    """The input stage."""
    output: str | None
    """The root layer written (sublayering the adoption layer and the input), or None."""
    lights: list[AdoptedLight] = field(default_factory=list)
    """Every UsdLux light with an IES file and no PhotometricLightAPI."""
    error: str | None = None
    """A stage-level error, or None."""

    @property
    def ok(self) -> bool:
        """True when the stage was adopted and no light failed."""
        return self.error is None and all(lt.status != "error" for lt in self.lights)


def _ies_attr(prim: Any) -> Any:
    """The light's IES file attribute, when it authors a value that is not an empty asset
    path (of any type: a string there is the light's error, not no file)."""
    for name in ("inputs:shaping:ies:file", "shaping:ies:file"):   # older files: no inputs:
        attr = prim.GetAttribute(name)
        if attr and attr.HasAuthoredValue():
            value = V.get(attr)
            if value is not None and getattr(value, "path", None) != "":
                return attr
    return None


def _input(prim: Any, names: tuple[str, ...], time: Any = None) -> tuple[str, Any]:
    """The first of the attributes `names` that is authored and its value at `time` (None:
    the default time, where an attribute with time samples only gives its fallback, as USD
    reads it), as it is (:mod:`.values` checks it); the first name and None where none is."""
    for name in names:
        attr = prim.GetAttribute(name)
        if attr and attr.HasAuthoredValue():
            value = V.get(attr, time)
            if value is not None:
                return name, value
    return names[0], None


def _number(problems: list[str], prim: Any, names: tuple[str, ...], default: float,
            time: Any = None, **limits: Any) -> float:
    """A number input (the first authored of `names`), read by :func:`.values.number`."""
    return V.number(problems, *_input(prim, names, time), default, **limits)


def _flag(problems: list[str], prim: Any, names: tuple[str, ...], time: Any = None) -> bool:
    return V.flag(problems, *_input(prim, names, time), False)


_SIZE = {"SphereLight": ("inputs:radius", "radius"), "DiskLight": ("inputs:radius", "radius"),
         "RectLight": ("inputs:width", "width", "inputs:height", "height")}
_TIMED = ("inputs:intensity", "intensity", "inputs:exposure", "exposure", "inputs:color",
          "color", "inputs:enableColorTemperature", "enableColorTemperature",
          "inputs:colorTemperature", "colorTemperature", "inputs:normalize", "normalize",
          "inputs:shaping:ies:normalize", "shaping:ies:normalize")
"""The inputs a UsdLux light's emitted candela depends on that a DCC may animate (with the
sizes of :data:`_SIZE`, and the transform, when inputs:normalize is off)."""


def _world_area_scale(prim: Any, time: Any) -> float:
    """How the light's transform scales its emitter's area, as the renderers measure it in
    world space (hdEmbree: the cross product of the transformed X and Y axes): |M x X| x |M
    x Y| ... for the plane of a disk or rect light, the same for a sphere's projection."""
    from pxr import Gf, Usd, UsdGeom

    m = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(
        Usd.TimeCode.Default() if time is None else time)
    u, v = m.TransformDir(Gf.Vec3d(1, 0, 0)), m.TransformDir(Gf.Vec3d(0, 1, 0))
    return float(Gf.Cross(u, v).GetLength())   # (NaN or inf for a broken scale: refused)


def _factor(problems: list[str], prim: Any, light_type: str, normalize: bool,
            time: Any = None) -> float | None:
    """Candela per unit of intensity x 2^exposure x Y x file candela (on the axis); with
    inputs:normalize off the emitter's area in world space (its transform's scale applied).
    None for a light type without one (UsdLux's rule: :func:`.interop.usdlux_factor`)."""
    normalized = usdlux_factor(light_type, True)
    if normalize or normalized is None:
        return normalized
    size = {"minimum": 0.0, "maximum": V.FLOAT_MAX}

    def dimension(name: str) -> float:
        fallback = float(usdlux_fallback(light_type, name))  # type: ignore[arg-type]
        return _number(problems, prim, (name, name.split(":")[-1]), fallback, time, **size)

    if light_type == "RectLight":
        area = dimension("inputs:width") * dimension("inputs:height")
    else:   # a sphere's or a disk's projected area
        area = math.pi * dimension("inputs:radius") ** 2
    try:
        scale = _world_area_scale(prim, time)
    except Exception as exc:   # an xformOp of a type USD cannot compose: Tf's error
        problems.append(f"its transform does not compose ({V.reason(exc)}); expected "
                        "xformOps of the types UsdGeom gives them")
        return 1.0
    if not math.isfinite(scale):
        problems.append(f"its world transform scales its area by {scale}; expected a finite "
                        "scale (an xformOp on it or above it is not finite)")
        return 1.0
    return usdlux_factor(light_type, normalize, area * scale)



_MOST_FRAMES = 10_000
"""Most frames an animated emitter area is sampled at (one a frame between its keys)."""


def _times(prim: Any, light_type: str) -> list[float]:
    """The stage times at which the light's multiplier is authored: every time any of
    :data:`_TIMED` is authored at; with inputs:normalize off anywhere, its sizes' and the
    transforms' (its own and its ancestors') too, and then every frame between their first
    and last key (up to :data:`_MOST_FRAMES`): the area is a product of interpolated sizes
    and scales, which a multiplier interpolated between two keys is not (1.28x at the middle
    frame of a scale keyed from 1 to 3). Intensity and colour enter linearly (exact between
    keys); exposure and colour temperature the processor reads itself."""
    from pxr import UsdGeom

    times: set[float] = set()
    area_times: set[float] = set()
    normalize = prim.GetAttribute("inputs:normalize") or prim.GetAttribute("normalize")
    values = [V.get(normalize), *(V.get(normalize, t) for t in normalize.GetTimeSamples())] \
        if normalize else [False]
    if not all(v is True for v in values):
        for name in _SIZE.get(light_type, ()):
            attr = prim.GetAttribute(name)
            if attr:
                area_times.update(attr.GetTimeSamples())
        p = prim
        while p and not p.IsPseudoRoot():
            xf = UsdGeom.Xformable(p)
            try:
                if xf:
                    area_times.update(xf.GetTimeSamples())
            except Exception:   # ops USD cannot read (an empty xformOpOrder entry): the
                pass            # area's own read says so (_factor)
            p = p.GetParent()
    for name in _TIMED:
        attr = prim.GetAttribute(name)
        if attr:
            times.update(attr.GetTimeSamples())
    if len(area_times) > 1:
        lo, hi = math.ceil(min(area_times)), math.floor(max(area_times))
        if hi - lo < _MOST_FRAMES:
            area_times.update(float(f) for f in range(lo, hi + 1))
    return sorted(times | area_times)


def _adopts(spec: Any) -> bool:
    """A prim spec (of a variant) that sets what adopting a light reads: an IES file or any
    UsdLux input (``inputs:`` or the older unprefixed names), the photometric controls, a
    transform (with inputs:normalize off the emitter's world-space area follows its scale,
    on the light or above it), or a reference or payload (which may bring lights in)."""
    names = spec.attributes.keys()
    return any(n.startswith(("inputs:", "photometric:", "shaping:", "xformOp"))
               or n in _TIMED or n in ("radius", "width", "height") for n in names) \
        or spec.hasReferences or spec.hasPayloads or str(spec.typeName).endswith("Light")


def _adopt_light(prim: Any, selections: tuple[Selection, ...], layer: Any,
                 roots: tuple[str, ...], profiles_dir: str, outdir: str,
                 report: AdoptReport, overwrite: bool = False) -> None:
    """Adopt one light (in the variants `selections`, where its override goes) into
    `layer`, its entry added to `report`; its profile is written into `profiles_dir` (over
    a file usdies did not write only with `overwrite`)."""
    from pxr import Sdf, Usd

    from .controls import color_space_of
    from .ledger import claim, wrote

    attr = _ies_attr(prim)
    if attr is None:
        return
    where = variant_path(str(prim.GetPath()), selections)
    problems: list[str] = []
    asset = V.asset(problems, attr.GetName(), V.get(attr))
    entry = AdoptedLight(where, asset.path if asset is not None else None, "error")
    report.lights.append(entry)
    if asset is None:
        entry.message = "; ".join(problems)
        return
    if prim.IsInstanceProxy():
        entry.status, entry.message = "skipped", ("inside an instance, which cannot be "
                                                  "overridden; adopt the asset itself")
        return
    light_type = str(prim.GetTypeName())
    if usdlux_factor(light_type, True) is None:
        entry.message = f"a {light_type} has no single intensity factor to carry over"
        return
    if not asset.resolvedPath:
        entry.message = f"the IES file {asset.path} does not resolve" \
            f"{unresolved_hint(asset.path)}"
        return
    try:
        profile = parse_profile(read_asset(asset.resolvedPath, roots), asset.resolvedPath)
    except UsdiesError as exc:
        entry.message = str(exc)
        return
    space = color_space_of(prim)
    means: dict[bool, float] = {}

    def multiplier(time: Any) -> float | str:
        """The multiplier at a stage time (None: the default time), or why there is none
        (each input that is not a finite value of its type and range, named)."""
        problems: list[str] = []
        normalize = _flag(problems, prim, ("inputs:normalize", "normalize"), time)
        factor = _factor(problems, prim, light_type, normalize, time)
        assert factor is not None
        color = V.color(problems, *_input(prim, ("inputs:color", "color"), time))
        if _flag(problems, prim, ("inputs:enableColorTemperature", "enableColorTemperature"),
                 time):   # what the light emits: the colour times its blackbody's
            color = emitted_color(color, _number(
                problems, prim, ("inputs:colorTemperature", "colorTemperature"),
                float(usdlux_fallback(light_type, "inputs:colorTemperature")),  # type: ignore[arg-type]
                time, above=0.0, maximum=1e6))
        intensity = _number(problems, prim, ("inputs:intensity", "intensity"), 1.0, time,
                            minimum=0.0, maximum=V.FLOAT_MAX)
        exposure = _number(problems, prim, ("inputs:exposure", "exposure"), 0.0, time,
                           minimum=-V.EXPOSURE_LIMIT, maximum=V.EXPOSURE_LIMIT)
        shaping_normalize = _flag(problems, prim, ("inputs:shaping:ies:normalize",
                                                   "shaping:ies:normalize"), time)
        if problems:
            return "; ".join(problems)
        m = emitted_candela(factor, intensity, exposure,
                            luminance((color[0], color[1], color[2]), space))
        if shaping_normalize:
            v = profile.vertical_angles
            hemisphere = bool(v[-1] - v[0] <= 90.0 + math.degrees(0.1))
            if hemisphere not in means:
                means[hemisphere] = luminous_flux(profile).value / (
                    (2.0 if hemisphere else 4.0) * math.pi)
            if not means[hemisphere] > 0:
                return "the profile emits no light to normalise by"
            m /= means[hemisphere]
        if not (V.fits_float(m) and m >= 0):
            sizes = " and ".join(n for n in _SIZE[light_type] if n.startswith("inputs:"))
            area = "" if normalize else (f" x the world-space area {factor:g} of {sizes} and "
                                         "its transform: inputs:normalize is off")
            return (f"the multiplier it needs is {m:g} (inputs:intensity {intensity:g} x "
                    f"2^inputs:exposure {exposure:g}{area}); expected a finite number >= 0 "
                    "that a 32-bit float holds")
        return float(m)

    default = multiplier(None)
    times = _times(prim, light_type)
    samples = [(t, multiplier(Usd.TimeCode(t))) for t in times]
    bad = next((m for m in [default, *(m for _, m in samples)] if isinstance(m, str)), None)
    if bad is not None or isinstance(default, str):
        entry.message = str(bad)
        return
    notes = []
    if samples:
        notes.append(f"animated: the multiplier is authored at the {len(samples)} time(s) "
                     "its intensity, exposure, colour, size or transform is")
    ignored: list[str] = []   # (what is not carried over is only a note, whatever it holds)
    scale = _number(ignored, prim, ("inputs:shaping:ies:angleScale", "shaping:ies:angleScale"),
                    0.0)
    if scale:
        notes.append(f"its IES angle scale {scale:g} is not carried over")
    cone = _number(ignored, prim, ("inputs:shaping:cone:angle", "shaping:cone:angle"), 180.0)
    if cone < 180.0:
        notes.append(f"its cone of {cone:g} degrees is not carried over")
    notes += [f"{p} (not carried over)" for p in ignored]
    # the file as the usdlux renderers showed it, in usdies' frame: turned 180 degrees
    turned = renderer_profile(profile, TARGETS["usdlux"])
    name = hashlib.sha256(f"{profile.sha256}|adopt|{__version__}".encode()).hexdigest()[:24]
    path = os.path.join(profiles_dir, f"{name}.ies")
    try:
        if not os.path.isfile(path) or not wrote(outdir, path):
            claim(outdir, path, overwrite=overwrite)
            os.makedirs(profiles_dir, exist_ok=True)
            write_ies(turned, path, version="2002")
    except (OSError, UsdiesError) as exc:
        entry.message = f"cannot write the adopted profile: {exc}"
        return
    spec = Sdf.CreatePrimInLayer(layer, Sdf.Path(where))
    spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=[schema.API_NAME]))
    vt = Sdf.ValueTypeNames
    Sdf.AttributeSpec(spec, schema.FILE, vt.Asset).default = Sdf.AssetPath(
        relative_asset(path, outdir))
    Sdf.AttributeSpec(spec, schema.MODE, vt.Token,
                      variability=Sdf.VariabilityUniform).default = "profile"
    mult = Sdf.AttributeSpec(spec, schema.MULTIPLIER, vt.Float)
    mult.default = default
    for t, m in samples:
        layer.SetTimeSample(mult.path, t, m)
    entry.status, entry.multiplier, entry.message = "adopted", default, "; ".join(notes)


def adopt_stage(stage_path: str, outdir: str, *, overwrite: bool = False) -> AdoptReport:
    """Adopt every UsdLux light with an IES file and no PhotometricLightAPI in `stage_path`
    into `outdir` (``NAME.usda`` sublayering ``[NAME.adopted.usda, the input]``). Never raises
    for bad input: problems are in the report. A file in the way of an output that usdies
    did not write (:mod:`.ledger`) refuses the stage, or with `overwrite` is replaced."""
    from pxr import Sdf, Usd, UsdLux

    from .ledger import NotOurs, check_ours, claim
    from .process import output_names

    schema.ensure_registered()
    outdir = os.path.abspath(outdir)
    report = AdoptReport(stage_path, None)
    try:
        stage = open_stage(stage_path)
        root_out, _photo = output_names(stage_path, outdir)
    except UsdiesError as exc:
        report.error = str(exc)
        return report
    except Exception as exc:
        report.error = f"{stage_path}: cannot open the stage: {exc}"
        return report
    adopted_out = root_out[:-len(".usda")] + ".adopted.usda"
    layers = {os.path.realpath(layer.realPath) for layer in stage.GetUsedLayers()
              if layer.realPath}
    if {os.path.realpath(root_out), os.path.realpath(adopted_out)} & layers:
        report.error = (f"{stage_path}: the run would write over a layer of the input; "
                        "choose another output folder")
        return report
    try:
        for path in (root_out, adopted_out):
            check_ours(outdir, path, overwrite=overwrite)
    except NotOurs as exc:
        report.error = f"{stage_path}: {exc}"
        return report
    try:
        roots = allowed_roots(stage)
    except UsdiesError as exc:   # e.g. a configuration file that does not read
        report.error = str(exc)
        return report
    profiles_dir = os.path.join(outdir, "profiles")
    layer = Sdf.Layer.CreateAnonymous(".usda")
    predicate = Usd.TraverseInstanceProxies(Usd.PrimAllPrimsPredicate)
    roots_with_variants: list[str] = []

    def visit(prim: Any, selections: tuple[Selection, ...]) -> None:
        if prim.HasAPI(UsdLux.LightAPI) and not prim.HasAPI(schema.API_NAME):
            before = len(report.lights)
            try:
                _adopt_light(prim, selections, layer, roots, profiles_dir, outdir, report,
                             overwrite)
            except Exception as exc:   # a bug: it costs this light, not the stage
                del report.lights[before:]
                report.lights.append(AdoptedLight(
                    variant_path(str(prim.GetPath()), selections), None, "error",
                    message=f"internal error: {type(exc).__name__}: {V.reason(exc)} (a bug in "
                    "usdies; the light is left as it was)"))

    it = iter(Usd.PrimRange.Stage(stage, predicate))
    for prim in it:
        # a variant set whose variants set a light's inputs: each variant is adopted inside
        # its own variant (authored on the light, the adoption would beat every variant's)
        if not prim.IsInstance() and not prim.IsInstanceProxy() and \
                light_variant_sets(prim, _adopts):
            roots_with_variants.append(str(prim.GetPath()))
            it.PruneChildren()
            continue
        visit(prim, ())
    for path in roots_with_variants:
        walk_variants(stage, stage.GetPrimAtPath(path), visit,
                      sets=lambda p: light_variant_sets(p, _adopts))
    layer.documentation = (f"PhotometricLightAPI adopted by usdies {__version__} onto the IES "
                           f"lights of {os.path.basename(stage_path)}. Generated: do not edit.")
    root = root_layer(stage.GetRootLayer(), stage_path, adopted_out, outdir)
    try:
        os.makedirs(outdir, exist_ok=True)
        claim(outdir, adopted_out, root_out, overwrite=overwrite)
        for out_path, out_layer in ((adopted_out, layer), (root_out, root)):
            export_if_changed(out_layer, out_path)
    except NotOurs as exc:
        report.error = f"{stage_path}: {exc}"
        return report
    except OSError as exc:
        report.error = f"{root_out}: cannot write the output: {exc.strerror or exc}"
        return report
    report.output = root_out
    return report
