"""``usdies inspect FILE...``: read IES and EULUMDAT files and report what each holds.

For every file it prints a table (or, with ``--json``, one JSON object a line) of its format,
angles, peak intensity, flux (the exact integral of the table and what the file declares),
beam and field angles, lamps, luminous opening, tilt, the reader's diagnostics and the claims
its data contradict. A file that cannot be read is reported and the others still are; the
status is 1 when any failed, or with ``--strict`` when any deviates from its format or claims
what its data contradict.
"""

from __future__ import annotations

import argparse
import json
from typing import Any, TextIO

from ..errors import UsdiesError
from ..formats import FORMATS, format_names, read_profile
from ..photometry import beam_angles, lamp_flux, luminaire_flux, luminous_flux
from ..profile import PhotometricProfile
from ._common import Subparsers

__all__ = ["add_parser", "profile_summary", "run"]


def add_parser(subparsers: Subparsers) -> None:
    """Add ``inspect`` and its arguments to the command line's `subparsers`."""
    p = subparsers.add_parser("inspect", help="read photometric files and report what they hold")
    p.add_argument("files", nargs="+", metavar="FILE",
                   help=" or ".join(f.title for f in FORMATS.values()) + " files")
    p.add_argument("--json", action="store_true",
                   help="one JSON object per file on its own line, for pipelines")
    p.add_argument("--strict", action="store_true",
                   help="fail a file on its first deviation from the format, or on a claim its "
                        "data contradict (a declared flux, a pole, a downward fraction)")
    p.add_argument("--format", choices=format_names(),
                   help="read every file as this format (default: by suffix, else content; "
                        "a file whose content is another format than its suffix says is read "
                        "as what it is, with a warning)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Inspect ``args.files``; return the exit status."""
    status = 0
    for path in args.files:
        try:
            profile = read_profile(path, format=args.format, strict=args.strict)
        except UsdiesError as exc:
            status = 1
            if args.json:
                print(json.dumps({"path": path, "error": str(exc),
                                  "line": getattr(exc, "line", None)}), file=out)
            else:
                print(f"{path}\n  error: {exc}", file=err)
            continue
        summary = profile_summary(profile)
        if args.json:
            print(json.dumps(summary), file=out)
        else:
            _print_table(summary, out)
        if args.strict and summary["claims"]:   # a claim its data contradict fails the file
            status = 1
            first = summary["claims"][0]
            print(f"error: {path}: {first['code']}: {first['message']}", file=err)
    return status


def profile_summary(p: PhotometricProfile) -> dict[str, Any]:
    """A JSON-ready summary of a profile (what ``usdies inspect --json`` prints per file).

    Fluxes are in lumens: ``flux_lm`` the exact integral of the table, ``lamp_flux_lm`` the
    bare lamps' flux the file declares (:func:`~usdies.photometry.lamp_flux`: the first
    EULUMDAT lamp set only), ``luminaire_flux_lm`` the luminaire's declared output
    (:func:`~usdies.photometry.luminaire_flux`: EULUMDAT LORL x lamp flux), None where the
    file declares none. What the file says of its luminaire comes from its luminaire
    metadata (:class:`~usdies.luminaire.Luminaire`), whatever the format: ``luminaire``,
    ``manufacturer``, ``catalogue_number``, ``lamp_sets`` (flux in lumens, wattage in watts),
    ``light_output_ratio_percent``, ``downward_flux_fraction_percent``, ``colour`` and
    ``emitters`` (openings in metres)."""
    import dataclasses

    from ..claims import check_claims

    v, h = p.vertical_angles, p.horizontal_angles
    lum = p.luminaire
    beam = beam_angles(p)
    field = beam_angles(p, 0.1)
    flux = luminous_flux(p).value
    return {
        "path": p.source_path,
        "sha256": p.sha256,
        "format": p.format,
        "version": p.version,
        "photometric_type": p.photometric_type.name,
        "symmetry": p.symmetry.value,
        "vertical_angles": {"count": int(v.size), "first": float(v[0]), "last": float(v[-1])},
        "horizontal_angles": {"count": int(h.size), "first": float(h[0]), "last": float(h[-1])},
        "max_candela": p.max_candela,
        "flux_lm": flux,
        "lamp_flux_lm": lamp_flux(p),
        "luminaire_flux_lm": luminaire_flux(p),
        "beam_angle_deg": {"c0_c180": beam.c0_c180, "c90_c270": beam.c90_c270},
        "field_angle_deg": {"c0_c180": field.c0_c180, "c90_c270": field.c90_c270},
        "lamp_count": p.lamp_count,
        "lumens_per_lamp": p.lumens_per_lamp,
        "absolute_photometry": p.absolute_photometry,
        "candela_scale": p.multipliers.scale,
        "input_watts": p.input_watts,
        "opening": {"shape": p.opening.shape, "width_m": p.opening.width,
                    "length_m": p.opening.length, "height_m": p.opening.height},
        "tilt": None if p.tilt is None else {"source": p.tilt.source,
                                             "geometry": p.tilt.geometry,
                                             "count": int(p.tilt.angles.size)},
        "luminaire": lum.name,
        "manufacturer": lum.manufacturer,
        "light_output_ratio_percent": lum.light_output_ratio,
        "catalogue_number": lum.catalogue_number,
        "lamp_sets": [{"count": s.count, "type": s.lamp_type, "flux_lm": s.flux,
                       "lumens_per_lamp": s.lumens_per_lamp, "colour": s.colour,
                       "colour_rendering": s.colour_rendering, "wattage_w": s.wattage}
                      for s in lum.lamp_sets],
        "downward_flux_fraction_percent": lum.downward_flux_fraction,
        "colour": None if lum.colour is None else dataclasses.asdict(lum.colour),
        "emitters": [dataclasses.asdict(m) for m in lum.emitters],
        "diagnostics": [
            {"code": d.code, "severity": d.severity.value, "line": d.line, "column": d.column,
             "message": d.message}
            for d in p.diagnostics
        ],
        "claims": [   # what the file claims that its data contradict (usdies.claims)
            {"code": d.code, "severity": d.severity.value, "message": d.message}
            for d in check_claims(p, flux)
        ],
    }


def _print_table(s: dict[str, Any], out: TextIO) -> None:
    va, ha = s["vertical_angles"], s["horizontal_angles"]
    lumens = ("absolute photometry" if s["absolute_photometry"]
              else f"{s['lamp_count']} x {s['lumens_per_lamp']:g} lm")
    rows = [
        ("format", f"{s['format']} {s['version']}"),
        ("luminaire", s["luminaire"] or "-"),
        ("type", f"{s['photometric_type']}, symmetry {s['symmetry']}"),
        ("vertical", f"{va['count']} angles, {va['first']:g} to {va['last']:g} deg"),
        ("horizontal", f"{ha['count']} angles, {ha['first']:g} to {ha['last']:g} deg"),
        ("max intensity", f"{s['max_candela']:.6g} cd"),
        ("flux", f"{s['flux_lm']:.6g} lm (exact integral)" + (
            f", luminaire {s['luminaire_flux_lm']:.6g} lm declared"
            if s["luminaire_flux_lm"] else "")),
        ("beam / field", f"{_angles(s['beam_angle_deg'])} / {_angles(s['field_angle_deg'])}"),
        ("lamps", lumens),
        ("candela scale", f"{s['candela_scale']:g}"),
        ("opening", f"{s['opening']['shape']} {s['opening']['width_m']:g} x "
                    f"{s['opening']['length_m']:g} x {s['opening']['height_m']:g} m"),
        ("tilt", "none" if s["tilt"] is None else
         f"{s['tilt']['source']}, geometry {s['tilt']['geometry']}, {s['tilt']['count']} angles"),
        ("diagnostics", str(len(s["diagnostics"])) if s["diagnostics"] else "none"),
        ("claims", f"{len(s['claims'])} contradicted by the data" if s["claims"] else
         "consistent with the data"),
    ]
    print(s["path"], file=out)
    for k, v in rows:
        print(f"  {k:<14} {v}", file=out)
    for d in s["diagnostics"]:
        where = f"line {d['line']}" if d["line"] is not None else "file"
        print(f"    {d['severity']:<7} {d['code']:<22} {where}: {d['message']}", file=out)
    for d in s["claims"]:
        print(f"    claim   {d['code']:<22} {d['message']}", file=out)


def _angles(a: dict[str, float | None]) -> str:
    def one(x: float | None) -> str:
        return "-" if x is None else f"{x:.1f}"

    return f"{one(a['c0_c180'])} x {one(a['c90_c270'])} deg"
