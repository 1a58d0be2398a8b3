"""Build IES and EULUMDAT texts for tests, with every layout choice a parameter."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt


def ies_text(
    *,
    version: str | None = "IESNA:LM-63-2002",
    keywords: Sequence[str] = ("[TEST] T1", "[MANUFAC] ACME"),
    tilt: str = "TILT=NONE",
    tilt_records: Sequence[float] = (),
    lamps: float = 1,
    lumens: float = 1000,
    multiplier: float = 1,
    vertical: Sequence[float] = (0, 45, 90),
    horizontal: Sequence[float] = (0,),
    candela: Sequence[Sequence[float]] | None = None,
    ptype: int = 1,
    units: int = 2,
    dims: Sequence[float] = (0, 0, 0),
    ballast: float = 1,
    third: float = 1,
    watts: float = 10,
    per_line: int = 10,
    sep: str = " ",
    eol: str = "\n",
    trailer: str = "",
) -> str:
    """An IES file; numbers after the TILT line are wrapped `per_line` to a line."""
    if candela is None:
        candela = [[100.0 * (i + 1) + j for j in range(len(vertical))]
                   for i in range(len(horizontal))]
    head = [version] if version is not None else []
    head += list(keywords)
    head.append(tilt)
    nums: list[float] = list(tilt_records)
    nums += [lamps, lumens, multiplier, len(vertical), len(horizontal), ptype, units, *dims]
    nums += [ballast, third, watts]
    nums += list(vertical) + list(horizontal)
    for row in candela:
        nums += list(row)
    text = [_num(x) for x in nums]
    body = [sep.join(text[i:i + per_line]) for i in range(0, len(text), per_line)]
    return eol.join(head + body) + eol + trailer


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(float(x))


def ldt_text(
    *,
    isym: int = 1,
    mc: int = 1,
    dc: float = 0,
    c_angles: Sequence[float] | None = None,
    gammas: Sequence[float] = (0, 45, 90),
    values: Sequence[float] | None = None,
    lamp_sets: Sequence[tuple[int, str, float, str, str, float]] = (
        (1, "LED", 1000.0, "3000K", "80", 12.0),),
    conversion: float = 1.0,
    lor: float = 80.0,
    comma: bool = False,
    eol: str = "\n",
    area: tuple[float, float] = (100.0, 50.0),
    trailer: Sequence[str] = (),
) -> str:
    """A EULUMDAT file; `values` are the stored cd/klm intensities plane after plane."""
    if c_angles is None:
        c_angles = [i * 360.0 / mc for i in range(mc)]
    stored = {0: mc, 1: 1, 2: mc // 2 + 1, 3: mc // 2 + 1, 4: mc // 4 + 1}[isym]
    if values is None:
        values = [float(10 * p + g) for p in range(stored) for g in range(len(gammas))]

    def f(x: float) -> str:
        s = _num(x)
        return s.replace(".", ",") if comma else s

    lines = ["ACME Lighting", "1", str(isym), str(mc), f(dc), str(len(gammas)), "0",
             "REP-1", "Test Luminaire", "LUM-001", "test.ldt", "2026-12-13 tester",
             "300", "100", "50", f(area[0]), f(area[1]), "0", "0", "0", "0",
             "100", f(lor), f(conversion), "0", str(len(lamp_sets))]
    for count, ltype, flux, colour, cri, watts in lamp_sets:
        lines += [str(count), ltype, f(flux), colour, cri, f(watts)]
    lines += [f(0.5 + 0.05 * i) for i in range(10)]
    lines += [f(c) for c in c_angles]
    lines += [f(g) for g in gammas]
    lines += [f(v) for v in values]
    lines += list(trailer)
    return eol.join(lines) + eol


# -- large tables, built at C speed --------------------------------------------------------
def _angles(n: int, step: float) -> tuple[bytes, npt.NDArray[np.float64]]:
    """n angles 0, step, 2 step, ... written with 4 decimals, and what they read as (float()
    of each text: a reference that owes nothing to the readers)."""
    texts = ["%.4f" % (k * step) for k in range(n)]
    return " ".join(texts).encode(), np.array([float(t) for t in texts])


def _rows(nv: int, wide: bool) -> tuple[list[bytes], npt.NDArray[np.float64]]:
    """Two rows of nv candela values as text (a line each) and their values, (2, nv). `wide`:
    6.6 characters a value on average (123.45 and 12.34), so that 10 million of them come
    near the 64 MiB file limit; else 2 to 4 (0 to 999)."""
    if wide:
        texts = [["%.2f" % (100 + (3 * v + r) % 900 + 0.25 * r) if v % 5 < 3 else
                  "%.2f" % (10 + (7 * v + r) % 90 + 0.5) for v in range(nv)] for r in (0, 1)]
    else:
        texts = [[str((7 * v + 13 * r) % 1000) for v in range(nv)] for r in (0, 1)]
    return ([(" ".join(t) + "\n").encode() for t in texts],
            np.array([[float(x) for x in t] for t in texts]))


def ies_grid(nv: int, nh: int, *, wide: bool = False) -> tuple[bytes, npt.NDArray[np.float64],
                                                                npt.NDArray[np.float64],
                                                                npt.NDArray[np.float64]]:
    """A type C LM-63-2002 file of `nv` vertical x `nh` horizontal angles (up to 100,000
    each), built by repeating bytes, not a Python loop per value: 10 million values take a
    fraction of a second. Vertical angles are k x 0.0018 x (100,000 // nv) degrees (0 to
    under 180), horizontal k x 0.0036 x (100,000 // nh) (0 to under 360); the candela rows
    alternate between two (see `_rows`). Returns (data, vertical, horizontal, rows): the
    candela of horizontal angle h is ``rows[h % 2]``."""
    vtext, vert = _angles(nv, 0.0018 * (100_000 // nv))
    htext, horiz = _angles(nh, 0.0036 * (100_000 // nh))
    (a, b), rows = _rows(nv, wide)
    head = (b"IESNA:LM-63-2002\n[TEST] grid\n[MANUFAC] usdies tests\nTILT=NONE\n"
            b"1 -1 1 %d %d 1 2 0 0 0\n1 1 10\n" % (nv, nh))
    body = (a + b) * (nh // 2) + (a if nh % 2 else b"")
    return head + vtext + b"\n" + htext + b"\n" + body, vert, horiz, rows


def ldt_grid(mc: int, ng: int) -> tuple[bytes, npt.NDArray[np.float64],
                                        npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """A EULUMDAT file without symmetry (Isym 0) of `mc` C planes x `ng` gamma angles (up to
    100,000 each), one value a line, built by repeating bytes. C angles are k x 0.0036 x
    (100,000 // mc) degrees, gamma angles k x 0.0018 x (100,000 // ng); 1000 lm and a
    conversion factor of 1, so that cd/klm read as candela. Returns (data, C angles, gamma
    angles, rows): the intensities of plane c are ``rows[c % 2]``."""
    ctext, c_angles = _angles(mc, 0.0036 * (100_000 // mc))
    gtext, gammas = _angles(ng, 0.0018 * (100_000 // ng))
    (a, b), rows = _rows(ng, False)
    a, b = a.replace(b" ", b"\n"), b.replace(b" ", b"\n")
    lines = [b"usdies tests", b"0", b"0", b"%d" % mc, b"0", b"%d" % ng, b"0", b"grid", b"grid",
             b"1", b"grid.ldt", b"tests", b"100", b"100", b"10", b"100", b"100", b"0", b"0",
             b"0", b"0", b"100", b"100", b"1", b"0", b"1", b"1", b"LED", b"1000", b"3000K",
             b"80", b"10", *([b"0.5"] * 10)]
    body = (a + b) * (mc // 2) + (a if mc % 2 else b"")
    return (b"\n".join(lines) + b"\n" + ctext.replace(b" ", b"\n") + b"\n"
            + gtext.replace(b" ", b"\n") + b"\n" + body, c_angles, gammas, rows)
