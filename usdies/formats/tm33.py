"""ANSI/IES TM-33 luminaire XML: TM-33-18 (= ATLA S001 = UNI 11733; root ``<IESTM33>``,
``<Version>`` 1.0 or 1.1) and TM-33-23 (root ``<IESTM33-22>``), read; TM-33-23 written.

What is read, per ``Emitter``: its luminous intensity (``LuminousData/LuminousIntensity``,
``IntData h="..." v="..."`` elements holding candela, times the ``Multiplier``; ``Symm``
checked against the stored angles), ``LuminousFlux`` (lm), ``ColorTemperature`` (K: fixed,
or ``Min``/``Max``), ``Duv``, ``CIE_CRI`` (``Ra``, ``R9``), TM-30 ``Rf``/``Rg``,
``SpectralData`` (``PwrData w="nm"``), ``EmissionAreas`` (faces ``Top``/``Bottom``: length x
width; ``C0``/``C180``: length x height; ``C90``/``C270``: width x height; ``Diameter`` for a
round one; metres) and ``EmitterCenter`` (``X``, ``Y``, ``Z``, metres). TM-33's ``h`` is the
horizontal (C) angle and ``v`` the vertical angle from nadir (gamma): CIE type C, usdies' own
convention, so the angles are taken as they are; a file that states type A or B photometry is
refused. Several emitters give one profile, their far-field sum about the luminaire's centre
(on their common grid, or resampled bilinearly onto the union of their grids, with a
diagnostic), and each emitter is listed in ``profile.luminaire.emitters``.

Radiant-only (W/sr) and photon-only (umol/s/sr) files are refused, never read as candela.
The XML is parsed with the standard library's expat; a document type declaration (and so any
entity declaration) is refused before it can expand anything.
"""

from __future__ import annotations

import itertools
import math
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, NoReturn
from xml.parsers import expat
from xml.sax.saxutils import escape, quoteattr

import numpy as np
import numpy.typing as npt

from ..errors import WriteError
from ..luminaire import Colour, Emitter, LampSet, Luminaire, LuminousOpening, luminous_opening
from ..profile import (
    Multipliers,
    PhotometricProfile,
    PhotometricType,
    Severity,
    Symmetry,
    make_profile,
)
from .limits import MAX_ANGLES, MAX_CANDELA, MAX_VALUES
from .registry import Format, register_format
from .report import Reporter
from .source import Source, load_source

__all__ = ["read_tm33", "sniff_tm33", "write_tm33"]

ROOTS = {"IESTM33": "TM-33-18", "IESTM33-22": "TM-33-23"}
"""Root element names and the edition each stands for."""

_HEAD = re.compile(
    rb"\A\s*(?:<\?xml[^>]*\?>\s*)?(?:(?:<!--.*?-->|<\?.*?\?>)\s*)*<([A-Za-z_][\w.:-]*)", re.S)


# -- the XML tree ------------------------------------------------------------------------


@dataclass
class _Node:
    """One XML element: local name (prefix dropped), attributes, text, children, its line
    and its path from the root (``IESTM33/Emitter[2]/LuminousData``)."""

    tag: str
    attrib: dict[str, str]
    line: int
    path: str
    text: str = ""
    children: list[_Node] = field(default_factory=list)

    def find(self, *names: str) -> _Node | None:
        """The first child whose name is one of `names` (case-insensitive)."""
        low = {n.lower() for n in names}
        for c in self.children:
            if c.tag.lower() in low:
                return c
        return None

    def findall(self, *names: str) -> list[_Node]:
        low = {n.lower() for n in names}
        return [c for c in self.children if c.tag.lower() in low]

    def walk(self) -> Iterator[_Node]:
        yield self
        for c in self.children:
            yield from c.walk()


def _local(name: str) -> str:
    return name.rpartition(":")[2]


