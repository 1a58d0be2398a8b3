"""Every format a light may name processes alike: one distribution written as LM-63, EULUMDAT
and TM-33 gives each light the same baked results."""

from __future__ import annotations

from pathlib import Path

import pytest
from pxr import Sdf, Usd

import usdies
from usdies.usd import schema as S
from usdies.usd.process import process_stage

ROOT = Path(__file__).resolve().parents[2]


def test_one_distribution_in_three_formats_bakes_alike(tmp_path: Path) -> None:
    profile = usdies.read_profile(ROOT / "stages" / "profiles" / "gallery_spot_15.ies")
    for fmt, suffix in (("ies", "ies"), ("eulumdat", "ldt"), ("tm33", "tm33")):
        usdies.write_profile(profile, tmp_path / f"spot.{suffix}", format=fmt)
    layer = Sdf.Layer.CreateNew(str(tmp_path / "s.usda"))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    for suffix in ("ies", "ldt", "tm33"):
        spec = Sdf.PrimSpec(world, suffix.upper(), Sdf.SpecifierDef, "SphereLight")
        spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=[S.API_NAME]))
        Sdf.AttributeSpec(spec, S.FILE, Sdf.ValueTypeNames.Asset).default = \
            Sdf.AssetPath(f"./spot.{suffix}")
        Sdf.AttributeSpec(spec, S.MODE, Sdf.ValueTypeNames.Token).default = "mask"
        Sdf.AttributeSpec(spec, S.DESIRED_FLUX, Sdf.ValueTypeNames.Float).default = 800.0
    layer.Save()
    report = process_stage(str(tmp_path / "s.usda"), str(tmp_path / "out"))
    assert report.ok, report.to_json()["errors"]
    stage = Usd.Stage.Open(str(tmp_path / "out" / "s.usda"))
    got = {}
    for suffix in ("ies", "ldt", "tm33"):
        prim = stage.GetPrimAtPath(f"/World/{suffix.upper()}")
        got[suffix] = [prim.GetAttribute(f"photometric:baked:{n}").Get()
                       for n in ("intensity", "integratedFlux", "maxIntensity")]
        got[suffix].append(prim.GetAttribute("inputs:intensity").Get())
    for suffix in ("ldt", "tm33"):
        assert got[suffix] == pytest.approx(got["ies"], rel=1e-5), got
