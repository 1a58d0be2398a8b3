"""UsdValidation validators for PhotometricLightAPI.

Declared in the schema folder's plugInfo.json (a ``"Type": "python"`` plugin named after this
module), so any USD application that loads that folder finds them; USD imports this module
when a validator is first asked for, and the import registers the task functions.

Validators (names ``usdies.usd.validators:<Name>``, keyword ``UsdiesValidators``): those of
``usdies.schemas.facts.VALIDATORS``, each with a task function in ``_TASKS`` here.
"""

from __future__ import annotations

from typing import Any

from pxr import UsdLux, UsdValidation

from ..errors import UsdiesError
from . import schema as F
from .assets import parse_profile, read_asset
from .controls import (
    NO_PROFILE_TYPES,
    SHAPING_NEUTRAL,
    control_times,
    inputs_hash,
    read_light,
)

__all__ = ["PLUGIN", "VALIDATOR_NAMES", "validate_stage"]

PLUGIN = F.VALIDATOR_PLUGIN
VALIDATOR_NAMES = tuple(v.name for v in F.VALIDATORS)
_E = UsdValidation.ValidationErrorType


def _error(name: str, prim: Any, message: str, prop: str | None = None,
           kind: Any = _E.Error) -> Any:
    path = prim.GetPath() if prop is None else prim.GetPath().AppendProperty(prop)
    site = UsdValidation.ValidationErrorSite(prim.GetStage(), path)
    return UsdValidation.ValidationError(name, kind, [site], message)


def _photometric(prim: Any) -> bool:
    return bool(prim.HasAPI(F.API_NAME))


def _baked_package(prim: Any) -> bool:
    """A light in a package that carries the baked results only (``usdies package``'s
    default): its profile was left out on purpose, so only the baked results are checked."""
    from .package import is_baked_package

    return is_baked_package(prim.GetStage())


_RUN: dict[str, Any] | None = None
"""While :func:`validate_stage` runs: each prim's controls, read once for all the validators
(the stage does not change during a run). None otherwise (validators called by another
application read afresh every time)."""


def _light(prim: Any) -> Any:
    """read_light(prim), once per prim during a validate_stage run."""
    if _RUN is None:
        return read_light(prim)
    key = str(prim.GetPath())
    if key not in _RUN:
        _RUN[key] = read_light(prim)
    return _RUN[key]


def _over_time(prim: Any) -> list[tuple[str, Any]]:
    """The light's controls where they are checked: at every time one of them is authored at
    when any is animated (a control authored only as time samples has no default-time
    value), else at the default time; as (``" at time T"`` or ``""``, settings)."""
    times = control_times(prim)
    if not times:
        return [("", _light(prim))]
    return [(f" at time {t:g}", read_light(prim, t)) for t in times]


def _profile_resolves(prim: Any, _time: Any = None) -> list[Any]:
    if not _photometric(prim):
        return []
    for when, s in _over_time(prim):
        if s.file is None and _baked_package(prim):
            return []
        if s.file is None:
            return [_error("MissingProfile", prim,
                           f"{prim.GetPath()}: {F.FILE} is not authored{when}", F.FILE)]
        if s.resolved is None:
            return [_error("UnresolvedProfile", prim,
                           f"{prim.GetPath()}: profile {s.file} does not resolve{when}",
                           F.FILE)]
    return []


_FACTS: dict[tuple[str, int, int], tuple[str | None, str | None]] = {}
"""Profile facts by (resolved path, size, mtime in ns) of the file on disk: a stage's lights
share few profiles, so each is read, hashed and parsed once per change, not once per light."""