def _parse(data: bytes, rep: Reporter) -> _Node:
    """The element tree of `data`; ParseError naming the line for malformed XML, a DOCTYPE or
    an entity declaration, or more elements than :data:`MAX_VALUES`."""
    parser = expat.ParserCreate()
    stack: list[_Node] = []
    roots: list[_Node] = []
    counts: list[dict[str, int]] = [{}]
    text: list[list[str]] = []
    total = [0]

    def refuse(what: str) -> NoReturn:
        rep.fail(f"{what} declaration refused: TM-33 files need none, and entities can "
                 "expand without bound", line=parser.CurrentLineNumber, code="xml-doctype")

    def start(name: str, attrs: dict[str, str]) -> None:
        total[0] += 1
        if total[0] > MAX_VALUES:
            rep.fail(f"more than {MAX_VALUES} XML elements", line=parser.CurrentLineNumber,
                     code="too-many-values", limit=True)
        tag = _local(name)
        n = counts[-1][tag] = counts[-1].get(tag, 0) + 1
        parent = stack[-1].path + "/" if stack else ""
        node = _Node(tag, {_local(k): v for k, v in attrs.items()}, parser.CurrentLineNumber,
                     f"{parent}{tag}" + (f"[{n}]" if n > 1 else ""))
        (stack[-1].children if stack else roots).append(node)
        stack.append(node)
        counts.append({})
        text.append([])

    def end(name: str) -> None:
        node = stack.pop()
        counts.pop()
        node.text = "".join(text.pop()).strip()

    def chars(data: str) -> None:
        if text:
            text[-1].append(data)

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = chars
    parser.StartDoctypeDeclHandler = lambda *a: refuse("document type (DOCTYPE)")
    parser.EntityDeclHandler = lambda *a: refuse("ENTITY")
    try:
        parser.Parse(data, True)
    except expat.ExpatError as exc:
        rep.fail(f"malformed XML: {expat.ErrorString(exc.code)} (expected well-formed TM-33 "
                 "XML)", line=exc.lineno, code="xml-malformed")
    if not roots:
        rep.fail("no XML element (expected a TM-33 root <IESTM33> or <IESTM33-22>)", line=1,
                 code="empty")
    return roots[0]


# -- reading ------------------------------------------------------------------------------


def sniff_tm33(head: bytes) -> bool:
    """True when the document's root element is ``IESTM33`` or ``IESTM33-22``."""
    if head.startswith(b"\xef\xbb\xbf"):
        head = head[3:]
    elif head[:2] in (b"\xff\xfe", b"\xfe\xff"):
        try:
            head = head.decode("utf-16", errors="ignore").encode("utf-8")
        except UnicodeError:
            return False
    m = _HEAD.match(head)
    return m is not None and _local(m.group(1).decode("ascii", "replace")) in ROOTS


def _number(node: _Node | None, rep: Reporter, what: str, *, text: str | None = None,
            attr: str | None = None) -> float | None:
    """The finite number `node` holds (its text, or its attribute `attr`); None for a missing
    or empty element, ParseError naming the element for anything else."""
    if node is None:
        return None
    raw = node.attrib.get(attr) if attr is not None else (node.text if text is None else text)
    if raw is None or not raw.strip():
        if attr is not None:
            rep.fail(f"{node.path}: expected the attribute {attr}= ({what})", line=node.line,
                     code="missing-attribute")
        return None
    try:
        value = float(raw)
    except ValueError:
        rep.fail(f"{node.path}{'@' + attr if attr else ''}: expected a number ({what}), "
                 f"found {raw.strip()[:40]!r}", line=node.line, code="not-a-number")
    if not math.isfinite(value):
        rep.fail(f"{node.path}: expected a finite number ({what}), found {raw.strip()!r}",
                 line=node.line, code="not-finite")
    return value


def _child_number(node: _Node | None, rep: Reporter, what: str, *names: str) -> float | None:
    if node is None:
        return None
    return _number(node.find(*names), rep, what)


def _text(node: _Node | None, *names: str) -> str | None:
    if node is None:
        return None
    c = node.find(*names)
    return c.text if c is not None and c.text else None


_TYPE_WORDS = ("GonioType", "GoniometerType", "PhotometricType", "PhotometryType")
_SYMM = {
    "none": Symmetry.NONE, "full": Symmetry.NONE, "asymmetric": Symmetry.NONE,
    "0-360": Symmetry.NONE, "rotational": Symmetry.ROTATIONAL, "axial": Symmetry.ROTATIONAL,
    "symmetric": Symmetry.ROTATIONAL, "quadrant": Symmetry.QUADRANT, "0-90": Symmetry.QUADRANT,
    "bilateral": Symmetry.BILATERAL_0_180, "bi-lateral": Symmetry.BILATERAL_0_180,
    "0-180": Symmetry.BILATERAL_0_180, "90-270": Symmetry.BILATERAL_90_270,
}
"""``Symm`` words (lower case, blanks and underscores dropped) and the symmetry they name."""
_SYMM_WORD = {Symmetry.NONE: "0-360", Symmetry.ROTATIONAL: "Rotational",
              Symmetry.QUADRANT: "0-90", Symmetry.BILATERAL_0_180: "0-180",
              Symmetry.BILATERAL_90_270: "90-270"}


