"""The PhotometricLightAPI schema: its facts in Python, registration, applying it, reading back.

``schemas/schema.usda`` is the USD statement of PhotometricLightAPI; this module is the one
Python statement of the same facts (attribute names, fallbacks, allowed tokens, validators),
imported by the processor, the validators, the renderers and ``schemas/generate.py`` (which
writes the validators into plugInfo.json). A test reads the schema's prim definition through
USD and requires it to agree with every fact here. The bake's own defaults (its layouts and
tolerance) are the schema's fallbacks, so they are taken from :mod:`usdies.bake`. Nothing here
imports pxr at module level.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from typing import Any

from ..errors import UsdiesError

__all__ = [
    "API_NAME",
    "BAKED",
    "BAKED_LAYOUTS",
    "BAKE_LAYOUT",
    "BAKE_TOLERANCE",
    "CONTROLS",
    "DEFAULT_LAYOUT",
    "DEFAULT_MODE",
    "DEFAULT_MULTIPLIER",
    "DEFAULT_TILT",
    "DEFAULT_TOLERANCE",
    "DESIRED_FLUX",
    "FILE",
    "LAYOUTS",
    "MODE",
    "MODES",
    "MULTIPLIER",
    "TILT",
    "TYPE_NAME",
    "VALIDATORS",
    "VALIDATOR_KEYWORD",
    "VALIDATOR_PLUGIN",
    "BakedResults",
    "Validator",
    "apply_photometric",
    "baked",
    "ensure_registered",
    "plugin_folder",
    "register",
]

from .. import bake as _bake

API_NAME = "PhotometricLightAPI"
"""The schema's identifier, as used by prim.ApplyAPI / HasAPI and the apiSchemas metadata."""
TYPE_NAME = "UsdiesPhotometricLightAPI"
"""The schema's TfType name."""

# -- the controls a TD authors ---------------------------------------------------------------
FILE = "photometric:file"
"""asset: the IES or EULUMDAT profile. No fallback."""
MODE = "photometric:mode"
"""uniform token: ``profile`` (as measured) or ``mask`` (shape only)."""
DESIRED_FLUX = "photometric:desiredFlux"
"""float, lumens (lm), > 0: mask mode's luminous power. No fallback."""
MULTIPLIER = "photometric:multiplier"
"""float, dimensionless, >= 0: profile mode's scale on the measured candela."""
TILT = "photometric:tilt"
"""float, degrees: selects the file's TILT factor."""
BAKE_LAYOUT = "photometric:bake:layout"
"""uniform token: ``auto``, ``1d`` or ``2d``."""
BAKE_TOLERANCE = "photometric:bake:tolerance"
"""float, fraction of the peak candela, > 0: the bake's largest RMS reconstruction error."""

MODES = ("profile", "mask")
"""Allowed tokens of photometric:mode."""
DEFAULT_MODE = "profile"
"""Fallback of photometric:mode."""
LAYOUTS = _bake.LAYOUTS
"""Allowed tokens of photometric:bake:layout (the layouts the bake takes)."""
DEFAULT_LAYOUT = "auto"
"""Fallback of photometric:bake:layout."""
BAKED_LAYOUTS = ("1d", "2d")
"""Allowed tokens of photometric:baked:layout."""
DEFAULT_MULTIPLIER = 1.0
"""Fallback of photometric:multiplier, dimensionless."""
DEFAULT_TILT = 0.0
"""Fallback of photometric:tilt, degrees."""
DEFAULT_TOLERANCE = _bake.DEFAULT_TOLERANCE
"""Fallback of photometric:bake:tolerance, fraction of the peak candela (the bake's default)."""

CONTROLS = (FILE, MODE, DESIRED_FLUX, MULTIPLIER, TILT, BAKE_LAYOUT, BAKE_TOLERANCE)
"""Every control attribute, in the schema's order."""

# -- what the processor authors --------------------------------------------------------------
BAKED = {
    "texture": "photometric:baked:texture",
    "layout": "photometric:baked:layout",
    "max_intensity": "photometric:baked:maxIntensity",
    "integrated_flux": "photometric:baked:integratedFlux",
    "declared_flux": "photometric:baked:declaredFlux",
    "multiplier": "photometric:baked:multiplier",
    "intensity": "photometric:baked:intensity",
    "texture_error": "photometric:baked:textureError",
    "inputs_hash": "photometric:baked:inputsHash",
    "target": "photometric:baked:target",
}
"""Python name -> attribute name of every baked result, in the schema's order."""


# -- validators ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Validator:
    """One UsdValidation validator of the schema (declared in plugInfo.json)."""

    name: str
    """Short name; the registered name is ``usdies.usd.validators:<name>``."""
    doc: str
    """What it checks (plugInfo.json's ``doc``)."""
    any_prim: bool = False
    """True when it must see prims of every type (no ``schemaTypes`` filter in plugInfo)."""


VALIDATOR_PLUGIN = "usdies.usd.validators"
"""The Python module (and plugin name) that registers the validators' tasks."""
VALIDATOR_KEYWORD = "UsdiesValidators"
"""The keyword every usdies validator carries."""
VALIDATORS = (
    Validator("ProfileResolves", "photometric:file is authored and resolves through Ar."),
    Validator("ProfileReadable",
              "The profile reads as IES or EULUMDAT without structural errors."),
    Validator("MaskHasDesiredFlux", "Mask mode authors a positive photometric:desiredFlux."),
    Validator("AppliedToLight",
              "PhotometricLightAPI is applied to a light (a prim with LightAPI).", True),
    Validator("BakedResultsCurrent",
              "The photometric:baked:* results exist and match the inputs hash."),
    Validator("BakedTextureExists", "photometric:baked:texture resolves to an existing image."),
    Validator("ShapingNotDoubled",
              "No UsdLux cone, focus or IES angle scale reshapes a photometric light on top of "
              "its profile."),
)
"""Every validator, in the order ``usdies validate`` runs them."""

