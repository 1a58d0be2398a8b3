"""UsdValidation validators for PhotometricLightAPI.

Declared in the schema folder's plugInfo.json (a ``"Type": "python"`` plugin named after this
module), so any USD application that loads that folder finds them; USD imports this module
when a validator is first asked for, and the import registers the task functions.

Validators (names ``usdies.usd.validators:<Name>``, keyword ``UsdiesValidators``): those of
:data:`usdies.usd.schema.VALIDATORS`. Their task functions (``_TASKS``) share one check per
prim (:func:`_check`): the light's controls and each profile are read once for all of them.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from pxr import UsdLux, UsdValidation

from ..errors import UsdiesError
from . import schema as F
from .assets import parse_profile, read_asset, unresolved_hint
from .controls import (
    NO_PROFILE_TYPES,
    SHAPING_NEUTRAL,
    control_times,
    inputs_hash,
    light_values,
    read_light,
    settings_of,
    stage_is_animated,
)

__all__ = ["PLUGIN", "VALIDATOR_NAMES", "validate_stage"]

PLUGIN = F.VALIDATOR_PLUGIN
VALIDATOR_NAMES = tuple(v.name for v in F.VALIDATORS)
_E = UsdValidation.ValidationErrorType


class _Run:
    """While :func:`validate_stage` runs: what every validator shares, read once (the stage
    does not change during a run): each prim's findings, the profiles' facts by resolved
    path, whether the stage has any time sample and whether it is a baked package."""

    def __init__(self, stage: Any) -> None:
        self.timed = stage_is_animated(stage)
        self.baked_package = _baked_package_stage(stage)
        self.found: dict[Any, dict[str, list[Any]]] = {}
        self.judged: dict[Any, list[_Found]] = {}
        self.profiles: dict[str, tuple[str | None, str | None]] = {}


_RUN: _Run | None = None
"""The run of :func:`validate_stage` under way, or None (validators called by another
application read afresh every time)."""


def _baked_package_stage(stage: Any) -> bool:
    """A stage of a package that carries the baked results only (``usdies package``'s
    default): its profiles were left out on purpose, so only the baked results are checked."""
    from .package import is_baked_package

    return is_baked_package(stage)


_BAKED_NAMES = frozenset(F.BAKED.values())
_REQUIRED = tuple(n for k, n in F.BAKED.items() if k not in ("declared_flux", "target"))
"""The baked results every processed light has (a relative profile has no declared flux; a
stage processed before targets existed has no target)."""


class _Light:
    """One photometric light as every validator sees it: its controls at the default time and
    at every time one of them is authored at, and its authored baked results."""

    def __init__(self, prim: Any, timed: bool) -> None:
        values = light_values(prim, timed=timed)
        self.settings = settings_of(prim, values)
        self.times = control_times(prim) if timed else ()
        self.over_time: list[tuple[str, Any]] = (
            [(f" at time {t:g}", read_light(prim, t)) for t in self.times] if self.times
            else [("", self.settings)])
        """(``" at time T"`` or ``""``, settings) where the controls are checked: at every
        time one is authored at when any is animated (a control authored only as time
        samples has no default-time value), else at the default time."""
        h = F.BAKED["inputs_hash"]
        if timed:   # a result may be authored as time samples only
            self.authored = {n for n in _BAKED_NAMES
                             if (a := prim.GetAttribute(n)) and a.HasAuthoredValue()}
            attr = prim.GetAttribute(h)
            self.stored_samples = {t: attr.Get(t) for t in attr.GetTimeSamples()} \
                if attr else {}
        else:       # no time sample anywhere: an authored value is a default (or a block)
            self.authored = set(_BAKED_NAMES & values.keys())
            if None in values.values():
                self.authored -= {n for n, v in values.items() if v is None}
            self.stored_samples = {}
        self.stored_hash = values.get(h)
        target = values.get(F.BAKED["target"])
        self.target = "" if target is None else str(target)
        self.texture = values.get(F.BAKED["texture"])


def _findings(prim: Any) -> dict[str, list[Any]]:
    """Every usdies validator's errors for the prim (validator name -> errors), found
    together: once per prim during a validate_stage run."""
    run = _RUN
    if run is None:
        return _check(prim, _Run(prim.GetStage()))
    key = prim.GetPath()
    found = run.found.get(key)
    if found is None:
        found = run.found[key] = _check(prim, run)
    return found


class _Found(NamedTuple):
    """A finding before it names its prim."""

    validator: str
    name: str
    text: str
    """The message after the prim's path."""
    prop: str | None = None
    kind: Any = _E.Error