def _photometric_type(nodes: list[_Node], rep: Reporter) -> None:
    """Refuse a file that states type A or B photometry (TM-33 intensity is type C)."""
    for node in nodes:
        for n in node.walk():
            if n.tag.lower() in {w.lower() for w in _TYPE_WORDS} and n.text:
                word = n.text.upper().replace("CIE", "").replace("TYPE", "")
                word = word.strip(" -_")
                if word in ("A", "B"):
                    rep.fail(f"{n.path}: states type {word} photometry; usdies reads TM-33 "
                             "intensity as type C (h: C plane, v: gamma from nadir) only",
                             line=n.line, code="photometric-type")
                if word != "C":
                    rep.note("photometric-type", Severity.WARNING,
                             f"{n.path}: unknown photometric type {n.text!r}; read as type C",
                             line=n.line)


@dataclass(frozen=True)
class _Table:
    """One emitter's intensity table as read."""

    h: npt.NDArray[np.float64]
    """Horizontal (C) angles, degrees, increasing."""
    v: npt.NDArray[np.float64]
    """Vertical angles (gamma from nadir), degrees, increasing."""
    cd: npt.NDArray[np.float64]
    """Candela, multiplier applied, shape (len(h), len(v))."""
    multiplier: float
    """The ``Multiplier`` read, dimensionless (1 when absent)."""