def _profile_facts(resolved: str) -> tuple[str | None, str | None]:
    """(sha256 of the profile's bytes or None, the reader's error or None)."""
    import hashlib
    import os

    from .assets import split_package

    try:
        st = os.stat(split_package(resolved)[0])
        key = (resolved, st.st_size, st.st_mtime_ns)
    except OSError:
        key = None
    if key is not None and key in _FACTS:
        return _FACTS[key]
    try:
        data = read_asset(resolved)
    except UsdiesError as exc:
        facts: tuple[str | None, str | None] = (None, str(exc))
    else:
        try:
            parse_profile(data, resolved)
            facts = (hashlib.sha256(data).hexdigest(), None)
        except UsdiesError as exc:
            facts = (hashlib.sha256(data).hexdigest(), str(exc))
    if key is not None:
        if len(_FACTS) > 4096:
            _FACTS.clear()
        _FACTS[key] = facts
    return facts


def _profile_readable(prim: Any, _time: Any = None) -> list[Any]:
    if not _photometric(prim):
        return []
    seen: set[str] = set()
    for when, s in _over_time(prim):
        if s.resolved is None or s.resolved in seen:
            continue  # a missing profile is reported by ProfileResolves
        seen.add(s.resolved)
        _sha, problem = _profile_facts(s.resolved)
        if problem is not None:
            return [_error("UnreadableProfile", prim,
                           f"{prim.GetPath()}: profile {s.file}{when}: {problem}", F.FILE)]
    return []


def _mask_has_flux(prim: Any, _time: Any = None) -> list[Any]:
    if not _photometric(prim):
        return []
    for when, s in _over_time(prim):
        if s.mode == "mask" and not (s.desired_flux is not None and s.desired_flux > 0):
            return [_error("MaskWithoutDesiredFlux", prim,
                           f"{prim.GetPath()}: mask mode needs {F.DESIRED_FLUX} > 0 "
                           f"lumens{when}", F.DESIRED_FLUX)]
    return []


def _applied_to_light(prim: Any, _time: Any = None) -> list[Any]:
    if _photometric(prim) and not prim.HasAPI(UsdLux.LightAPI):
        return [_error("NotALight", prim,
                       f"{prim.GetPath()}: {F.API_NAME} is applied to a "
                       f"{prim.GetTypeName() or 'typeless'} prim; it applies only to lights")]
    if _photometric(prim) and str(prim.GetTypeName()) in NO_PROFILE_TYPES:
        return [_error("NoPositionForAProfile", prim,
                       f"{prim.GetPath()}: {F.API_NAME} is applied to a {prim.GetTypeName()}, "
                       "which has no position to emit a measured distribution from")]
    return []


def _baked_current(prim: Any, _time: Any = None) -> list[Any]:
    if not _photometric(prim) or not prim.HasAPI(UsdLux.LightAPI):
        return []
    s = _light(prim)
    attr = prim.GetAttribute(F.BAKED["inputs_hash"])
    stored = attr.Get() if attr and attr.HasAuthoredValue() else None
    missing = [n for n in F.BAKED.values() if n not in (F.BAKED["declared_flux"],
                                                         F.BAKED["target"])
               and not (prim.GetAttribute(n) and prim.GetAttribute(n).HasAuthoredValue())]
    if missing:
        return [_error("BakedResultsMissing", prim,
                       f"{prim.GetPath()}: not processed: {', '.join(missing)} missing "
                       "(run usdies process)")]
    if _baked_package(prim):
        return []
    target_attr = prim.GetAttribute(F.BAKED["target"])
    target = str(target_attr.Get()) if target_attr and target_attr.HasAuthoredValue() else ""
    shas: dict[str, str | None] = {}

    def current(settings: Any) -> str | None:
        """The inputs hash the controls give now (None: the profile cannot be read, which
        ProfileResolves and ProfileReadable report)."""
        if settings.resolved is None:
            return None
        if settings.resolved not in shas:
            shas[settings.resolved] = _profile_facts(settings.resolved)[0]
        sha = shas[settings.resolved]
        return None if sha is None else inputs_hash(sha, settings, target)

    controls = control_times(prim)
    stored_times = list(attr.GetTimeSamples())
    if not stored_times:
        if controls:
            return [_error("BakedResultsNotAnimated", prim,
                           f"{prim.GetPath()}: its controls gained time samples after "
                           f"processing ({len(controls)} times, from {controls[0]:g}): the "
                           "results hold one value (run usdies process again)",
                           F.BAKED["inputs_hash"])]
        now = current(s)
        if now is not None and now != stored:
            return [_error("BakedResultsStale", prim,
                           f"{prim.GetPath()}: baked results are stale: the profile or a "
                           "setting changed since they were computed (run usdies process "
                           "again)", F.BAKED["inputs_hash"])]
        return []
    if not controls:   # processed animated, the controls no longer are: every sample must
        now = current(s)   # agree with the controls' one value
        if now is not None and any(now != attr.Get(t) for t in stored_times):
            return [_error("BakedResultsStale", prim,
                           f"{prim.GetPath()}: baked results are stale: they were computed "
                           "for animated controls that no longer are (run usdies process "
                           "again)", F.BAKED["inputs_hash"])]
        return []
    new = sorted(set(controls) - set(stored_times))
    if new:
        return [_error("BakedResultsNotAnimated", prim,
                       f"{prim.GetPath()}: its controls gained time samples after processing "
                       f"(at {', '.join(f'{t:g}' for t in new[:5])}"
                       f"{', ...' if len(new) > 5 else ''}): run usdies process again",
                       F.BAKED["inputs_hash"])]
    for t in controls:   # every time a control is authored at: a stale sample is an error
        now = current(read_light(prim, t))
        if now is not None and now != attr.Get(t):
            return [_error("BakedResultsStale", prim,
                           f"{prim.GetPath()}: baked results are stale at time {t:g}: the "
                           "profile or a setting changed since they were computed (run "
                           "usdies process again)", F.BAKED["inputs_hash"])]
    return []


