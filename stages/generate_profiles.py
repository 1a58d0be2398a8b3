"""Write the example stages' photometric profiles (designed distributions, not measurements).

Every profile here is computed from a formula and written with ``usdies.write_ies``, so the
project ships only profiles it wrote itself. Candela levels follow from a target luminaire flux
and a light output ratio, so the files look like real ones (rated lamp lumens > luminaire flux).

    .venv/bin/python stages/generate_profiles.py      # rewrites stages/profiles/*
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import usdies

HERE = Path(__file__).resolve().parent / "profiles"


def flux_of(v: np.ndarray, h: np.ndarray, cand: np.ndarray) -> float:
    """Luminous flux (lm) of a table by a fine trapezoid rule (good to well under 1%)."""
    g = np.radians(v)
    if h.size == 1:
        return float(2 * np.pi * np.trapezoid(cand[0] * np.sin(g), g))
    c = np.radians(h)
    per_plane = np.trapezoid(cand * np.sin(g)[None, :], g, axis=1)
    span = c[-1] - c[0]
    factor = 2 * np.pi / span if span > 0 else 1.0
    return float(np.trapezoid(per_plane, c) * factor)


def scaled(v: np.ndarray, h: np.ndarray, shape: np.ndarray, flux: float) -> np.ndarray:
    """`shape` scaled so that the table's flux is `flux` lumens, rounded to 0.1 cd."""
    return np.round(shape * (flux / flux_of(v, h, shape)), 1)


def spot(beam_deg: float, flux: float, name: str, lor: float = 0.85) -> None:
    """A rotationally symmetric LED spot: Gaussian core with a faint spill, downlight only."""
    v = np.concatenate([np.arange(0, 30, 0.5), np.arange(30, 90.01, 2.5)])
    sigma = (beam_deg / 2) / np.sqrt(np.log(2))
    shape = np.exp(-((v / sigma) ** 2)) + 0.01 * np.cos(np.radians(v)) ** 2
    shape[v >= 90] = 0
    cand = scaled(v, np.array([0.0]), shape[None, :], flux)
    write(name, v, np.array([0.0]), cand, flux / lor,
          f"LED spot, {beam_deg:g} deg beam", watts=flux / 95)


def downlight(n: float, flux: float, name: str, lor: float = 0.8) -> None:
    """A recessed downlight with a cos^n distribution and a little uplight from the trim."""
    v = np.arange(0, 180.01, 5.0)
    g = np.radians(v)
    shape = np.where(v <= 90, np.cos(g).clip(0) ** n, 0.02 * np.sin(g) ** 2)
    cand = scaled(v, np.array([0.0]), shape[None, :], flux)
    write(name, v, np.array([0.0]), cand, flux / lor, f"Recessed downlight, cos^{n:g}",
          watts=flux / 90, opening=(-0.15, -0.15, 0.0))


def street(flux: float, name: str, lor: float = 0.9) -> None:
    """An asymmetric road luminaire (IES type II-like): batwing along the road, throw to the
    street side (C90 is the street, C270 the houses)."""
    v = np.arange(0, 90.01, 2.5)
    h = np.arange(0, 360.01, 10.0)
    G, C = np.meshgrid(np.radians(v), np.radians(h))
    along = np.abs(np.cos(C))          # 1 along the road (C0, C180)
    street_side = np.clip(np.sin(C), 0, None)
    peak = np.radians(62) * along + np.radians(48) * street_side * (1 - along)
    width = np.radians(18) + np.radians(10) * street_side
    lobe = np.exp(-(((G - peak) / width) ** 2))
    house = 0.35 + 0.65 * (1 - np.clip(-np.sin(C), 0, None))
    shape = (0.25 * np.cos(G) + lobe) * house
    # one direction has one intensity: towards nadir every plane blends into their mean
    # (usdies.claims checks this of every file: pole-inconsistent)
    blend = np.sin(G) ** 0.5
    shape = shape * blend + shape.mean(axis=0, keepdims=True) * (1 - blend)
    shape[:, v >= 90] = 0
    cand = scaled(v, h, shape, flux)
    write(name, v, h, cand, flux / lor, "Road luminaire, asymmetric type II",
          watts=flux / 130, opening=(0.3, 0.6, 0.0))


def office_panel(flux: float, name: str, lor: float = 0.82) -> None:
    """A recessed LED panel with a louvre: quadrant symmetric, wider across the louvre blades
    (C0) than along them (C90), cut off above 75 degrees. Written as EULUMDAT."""
    v = np.arange(0, 180.01, 5.0)
    h = np.arange(0, 90.01, 15.0)
    gam, cpl = np.meshgrid(np.radians(v), np.radians(h))
    cutoff = np.radians(70 + 8 * np.cos(cpl) ** 2)
    shape = np.cos(gam).clip(0) ** 1.3 * (1 + 0.25 * np.cos(2 * cpl) * np.sin(gam))
    shape = np.where(gam < cutoff, shape, 0.0)
    cand = scaled(v, h, shape, flux)
    profile = usdies.make_profile(
        v, h, cand, lumens_per_lamp=round(flux / lor), input_watts=round(flux / 120, 1),
        opening=(0.58, 0.58, 0.0),
        keywords=(("TEST", f"usdies-{name}"), ("MANUFAC", "usdies examples"),
                  ("LUMINAIRE", "Recessed LED panel 600 x 600, louvre"), ("LUMCAT", name),
                  ("ISSUEDATE", "2026-12-13"), ("LAMP", "LED module 4000K")))
    usdies.write_ldt(profile, HERE / f"{name}.ldt")


def write(name: str, v: np.ndarray, h: np.ndarray, cand: np.ndarray, lamp_lumens: float,
          luminaire: str, watts: float, opening: tuple[float, float, float] = (0, 0, 0)) -> None:
    profile = usdies.make_profile(
        v, h, cand, lumens_per_lamp=round(lamp_lumens), input_watts=round(watts, 1),
        opening=opening,
        keywords=(("TEST", f"usdies-{name}"), ("TESTLAB", "usdies designed distribution"),
                  ("ISSUEDATE", "2026-12-13"), ("MANUFAC", "usdies examples"),
                  ("LUMINAIRE", luminaire), ("FILEGENINFO", "computed from a formula by "
                                             "stages/generate_profiles.py")))
    usdies.write_ies(profile, HERE / f"{name}.ies")


def main() -> None:
    HERE.mkdir(exist_ok=True)
    spot(15, 1200, "gallery_spot_15")
    spot(36, 1500, "gallery_flood_36")
    downlight(1.5, 2000, "office_downlight")
    street(9000, "street_type2")
    office_panel(3600, "office_panel")


if __name__ == "__main__":
    main()