def _intensity(em: _Node, rep: Reporter) -> _Table:
    """The luminous intensity table of the emitter `em`; refuses radiant- or photon-only
    data and a missing table, naming the element."""
    data = em.find("LuminousData")
    table = data.find("LuminousIntensity") if data is not None else em.find("LuminousIntensity")
    if table is None:
        other = [n for n in em.walk() if n.tag.lower() in (
            "radiometricdata", "radiantintensity", "radiantdata", "photondata",
            "photonintensity", "photonfluxdata", "quantumdata")]
        if other:
            kind = "photon" if any("photon" in n.tag.lower() or "quantum" in n.tag.lower()
                                   for n in other) else "radiant"
            rep.fail(f"{em.path}: holds {kind} data only ({other[0].tag}, "
                     f"{'umol/s/sr' if kind == 'photon' else 'W/sr'}); usdies needs luminous "
                     "intensity (LuminousData/LuminousIntensity in candela)",
                     line=other[0].line, code="not-luminous")
        rep.fail(f"{em.path}: expected LuminousData/LuminousIntensity (the luminous "
                 "intensity in candela)", line=em.line, code="missing-intensity")
    points = table.findall("IntData")
    if not points:
        rep.fail(f"{table.path}: expected IntData elements (h=, v= and the candela)",
                 line=table.line, code="missing-intdata")
    mult = _child_number(table, rep, "the candela multiplier", "Multiplier")
    if mult is None:
        mult = _child_number(data, rep, "the candela multiplier", "Multiplier")
    mult = 1.0 if mult is None else mult
    if mult <= 0:
        m = table.find("Multiplier") or (data.find("Multiplier") if data else None)
        rep.fail(f"{m.path if m else table.path}: expected a multiplier above 0, found "
                 f"{mult:g}", line=m.line if m else table.line, code="bad-multiplier")
    values: dict[tuple[float, float], float] = {}
    for p in points:
        h = _number(p, rep, "the horizontal angle, degrees", attr="h")
        v = _number(p, rep, "the vertical angle, degrees", attr="v")
        cd = _number(p, rep, "the luminous intensity, cd")
        assert h is not None and v is not None
        if cd is None:
            rep.fail(f"{p.path}: expected the candela as the element's text", line=p.line,
                     code="missing-candela")
        if not (0.0 <= v <= 180.0 and -360.0 < h <= 360.0):
            rep.fail(f"{p.path}: angles h={h:g}, v={v:g} out of range (expected 0..360 and "
                     "0..180 degrees)", line=p.line, code="angle-range")
        if cd < 0:
            rep.note("negative-candela", Severity.ERROR, f"{p.path}: {cd:g} cd set to 0",
                     line=p.line)
            cd = 0.0
        if cd * mult > MAX_CANDELA:
            rep.fail(f"{p.path}: {cd * mult:g} cd is above {MAX_CANDELA:g}", line=p.line,
                     code="candela-too-large", limit=True)
        if (h, v) in values:
            rep.note("duplicate-angle", Severity.WARNING,
                     f"{p.path}: h={h:g}, v={v:g} given again; the last value kept",
                     line=p.line)
        values[(h % 360.0 if h < 0 else h, v)] = cd
    hs = sorted({k[0] for k in values})
    vs = sorted({k[1] for k in values})
    if len(hs) > MAX_ANGLES or len(vs) > MAX_ANGLES:
        rep.fail(f"{table.path}: more than {MAX_ANGLES} angles", line=table.line,
                 code="too-many-angles", limit=True)
    if len(values) != len(hs) * len(vs):
        missing = next((h, v) for h in hs for v in vs if (h, v) not in values)
        rep.fail(f"{table.path}: the IntData do not form a full grid: no value at h="
                 f"{missing[0]:g}, v={missing[1]:g} (expected one IntData per h and v)",
                 line=table.line, code="missing-intdata")
    grid = np.array([[values[(h, v)] for v in vs] for h in hs], dtype=np.float64) * mult
    out = _Table(np.array(hs), np.array(vs), grid, mult)
    symm = table.find("Symm") or (data.find("Symm") if data else None) or em.find("Symm")
    if symm is not None and symm.text:
        key = symm.text.lower().replace(" ", "").replace("_", "")
        named = _SYMM.get(key)
        from ..profile import horizontal_symmetry
        have = horizontal_symmetry(out.h, PhotometricType.C)
        if named is None:
            rep.note("unknown-symmetry", Severity.WARNING,
                     f"{symm.path}: unknown Symm {symm.text!r}; the stored angles "
                     f"({have.value}) decide", line=symm.line)
        elif named is not have:
            rep.note("symmetry-mismatch", Severity.WARNING,
                     f"{symm.path}: Symm {symm.text!r} says {named.value} but the stored "
                     f"angles are {have.value}; the stored angles decide", line=symm.line)
    return out


_FACES = {"top": "lw", "bottom": "lw", "c0": "lh", "c180": "lh", "c90": "wh", "c270": "wh"}


def _opening(em: _Node, rep: Reporter) -> LuminousOpening | None:
    """The emitter's luminous opening from its ``EmissionAreas`` (metres): faces Top/Bottom
    length x width, C0/C180 length x height, C90/C270 width x height; a ``Diameter`` makes a
    face round. A box of faces gives a rectangular opening with sides."""
    areas = em.find("EmissionAreas", "EmissionArea")
    if areas is None:
        return None
    w = ln = h = 0.0
    round_lw = round_v = False
    faces = [c for c in areas.children if c.tag.lower() in _FACES]
    for face in faces:
        dims = _FACES[face.tag.lower()]
        d = _child_number(face, rep, "a diameter, m", "Diameter")
        if d is not None:
            if dims == "lw":
                w, ln, round_lw = max(w, d), max(ln, d), True
            else:
                h, round_v = max(h, d), True
                if dims == "lh":
                    ln = max(ln, d)
                else:
                    w = max(w, d)
            continue
        a = _child_number(face, rep, "a length, m", "Length" if dims[0] == "l" else "Width")
        b = _child_number(face, rep, "a size, m", "Width" if dims[1] == "w" else "Height")
        for name, x in ((dims[0], a), (dims[1], b)):
            if x is None:
                continue
            if x < 0:
                rep.fail(f"{face.path}: expected sizes of 0 m or more, found {x:g}",
                         line=face.line, code="bad-opening")
            if name == "l":
                ln = max(ln, x)
            elif name == "w":
                w = max(w, x)
            else:
                h = max(h, x)
    if not faces:
        return None
    if round_lw and not round_v:
        return luminous_opening(-w, -ln, h)
    if round_v and not round_lw and (w == 0 or ln == 0):
        return luminous_opening(-w, -ln, -h) if w or ln else luminous_opening(-w, 0, -h)
    return luminous_opening(w, ln, h)