_NOTHING: dict[str, list[Any]] = {}


def _check(prim: Any, run: _Run) -> dict[str, list[Any]]:
    """The findings of every validator for one prim. Lights that share their controls (or
    their controls and results) share the findings' texts: each distinct set is judged once
    per run, each light only read."""
    if not prim.HasAPI(F.API_NAME):
        return _NOTHING
    if not prim.HasAPI(UsdLux.LightAPI) or str(prim.GetTypeName()) in NO_PROFILE_TYPES:
        found = _applied_to_light(prim)
    else:
        light = _Light(prim, run.timed)
        controls = (light.times, tuple(s for _w, s in light.over_time))
        judged = run.judged.get(controls)
        if judged is None:
            judged = run.judged[controls] = _controls_findings(light, run)
        if light.times:   # animated results: judged per light
            more = _results_findings(light, run)
        else:
            results = (controls, light.stored_hash, light.target, frozenset(light.authored),
                       light.texture)
            cached = run.judged.get(results)
            more = run.judged[results] = _results_findings(light, run) if cached is None \
                else cached
        found = judged + more
    if not found:
        return _NOTHING
    path = prim.GetPath()
    stage = prim.GetStage()
    errors: dict[str, list[Any]] = {}
    for f in found:
        where = path if f.prop is None else path.AppendProperty(f.prop)
        errors.setdefault(f.validator, []).append(UsdValidation.ValidationError(
            f.name, f.kind, [UsdValidation.ValidationErrorSite(stage, where)],
            f"{path}: {f.text}"))
    return errors


def _controls_findings(light: _Light, run: _Run) -> list[_Found]:
    return [*_profile_resolves(light, run.baked_package), *_profile_readable(light),
            *_mask_has_flux(light), *_shaping_not_doubled(light)]


def _results_findings(light: _Light, run: _Run) -> list[_Found]:
    return [*_baked_current(light, run.baked_package), *_texture_exists(light)]


def _profile_resolves(light: _Light, baked_package: bool) -> list[_Found]:
    for when, s in light.over_time:
        if s.file is None and baked_package:
            return []
        if s.file is None:
            return [_Found("ProfileResolves", "MissingProfile",
                           f"{F.FILE} is not authored{when}", F.FILE)]
        if s.resolved is None:
            return [_Found("ProfileResolves", "UnresolvedProfile",
                           f"profile {s.file} does not resolve{when}"
                           f"{unresolved_hint(s.file)}", F.FILE)]
    return []


_FACTS: dict[tuple[str, int, int], tuple[str | None, str | None]] = {}
"""Profile facts by (resolved path, size, mtime in ns) of the file on disk: a stage's lights
share few profiles, so each is read, hashed and parsed once per change, not once per light."""


def _profile_facts(resolved: str) -> tuple[str | None, str | None]:
    """(the profile's key or None, the reader's error or None): the key the store gives the
    results (:func:`~.assets.profile_sha256`: its bytes' sha256, and its TILT=<file>
    companion's); once per resolved path during a validate_stage run."""
    if _RUN is not None and resolved in _RUN.profiles:
        return _RUN.profiles[resolved]
    facts = _read_profile_facts(resolved)
    if _RUN is not None:
        _RUN.profiles[resolved] = facts
    return facts


