"""The README's marked light is a light a TD can type: its ``usda`` block, put in a stage
beside a profile, processes into a light of the desired flux."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
from pxr import Usd

import usdies
from usdies.usd.process import process_stage

ROOT = Path(__file__).resolve().parents[2]


def test_the_readme_light_processes_to_its_desired_flux(tmp_path: Path) -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```usda\n(.*?)```", text, flags=re.S)
    assert blocks, "the README shows a light marked in usda"
    light = blocks[0]
    (tmp_path / "profiles").mkdir()
    shutil.copyfile(ROOT / "stages" / "profiles" / "gallery_spot_15.ies",
                    tmp_path / "profiles" / "spot.ies")
    (tmp_path / "shot.usda").write_text(
        '#usda 1.0\n(\n    defaultPrim = "World"\n)\n\ndef Xform "World"\n{\n'
        + "".join(f"    {line}\n" for line in light.splitlines()) + "}\n")
    report = process_stage(str(tmp_path / "shot.usda"), str(tmp_path / "baked"))
    assert report.ok, report.to_json()["errors"]
    stage = Usd.Stage.Open(str(tmp_path / "baked" / "shot.usda"))
    prim = stage.GetPrimAtPath("/World/Spot")
    flux = usdies.luminous_flux(usdies.read_profile(tmp_path / "profiles" / "spot.ies")).value
    multiplier = prim.GetAttribute("photometric:baked:multiplier").Get()
    assert multiplier * flux == pytest.approx(800.0, rel=1e-6)