def _centre(em: _Node, rep: Reporter) -> tuple[float, float, float] | None:
    c = em.find("EmitterCenter", "EmitterCentre")
    if c is None:
        return None
    xyz = []
    for axis in ("X", "Y", "Z"):
        value = _child_number(c, rep, f"the {axis} position, m", axis)
        if value is None and axis.lower() in c.attrib:
            value = _number(c, rep, f"the {axis} position, m", attr=axis.lower())
        if value is None and axis in c.attrib:
            value = _number(c, rep, f"the {axis} position, m", attr=axis)
        xyz.append(0.0 if value is None else value)
    return (xyz[0], xyz[1], xyz[2])


@dataclass(frozen=True)
class _Extras:
    """What an emitter states that :class:`Colour` has no field for."""

    duv: float | None
    r9: float | None
    cct_min: float | None
    cct_max: float | None


def _colour(em: _Node, rep: Reporter) -> tuple[Colour, _Extras]:
    ct = em.find("ColorTemperature", "ColourTemperature", "CCT")
    fixed = lo = hi = None
    if ct is not None:
        if ct.children:
            fixed = _child_number(ct, rep, "a colour temperature, K", "Fixed", "Nominal", "CCT")
            lo = _child_number(ct, rep, "a colour temperature, K", "Min", "Minimum")
            hi = _child_number(ct, rep, "a colour temperature, K", "Max", "Maximum")
        else:
            fixed = _number(ct, rep, "the colour temperature, K")
    duv = _child_number(em, rep, "Duv", "Duv")
    cri = em.find("CIE_CRI", "CRI", "ColorRendering")
    ra = _child_number(cri, rep, "CIE Ra", "Ra")
    r9 = _child_number(cri, rep, "CIE R9", "R9")
    tm30 = em.find("TM30", "TM-30", "IES_TM30")
    rf = _child_number(tm30, rep, "TM-30 Rf", "Rf")
    rg = _child_number(tm30, rep, "TM-30 Rg", "Rg")
    spectrum: list[tuple[float, float]] = []
    sd = em.find("SpectralData")
    if sd is not None:
        pwr = sd.findall("PwrData")
        if not pwr:
            rep.fail(f"{sd.path}: expected PwrData elements (w= and the relative power)",
                     line=sd.line, code="missing-pwrdata")
        for p in pwr:
            w = _number(p, rep, "the wavelength, nm", attr="w")
            value = _number(p, rep, "the relative spectral power")
            assert w is not None
            if value is None:
                rep.fail(f"{p.path}: expected the spectral power as the element's text",
                         line=p.line, code="missing-pwrdata")
            spectrum.append((w, value))
        spectrum.sort()
        if any(a[0] == b[0] for a, b in itertools.pairwise(spectrum)):
            rep.fail(f"{sd.path}: a wavelength given twice", line=sd.line,
                     code="duplicate-wavelength")
    x = _child_number(em, rep, "CIE x", "CIE_x", "x")
    y = _child_number(em, rep, "CIE y", "CIE_y", "y")
    colour = Colour(fixed, ra, rf, rg, (x, y) if x is not None and y is not None else None,
                    tuple(spectrum))
    return colour, _Extras(duv, r9, lo, hi)


def _fmt(x: float) -> str:
    return repr(float(x)) if x != int(x) or abs(x) >= 1e15 else str(int(x))