def _read_profile_facts(resolved: str) -> tuple[str | None, str | None]:
    import os

    from .assets import profile_sha256, split_package, tilt_file_name

    try:
        st = os.stat(split_package(resolved)[0])
        key = (resolved, st.st_size, st.st_mtime_ns)
    except OSError:
        key = None
    if key is not None and key in _FACTS:
        return _FACTS[key]
    try:
        data = read_asset(resolved)
        sha = profile_sha256(data, resolved)
    except UsdiesError as exc:
        facts: tuple[str | None, str | None] = (None, str(exc))
        data = b""
    else:
        try:
            parse_profile(data, resolved)
            facts = (sha, None)
        except UsdiesError as exc:
            facts = (sha, str(exc))
    # kept by the profile's own stat, which an edit of its TILT file alone does not change:
    # a profile naming one is read again each run
    if key is not None and tilt_file_name(data, resolved) is None:
        if len(_FACTS) > 4096:
            _FACTS.clear()
        _FACTS[key] = facts
    return facts


def _profile_readable(light: _Light) -> list[_Found]:
    seen: set[str] = set()
    for when, s in light.over_time:
        if s.resolved is None or s.resolved in seen:
            continue  # a missing profile is reported by ProfileResolves
        seen.add(s.resolved)
        _sha, problem = _profile_facts(s.resolved)
        if problem is not None:
            return [_Found("ProfileReadable", "UnreadableProfile",
                           f"profile {s.file}{when}: {problem}", F.FILE)]
    return []


def _mask_has_flux(light: _Light) -> list[_Found]:
    for when, s in light.over_time:
        if s.mode == "mask" and not (s.desired_flux is not None and s.desired_flux > 0):
            return [_Found("MaskHasDesiredFlux", "MaskWithoutDesiredFlux",
                           f"mask mode needs {F.DESIRED_FLUX} > 0 lumens{when}",
                           F.DESIRED_FLUX)]
    return []


def _applied_to_light(prim: Any) -> list[_Found]:
    if not prim.HasAPI(UsdLux.LightAPI):
        return [_Found("AppliedToLight", "NotALight",
                       f"{F.API_NAME} is applied to a {prim.GetTypeName() or 'typeless'} "
                       "prim; it applies only to lights")]
    return [_Found("AppliedToLight", "NoPositionForAProfile",
                   f"{F.API_NAME} is applied to a {prim.GetTypeName()}, which has no position "
                   "to emit a measured distribution from")]


_STALE = "BakedResultsCurrent", "BakedResultsStale"
_NOT_ANIMATED = "BakedResultsCurrent", "BakedResultsNotAnimated"


def _baked_current(light: _Light, baked_package: bool) -> list[_Found]:
    if not light.authored.issuperset(_REQUIRED):
        missing = [n for n in _REQUIRED if n not in light.authored]
        return [_Found("BakedResultsCurrent", "BakedResultsMissing",
                       f"not processed: {', '.join(missing)} missing (run usdies process)")]
    if baked_package:
        return []
    h = F.BAKED["inputs_hash"]

    def current(settings: Any) -> str | None:
        """The inputs hash the controls give now (None: the profile cannot be read, which
        ProfileResolves and ProfileReadable report)."""
        if settings.resolved is None:
            return None
        sha = _profile_facts(settings.resolved)[0]
        return None if sha is None else inputs_hash(sha, settings, light.target)

    controls, stored = light.times, light.stored_samples
    if not stored:
        if controls:
            return [_Found(*_NOT_ANIMATED,
                           f"its controls gained time samples after processing "
                           f"({len(controls)} times, from {controls[0]:g}): the results hold "
                           "one value (run usdies process again)", h)]
        now = current(light.settings)
        if now is not None and now != light.stored_hash:
            return [_Found(*_STALE, "baked results are stale: the profile or a setting "
                           "changed since they were computed (run usdies process again)", h)]
        return []
    if not controls:   # processed animated, the controls no longer are: every sample must
        now = current(light.settings)   # agree with the controls' one value
        if now is not None and any(now != v for v in stored.values()):
            return [_Found(*_STALE, "baked results are stale: they were computed for "
                           "animated controls that no longer are (run usdies process "
                           "again)", h)]
        return []
    new = sorted(set(controls) - set(stored))
    if new:
        return [_Found(*_NOT_ANIMATED,
                       f"its controls gained time samples after processing "
                       f"(at {', '.join(f'{t:g}' for t in new[:5])}"
                       f"{', ...' if len(new) > 5 else ''}): run usdies process again", h)]
    hashes: dict[Any, str | None] = {}   # settings objects repeat across frames
    for t, (_when, s) in zip(controls, light.over_time, strict=True):
        if s not in hashes:   # every time a control is authored at: a stale sample errs
            hashes[s] = current(s)
        now = hashes[s]
        if now is not None and now != stored[t]:
            return [_Found(*_STALE, f"baked results are stale at time {t:g}: the profile or "
                           "a setting changed since they were computed (run usdies process "
                           "again)", h)]
    return []


