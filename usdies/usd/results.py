"""A light's results: what its controls and its baked profile come to, before any authoring.

No Sdf here: :func:`compute_result` turns a light's :class:`~usdies.usd.controls.LightSettings`
and the texture store's bake into a :class:`LightResult`, the numbers the authoring step
writes (the ``photometric:baked:*`` attributes and the UsdLux interop inputs).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

from ..errors import UsdiesError
from ..photometry import lamp_flux, tilt_factor
from ..profile import Severity
from .assets import relative_asset
from .controls import LightError, LightSettings, inputs_hash
from .interop import Target, renderer_intensity
from .schema import BAKED, DESIRED_FLUX, MULTIPLIER
from .store import TextureStore
from .values import fits_float

__all__ = ["LightResult", "Timeline", "compute_result"]


@dataclass(frozen=True)
class LightResult:
    """Everything the processor authors on one light (and shares between lights with equal
    controls)."""

    texture: str
    """photometric:baked:texture: asset path of the texture, relative to the override layer."""
    layout: str
    """photometric:baked:layout: ``1d`` or ``2d``."""
    max_intensity: float
    """photometric:baked:maxIntensity: candela a texel of 1 stands for (cd), TILT applied."""
    integrated_flux: float
    """photometric:baked:integratedFlux: the profile's flux, lumens (lm), TILT applied."""
    declared_flux: float | None
    """photometric:baked:declaredFlux: the file's lamp flux, lumens (lm); None for absolute
    photometry."""
    multiplier: float
    """photometric:baked:multiplier, dimensionless: mask desired / integrated flux, profile
    the light's multiplier."""
    intensity: float
    """photometric:baked:intensity: max_intensity x multiplier, candela (cd)."""
    texture_error: float
    """photometric:baked:textureError: RMS reconstruction error, fraction of the peak."""
    inputs_hash: str
    """photometric:baked:inputsHash: hash of the profile bytes and the settings."""
    profile_sha256: str
    """sha256 of the profile's bytes."""
    store_path: str
    """The texture's path relative to the output folder (for the report)."""
    target: str
    """photometric:baked:target: the renderer target the UsdLux inputs are authored for."""
    ies_file: str
    """inputs:shaping:ies:file: asset path of the renderer-facing profile (written for the
    target), relative to the override layer."""
    usdlux_intensity: float | None
    """inputs:intensity for renderers that read the IES file (None: not authored for this
    light type)."""
    warnings: tuple[str, ...] = ()
    """What the light's results cannot do or what the processor changed (e.g. no
    inputs:intensity for a cylinder light, shaping inputs neutralised)."""

    def baked_attributes(self) -> dict[str, Any]:
        """Attribute name -> value of every photometric:baked:* result (None: not authored)."""
        return {name: getattr(self, key) for key, name in BAKED.items()}


@dataclass(frozen=True)
class Timeline:
    """A light's results over time: what it gets at the default time and, where its controls
    are animated, at each time they are authored at (shared by lights with equal controls)."""

    default: LightResult
    """The results at the default time (those of the first sample when the controls are
    authored only as time samples)."""
    samples: tuple[tuple[float, LightResult], ...] = ()
    """(stage time, results) at every time a control is authored at; empty when nothing is
    animated."""
    animated: tuple[str, ...] = ()
    """The controls that are time-sampled."""

    def results(self) -> tuple[LightResult, ...]:
        """Every distinct result the light has."""
        return tuple(dict.fromkeys([self.default, *(r for _t, r in self.samples)]))


_CLAIMS: dict[str, tuple[str, ...]] = {}
"""What each profile (by sha256) claims that its data contradict, as report lines."""


def claims_of(sha: str, profile: Any, flux: float) -> tuple[str, ...]:
    """The profile's contradicted claims (:func:`usdies.claims.check_claims`) as warning
    lines, once per profile content."""
    if sha not in _CLAIMS:
        from ..claims import check_claims

        if len(_CLAIMS) > 4096:
            _CLAIMS.clear()
        _CLAIMS[sha] = tuple(f"the file's claims contradict its data: {d.code}: {d.message}"
                             for d in check_claims(profile, flux))
    return _CLAIMS[sha]