def read_tm33(source: Source | str | os.PathLike[str] | bytes, *,
              strict: bool = False) -> PhotometricProfile:
    """Read an IES TM-33 XML file (TM-33-18 / ATLA S001 / UNI 11733, TM-33-23).

    Raises:
        ParseError: malformed XML, a DOCTYPE, another root, a radiant- or photon-only file,
            type A/B photometry, a missing or incomplete ``IntData`` table... (the message
            names the element path, the line is the element's).
    """
    src = source if isinstance(source, Source) else load_source(source)
    data = src.data
    rep = Reporter(data, src.path, strict)
    root = _parse(data, rep)
    edition = ROOTS.get(root.tag)
    if edition is None:
        rep.fail(f"root element <{root.tag}>: expected <IESTM33> (TM-33-18) or <IESTM33-22> "
                 "(TM-33-23)", line=root.line, code="not-tm33")
    version_text = _text(root, "Version") or _text(root.find("Header"), "Version")
    version = edition + (f" {version_text}" if version_text else "")
    if edition == "TM-33-18" and version_text and version_text not in ("1.0", "1.1"):
        rep.note("unknown-version", Severity.WARNING,
                 f"{root.path}/Version: {version_text!r}; read as TM-33-18 1.0/1.1",
                 line=root.line)
    emitters = root.findall("Emitter")
    if not emitters:
        lum = root.find("Luminaire")
        emitters = lum.findall("Emitter") if lum is not None else []
    if not emitters:
        rep.fail(f"{root.path}: expected at least one Emitter", line=root.line,
                 code="missing-emitter")
    equipment = [n for n in (root.find("Equipment"),) if n is not None]
    _photometric_type(equipment + emitters, rep)
    header = root.find("Header")
    tables = [_intensity(em, rep) for em in emitters]
    h, v, cd = _combine(tables, emitters, rep)
    listed: list[Emitter] = []
    keywords: list[tuple[str, str]] = []
    names = {"MANUFAC": _text(header, "Manufacturer"), "LUMCAT": _text(header, "CatalogNumber"),
             "LUMINAIRE": _text(header, "Description")}
    keywords += [(k, x) for k, x in names.items() if x]
    total_flux = 0.0
    fluxes_known = True
    watts = 0.0
    colours: list[Colour] = []
    for i, (em, table) in enumerate(zip(emitters, tables, strict=True), start=1):
        colour, extras = _colour(em, rep)
        colours.append(colour)
        flux = _child_number(em, rep, "the luminous flux, lm", "LuminousFlux", "RatedLumens")
        if flux is None:
            fluxes_known = False
        else:
            total_flux += flux
        quantity = _child_number(em, rep, "the quantity", "Quantity")
        count = 1 if quantity is None else int(quantity)
        wattage = _child_number(em, rep, "the input power, W", "InputWattage", "InputWatts")
        watts += wattage or 0.0
        cct = colour.correlated_colour_temperature
        lamps = LampSet(count, _text(em, "Description", "CatalogNumber") or "", flux,
                        f"{_fmt(cct)}K" if cct is not None else "",
                        _fmt(colour.colour_rendering_index)
                        if colour.colour_rendering_index is not None else "",
                        wattage or 0.0)
        listed.append(Emitter(_text(em, "ID", "Id", "Name") or "", _opening(em, rep),
                              _centre(em, rep), lamps, colour))
        tag = "" if len(emitters) == 1 else f"_{i}"
        for key, x in (("_TM33_DUV", extras.duv), ("_TM33_R9", extras.r9),
                       ("_TM33_CCT_MIN", extras.cct_min), ("_TM33_CCT_MAX", extras.cct_max),
                       ("_TM33_MULTIPLIER", None if table.multiplier == 1 else
                        table.multiplier)):
            if x is not None:
                keywords.append((key + tag, _fmt(x)))
    luminaire = Luminaire(
        names["LUMINAIRE"], names["MANUFAC"], names["LUMCAT"],
        tuple(e.lamps for e in listed if e.lamps is not None), None,
        total_flux if fluxes_known else None,
        colour=colours[0] if len(colours) == 1 else None, emitters=tuple(listed))
    mult = tables[0].multiplier if len(tables) == 1 else 1.0
    opening = listed[0].opening if len(listed) == 1 else None
    signed = opening.signed if opening is not None else (0.0, 0.0, 0.0)
    profile = make_profile(
        v, h, cd, lumens_per_lamp=None, lamp_count=len(emitters), input_watts=watts,
        opening=signed, keywords=tuple(keywords), format="tm33", version=version,
        source_path=src.path, content=src.data, diagnostics=tuple(rep.diagnostics),
        luminaire=luminaire)
    if mult != 1.0:
        import dataclasses

        profile = dataclasses.replace(profile, multipliers=Multipliers(
            mult, 1.0, None, None, None, 1.0, mult))
    return profile


