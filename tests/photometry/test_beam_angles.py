"""Beam and field angles of the main downward lobe, against analytic beams with known angles
and values read by hand off the tables."""

from __future__ import annotations

import math

import numpy as np
import pytest
from corpus import corpus_file, readable_profiles, require_corpus
from scipy.optimize import brentq

import usdies
from usdies import PhotometricType, make_profile
from usdies.photometry import BeamAngles, beam_angles


def rotational(v: np.ndarray, f: object) -> usdies.PhotometricProfile:
    vals = np.array([f(g) for g in v], dtype=float)  # type: ignore[operator]
    return make_profile(v, [0], vals[None, :])


def gaussian(sigma: float, step: float, peak: float = 1000.0) -> usdies.PhotometricProfile:
    v = np.arange(0, 180 + step / 2, step)
    return rotational(v, lambda g: peak * math.exp(-0.5 * (g / sigma) ** 2))


def gaussian_angle(sigma: float, fraction: float) -> float:
    """Full angle where exp(-g^2 / 2 sigma^2) = fraction."""
    return 2 * sigma * math.sqrt(-2 * math.log(fraction))


def cos_n(n: int, step: float) -> usdies.PhotometricProfile:
    v = np.arange(0, 180 + step / 2, step)
    return rotational(v, lambda g: 1000 * math.cos(math.radians(g)) ** n if g < 90 else 0.0)


def cos_n_angle(n: int, fraction: float) -> float:
    """Full angle where cos^n gamma = fraction: 2 arccos(fraction^(1/n))."""
    return 2 * math.degrees(math.acos(fraction ** (1 / n)))


@pytest.mark.parametrize("sigma,step", [(5, 2.5), (10, 5), (10, 2.5), (20, 5), (20, 10)])
def test_gaussian_beams_on_coarse_grids(sigma: float, step: float) -> None:
    """The crossing on the monotone cubic lands within 0.35% of the analytic angle where the
    grid is at most half the beam's sigma; the bilinear reading's field angle runs wide
    (2.2% for step = sigma / 2, the issue's figure), its beam angle less so."""
    p = gaussian(sigma, step)
    for fraction in (0.5, 0.1):
        truth = gaussian_angle(sigma, fraction)
        cubic = beam_angles(p, fraction)
        linear = beam_angles(p, fraction, interpolation="linear")
        assert cubic.c0_c180 == cubic.c90_c270 and cubic.c0_c180_axis == 0.0
        assert cubic.c0_c180 is not None and linear.c0_c180 is not None
        assert abs(cubic.c0_c180 / truth - 1) < 0.0036, (fraction, cubic.c0_c180, truth)
        assert abs(cubic.c0_c180 - truth) < abs(linear.c0_c180 - truth)
        assert linear.c0_c180 > truth                    # chords outside a convex flank
        if fraction == 0.1 and step == sigma / 2:
            assert linear.c0_c180 / truth - 1 == pytest.approx(0.0221, abs=2e-4)
            assert cubic.c0_c180 / truth - 1 == pytest.approx(0.0030, abs=2e-4)


@pytest.mark.parametrize("n,step,tol", [(2, 10, 1e-3), (10, 5, 1e-3), (10, 10, 4e-3),
                                        (50, 2.5, 1e-3), (50, 5, 5e-3)])
def test_cos_n_beams_with_known_half_angles(n: int, step: float, tol: float) -> None:
    """cos^n falls to 50% at arccos(0.5^(1/n)) and to 10% at arccos(0.1^(1/n))."""
    p = cos_n(n, step)
    for fraction in (0.5, 0.1):
        got = beam_angles(p, fraction).c0_c180
        assert got is not None
        assert got / cos_n_angle(n, fraction) - 1 == pytest.approx(0, abs=tol), fraction


def test_a_crossing_on_a_stored_angle_is_exact() -> None:
    """cos^2 is 50% at 45 degrees, a stored angle: 90 degrees exactly on either reading."""
    p = cos_n(2, 5)
    assert beam_angles(p).c0_c180 == pytest.approx(90.0, abs=1e-10)
    assert beam_angles(p, interpolation="linear").c0_c180 == pytest.approx(90.0, abs=1e-10)


