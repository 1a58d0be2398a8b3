"""usdies.usd.schema (the Python statement of the schema's facts) agrees with the schema."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from pxr import Usd

import usdies  # noqa: F401  (registers the schema)
from usdies.usd import schema as F
from usdies.usd import schema as S

SCHEMAS = Path(__file__).resolve().parents[2] / "schemas"


@pytest.fixture(scope="module")
def definition() -> Usd.PrimDefinition:
    S.ensure_registered()
    d = Usd.SchemaRegistry().FindAppliedAPIPrimDefinition(F.API_NAME)
    assert d is not None
    return d


def test_every_attribute_of_the_schema_is_a_fact_and_back(definition: Usd.PrimDefinition) -> None:
    names = set(definition.GetPropertyNames())
    assert names == set(F.CONTROLS) | set(F.BAKED.values())


@pytest.mark.parametrize(("name", "fallback"), [
    (F.MODE, F.DEFAULT_MODE), (F.MULTIPLIER, F.DEFAULT_MULTIPLIER), (F.TILT, F.DEFAULT_TILT),
    (F.BAKE_LAYOUT, F.DEFAULT_LAYOUT), (F.BAKE_TOLERANCE, F.DEFAULT_TOLERANCE),
    (F.FILE, None), (F.DESIRED_FLUX, None)])
def test_fallbacks_match(definition: Usd.PrimDefinition, name: str, fallback: object) -> None:
    value = definition.GetAttributeFallbackValue(name)
    if fallback is None:
        assert value is None
    else:
        assert value == pytest.approx(fallback) if isinstance(fallback, float) \
            else value == fallback


@pytest.mark.parametrize(("name", "tokens"), [
    (F.MODE, F.MODES), (F.BAKE_LAYOUT, F.LAYOUTS), (F.BAKED["layout"], F.BAKED_LAYOUTS)])
def test_allowed_tokens_match(definition: Usd.PrimDefinition, name: str,
                              tokens: tuple[str, ...]) -> None:
    spec = definition.GetSchemaAttributeSpec(name)
    assert tuple(spec.allowedTokens) == tokens


def test_plugin_declares_exactly_the_validators_of_the_facts() -> None:
    info = json.loads((SCHEMAS / "plugInfo.json").read_text())
    (plugin,) = [p for p in info["Plugins"] if p["Name"] == F.VALIDATOR_PLUGIN]
    declared = plugin["Info"]["Validators"]
    assert declared.pop("keywords") == [F.VALIDATOR_KEYWORD]
    assert set(declared) == {v.name for v in F.VALIDATORS}
    for v in F.VALIDATORS:
        assert declared[v.name]["doc"] == v.doc
        assert ("schemaTypes" not in declared[v.name]) == v.any_prim


def test_every_validator_of_the_facts_is_registered() -> None:
    from pxr import UsdValidation

    from usdies.usd import validators

    registry = UsdValidation.ValidationRegistry()
    assert tuple(v.name for v in F.VALIDATORS) == validators.VALIDATOR_NAMES
    for v in F.VALIDATORS:
        assert registry.HasValidator(f"{F.VALIDATOR_PLUGIN}:{v.name}")


def test_the_bake_and_the_processor_use_the_schema_fallbacks() -> None:
    import inspect

    from usdies import bake

    assert inspect.signature(bake.bake_profile).parameters["tolerance"].default \
        == F.DEFAULT_TOLERANCE
    assert bake.LAYOUTS == F.LAYOUTS
