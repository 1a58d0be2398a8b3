"""The renderer-facing IES files usdies writes avoid what the real consumers' readers are known
to trip on (measured with Radiance 6.0a's ies2rad and rtrace, three.js 0.187's IESLoader and
Babylon.js 9's IES reader under node):

* ies2rad prints angles with 6 significant digits (``%g``): two angles that print alike (a
  node 1e-5 degrees past 90) make a repeated angle, and rtrace refuses the file as a "bad
  format in data file";
* three.js takes the first line holding the word ``TILT`` for the TILT line: a keyword that
  says "TILT" crashes it;
* both real-time readers split on spaces (a tab crashes Babylon, a lone tab three.js);
* both extrapolate past the last vertical angle (a file that stops at 90 degrees reads
  negative values to 180): every file runs 0..180 with zeros (Cycles also refuses a file
  whose first vertical angle is not 0 or 90);
* Babylon.js reads no TILT=INCLUDE: the file says TILT=NONE, the factor applied.

Every readable corpus profile, for every target, at a tilt of 0 and of 30 degrees."""

from __future__ import annotations

import itertools
import tempfile
from pathlib import Path

import numpy as np
import pytest
from corpus import readable_profiles, require_corpus

from usdies import write_ies
from usdies.usd.interop import TARGETS
from usdies.usd.renderer_files import renderer_profile


def _text(profile: object, target: str, tilt: float, folder: str) -> str:
    out = Path(folder) / "r.ies"
    write_ies(renderer_profile(profile, TARGETS[target], tilt), out, version="2002")
    return out.read_text(encoding="latin-1")


def _angles(text: str) -> tuple[list[float], list[float]]:
    body = text.split("TILT=NONE", 1)[1].split()
    nums = [float(t) for t in body]
    nv, nh = int(nums[3]), int(nums[4])
    return nums[13:13 + nv], nums[13 + nv:13 + nv + nh]


@pytest.mark.parametrize("target", list(TARGETS))
def test_every_renderer_file_reads_in_radiance_three_js_and_babylon(target: str) -> None:
    require_corpus()
    folder = tempfile.mkdtemp(prefix="usdies-renderer-files-")
    checked = 0
    bad: list[str] = []
    for path, profile in readable_profiles():
        if profile.max_candela <= 0:
            continue
        for tilt in ((0.0, 30.0) if profile.tilt is not None else (0.0,)):
            text = _text(profile, target, tilt, folder)
            lines = text.splitlines()
            tilt_lines = [n for n, line in enumerate(lines) if "TILT" in line]
            if [lines[n] for n in tilt_lines] != ["TILT=NONE"]:
                bad.append(f"{path.name}: lines holding TILT: {[lines[n] for n in tilt_lines]}")
            if "\t" in text:
                bad.append(f"{path.name}: a tab")
            vertical, horizontal = _angles(text)
            for name, angles in (("vertical", vertical), ("horizontal", horizontal)):
                printed = [float(f"{a:g}") for a in angles]   # as ies2rad prints them
                if any(b <= a for a, b in itertools.pairwise(printed)):
                    bad.append(f"{path.name}: {name} angles repeat at 6 digits")
            if (vertical[0], vertical[-1]) != (0.0, 180.0):
                bad.append(f"{path.name}: vertical angles {vertical[0]:g}..{vertical[-1]:g}")
            checked += 1
    assert not bad, "\n".join(bad[:20]) + f"\n({len(bad)} in all)"
    assert checked >= 140


def test_one_renderer_file_per_distinct_profile_tilt_and_target(tmp_path: Path) -> None:
    """A profile without TILT data gives one renderer-facing file whatever the lights'
    photometric:tilt (the factor is 1 at every tilt); a profile with TILT data one per tilt."""
    from pxr import Sdf, Usd

    from usdies.profile import Tilt, make_profile
    from usdies.usd import schema as S
    from usdies.usd.process import process_stage

    root = Path(__file__).resolve().parents[2]
    spot = root / "stages" / "profiles" / "gallery_spot_15.ies"
    (tmp_path / "spot.ies").write_bytes(spot.read_bytes())
    base = make_profile([0.0, 45.0, 90.0], [0.0], [[500.0, 300.0, 0.0]], lumens_per_lamp=-1)
    tilted = make_profile(base.vertical_angles, base.horizontal_angles, base.candela,
                          lumens_per_lamp=-1,
                          tilt=Tilt("include", 1, np.array([0.0, 45.0, 90.0]),
                                    np.array([1.0, 0.8, 0.5])))
    write_ies(tilted, tmp_path / "tilted.ies")
    layer = Sdf.Layer.CreateNew(str(tmp_path / "s.usda"))
    world = Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    vt = Sdf.ValueTypeNames
    for name, rel, tilt in (("A", "spot", 0.0), ("B", "spot", 30.0), ("C", "spot", 60.0),
                            ("D", "tilted", 0.0), ("E", "tilted", 30.0)):
        spec = Sdf.PrimSpec(world, name, Sdf.SpecifierDef, "SphereLight")
        spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=[S.API_NAME]))
        Sdf.AttributeSpec(spec, S.FILE, vt.Asset).default = Sdf.AssetPath(f"./{rel}.ies")
        Sdf.AttributeSpec(spec, S.TILT, vt.Float).default = tilt
    layer.Save()
    report = process_stage(str(tmp_path / "s.usda"), str(tmp_path / "out"))
    assert report.ok, report.to_json()["errors"]
    stage = Usd.Stage.Open(str(tmp_path / "out" / "s.usda"))
    files = {n: stage.GetPrimAtPath(f"/World/{n}").GetAttribute("inputs:shaping:ies:file")
             .Get().resolvedPath for n in "ABCDE"}
    assert files["A"] == files["B"] == files["C"]
    assert files["D"] != files["E"]
    assert len(list((tmp_path / "out" / "textures").glob("*.ies"))) == 3