def direct_indirect(down: float = 2000.0, up: float = 3000.0) -> usdies.PhotometricProfile:
    """A downward Gaussian lobe (sigma 10) at nadir and a brighter upward one (sigma 20) at
    zenith, on a 2.5-degree grid."""
    v = np.arange(0, 180.1, 2.5)
    return rotational(v, lambda g: down * math.exp(-0.5 * (g / 10) ** 2)
                      + up * math.exp(-0.5 * ((180 - g) / 20) ** 2))


def test_direct_indirect_beam_is_that_of_the_downward_lobe() -> None:
    """The threshold is half the downward lobe's own maximum (2000 cd), not half the upward
    peak (3000 cd), which would read 50% of 3000 on the downward lobe: 2 x 7.59 degrees."""
    p = direct_indirect()
    b = beam_angles(p)
    assert b.c0_c180_peak == pytest.approx(2000.0, rel=1e-6) and b.c0_c180_axis == 0.0
    assert b.c0_c180 == pytest.approx(gaussian_angle(10, 0.5), rel=2e-3)
    assert b.c0_c180_edges == pytest.approx((-b.c0_c180 / 2, b.c0_c180 / 2))
    wrong = 2 * 10 * math.sqrt(2 * math.log(2000 / 1500))
    assert abs(b.c0_c180 - wrong) > 8
    assert beam_angles(p, 0.1).c0_c180 == pytest.approx(gaussian_angle(10, 0.1), rel=2e-3)
    # with the downward lobe dimmer than half the upward peak it still has its beam
    assert beam_angles(direct_indirect(down=500)).c0_c180 == pytest.approx(
        gaussian_angle(10, 0.5), rel=2e-3)


def test_direct_indirect_corpus_file_read_by_hand() -> None:
    """A direct-indirect EULUMDAT file whose upward peak (2729.6 cd at 140 degrees) is nearly
    twice the downward lobe (1410.5394 cd at nadir): on the C0 plane the table gives 802.3 cd
    at 35 and 677.1 at 40 degrees, so 50% of the lobe (705.2697 cd) falls between them (38.9
    on the bilinear reading; the quadrant symmetry makes C180 the same) where the old
    definition, at 50% of the upward peak, reported 10.9 degrees."""
    p = usdies.read_profile(corpus_file("123VincentB__eulumdat-plot/"
                                        "data__input__sample_18_isym4.ldt"))
    c0 = p.candela[0]
    v = list(p.vertical_angles)
    assert (c0[v.index(35)], c0[v.index(40)]) == pytest.approx((802.3, 677.1), abs=0.06)
    assert p.max_candela == pytest.approx(2729.6, abs=0.06)
    half = c0[0] / 2
    hand = 2 * (35 + 5 * (c0[v.index(35)] - half) / (c0[v.index(35)] - c0[v.index(40)]))
    lin = beam_angles(p, interpolation="linear")
    assert lin.c0_c180_peak == c0[0] and lin.c0_c180 == pytest.approx(hand, abs=1e-9)
    b = beam_angles(p)
    assert b.c0_c180 == pytest.approx(77.89, abs=0.01) and b.c90_c270 == pytest.approx(77.80,
                                                                                        abs=0.01)
    assert abs(b.c0_c180 - hand) < 0.3 and b.c0_c180_axis == 0.0