_state: dict[str, Any] = {"registered": False, "checked": False}


def plugin_folder() -> str:
    """The folder holding plugInfo.json and generatedSchema.usda (point PXR_PLUGINPATH_NAME
    at it to use the schema without importing usdies)."""
    return str(resources.files("usdies.schemas"))


def register() -> None:
    """Register the schema plugin with USD (idempotent). Must run before the schema registry
    is first built; importing usdies does it."""
    if _state["registered"]:
        return
    from pxr import Plug

    Plug.Registry().RegisterPlugins(plugin_folder())
    _state["registered"] = True


def ensure_registered() -> None:
    """Register if needed and check that USD knows the schema; raise a clear error if not."""
    register()
    if _state["checked"]:
        return
    from pxr import Usd

    if Usd.SchemaRegistry().FindAppliedAPIPrimDefinition(API_NAME) is None:
        raise UsdiesError(
            f"USD's schema registry was built before usdies registered {API_NAME}, so USD "
            "does not know the schema. Import usdies before opening any stage, or set "
            f"PXR_PLUGINPATH_NAME={plugin_folder()} before USD starts.")
    _state["checked"] = True


def apply_photometric(prim: Any, *, file: str, mode: str = "profile",
                      desired_flux: float | None = None, multiplier: float | None = None,
                      tilt: float | None = None, layout: str | None = None,
                      tolerance: float | None = None) -> None:
    """Apply PhotometricLightAPI to a light prim and author its controls.

    Args:
        prim: a Usd.Prim with UsdLux LightAPI (any UsdLux light).
        file: asset path of the IES or EULUMDAT profile (relative to the edit target's layer).
        mode: ``"profile"`` (as measured, times `multiplier`) or ``"mask"`` (emits
            `desired_flux` lumens).
        desired_flux: lumens, required (> 0) in mask mode.
        multiplier: dimensionless scale on the measured candela (profile mode).
        tilt: luminaire tilt, degrees, for TILT data.
        layout, tolerance: bake settings (``auto``/``1d``/``2d``; fraction of the peak).

    Raises:
        UsdiesError: the prim is not a light, or mask mode lacks a positive desired flux.
    """
    from pxr import Sdf

    ensure_registered()
    if not prim.CanApplyAPI(API_NAME):
        raise UsdiesError(f"{prim.GetPath()}: {API_NAME} applies only to lights (LightAPI); "
                          f"this is a {prim.GetTypeName() or 'typeless'} prim")
    if mode not in MODES:
        raise UsdiesError(f"{prim.GetPath()}: mode must be one of {', '.join(MODES)}, "
                          f"not {mode!r}")
    if mode == "mask" and not (desired_flux is not None and desired_flux > 0):
        raise UsdiesError(f"{prim.GetPath()}: mask mode needs a desired flux > 0 lumens")
    prim.ApplyAPI(API_NAME)
    prim.GetAttribute(FILE).Set(Sdf.AssetPath(file))
    prim.GetAttribute(MODE).Set(mode)
    for name, value in ((DESIRED_FLUX, desired_flux), (MULTIPLIER, multiplier), (TILT, tilt),
                        (BAKE_LAYOUT, layout), (BAKE_TOLERANCE, tolerance)):
        if value is not None:
            prim.GetAttribute(name).Set(value)


@dataclass(frozen=True)
class BakedResults:
    """The photometric:baked:* attributes of a processed light."""

    texture: str | None
    """Resolved path of the baked texture (or the authored path if it does not resolve)."""
    layout: str | None
    """``"1d"`` or ``"2d"``."""
    max_intensity: float | None
    """Candela a texel value of 1 stands for (cd)."""
    integrated_flux: float | None
    """The profile's flux, lumens (lm)."""
    declared_flux: float | None
    """The lamp flux the file declares, lumens (lm); None for absolute photometry."""
    multiplier: float | None
    """Mask: desired / integrated flux; profile: the multiplier (dimensionless)."""
    intensity: float | None
    """maxIntensity x multiplier, candela (cd)."""
    texture_error: float | None
    """Reconstruction error of the texture, fraction of the peak candela."""
    inputs_hash: str | None
    """Hash of the profile bytes and settings the results were computed from."""
    target: str | None
    """The renderer target the UsdLux inputs were authored for (``usdlux``, ``cycles``)."""


def baked(prim: Any, time: float | None = None) -> BakedResults:
    """Read back the baked results of a light at a stage time (None: the default time; an
    animated light's results are time samples), None for what is not authored."""
    from pxr import Usd

    code = Usd.TimeCode.Default() if time is None else Usd.TimeCode(time)
    values: dict[str, Any] = {}
    for key, name in BAKED.items():
        attr = prim.GetAttribute(name)
        v = attr.Get(code) if attr and attr.HasAuthoredValue() else None
        if key == "texture" and v is not None:
            v = v.resolvedPath or v.path
        values[key] = v
    return BakedResults(**values)
