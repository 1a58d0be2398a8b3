"""A file's claims checked against its data: analytic profiles whose flux
is known in closed form, EULUMDAT files written here, and the corpus files whose claims are
known to be wrong."""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np
import pytest
from corpus import readable_profiles, require_corpus
from ies_text import ldt_text

import usdies
from usdies.claims import check_claims, downward_fraction
from usdies.cli import main

ISOTROPIC_FLUX = 4 * math.pi * 100.0   # 100 cd in every direction, lumens


def isotropic(**kw: object) -> usdies.PhotometricProfile:
    v = np.arange(0.0, 180.1, 5.0)
    return usdies.make_profile(v, [0.0], np.full((1, v.size), 100.0), **kw)  # type: ignore[arg-type]


def codes(p: usdies.PhotometricProfile) -> list[str]:
    return [d.code for d in check_claims(p)]


def test_an_honest_relative_file_claims_nothing_wrong() -> None:
    assert usdies.luminous_flux(isotropic()).value == pytest.approx(ISOTROPIC_FLUX, rel=1e-12)
    assert codes(isotropic(lumens_per_lamp=ISOTROPIC_FLUX)) == []          # efficiency 1
    assert codes(isotropic(lumens_per_lamp=ISOTROPIC_FLUX / 1.015)) == []  # within 2%
    assert codes(isotropic(lumens_per_lamp=ISOTROPIC_FLUX / 0.5)) == []    # 50% efficient
    assert codes(isotropic()) == []                                         # absolute


def test_relative_fluxes_that_cannot_be_right() -> None:
    (d,) = check_claims(isotropic(lumens_per_lamp=ISOTROPIC_FLUX / 3.4))
    assert d.code == "flux-above-lamp-flux" and "3.4 x" in d.message
    # one LED's lumens declared for a set of 60: 1/60 of the flux
    (d,) = check_claims(isotropic(lumens_per_lamp=ISOTROPIC_FLUX * 60, lamp_count=1))
    assert d.code == "flux-far-below-lamp-flux" and "0.0167 x" in d.message
    (d,) = check_claims(isotropic(lumens_per_lamp=0.0))
    assert d.code == "lamp-flux-zero"


def test_absolute_lumens_keyword_is_checked() -> None:
    ok = isotropic(keywords=(("_ABSOLUTELUMENS", f"{ISOTROPIC_FLUX:.2f}"),))
    assert codes(ok) == []
    (d,) = check_claims(isotropic(keywords=(("_ABSOLUTELUMENS", "628.3"),)))
    assert d.code == "declared-flux-mismatch" and "2 x" in d.message


def lower_hemisphere_ldt(lor: float, dff: float | None = None, nadir: tuple[float, ...] = ()
                         ) -> usdies.PhotometricProfile:
    """200 cd/klm below the horizontal (0 from 90 on), 1,000 lm lamps; `nadir`: per-plane
    nadir values of a 4-plane file without symmetry."""
    gammas = list(np.arange(0.0, 180.1, 5.0))
    row = [200.0 if g <= 85 else 0.0 for g in gammas]
    if nadir:
        values = [x for n in nadir for x in [n, *row[1:]]]
        text = ldt_text(isym=0, mc=4, dc=90, gammas=gammas, values=values, lor=lor)
    else:
        text = ldt_text(isym=1, mc=1, gammas=gammas, values=row, lor=lor)
    lines = text.split("\n")
    if dff is not None:
        lines[21] = f"{dff:g}"
    return usdies.read_profile(io.BytesIO("\n".join(lines).encode()), format="eulumdat")


def test_eulumdat_lorl_and_downward_fraction_against_the_data() -> None:
    p = lower_hemisphere_ldt(lor=100.0)
    flux = usdies.luminous_flux(p).value
    assert downward_fraction(p) == pytest.approx(100.0, abs=1e-9)   # nothing above 90
    honest = lower_hemisphere_ldt(lor=100.0 * flux / 1000.0)         # LORL as the data say
    assert codes(honest) == []
    (d,) = check_claims(lower_hemisphere_ldt(lor=100.0 * flux / 1000.0 / 3.4))
    assert d.code == "declared-flux-mismatch" and "3.4 x" in d.message
    (d,) = check_claims(lower_hemisphere_ldt(lor=100.0 * flux / 1000.0, dff=60.0))
    assert d.code == "downward-fraction-mismatch" and "60%" in d.message and "100.0%" in d.message


def test_an_isotropic_profile_sends_half_its_flux_down() -> None:
    assert downward_fraction(isotropic()) == pytest.approx(50.0, abs=1e-6)