def test_batwing_is_measured_about_its_peak() -> None:
    """Two wings at +-30 degrees (sigma 8) and almost nothing at nadir: the beam is the wing
    around the largest maximum (the C0 one of two equal), 2 sigma sqrt(2 ln 2) wide about
    30 degrees, as the IES/CIE rule for beams off nadir measures it. With a shallow dip (the
    curve above the threshold through nadir) it spans both wings to their outer crossings."""
    v = np.arange(0, 180.1, 2.0)

    def wings(g: float, at: float, sigma: float) -> float:
        return 1000 * (math.exp(-0.5 * ((g - at) / sigma) ** 2)
                       + math.exp(-0.5 * ((g + at) / sigma) ** 2))

    deep = rotational(v, lambda g: wings(g, 30, 8))
    b = beam_angles(deep)
    assert b.c0_c180_axis == 30.0
    assert b.c0_c180 == pytest.approx(gaussian_angle(8, 0.5), rel=2e-3)
    lo, hi = b.c0_c180_edges  # type: ignore[misc]
    assert lo == pytest.approx(30 - gaussian_angle(8, 0.5) / 2, abs=0.05)
    assert hi == pytest.approx(30 + gaussian_angle(8, 0.5) / 2, abs=0.05)
    shallow = rotational(v, lambda g: wings(g, 20, 14))
    f = shallow.candela[0]
    assert f[0] / f.max() > 0.6                            # the dip stays above 50%
    s = beam_angles(shallow)
    outer = brentq(lambda g: wings(g, 20, 14) - 0.5 * float(f.max()), 20, 80)
    assert s.c0_c180_edges == pytest.approx((-outer, outer), abs=0.02)


def type_b_flood() -> usdies.PhotometricProfile:
    """A type B floodlight aimed 20 degrees up V (towards C0), sigma 15 in V and 30 in H."""
    v = np.arange(-90.0, 90.5, 5.0)
    h = np.arange(-90.0, 90.5, 5.0)
    vv, hh = np.meshgrid(v, h)
    cd = 3000.0 * np.exp(-0.5 * ((vv - 20.0) / 15.0) ** 2 - 0.5 * (hh / 30.0) ** 2)
    return make_profile(v, h, cd, photometric_type=PhotometricType.B)


def test_tilted_flood_measured_about_its_axis_and_each_plane_against_its_own_maximum() -> None:
    """C0-C180 runs along V through the beam axis: the beam is 2 x 15 sqrt(2 ln 2) wide about
    20 degrees (the intensity at nadir, 41% of the peak, is outside it). C90-C270 runs along H
    at V = 0, where the plane's maximum is 3000 exp(-0.5 (20/15)^2) at nadir: its beam is the
    H lobe's, 2 x 30 sqrt(2 ln 2), relative to that."""
    b = beam_angles(type_b_flood())
    assert b.c0_c180_axis == 20.0 and b.c0_c180_peak == pytest.approx(3000.0)
    assert b.c0_c180 == pytest.approx(gaussian_angle(15, 0.5), rel=3e-3)
    assert b.c90_c270_axis == 0.0
    assert b.c90_c270_peak == pytest.approx(3000 * math.exp(-0.5 * (20 / 15) ** 2))
    assert b.c90_c270 == pytest.approx(gaussian_angle(30, 0.5), rel=3e-3)
    f = beam_angles(type_b_flood(), 0.1)
    assert f.c0_c180 == pytest.approx(gaussian_angle(15, 0.1), rel=3e-3)


@pytest.mark.parametrize("ptype", [PhotometricType.A, PhotometricType.B])
def test_types_a_and_b_read_the_same_beam_as_type_c(ptype: PhotometricType) -> None:
    """A round beam centred on nadir, exp(-angle^2 / 2 sigma^2) with cos(angle) = cos H cos V,
    tabulated in a type A or B file's own angles: the angles of the type C file."""
    a = np.arange(-90.0, 90.5, 2.5)
    hh, vv = np.meshgrid(np.radians(a), np.radians(a), indexing="ij")
    angle = np.degrees(np.arccos(np.cos(hh) * np.cos(vv)))
    p = make_profile(a, a, 1000 * np.exp(-0.5 * (angle / 10) ** 2), photometric_type=ptype)
    b = beam_angles(p)
    want = beam_angles(gaussian(10, 2.5)).c0_c180
    assert b.c0_c180 == pytest.approx(want, abs=1e-6)
    assert b.c90_c270 == pytest.approx(want, abs=1e-6)