def _texture_exists(light: _Light) -> list[_Found]:
    v = light.texture
    if v is None or v.resolvedPath:
        return []  # (not authored: reported by BakedResultsCurrent)
    return [_Found("BakedTextureExists", "BakedTextureMissing",
                   f"baked texture {v.path} does not resolve", F.BAKED["texture"])]


def _shaping_not_doubled(light: _Light) -> list[_Found]:
    return [_Found("ShapingNotDoubled", "ShapingDoublesUp",
                   f"{name} = {value:g} would reshape the light on top of its profile (the "
                   "profile is the distribution; usdies process neutralises it to "
                   f"{SHAPING_NEUTRAL[name]:g})", name, _E.Warn)
            for name, value in light.settings.shaping]


def _task(name: str) -> Any:
    """The task function USD calls for validator `name` on each prim."""
    def task(prim: Any, _time: Any = None) -> list[Any]:
        found = _RUN.found.get(prim.GetPath()) if _RUN is not None else None
        return (found if found is not None else _findings(prim)).get(name, [])

    task.__name__ = task.__qualname__ = f"_{name}"
    return task


_TASKS = {name: _task(name) for name in VALIDATOR_NAMES}


def _register() -> None:
    registry = UsdValidation.ValidationRegistry()
    for name in VALIDATOR_NAMES:  # a validator of the facts without a task fails here
        full = f"{PLUGIN}:{name}"
        if not registry.HasValidator(full):
            registry.RegisterPluginPrimValidator(full, _TASKS[name])


_register()


def validate_stage(stage: Any, *, builtin: bool = True) -> list[Any]:
    """Run the usdies validators (and USD's own, with `builtin`) on a stage; the errors
    (usdies' first).

    USD's validators are C++ and run on every core, in a thread of their own while usdies'
    checks (Python) run in this one: each light's controls and each profile read once for
    all seven validators. usdies' validators then run on one thread (their findings are in
    hand; Python threads would only take turns for the interpreter lock)."""
    import threading

    from pxr import Usd, Work

    registry = UsdValidation.ValidationRegistry()
    ours = [registry.GetOrLoadValidatorByName(f"{PLUGIN}:{n}") for n in VALIDATOR_NAMES]
    theirs_found: list[Any] = []
    failed: list[BaseException] = []
    worker = None
    if builtin:
        names = {f"{PLUGIN}:{n}" for n in VALIDATOR_NAMES}
        theirs = UsdValidation.ValidationContext(
            [v for v in registry.GetOrLoadAllValidators() if v.GetMetadata().name not in names])

        def run_theirs() -> None:
            try:   # USD's Validate lets go of the interpreter lock while it works
                theirs_found.extend(theirs.Validate(stage))
            except BaseException as exc:   # re-raised in the caller's thread below
                failed.append(exc)

        worker = threading.Thread(target=run_theirs, name="usd-validators")
        worker.start()
    global _RUN
    run = _Run(stage)
    _RUN = run
    limit = Work.GetConcurrencyLimit()
    try:
        predicate = Usd.TraverseInstanceProxies(Usd.PrimAllPrimsPredicate)
        for prim in Usd.PrimRange.Stage(stage, predicate):
            if prim.HasAPI(F.API_NAME):
                run.found[prim.GetPath()] = _check(prim, run)
        if worker is not None:
            worker.join()
        Work.SetConcurrencyLimit(1)
        errors = list(UsdValidation.ValidationContext(ours).Validate(stage))
    finally:
        if worker is not None:
            worker.join()
        Work.SetConcurrencyLimit(limit)
        _RUN = None
    if failed:
        raise failed[0]
    return errors + theirs_found
