"""The ``usdies`` command line.

``main(argv)`` returns the exit status and never calls ``sys.exit``; the console script that
pip generates passes the status on. Exit status: 0 when every input was handled, 1 when any
input failed (every other input is still handled and reported), 2 for a usage error.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
from collections.abc import Iterable, Sequence
from typing import Any, TextIO

from . import __version__
from .errors import UsdiesError
from .formats import FORMATS, format_names, read_profile
from .photometry import beam_angles, lamp_flux, luminaire_flux, luminous_flux
from .profile import PhotometricProfile

__all__ = ["main", "profile_summary"]


def profile_summary(p: PhotometricProfile) -> dict[str, Any]:
    """A JSON-ready summary of a profile (what ``usdies inspect --json`` prints per file).

    Fluxes are in lumens: ``flux_lm`` the exact integral of the table, ``lamp_flux_lm`` the
    bare lamps' flux the file declares (:func:`~usdies.photometry.lamp_flux`: the first
    EULUMDAT lamp set only), ``luminaire_flux_lm`` the luminaire's declared output
    (:func:`~usdies.photometry.luminaire_flux`: EULUMDAT LORL x lamp flux), None where the
    file declares none."""
    from .claims import check_claims

    v, h = p.vertical_angles, p.horizontal_angles
    e = p.eulumdat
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
        "luminaire": p.keyword("LUMINAIRE") or (e.luminaire_name if e else None),
        "manufacturer": p.keyword("MANUFAC") or (e.company if e else None),
        "light_output_ratio_percent": e.light_output_ratio if e else None,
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


def _cmd_inspect(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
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


def _stage_list(args: argparse.Namespace, err: TextIO) -> list[str] | None:
    """The stages named on the command line, then those of --files-from
    (:func:`usdies.farm.read_stage_list_file`); None (after a message) when the list cannot
    be read or is empty."""
    from .farm import read_stage_list_file

    stages = list(args.stages)
    if args.files_from:
        try:
            stages += read_stage_list_file(args.files_from)
        except UsdiesError as exc:
            print(f"error: --files-from {exc}", file=err)
            return None
    if not stages:
        print("error: no stages: name them or give --files-from FILE", file=err)
        return None
    return stages


def _cmd_process(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from .usd.process import process

    stages = _stage_list(args, err)
    if stages is None:
        return 2
    if args.report and not args.overwrite and not _report_is_ours(args.report):
        print(f"error: --report {args.report}: a file usdies did not write is there; it is "
              "never replaced: name another report file, or give --overwrite", file=err)
        return 1   # (before anything is processed)
    reports = process(stages, args.output, jobs=args.jobs,
                      progress=False if args.quiet else None,
                      allow_roots=tuple(args.allow_root or ()), target=args.target,
                      layer_format=args.layer_format, shard=args.shard,
                      strict=args.strict, overwrite=args.overwrite)
    for r in reports:
        for note in r.notes:
            print(f"note: {note}", file=err)
        if r.error:
            print(f"error: {r.error}", file=err)
            continue
        for problem in r.problems:
            print(f"  error: {problem}", file=err)
        bad = [lr for lr in r.lights if lr.status == "error"]
        print(f"{r.stage} -> {r.output}: {len(r.lights) - len(bad)} light(s), "
              f"{r.profiles_distinct} distinct profile(s), {r.profiles_baked} baked"
              + (f", {len(bad)} error(s)" if bad else ""), file=out)
        # each distinct problem once, with the lights that share it (the report keeps every
        # light's own entry): a profile's claim is one line, not one per light that uses it
        for who, text in _grouped((lr.path, lr.message[len(lr.path):]
                                   if lr.message.startswith(lr.path) else f": {lr.message}")
                                  for lr in bad):
            print(f"  error: {who}{text}", file=err)
        for who, text in _grouped((lr.path, f": {w}") for lr in r.lights for w in lr.warnings):
            print(f"  warning: {who}{text}", file=err)
    if args.report:
        from ._atomic import atomic_write_bytes

        layers = {layer for r in reports for layer in r.layers}
        layers |= {os.path.realpath(s) for s in stages}
        if os.path.realpath(args.report) in layers:
            print(f"error: {args.report}: is a layer of an input stage; the report is never "
                  "written over an input (choose another path)", file=err)
            return 1

        doc = {"generator": f"usdies {__version__}", "ok": all(r.ok for r in reports),
               "output": args.output,
               "shard": f"{args.shard[0]}/{args.shard[1]}",
               "stages": [r.to_json() for r in reports],
               "lights": sum(len(r.lights) for r in reports),
               "profiles_baked": sum(r.profiles_baked for r in reports),
               "errors": sum((len(r.to_json()["errors"]) + (1 if r.error else 0))
                             for r in reports)}
        if os.path.isdir(args.report):
            print(f"error: --report {args.report}: is a directory; expected a file name",
                  file=err)
            return 1
        report_dir = os.path.dirname(os.path.abspath(args.report))
        if report_dir == os.path.abspath(args.output):   # a shard with no stage of its own
            os.makedirs(report_dir, exist_ok=True)      # still reports into the output
        # strict JSON: no NaN or Infinity (nothing non-finite reaches a report)
        try:
            atomic_write_bytes(args.report,
                               (json.dumps(doc, indent=2, allow_nan=False) + "\n").encode())
        except UsdiesError as exc:
            print(f"error: --report {exc}", file=err)
            return 1
    return 0 if all(r.ok for r in reports) else 1


GROUP_NAMES = 3
"""Lights named on the line of a problem they share (the rest are counted)."""


def _grouped(items: Iterable[tuple[str, str]]) -> list[tuple[str, str]]:
    """(light path, problem text) pairs as (who, text), one per distinct text in the order
    first met: who is the light's path, or for a text several lights share how many they are
    and the first :data:`GROUP_NAMES` paths."""
    groups: dict[str, list[str]] = {}
    for path, text in items:
        groups.setdefault(text, []).append(path)
    out = []
    for text, paths in groups.items():
        if len(paths) == 1:
            out.append((paths[0], text))
            continue
        more = f" and {len(paths) - GROUP_NAMES:,} more" if len(paths) > GROUP_NAMES else ""
        out.append((f"{len(paths):,} lights ({', '.join(paths[:GROUP_NAMES])}{more})", text))
    return out


def _report_is_ours(path: str) -> bool:
    """True when nothing is at `path`, or a run report usdies wrote (its generator says so;
    a report of a usdies that wrote none has its keys)."""
    if not os.path.lexists(path):
        return True
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except (OSError, ValueError):
        return False
    return isinstance(doc, dict) and (str(doc.get("generator", "")).startswith("usdies ")
                                      or {"ok", "output", "shard", "stages"} <= set(doc))


def _cmd_validate(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from pxr import UsdValidation

    from .usd.layers import open_stage
    from .usd.schema import ensure_registered
    from .usd.validators import validate_stage

    ensure_registered()
    status = 0
    for path in args.stages:
        try:
            stage = open_stage(path)
        except UsdiesError as exc:
            print(str(exc), file=err)
            status = 1
            continue
        errors = validate_stage(stage, builtin=not args.usdies_only)
        n_err = 0
        for e in errors:
            sites = ", ".join(
                str(x.GetProperty().GetPath()) if x.IsProperty() else
                str(x.GetPrim().GetPath()) if x.IsPrim() else (x.GetLayer().identifier
                                                               if x.GetLayer() else "-")
                for x in e.GetSites()) or "-"
            kind = str(e.GetType()).rsplit(".", 1)[-1]
            if _profile_in_package(e):
                kind = "Documented exception"    # the IES files a usdies package carries
            elif e.GetType() == UsdValidation.ValidationErrorType.Error:
                n_err += 1
            print(f"{path}: {kind}: {sites}: {e.GetIdentifier()}: {e.GetMessage()}", file=out)
        if n_err:
            status = 1
        print(f"{path}: {n_err} error(s), {len(errors) - n_err} other finding(s)", file=out)
    return status


def _cmd_farm_template(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from .farm import job_template

    out.write(job_template(shards=args.shards, target=args.target, command=args.command))
    return 0


def _cmd_adopt(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from .usd.adopt import adopt_stage

    status = 0
    for path in args.stages:
        r = adopt_stage(path, args.output, overwrite=args.overwrite)
        if r.error:
            print(f"error: {r.error}", file=err)
            status = 1
            continue
        adopted = [lt for lt in r.lights if lt.status == "adopted"]
        print(f"{path} -> {r.output}: {len(adopted)} IES light(s) adopted", file=out)
        for lt in r.lights:
            if lt.status == "adopted":
                note = f" ({lt.message})" if lt.message else ""
                print(f"  {lt.path}: {lt.file}, photometric:multiplier {lt.multiplier:.6g}"
                      f"{note}", file=out)
            else:
                print(f"  {'error' if lt.status == 'error' else 'skipped'}: {lt.path} "
                      f"({lt.file}): {lt.message}", file=err)
        if not r.ok:
            status = 1
    return status


def _profile_in_package(error: Any) -> bool:
    """USD's file-extension finding on a photometric profile inside a usdz: the one documented
    exception (``usdies package`` carries the renderer-facing IES files on purpose, and with
    --with-profiles the source profiles; USD knows no .ies or .ldt)."""
    from .usd.package import PROFILE_SUFFIXES

    text = str(error.GetMessage()).lower()
    return ("fileextensionvalidator" in str(error.GetIdentifier()).lower()
            and any(f"'{s.lstrip('.')}'" in text for s in PROFILE_SUFFIXES))


def _cmd_package(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from .usd.package import package

    try:
        contents = "profiles" if args.with_profiles else \
            "baked" if args.baked_only else "renderer"
        notes = package(args.stage, args.output, contents=contents, overwrite=args.overwrite)
    except Exception as exc:
        print(f"error: {exc}", file=err)
        return 1
    for note in notes:
        print(f"warning: {args.stage}: {note}", file=err)
    print(f"{args.stage} -> {args.output}", file=out)
    return 0


def _positive(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, not {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected at least 1, not {n}")
    return n


def _shard(text: str) -> tuple[int, int]:
    try:
        i, n = (int(x) for x in text.split("/"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected I/N (e.g. 2/8), not {text!r}") from None
    if not (n >= 1 and 1 <= i <= n):
        raise argparse.ArgumentTypeError(f"expected I/N with 1 <= I <= N, not {text!r}")
    return i, n


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT, e.g. 480x270, not {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError("width and height must be 16 to 8192 pixels")
    return w, h


def _cmd_render_profile(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from .render.profile import render_profile

    try:
        fig = render_profile(read_profile(args.file), args.output)
    except UsdiesError as exc:
        print(f"error: {exc}", file=err)
        return 1
    print(f"{args.file} -> {fig.path}", file=out)
    return 0


def _cmd_render_stage(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    import numpy as np

    from .render.stage import compare, false_colour, render_stage, tone_map, write_rgb

    w, h = args.size
    base, ext = os.path.splitext(args.output)
    ext = ext or ".png"
    try:
        main_render = render_stage(args.stage, width=w, height=h, reference=args.reference,
                                   as_target=args.as_target, time=args.time)
        ref = None
        if args.compare:
            ref = main_render if args.reference else render_stage(args.stage, width=w, height=h,
                                                                  reference=True,
                                                                  time=args.time)
        white_src = ref if ref is not None else main_render
        lit = white_src.luminance[white_src.hit]
        white = float(np.percentile(lit, 99)) if lit.size else 1.0
        write_rgb(base + ext, tone_map(main_render.rgb, white))
        print(f"{args.stage} -> {base + ext}", file=out)
        if ref is not None:
            write_rgb(f"{base}-reference{ext}", tone_map(ref.rgb, white))
            rel = np.where(ref.luminance > 0, np.abs(main_render.luminance - ref.luminance)
                           / np.maximum(ref.luminance, 1e-30), 0.0)
            write_rgb(f"{base}-difference{ext}",
                      false_colour(rel * 100, ref.hit, label="% diff", vmax=5.0))
            c = compare(main_render, ref)
            what = f"as {args.as_target}" if args.as_target else "baked"
            print(f"{args.stage}: {what} vs reference over {c.lit_pixels} lit pixels: "
                  f"RMS relative error {c.rms_relative:.4%}, max {c.max_relative:.4%}",
                  file=out)
        if args.illuminance:
            write_rgb(f"{base}-lux{ext}", false_colour(main_render.illuminance, main_render.hit))
            lux = main_render.illuminance[main_render.hit]
            figures = (f"min {lux.min():.4g} lx, mean {lux.mean():.4g} lx, max {lux.max():.4g} "
                       "lx over lit pixels (distances in metres: metersPerUnit applied)"
                       if lux.size else "no lit pixels")
            print(f"{args.stage} -> {base}-lux{ext}: {figures}", file=out)
    except UsdiesError as exc:
        print(f"error: {args.stage}: {exc}", file=err)
        return 1
    return 0


def _cmd_blender(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from .adapters.blender import build_blend

    try:
        summary = build_blend(args.stage, args.output, python=args.bpy, render=args.render,
                              size=args.size, samples=args.samples, exposure=args.exposure,
                              ies_mode=args.ies_mode, time=args.time)
    except UsdiesError as exc:
        print(f"error: {exc}", file=err)
        return 1
    for miss in summary["unmatched"]:
        print(f"error: {args.stage}: {miss['path']}: not found among the imported objects: "
              f"{miss['reason']}", file=err)
    for skip in summary["skipped"]:
        print(f"  warning: {args.stage}: {skip['path']}: {skip['reason']}", file=err)
    for path in summary["transform_mismatches"]:
        print(f"  warning: {args.stage}: {path}: the imported object is not where the stage "
              "puts the light", file=err)
    print(f"{args.stage} -> {summary['blend']}: IES photometry on {summary['applied']} "
          f"light(s) (manifest {summary['manifest']})"
          + (f", rendered {summary['rendered']}" if summary.get("rendered") else ""), file=out)
    return 1 if summary["unmatched"] else 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``usdies`` command."""
    parser = argparse.ArgumentParser(
        prog="usdies", description="Measured light distributions (IES, EULUMDAT) for USD.")
    parser.add_argument("--version", action="version", version=f"usdies {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("inspect", help="read photometric files and report what they hold")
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
    p.set_defaults(run=_cmd_inspect)
    p = sub.add_parser("process", help="bake photometric lights of stages into an output folder")
    p.add_argument("stages", nargs="*", metavar="STAGE")
    p.add_argument("--files-from", metavar="FILE",
                   help="also process the stages listed in FILE, one path a line ('-': "
                        "standard input; blank lines and # comments skipped)")
    p.add_argument("--shard", type=_shard, default=(1, 1), metavar="I/N",
                   help="process only shard I of N of the stages (1 <= I <= N): the same stage "
                        "always lands in the same shard, whatever the machine; shards may run "
                        "at once into one output folder")
    p.add_argument("-o", "--output", required=True, metavar="OUTDIR",
                   help="output folder: NAME.usda, NAME.photometric.usda and textures/")
    p.add_argument("-j", "--jobs", type=_positive, default=1,
                   help="parallel processes (default 1)")
    p.add_argument("--report", metavar="FILE", help="write a JSON report of the run")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.add_argument("--strict", action="store_true",
                   help="a profile whose claims its data contradict (a declared flux, a pole, "
                        "a downward fraction) fails its lights instead of a warning")
    p.add_argument("--allow-root", action="append", metavar="DIR",
                   help="a folder profiles may also be read from (besides the folders of the "
                        "stage's layers); repeatable")
    p.add_argument("--overwrite", action="store_true",
                   help="replace files in the way of the outputs (and the report) that usdies "
                        "did not write; without it they are never replaced and the stage is "
                        "refused")
    from .usd.interop import DEFAULT_TARGET, TARGETS

    p.add_argument("--layer-format", choices=("auto", "usda", "usdc"), default="auto",
                   help="the override layer's format (default auto: the input's, usdc for a "
                        "binary stage)")
    p.add_argument("--target", choices=tuple(TARGETS), default=DEFAULT_TARGET,
                   help="the renderers the UsdLux inputs (inputs:intensity, the IES file) are "
                        f"written for (default {DEFAULT_TARGET}): "
                        + "; ".join(f"{t.name}: {t.renderers}" for t in TARGETS.values()))
    p.set_defaults(run=_cmd_process)
    p = sub.add_parser("farm", help="run on a render farm: an Open Job Description template")
    fsub = p.add_subparsers(dest="what", required=True)
    fp = fsub.add_parser("template", help="print an OpenJD job template: one task per shard")
    fp.add_argument("--shards", type=_positive, default=8, help="the default shard count")
    fp.add_argument("--target", choices=tuple(TARGETS), default=DEFAULT_TARGET)
    fp.add_argument("--command", default="usdies",
                    help="the usdies executable on the workers (default: usdies on PATH)")
    fp.set_defaults(run=_cmd_farm_template)
    p = sub.add_parser("adopt", help="apply PhotometricLightAPI to UsdLux lights that carry an "
                       "IES file, so that they emit what they did (then run usdies process)")
    p.add_argument("stages", nargs="+", metavar="STAGE")
    p.add_argument("-o", "--output", required=True, metavar="OUTDIR",
                   help="output folder: NAME.usda, NAME.adopted.usda and profiles/")
    p.add_argument("--overwrite", action="store_true",
                   help="replace files in the way of the outputs that usdies did not write")
    p.set_defaults(run=_cmd_adopt)
    p = sub.add_parser("validate", help="run the usdies and USD validators on stages")
    p.add_argument("stages", nargs="+", metavar="STAGE")
    p.add_argument("--usdies-only", action="store_true", help="skip USD's own validators")
    p.set_defaults(run=_cmd_validate)
    p = sub.add_parser("package", help="package a processed stage, its baked textures and the "
                                       "IES files its renderers read (.usdz)")
    p.add_argument("stage", metavar="STAGE")
    p.add_argument("-o", "--output", required=True, metavar="OUT.usdz")
    what = p.add_mutually_exclusive_group()
    what.add_argument("--with-profiles", action="store_true",
                      help="also carry the source profiles, so that usdies can process the "
                           "package again")
    what.add_argument("--baked-only", action="store_true",
                      help="carry the baked textures only, for engines that read the baked "
                           "results alone: no IES file, and inputs:intensity 0 (UsdLux "
                           "renderers show the photometric lights off; a warning says so)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace a file at OUT.usdz that is not a package usdies wrote")
    p.set_defaults(run=_cmd_package)
    p = sub.add_parser("render", help="render a profile's diagrams or a processed stage")
    rsub = p.add_subparsers(dest="what", required=True)
    rp = rsub.add_parser("profile", help="photometric web and polar candela diagram")
    rp.add_argument("file", metavar="FILE")
    rp.add_argument("-o", "--output", required=True, metavar="OUT.png")
    rp.set_defaults(run=_cmd_render_profile)
    rs = rsub.add_parser("stage", help="the stage's photometric lights on its meshes")
    rs.add_argument("stage", metavar="STAGE", help="a stage written by usdies process")
    rs.add_argument("-o", "--output", required=True, metavar="OUT.png")
    rs.add_argument("--size", type=_size, default=(480, 270), metavar="WxH")
    rs.add_argument("--time", type=float, default=None, metavar="T",
                    help="the stage time code to render at (default: the default time)")
    rs.add_argument("--as", dest="as_target", choices=tuple(TARGETS), default=None,
                    help="render what that target's renderers show from the UsdLux inputs "
                         "(the IES file they read, inputs:intensity) instead of the baked "
                         "texture")
    rs.add_argument("--reference", action="store_true",
                    help="light from the full profiles instead of the baked textures")
    rs.add_argument("--compare", action="store_true",
                    help="also render the reference and a difference image; print the errors")
    rs.add_argument("--illuminance", action="store_true",
                    help="also write a false-colour illuminance (lux) map")
    rs.set_defaults(run=_cmd_render_stage)
    p = sub.add_parser("blender", help="import a stage processed for Cycles into Blender with "
                       "its photometry (IES Texture nodes) and save a .blend")
    p.add_argument("stage", metavar="STAGE", help="a stage written by usdies process --target "
                   "cycles")
    p.add_argument("-o", "--output", required=True, metavar="OUT.blend",
                   help="the .blend to write; the manifest goes beside it (OUT.usdies.json)")
    p.add_argument("--bpy", metavar="PYTHON",
                   help="a Python with Blender's bpy module (default: the checkout's "
                        ".venv-bpy/bin/python if it exists, else $USDIES_BPY_PYTHON)")
    p.add_argument("--render", metavar="IMAGE",
                   help="also render the stage camera's view with Cycles (.exr: float, "
                        "scene-linear; else PNG)")
    p.add_argument("--size", type=_size, default=None, metavar="WxH",
                   help="render resolution (default: Blender's, 1920x1080)")
    p.add_argument("--samples", type=int, default=None, help="Cycles samples per pixel")
    p.add_argument("--exposure", type=float, default=None, metavar="STOPS",
                   help="view exposure of the render and the saved scene (lights are in "
                        "physical units: a street at 20 lux wants about +4)")
    p.add_argument("--ies-mode", choices=("internal", "external"), default="internal",
                   help="IES files packed into the .blend (internal, default) or read from "
                        "disk at render time (external)")
    p.add_argument("--time", type=float, default=None, metavar="T",
                   help="an animated stage's time to bring in (default: the default time); "
                        "the lights' values there are applied as constants")
    p.set_defaults(run=_cmd_blender)
    return parser


SIGPIPE_STATUS = 141
"""The exit status when the output's reader has gone (a broken pipe): 128 + SIGPIPE, what a
shell reports for a command that signal ended."""


def _silence(stream: TextIO) -> None:
    """Point the process's standard output at /dev/null when `stream` is it, so that the
    interpreter's last flush finds no broken pipe to complain of ("Exception ignored ...")."""
    if stream is not sys.stdout:
        return
    try:
        fd = stream.fileno()
    except (OSError, ValueError):
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
    finally:
        os.close(devnull)


def main(argv: Sequence[str] | None = None, *, stdout: TextIO | None = None,
         stderr: TextIO | None = None) -> int:
    """Run the command line with `argv` (default: ``sys.argv[1:]``); return the exit status."""
    out = stdout or sys.stdout
    err = stderr or sys.stderr
    parser = build_parser()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            args = parser.parse_args(argv)   # (--help and usage errors to the given streams)
    except SystemExit as exc:  # argparse exits on --help and usage errors
        return int(exc.code) if isinstance(exc.code, int) else 2
    try:
        status: int = args.run(args, out, err)
        out.flush()   # a broken pipe shows here, not in the interpreter's last flush
    except UsdiesError as exc:   # a usage error found past the parser, a file it names
        print(f"error: {exc}", file=err)
        return 1
    except BrokenPipeError:
        # whoever read the output went away (`usdies inspect ... | head`): stop quietly, with
        # the status a shell gives a command that SIGPIPE ended, as other tools do
        _silence(out)
        return SIGPIPE_STATUS
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"error: {where}{exc.strerror or exc}", file=err)
        return 1
    return status