def compute_result(s: LightSettings, sha: str, store: TextureStore, outdir: str,
                   override_layer: str, target: Target, *, strict: bool = False
                   ) -> LightResult:
    """The results for a light's controls, once the store has baked its profile.

    Args:
        s: the light's controls.
        sha: sha256 of the profile's bytes (the store's key).
        store: the texture store that baked it.
        outdir: the output folder.
        override_layer: path of the override layer the results are authored in (asset paths
            are relative to it).
        target: the renderers the UsdLux inputs are authored for.
        strict: a claim of the file that its data contradict (:mod:`usdies.claims`) fails
            the light instead of being a warning.

    Raises:
        LightError: the bake failed, mask mode on a profile that emits no light, or (strict)
            a contradicted claim.
    """
    try:
        result, profile = store.result(sha, s.layout, s.tolerance)
    except UsdiesError as exc:
        raise LightError(str(exc), s.file) from None
    claims = claims_of(sha, profile, result.flux)
    if strict and claims:
        raise LightError(f"{claims[0]} (--strict)", s.file)
    f = tilt_factor(profile, s.tilt)
    max_int = result.max_intensity * f
    flux = result.flux * f
    if s.mode == "mask":
        if flux <= 0:
            raise LightError("the profile emits no light; a mask cannot scale it", s.file)
        mult = float(s.desired_flux) / flux  # type: ignore[arg-type]
    else:
        mult = s.multiplier
    source = (f"{DESIRED_FLUX} {s.desired_flux:g} lm over {flux:g} lm" if s.mode == "mask"
              else f"{MULTIPLIER} {mult:g}")
    if not fits_float(max_int, flux, mult, max_int * mult):
        raise LightError(f"the results overflow a 32-bit float ({source} x {max_int:g} cd); "
                         "nothing non-finite is authored", s.file)
    folder = os.path.dirname(override_layer)
    try:
        rfile = store.renderer_file(sha, profile, s.tilt, target)
    except (OSError, UsdiesError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise LightError(f"cannot write the renderer-facing profile: {reason}",
                         s.file) from None
    usdlux = renderer_intensity(target, s.prim_type, mode=s.mode, multiplier=mult,
                                desired_flux=s.desired_flux, flux=rfile.flux,
                                projected=rfile.projected, exposure=s.exposure,
                                color=s.emitted_color(), space=s.color_space)
    declared = lamp_flux(profile)
    if not fits_float(usdlux):
        raise LightError(f"the results overflow a 32-bit float (inputs:intensity {usdlux:g} "
                         f"for {source} at inputs:exposure {s.exposure:g}); nothing "
                         "non-finite is authored", s.file)
    if not fits_float(declared):
        raise LightError(f"the profile's declared lamp flux {declared:g} lm overflows a "
                         "32-bit float; nothing non-finite is authored", s.file)
    warnings = [f"profile {s.file}: {d}" for d in profile.diagnostics   # (a TILT file's
                if d.severity is not Severity.INFO]                        # included)
    warnings += claims
    if result.unreachable:   # a tolerance no texture meets: clamped to the best one, said once
        warnings.append(f"{result.unreachable} (photometric:bake:tolerance)")
    if usdlux is None:
        why = (f"a {s.prim_type or 'typeless'} light has no single intensity factor for "
               f"target {target.name}" if s.prim_type not in target.emission else
               "its colour is black, or the profile puts no light in front of a one-sided "
               "light that mask mode could scale")
        warnings.append(f"inputs:intensity is not authored: {why}; renderers that read "
                        "the IES file will not show the photometric power")
    if s.shaping:
        names = ", ".join(f"{n} = {v:g}" for n, v in s.shaping)
        warnings.append(f"shaping inputs would double up with the profile ({names}); the "
                        "override layer neutralises them")
    return LightResult(
        texture="./" + os.path.relpath(result.path, folder).replace(os.sep, "/"),
        layout=result.layout, max_intensity=max_int, integrated_flux=flux,
        declared_flux=declared, multiplier=mult, intensity=max_int * mult,
        texture_error=result.error, inputs_hash=inputs_hash(sha, s, target.name),
        target=target.name, profile_sha256=sha,
        store_path=os.path.relpath(result.path, outdir),
        ies_file=relative_asset(rfile.path, folder), usdlux_intensity=usdlux,
        warnings=tuple(warnings))