def _texture_exists(prim: Any, _time: Any = None) -> list[Any]:
    if not _photometric(prim):
        return []
    attr = prim.GetAttribute(F.BAKED["texture"])
    if not (attr and attr.HasAuthoredValue()):
        return []  # reported by BakedResultsCurrent
    v = attr.Get()
    if not v.resolvedPath:
        return [_error("BakedTextureMissing", prim,
                       f"{prim.GetPath()}: baked texture {v.path} does not resolve",
                       F.BAKED["texture"])]
    return []


def _shaping_not_doubled(prim: Any, _time: Any = None) -> list[Any]:
    if not _photometric(prim):
        return []
    s = _light(prim)
    return [_error("ShapingDoublesUp", prim,
                   f"{prim.GetPath()}: {name} = {value:g} would reshape the light on top of "
                   f"its profile (the profile is the distribution; usdies process neutralises "
                   f"it to {SHAPING_NEUTRAL[name]:g})", name, _E.Warn)
            for name, value in s.shaping]


_TASKS = {
    "ProfileResolves": _profile_resolves,
    "ProfileReadable": _profile_readable,
    "MaskHasDesiredFlux": _mask_has_flux,
    "AppliedToLight": _applied_to_light,
    "BakedResultsCurrent": _baked_current,
    "BakedTextureExists": _texture_exists,
    "ShapingNotDoubled": _shaping_not_doubled,
}


def _register() -> None:
    registry = UsdValidation.ValidationRegistry()
    for name in VALIDATOR_NAMES:  # a validator of the facts without a task fails here
        full = f"{PLUGIN}:{name}"
        if not registry.HasValidator(full):
            registry.RegisterPluginPrimValidator(full, _TASKS[name])


_register()


def validate_stage(stage: Any, *, builtin: bool = True) -> list[Any]:
    """Run the usdies validators (and USD's own, with `builtin`) on a stage; the errors."""
    registry = UsdValidation.ValidationRegistry()
    validators = [registry.GetOrLoadValidatorByName(f"{PLUGIN}:{n}") for n in VALIDATOR_NAMES]
    if builtin:
        names = {f"{PLUGIN}:{n}" for n in VALIDATOR_NAMES}
        validators += [v for v in registry.GetOrLoadAllValidators()
                       if v.GetMetadata().name not in names]
    context = UsdValidation.ValidationContext(validators)
    global _RUN
    _RUN = {}
    try:
        return list(context.Validate(stage))
    finally:
        _RUN = None