def test_planes_that_disagree_at_nadir() -> None:
    flux_lor = 100.0 * usdies.luminous_flux(lower_hemisphere_ldt(lor=100.0)).value / 1000.0
    # 1.5% apart (measurement noise): not judged a contradiction
    assert "pole-inconsistent" not in codes(
        lower_hemisphere_ldt(lor=flux_lor, nadir=(200, 200, 202, 199)))
    p = lower_hemisphere_ldt(lor=flux_lor, nadir=(200, 256, 200, 230))   # 56 of 256
    found = [d for d in check_claims(p) if d.code == "pole-inconsistent"]
    assert len(found) == 1 and "21.9% apart" in found[0].message and "gamma 0" in found[0].message


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    return main(list(argv), stdout=out, stderr=err), out.getvalue(), err.getvalue()


def test_inspect_shows_claims_and_strict_fails_on_them(tmp_path: Path) -> None:
    bad = tmp_path / "bad.ies"
    usdies.write_ies(isotropic(lumens_per_lamp=ISOTROPIC_FLUX / 3.4), bad)
    good = tmp_path / "good.ies"
    usdies.write_ies(isotropic(lumens_per_lamp=ISOTROPIC_FLUX), good)
    status, out, _err = run("inspect", "--json", str(bad), str(good))
    docs = [json.loads(line) for line in out.splitlines()]
    assert status == 0
    assert [c["code"] for c in docs[0]["claims"]] == ["flux-above-lamp-flux"]
    assert docs[1]["claims"] == []
    status, out, _err = run("inspect", str(bad))
    assert "claims" in out and "flux-above-lamp-flux" in out
    status, _out, err = run("inspect", "--strict", str(bad), str(good))
    assert status == 1 and "flux-above-lamp-flux" in err and "good.ies" not in err


def test_process_warns_per_light_and_strict_fails_the_light(tmp_path: Path) -> None:
    from pxr import Sdf

    from usdies.usd.process import process_stage

    (tmp_path / "profiles").mkdir()
    usdies.write_ies(isotropic(lumens_per_lamp=ISOTROPIC_FLUX * 60), tmp_path / "profiles" /
                     "led.ies")
    usdies.write_ies(isotropic(lumens_per_lamp=ISOTROPIC_FLUX), tmp_path / "profiles" /
                     "ok.ies")
    layer = Sdf.Layer.CreateNew(str(tmp_path / "shot.usda"))
    for name, file in (("A", "led.ies"), ("B", "ok.ies")):
        spec = Sdf.PrimSpec(layer, name, Sdf.SpecifierDef, "SphereLight")
        spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=["PhotometricLightAPI"]))
        Sdf.AttributeSpec(spec, "photometric:file", Sdf.ValueTypeNames.Asset).default = \
            Sdf.AssetPath(f"./profiles/{file}")
    layer.Save()
    r = process_stage(str(tmp_path / "shot.usda"), str(tmp_path / "out"))
    a, b = r.lights
    assert r.ok and a.status == b.status == "baked"
    assert any("flux-far-below-lamp-flux" in w for w in a.warnings)
    assert not any("claims" in w for w in b.warnings)
    strict = process_stage(str(tmp_path / "shot.usda"), str(tmp_path / "strict"), strict=True)
    a, b = strict.lights
    assert a.status == "error" and "flux-far-below-lamp-flux" in a.message
    assert b.status == "baked"


def test_inspect_on_the_corpus_lists_the_files_whose_claims_are_wrong() -> None:
    require_corpus()
    flagged: dict[str, list[str]] = {}
    ldt_checked = 0
    for f, p in readable_profiles():
        found = check_claims(p)
        if p.eulumdat is not None and usdies.luminaire_flux(p):
            ldt_checked += 1
        if found:
            flagged[f.name] = [d.code for d in found]
    # a symmetry flag that multiplies the flux, and nadir values 28% apart between planes
    assert set(flagged["tests__data__photometrics__ldt__no_symmetry.ldt"]) == {
        "declared-flux-mismatch", "pole-inconsistent"}
    c0c180 = "tests__data__photometrics__ldt__symmetry_to_c0c180.ldt"
    assert "declared-flux-mismatch" in flagged[c0c180]
    # relative IES files emitting more than their lamps
    assert "flux-above-lamp-flux" in flagged["sample.ies"]
    # most EULUMDAT files integrate to their declared flux: few are flagged for it
    ldt_mismatch = sum("declared-flux-mismatch" in c for c in flagged.values())
    assert ldt_checked > 100 and ldt_mismatch < 0.25 * ldt_checked