def _combine(tables: list[_Table], emitters: list[_Node],
             rep: Reporter) -> tuple[Any, Any, Any]:
    """The emitters' far-field sum: on their common grid, else resampled bilinearly (with
    usdies' own sampling of each emitter, symmetry honoured) onto the union of the grids."""
    first = tables[0]
    if all(np.array_equal(t.h, first.h) and np.array_equal(t.v, first.v) for t in tables):
        return first.h, first.v, sum((t.cd for t in tables[1:]), first.cd.copy())
    from ..photometry.interpolation import intensity_at
    from ..profile import horizontal_symmetry

    v = np.unique(np.concatenate([t.v for t in tables]))
    syms = {horizontal_symmetry(t.h, PhotometricType.C) for t in tables}
    if syms == {Symmetry.ROTATIONAL}:
        h = np.array([0.0])
    elif len(syms) == 1 and len({(t.h[0], t.h[-1]) for t in tables}) == 1:
        h = np.unique(np.concatenate([t.h for t in tables]))
    else:  # different symmetries: the whole circle, every emitter's planes and mirrors
        planes = np.concatenate([t.h for t in tables] + [np.array([0.0, 360.0])])
        planes = np.concatenate([planes, 360.0 - planes, (180.0 - planes) % 360.0,
                                 (180.0 + planes) % 360.0])
        h = np.unique(np.round(planes[(planes >= 0) & (planes <= 360)], 9))
    hh, vv = np.meshgrid(h, v, indexing="ij")
    cd = np.zeros(hh.shape)
    for t in tables:
        part = make_profile(t.v, t.h, t.cd)
        cd += intensity_at(part, hh, vv)
    rep.note("emitter-grids-resampled", Severity.INFO,
             f"the {len(tables)} emitters' intensity grids differ; each resampled bilinearly "
             f"onto the union grid ({h.size} x {v.size} angles) and summed",
             line=emitters[0].line)
    return h, v, np.maximum(cd, 0.0)


# -- writing ------------------------------------------------------------------------------


