"""A photometric light's controls: reading them from a prim, checking them, hashing them.

This is the first room of the processor (controls -> assets -> texture store -> results ->
authoring -> batch): what a TD authored on a light, read once into a :class:`LightSettings`.
Lights with equal settings get equal results, so the settings are also the key results are
computed once under.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any, NamedTuple

from .._version import __version__
from ..errors import UsdiesError
from . import schema as F
from . import values as V
from .assets import unresolved_hint

__all__ = ["CONTROL_ATTRIBUTES", "NO_PROFILE_TYPES", "SHAPING_NEUTRAL",
           "LightError", "LightSettings", "check_controls", "color_space_of", "control_times",
           "inputs_hash", "read_light", "read_timeline", "stage_is_animated",
           "unreadable_light"]

CONTROL_ATTRIBUTES = (F.FILE, F.MODE, F.DESIRED_FLUX, F.MULTIPLIER, F.TILT, "inputs:exposure",
                      "inputs:color", "inputs:enableColorTemperature", "inputs:colorTemperature")
"""The attributes a light's results depend on that a DCC may animate: each is read at every
time it is authored at (the bake settings are read at the default time)."""

NO_PROFILE_TYPES = ("DistantLight", "DomeLight", "DomeLight_1", "PortalLight")
"""Light types a photometric profile means nothing on: they have no position to measure
candela from (a distant light is a direction, a dome an environment)."""

SHAPING_NEUTRAL = {
    "inputs:shaping:cone:angle": 180.0,
    "inputs:shaping:cone:softness": 0.0,
    "inputs:shaping:focus": 0.0,
    "inputs:shaping:ies:angleScale": 0.0,
}
"""UsdLux shaping inputs that would double up with the profile, and the value that makes each
one shape nothing (a 180 degree cone restricts no direction; UsdLux's own fallback of 90 would
cut a sphere light's upward light)."""


class LightSettings(NamedTuple):
    """A photometric light's controls, as the processor reads them (composed values; the
    schema's fallbacks where nothing is authored). A NamedTuple: cheap to build and hash for
    every light of a big stage."""

    prim_type: str
    """The prim's type name (``SphereLight``...), empty for a typeless prim."""
    is_light: bool
    """True when the prim has UsdLux LightAPI."""
    file: str | None
    """photometric:file as authored (asset path), or None when not authored."""
    resolved: str | None
    """photometric:file resolved through Ar, or None when it does not resolve."""
    mode: str
    """photometric:mode: ``profile`` or ``mask`` (anything else is an error)."""
    desired_flux: float | None
    """photometric:desiredFlux, lumens (lm), or None when not authored."""
    multiplier: float
    """photometric:multiplier, dimensionless."""
    tilt: float
    """photometric:tilt, degrees."""
    layout: str
    """photometric:bake:layout: ``auto``, ``1d`` or ``2d``."""
    tolerance: float
    """photometric:bake:tolerance, fraction of the peak candela."""
    color: tuple[float, float, float]
    """inputs:color, linear RGB in `color_space`."""
    exposure: float
    """inputs:exposure, stops."""
    color_space: str
    """The colour space inputs:color is in (UsdLux's default, lin_rec709_scene)."""
    shaping: tuple[tuple[str, float], ...] = ()
    """UsdLux shaping inputs authored with a value that would reshape the light on top of the
    profile (cone angle below 180 degrees, softness, focus, IES angle scale), as (name,
    value): the profile is the distribution, so the processor neutralises them."""
    color_temperature: float | None = None
    """inputs:colorTemperature, kelvin, when inputs:enableColorTemperature is on, else None."""
    problems: tuple[str, ...] = ()
    """Controls authored with a wrong type or out of range (prim-level messages naming the
    attribute, what was found and what is expected): the light is not processed."""

    def emitted_color(self) -> tuple[float, float, float]:
        """inputs:color times the blackbody colour of the colour temperature (UsdLux's own,
        normalised to luminance 1), linear RGB: what the light's luminance is made of."""
        from .interop import emitted_color

        return emitted_color(self.color, self.color_temperature)


class LightError(UsdiesError):
    """A light's controls or its profile cannot be processed.

    The same error serves every light that shares the settings, so it does not name a prim;
    :meth:`for_light` gives the message for one of them.
    """

    def __init__(self, reason: str, file: str | None = None, *, names_file: bool = True) -> None:
        self.reason = reason
        """What is wrong and what was expected."""
        self.file = file
        """The profile as authored (asset path), or None."""
        self.names_file = names_file
        """Whether the message names the profile (not for problems of the prim itself)."""
        super().__init__(self.for_light(None))

    def for_light(self, path: str | None) -> str:
        """The message for the light at prim `path` (None: no prim)."""
        where = path or "light"
        if self.names_file:
            where += f" (profile {self.file or 'not authored'})"
        return f"{where}: {self.reason}"


def stage_is_animated(stage: Any) -> bool:
    """True when any layer the stage uses holds a time sample or authors value clips:
    otherwise no control can be animated, and no light need be asked for its samples.

    (The clip layers themselves are no guide: USD lists them among the used layers only once
    a clip value has been read, and with a manifest it opens none before; a stage whose
    multiplier came from clips was baked constant.)"""
    from .layers import authors_clips

    layers = stage.GetUsedLayers(includeClipLayers=True)
    return any(layer.ListAllTimeSamples() for layer in layers) or \
        any(authors_clips(layer) for layer in layers)


def control_times(prim: Any) -> tuple[float, ...]:
    """The stage times (layer offsets, scales and value clips applied, as USD composes them)
    at which any of the light's :data:`CONTROL_ATTRIBUTES` is authored; empty when none is
    animated."""
    times: set[float] = set()
    for name in CONTROL_ATTRIBUTES:
        attr = prim.GetAttribute(name)
        if attr:
            times.update(attr.GetTimeSamples())
    return tuple(sorted(times))


def read_light(prim: Any, time: float | None = None, *, timed: bool = True) -> LightSettings:
    """Read a photometric light's controls: composed values at `time` (a stage time code; None:
    the default time), the schema's fallbacks where nothing is authored. The bake settings
    (layout, tolerance) are read at the default time: one bake serves every frame. `timed`
    False says the stage has no time samples at all (no value clips either), which saves
    asking each control for them."""
    return settings_of(prim, light_values(prim, time, timed=timed))


def light_values(prim: Any, time: float | None = None, *, timed: bool = True
                 ) -> dict[str, Any]:
    """The prim's authored attributes' values at the default time (name -> value; None where
    only time samples are authored), the controls at `time` (see :func:`read_light`)."""
    from pxr import Usd

    attrs = prim.GetAuthoredAttributes()
    names = list(map(Usd.Attribute.GetName, attrs))   # (map: no Python line per attribute)
    file_attr = attrs.pop(names.index(F.FILE)) if F.FILE in names else None
    if file_attr is not None:
        names.remove(F.FILE)
    try:
        values = dict(zip(names, map(Usd.Attribute.Get, attrs), strict=True))
    except Exception:   # one value USD cannot read: each one alone, that one marked
        values = {name: V.get(a) for name, a in zip(names, attrs, strict=True)}
    code = Usd.TimeCode.Default() if time is None else Usd.TimeCode(time)
    if file_attr is not None:
        values[F.FILE] = _file_value(file_attr, code, timed)
    if timed:
        for name in CONTROL_ATTRIBUTES:  # also where only a value clip has them
            if name == F.FILE and file_attr is not None:
                continue                 # (read above, at `time`)
            attr = prim.GetAttribute(name)
            if attr and (name in values or attr.GetNumTimeSamples()):
                values[name] = _file_value(attr, code, timed) if name == F.FILE else \
                    V.get(attr, code)
    return values


def _file_value(attr: Any, code: Any, timed: bool) -> Any:
    """photometric:file's value, without opening a package: USD resolves an asset path when
    it is read, and resolving a path into a package (``lib.usdz[spot.ies]``) opens the
    package, before usdies could check it against the allowed roots. So the strongest
    default opinion is read as authored and a package path is only anchored to the layer
    that authors it (the texture store checks it, then reads it). Time samples and value
    clips are read (and resolved) by USD."""
    from pxr import Sdf

    if timed and (attr.GetNumTimeSamples() or attr.ValueMightBeTimeVarying()):
        return V.get(attr, code)
    for spec in attr.GetPropertyStack(code):
        if spec.HasDefaultValue():
            raw = spec.default
            if isinstance(raw, Sdf.AssetPath) and "[" in raw.path \
                    and not raw.path.startswith("`"):
                return Sdf.AssetPath(raw.path, spec.layer.ComputeAbsolutePath(raw.path))
            break
    return V.get(attr, code)


def settings_of(prim: Any, values: dict[str, Any]) -> LightSettings:
    """The light's settings from :func:`light_values`."""
    return _settings(prim, values, _color_space(prim, values))


def read_timeline(prim: Any, memo: dict[Any, LightSettings] | None = None
                  ) -> tuple[LightSettings, tuple[tuple[float, LightSettings], ...],
                             tuple[str, ...]]:
    """A light's controls at the default time, at every time one of them is authored at, and
    the names of the animated ones. Only the animated controls are read again at each time
    (one Get each); lights whose animated values repeat share settings objects through
    `memo` (a dict the caller keeps across lights)."""
    from pxr import Usd

    attrs = [(name, prim.GetAttribute(name)) for name in CONTROL_ATTRIBUTES]
    animated = [(name, a) for name, a in attrs if a and a.GetNumTimeSamples()]
    if not animated:
        return read_light(prim, timed=False), (), ()
    values = {a.GetName(): V.get(a) for a in prim.GetAuthoredAttributes()}
    for name, a in animated:    # at the default time, as read_light reads it
        values[name] = V.get(a)
    space = _color_space(prim, values)
    default = _settings(prim, values, space)
    times = sorted({t for _n, a in animated for t in a.GetTimeSamples()})
    memo = {} if memo is None else memo
    samples = []
    for t in times:
        code = Usd.TimeCode(t)
        now = tuple(V.get(a, code) for _n, a in animated)
        key = (default, space, tuple(n for n, _a in animated), now)
        s = memo.get(key)
        if s is None:
            timed_values = dict(values)
            timed_values.update((n, v) for (n, _a), v in zip(animated, now, strict=True))
            s = memo[key] = _settings(prim, timed_values, space)
        samples.append((t, s))
    return default, tuple(samples), tuple(n for n, _a in animated)


def _color_space(prim: Any, values: dict[str, Any]) -> str:
    """The colour space the light's colour is in (UsdLux's default where it cannot matter)."""
    if V.color([], "inputs:color", values.get("inputs:color")) != (1.0, 1.0, 1.0) \
            or values.get("inputs:enableColorTemperature") is True \
            or prim.GetAttribute("inputs:color").GetNumTimeSamples():
        # (white has luminance 1 in every scene-linear space)
        return color_space_of(prim)
    return "lin_rec709_scene"


def color_space_of(prim: Any) -> str:
    """The colour space of a light's inputs:color: the attribute's own colorSpace metadata
    (USD 24.x), else the prim's or an ancestor's ColorSpaceAPI (USD 25+; USD 26 asks for a
    cache), else UsdLux's default, lin_rec709_scene."""
    from pxr import Usd

    attr = prim.GetAttribute("inputs:color")
    if attr and attr.HasColorSpace():
        return str(attr.GetColorSpace())
    api = getattr(Usd, "ColorSpaceAPI", None)
    if api is None:
        return "lin_rec709_scene"
    target = attr if attr else prim
    try:
        name = api.ComputeColorSpaceName(target, Usd.ColorSpaceHashCache())
    except (TypeError, AttributeError):   # USD 25: no cache argument
        name = api.ComputeColorSpaceName(prim)
    return str(name) or "lin_rec709_scene"


def _settings(prim: Any, values: dict[str, Any], space: str) -> LightSettings:
    """Settings from attribute values (name -> value; missing: the schema's fallback). A value
    of the wrong type or out of range becomes a problem of the settings (check_controls
    raises it for the light), never an exception that would lose the stage's other lights."""
    from pxr import UsdLux

    from .interop import COLOUR_SPACES, usdlux_fallback

    prim_type = str(prim.GetTypeName())

    def fallback(name: str) -> float:
        return float(usdlux_fallback(prim_type, name))  # type: ignore[arg-type]

    problems: list[str] = []
    asset = V.asset(problems, F.FILE, values.get(F.FILE))
    file = asset.path if asset is not None and asset.path else None
    resolved = asset.resolvedPath if asset is not None and asset.resolvedPath else None
    color = V.color(problems, "inputs:color", values.get("inputs:color"))
    enable = V.flag(problems, "inputs:enableColorTemperature",
                    values.get("inputs:enableColorTemperature"), False)
    if space not in COLOUR_SPACES and (color != (1.0, 1.0, 1.0) or enable):
        problems.append(f"inputs:color is in colour space {space!r}, which usdies cannot "
                        f"weigh; expected one of {', '.join(COLOUR_SPACES)}")
    desired_raw = values.get(F.DESIRED_FLUX)
    desired = None if desired_raw is None else V.number(problems, F.DESIRED_FLUX, desired_raw,
                                                        0.0, minimum=0.0, unit=" of lumens")
    mode = V.token(problems, F.MODE, values.get(F.MODE), F.DEFAULT_MODE)
    layout = V.token(problems, F.BAKE_LAYOUT, values.get(F.BAKE_LAYOUT), F.DEFAULT_LAYOUT)
    shaping = []
    for name, neutral in SHAPING_NEUTRAL.items():
        # neutralised whatever they hold: only a number that shapes is worth a warning
        v = values.get(name)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and float(v) != neutral \
                and not (name.endswith("cone:angle") and float(v) >= 180.0):
            shaping.append((name, float(v)))
    return LightSettings(
        prim_type=str(prim.GetTypeName()), is_light=bool(prim.HasAPI(UsdLux.LightAPI)),
        file=file, resolved=resolved, mode=mode, desired_flux=desired,
        multiplier=V.number(problems, F.MULTIPLIER, values.get(F.MULTIPLIER),
                            F.DEFAULT_MULTIPLIER, minimum=0.0),
        tilt=V.number(problems, F.TILT, values.get(F.TILT), F.DEFAULT_TILT,
                      unit=" of degrees"),
        layout=layout,
        tolerance=V.number(problems, F.BAKE_TOLERANCE, values.get(F.BAKE_TOLERANCE),
                           F.DEFAULT_TOLERANCE, above=0.0),
        color=color,
        exposure=V.number(problems, "inputs:exposure", values.get("inputs:exposure"),
                          fallback("inputs:exposure"),
                          minimum=-V.EXPOSURE_LIMIT, maximum=V.EXPOSURE_LIMIT,
                          unit=" of stops"),
        color_space=space, shaping=tuple(shaping),
        color_temperature=V.number(problems, "inputs:colorTemperature",
                                   values.get("inputs:colorTemperature"),
                                   fallback("inputs:colorTemperature"), above=0.0,
                                   maximum=1e6, unit=" of kelvin")
        if enable else None,
        problems=tuple(problems))


def unreadable_light(prim: Any, reason: str) -> LightSettings:
    """The settings of a light whose controls could not be read at all (`reason`: what
    happened): check_controls fails it, and it alone."""
    from pxr import UsdLux

    return LightSettings(
        prim_type=str(prim.GetTypeName()), is_light=bool(prim.HasAPI(UsdLux.LightAPI)),
        file=None, resolved=None, mode=F.DEFAULT_MODE, desired_flux=None,
        multiplier=F.DEFAULT_MULTIPLIER, tilt=F.DEFAULT_TILT, layout=F.DEFAULT_LAYOUT,
        tolerance=F.DEFAULT_TOLERANCE, color=(1.0, 1.0, 1.0), exposure=0.0,
        color_space="lin_rec709_scene", problems=(reason,))


def check_controls(s: LightSettings) -> None:
    """Raise :class:`LightError` for controls that cannot be processed."""
    if s.problems:
        raise LightError("; ".join(s.problems), s.file)
    if not s.is_light:
        raise LightError(f"{F.API_NAME} is applied to a {s.prim_type or 'typeless'} prim; it "
                         "applies only to lights (LightAPI)", s.file, names_file=False)
    if s.prim_type in NO_PROFILE_TYPES:
        raise LightError(f"{F.API_NAME} is applied to a {s.prim_type}, which has no position to "
                         "emit a measured distribution from; apply it to a sphere, disk, rect "
                         "or cylinder light", s.file, names_file=False)
    if s.file is None:
        raise LightError(f"{F.FILE} is not authored", names_file=False)
    if s.resolved is None:
        raise LightError("the profile does not resolve (no such asset)"
                         f"{unresolved_hint(s.file)}", s.file)
    if s.mode not in F.MODES:
        raise LightError(f"{F.MODE} must be one of {', '.join(F.MODES)}, not {s.mode!r}",
                         s.file)
    if s.mode == "mask" and not (s.desired_flux is not None and s.desired_flux > 0):
        raise LightError(f"mask mode needs {F.DESIRED_FLUX} > 0 lumens", s.file)
    if s.layout not in F.LAYOUTS:
        raise LightError(f"{F.BAKE_LAYOUT} must be one of {', '.join(F.LAYOUTS)}, not "
                         f"{s.layout!r}", s.file)


def inputs_hash(profile_sha256: str, s: LightSettings, target: str) -> str:
    """Hash of the profile's bytes, every setting that shapes a light's results, the renderer
    target and the usdies version: results whose stored hash differs are stale."""
    key = {"profile": profile_sha256, "target": target, "mode": s.mode,
           "desiredFlux": s.desired_flux, "multiplier": s.multiplier, "tilt": s.tilt,
           "layout": s.layout, "tolerance": s.tolerance, "color": list(s.color),
           "exposure": s.exposure, "colorSpace": s.color_space, "type": s.prim_type,
           "colorTemperature": s.color_temperature, "usdies": __version__}
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()
