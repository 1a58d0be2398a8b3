"""Adopting existing IES lights: UsdLux lights with an IES file become photometric lights.

Stages from Houdini, Maya or Omniverse carry ``inputs:shaping:ies:file`` on lights without
PhotometricLightAPI. :func:`adopt_stage` applies the API to each of them in an override layer
(the input is never written), in profile mode, so that after ``usdies process`` (target
``usdlux``) the light emits what it emitted before under UsdLux's definition, as the usdlux
renderers read it (see :mod:`usdies.usd.interop`):

* power: the light emitted ``intensity x 2^exposure x Y(color) x factor x cd`` candela
  (on the axis of a disk or rect light), with factor 1/4 for a sphere light and 1 for a disk
  or rect light when ``inputs:normalize`` is on, and when it is off the emitter's projected
  area (pi r^2 for a sphere or disk, w x h for a rect); divided by the profile's mean candela
  when ``inputs:shaping:ies:normalize`` is on (over the sphere, or over the hemisphere for
  files whose vertical angles span at most 90 degrees + 0.1 rad, as hdEmbree does). That
  product is the adopted ``photometric:multiplier``;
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
from .assets import allowed_roots, parse_profile, read_asset, relative_asset, unresolved_hint
from .author import export_if_changed, root_layer
from .interop import TARGETS, luminance, renderer_profile
from .layers import open_stage

__all__ = ["AdoptReport", "AdoptedLight", "adopt_stage"]


@dataclass
class AdoptedLight:
    """One light adopted (or not)."""

    path: str
    """Prim path."""
    file: str
    """inputs:shaping:ies:file as authored."""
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
    for name in ("inputs:shaping:ies:file", "shaping:ies:file"):   # older files: no inputs:
        attr = prim.GetAttribute(name)
        if attr and attr.HasAuthoredValue() and attr.Get() is not None and attr.Get().path:
            return attr
    return None


def _get(prim: Any, names: tuple[str, ...], default: Any) -> Any:
    for name in names:
        attr = prim.GetAttribute(name)
        if attr and attr.HasAuthoredValue():
            return attr.Get()
    return default


def _factor(prim: Any, light_type: str, normalize: bool) -> float | None:
    """Candela per unit of intensity x 2^exposure x Y x file candela (on the axis)."""
    if light_type == "SphereLight":
        r = float(_get(prim, ("inputs:radius", "radius"), 0.5))
        return 0.25 if normalize else math.pi * r * r
    if light_type == "DiskLight":
        r = float(_get(prim, ("inputs:radius", "radius"), 0.5))
        return 1.0 if normalize else math.pi * r * r
    if light_type == "RectLight":
        w = float(_get(prim, ("inputs:width", "width"), 1.0))
        h = float(_get(prim, ("inputs:height", "height"), 1.0))
        return 1.0 if normalize else w * h
    return None


def adopt_stage(stage_path: str, outdir: str) -> AdoptReport:
    """Adopt every UsdLux light with an IES file and no PhotometricLightAPI in `stage_path`
    into `outdir` (``NAME.usda`` sublayering ``[NAME.adopted.usda, the input]``). Never raises
    for bad input: problems are in the report."""
    from pxr import Sdf, Usd, UsdLux

    from .controls import color_space_of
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
        roots = allowed_roots(stage)
    except UsdiesError as exc:   # e.g. a configuration file that does not read
        report.error = str(exc)
        return report
    profiles_dir = os.path.join(outdir, "profiles")
    layer = Sdf.Layer.CreateAnonymous(".usda")
    predicate = Usd.TraverseInstanceProxies(Usd.PrimAllPrimsPredicate)
    target = TARGETS["usdlux"]
    for prim in Usd.PrimRange.Stage(stage, predicate):
        if not prim.HasAPI(UsdLux.LightAPI) or prim.HasAPI(schema.API_NAME):
            continue
        attr = _ies_attr(prim)
        if attr is None:
            continue
        asset = attr.Get()
        entry = AdoptedLight(str(prim.GetPath()), asset.path, "error")
        report.lights.append(entry)
        if prim.IsInstanceProxy():
            entry.status, entry.message = "skipped", ("inside an instance, which cannot be "
                                                      "overridden; adopt the asset itself")
            continue
        light_type = str(prim.GetTypeName())
        normalize = bool(_get(prim, ("inputs:normalize", "normalize"), False))
        factor = _factor(prim, light_type, normalize)
        if factor is None:
            entry.message = f"a {light_type} has no single intensity factor to carry over"
            continue
        if not asset.resolvedPath:
            entry.message = f"the IES file {asset.path} does not resolve" \
                f"{unresolved_hint(asset.path)}"
            continue
        try:
            profile = parse_profile(read_asset(asset.resolvedPath, roots), asset.resolvedPath)
        except UsdiesError as exc:
            entry.message = str(exc)
            continue
        color = tuple(float(c) for c in _get(prim, ("inputs:color", "color"), (1, 1, 1)))
        m = (float(_get(prim, ("inputs:intensity", "intensity"), 1.0))
             * 2.0 ** float(_get(prim, ("inputs:exposure", "exposure"), 0.0))
             * luminance((color[0], color[1], color[2]), color_space_of(prim)) * factor)
        if bool(_get(prim, ("inputs:shaping:ies:normalize", "shaping:ies:normalize"), False)):
            v = profile.vertical_angles
            hemisphere = v[-1] - v[0] <= 90.0 + math.degrees(0.1)
            mean = luminous_flux(profile).value / ((2.0 if hemisphere else 4.0) * math.pi)
            if not mean > 0:
                entry.message = "the profile emits no light to normalise by"
                continue
            m /= mean
        if not (math.isfinite(m) and m >= 0):
            entry.message = f"the multiplier it needs is {m}; expected a finite number >= 0"
            continue
        notes = []
        scale = _get(prim, ("inputs:shaping:ies:angleScale", "shaping:ies:angleScale"), 0.0)
        if scale:
            notes.append(f"its IES angle scale {scale:g} is not carried over")
        cone = _get(prim, ("inputs:shaping:cone:angle", "shaping:cone:angle"), None)
        if cone is not None and float(cone) < 180.0:
            notes.append(f"its cone of {float(cone):g} degrees is not carried over")
        # the file as the usdlux renderers showed it, in usdies' frame: turned 180 degrees
        turned = renderer_profile(profile, target)
        name = hashlib.sha256(f"{profile.sha256}|adopt|{__version__}".encode()).hexdigest()[:24]
        path = os.path.join(profiles_dir, f"{name}.ies")
        try:
            if not os.path.isfile(path):
                os.makedirs(profiles_dir, exist_ok=True)
                write_ies(turned, path, version="2002")
        except (OSError, UsdiesError) as exc:
            entry.message = f"cannot write the adopted profile: {exc}"
            continue
        spec = Sdf.CreatePrimInLayer(layer, prim.GetPath())
        spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=[schema.API_NAME]))
        vt = Sdf.ValueTypeNames
        Sdf.AttributeSpec(spec, schema.FILE, vt.Asset).default = Sdf.AssetPath(
            relative_asset(path, outdir))
        Sdf.AttributeSpec(spec, schema.MODE, vt.Token,
                          variability=Sdf.VariabilityUniform).default = "profile"
        Sdf.AttributeSpec(spec, schema.MULTIPLIER, vt.Float).default = m
        entry.status, entry.multiplier, entry.message = "adopted", m, "; ".join(notes)
    layer.documentation = (f"PhotometricLightAPI adopted by usdies {__version__} onto the IES "
                           f"lights of {os.path.basename(stage_path)}. Generated: do not edit.")
    root = root_layer(stage.GetRootLayer(), stage_path, adopted_out, outdir)
    try:
        os.makedirs(outdir, exist_ok=True)
        export_if_changed(layer, adopted_out)
        export_if_changed(root, root_out)
    except OSError as exc:
        report.error = f"{root_out}: cannot write the output: {exc.strerror or exc}"
        return report
    report.output = root_out
    return report