def write_tm33(profile: PhotometricProfile, path: str | os.PathLike[str]) -> None:
    """Write `profile` as a TM-33-23 file (root ``<IESTM33-22>``, version 1.1) that reads back
    to equal angles and candela (every multiplier folded: ``Multiplier`` 1), with one
    ``Emitter`` holding the whole distribution and the luminaire's names, flux, colour and
    opening; the per-emitter metadata of a several-emitter profile is not written. Angles and
    candela with the shortest digits that read back exactly; atomically.

    Raises:
        WriteError: type A or B photometry (TM-33 intensity is type C).
    """
    if profile.photometric_type is not PhotometricType.C:
        raise WriteError(f"TM-33 holds type C photometry; this profile is type "
                         f"{profile.photometric_type.name}", path)
    lum = profile.luminaire
    em = lum.emitters[0] if len(lum.emitters) == 1 else None
    colour = em.colour if em is not None and em.colour is not None else lum.colour
    out = ['<?xml version="1.0" encoding="UTF-8"?>', "<IESTM33-22>", "  <Version>1.1</Version>",
           "  <Header>"]
    for tag, value in (("Manufacturer", lum.manufacturer), ("CatalogNumber", lum.catalogue_number),
                       ("Description", lum.name)):
        if value:
            out.append(f"    <{tag}>{escape(value)}</{tag}>")
    out += ["  </Header>", "  <Emitter>"]
    if em is not None and em.name:
        out.append(f"    <ID>{escape(em.name)}</ID>")
    if em is not None and em.lamps is not None:
        if em.lamps.lamp_type:
            out.append(f"    <Description>{escape(em.lamps.lamp_type)}</Description>")
        if em.lamps.count != 1:
            out.append(f"    <Quantity>{em.lamps.count}</Quantity>")
    flux = em.lamps.flux if em is not None and em.lamps is not None else lum.luminaire_flux
    if flux is not None:
        out.append(f"    <LuminousFlux>{_fmt(flux)}</LuminousFlux>")
    if profile.input_watts:
        out.append(f"    <InputWattage>{_fmt(profile.input_watts)}</InputWattage>")
    kw = dict(profile.keywords)
    if colour is not None:
        cct = colour.correlated_colour_temperature
        lo, hi = kw.get("_TM33_CCT_MIN"), kw.get("_TM33_CCT_MAX")
        if cct is not None or lo or hi:
            out.append("    <ColorTemperature>")
            out += [f"      <{t}>{escape(x)}</{t}>" for t, x in (
                ("Fixed", _fmt(cct) if cct is not None else None), ("Min", lo), ("Max", hi)) if x]
            out.append("    </ColorTemperature>")
        if kw.get("_TM33_DUV"):
            out.append(f"    <Duv>{escape(kw['_TM33_DUV'])}</Duv>")
        ra, r9 = colour.colour_rendering_index, kw.get("_TM33_R9")
        if ra is not None or r9:
            out.append("    <CIE_CRI>" + (f"<Ra>{_fmt(ra)}</Ra>" if ra is not None else "")
                       + (f"<R9>{escape(r9)}</R9>" if r9 else "") + "</CIE_CRI>")
        if colour.tm30_rf is not None or colour.tm30_rg is not None:
            out.append("    <TM30>" + "".join(f"<{t}>{_fmt(x)}</{t}>" for t, x in (
                ("Rf", colour.tm30_rf), ("Rg", colour.tm30_rg)) if x is not None) + "</TM30>")
        if colour.chromaticity is not None:
            out.append(f"    <CIE_x>{_fmt(colour.chromaticity[0])}</CIE_x>"
                       f"<CIE_y>{_fmt(colour.chromaticity[1])}</CIE_y>")
        if colour.spectrum:
            out.append("    <SpectralData>")
            out += [f'      <PwrData w="{_fmt(w)}">{_fmt(p)}</PwrData>' for w, p in colour.spectrum]
            out.append("    </SpectralData>")
    opening = em.opening if em is not None else profile.opening
    if opening is not None and opening.shape != "point":
        out += _write_opening(opening)
    if em is not None and em.position is not None:
        xyz = "".join(f"<{a}>{_fmt(x)}</{a}>" for a, x in zip("XYZ", em.position, strict=True))
        out.append(f"    <EmitterCenter>{xyz}</EmitterCenter>")
    out += ["    <LuminousData>", "      <LuminousIntensity>",
            "        <GonioType>C</GonioType>",
            f"        <Symm>{_SYMM_WORD.get(profile.symmetry, 'None')}</Symm>",
            "        <Multiplier>1</Multiplier>"]
    for hi_, h in enumerate(profile.horizontal_angles):
        for vi, v in enumerate(profile.vertical_angles):
            out.append(f'        <IntData h={quoteattr(_fmt(h))} v={quoteattr(_fmt(v))}>'
                       f"{_fmt(profile.candela[hi_, vi])}</IntData>")
    out += ["      </LuminousIntensity>", "    </LuminousData>", "  </Emitter>", "</IESTM33-22>"]
    from .._atomic import atomic_write_bytes

    atomic_write_bytes(os.fspath(path), ("\n".join(out) + "\n").encode("utf-8"))


def _write_opening(o: LuminousOpening) -> list[str]:
    """``EmissionAreas`` for an opening: the bottom face (round for circular shapes), and the
    C0 and C90 faces where it has a height."""
    out = ["    <EmissionAreas>"]
    if o.shape in ("circular", "vertical-cylinder"):
        out.append(f"      <Bottom><Diameter>{_fmt(o.width)}</Diameter></Bottom>")
    else:
        out.append(f"      <Bottom><Length>{_fmt(o.length)}</Length>"
                   f"<Width>{_fmt(o.width)}</Width></Bottom>")
    if o.height and o.shape != "circular":
        out.append(f"      <C0><Length>{_fmt(o.length)}</Length>"
                   f"<Height>{_fmt(o.height)}</Height></C0>")
        out.append(f"      <C90><Width>{_fmt(o.width)}</Width>"
                   f"<Height>{_fmt(o.height)}</Height></C90>")
    out.append("    </EmissionAreas>")
    return out


FORMAT = register_format(Format(
    name="tm33", title="IES TM-33",
    description="IES TM-33 XML (TM-33-18 / ATLA S001 / UNI 11733, TM-33-23)",
    suffixes=(".tm33",), sniff=sniff_tm33, read=read_tm33, write=write_tm33))
"""IES TM-33 in the format registry. ``.xml`` is not claimed (the registry chooses by suffix
alone and would take every XML file): a TM-33 file named ``.xml`` is found by its root
element."""