def test_planes_without_a_downward_lobe() -> None:
    up = make_profile([90, 120, 150, 180], [0], [[0, 200, 600, 1000]])
    assert beam_angles(up) == BeamAngles(0.5, None, None)
    # light below the horizontal only rising towards an upward lobe: no lobe there
    rising = make_profile([0, 45, 90, 135, 180], [0], [[10, 50, 200, 600, 1000]])
    assert beam_angles(rising).c0_c180 is None
    # spill under 1% of the peak below the horizontal is no beam
    spill = make_profile([0, 30, 60, 90, 135, 180], [0], [[5, 8, 3, 0, 400, 1000]])
    assert beam_angles(spill).c0_c180 is None
    # a plane outside a partial set of planes is dark
    part = make_profile([0, 30, 60, 90], [20, 40, 60], [[100, 50, 10, 0]] * 3)
    pb = beam_angles(part)
    assert pb.c0_c180 is None and pb.c90_c270 is None


def test_zero_at_nadir_with_a_ring_below_the_horizontal_has_a_beam() -> None:
    ring = make_profile([0, 15, 30, 45, 60, 90], [0], [[0, 300, 1000, 300, 0, 0]])
    b = beam_angles(ring)
    assert b.c0_c180_axis == 30.0 and b.c0_c180 is not None
    assert 15 < b.c0_c180_edges[0] < 30 < b.c0_c180_edges[1] < 45  # type: ignore[index]


def test_wide_distributions_end_at_the_data_or_at_zenith() -> None:
    iso = make_profile([0, 90, 180], [0], [[100, 100, 100]])
    assert beam_angles(iso).c0_c180 == 360.0 and beam_angles(iso).c0_c180_edges == (-180, 180)
    hemi = make_profile([0, 45, 90], [0], [[100, 100, 100]])       # nothing measured above
    assert beam_angles(hemi).c0_c180 == 180.0


def test_asymmetric_planes_add_their_half_angles() -> None:
    """A full 0-360 set whose C0 half is twice as wide as its C180 half: the beam is the sum
    of the two half-angles, each that of its own half-plane's Gaussian."""
    v = np.arange(0, 180.1, 1.0)
    h = np.arange(0, 360, 30.0)
    widths = np.where(np.cos(np.radians(h)) >= 0, 12.0, 6.0)
    table = 1000 * np.exp(-0.5 * (v[None, :] / widths[:, None]) ** 2)
    p = make_profile(v, h, table)
    b = beam_angles(p)
    half = math.sqrt(2 * math.log(2))
    assert b.c0_c180_edges == pytest.approx((-6 * half, 12 * half), abs=0.01)
    assert b.c0_c180 == pytest.approx(18 * half, abs=0.02)


def test_call_and_return_type_unchanged() -> None:
    p = gaussian(10, 1)
    beam, field = beam_angles(p), beam_angles(p, 0.1)
    assert isinstance(beam, BeamAngles) and (beam.fraction, field.fraction) == (0.5, 0.1)
    assert beam.c0_c180 is not None and field.c90_c270 is not None
    for bad in (0.0, 1.0, -0.5, 2.0):
        with pytest.raises(ValueError, match="fraction"):
            beam_angles(p, bad)
    with pytest.raises(ValueError, match="interpolation"):
        beam_angles(p, interpolation="spline")


def test_every_corpus_profile_gets_a_lobe_or_none() -> None:
    """On every readable corpus profile: a beam inside its field, both about the same lobe,
    its edges on either side of its axis, within the plane."""
    require_corpus()
    count = 0
    for path, p in readable_profiles():
        if p.max_candela <= 0:
            continue
        b, f = beam_angles(p), beam_angles(p, 0.1)
        for plane in ("c0_c180", "c90_c270"):
            width, fw = getattr(b, plane), getattr(f, plane)
            if width is None:
                assert fw is None, path.name
                continue
            axis, (lo, hi) = getattr(b, plane + "_axis"), getattr(b, plane + "_edges")
            flo, fhi = getattr(f, plane + "_edges")
            assert -180 <= flo <= lo <= axis <= hi <= fhi <= 180, (path.name, plane)
            assert 0 <= width <= fw <= 360 and abs(axis) < 90
            assert getattr(b, plane + "_peak") >= 0.01 * p.max_candela
        count += 1
    assert count >= 280
