"""What a photometric file claims about itself, checked against its own data.

Readers check the format; this checks the photometry. A file declares fluxes (EULUMDAT's
light output ratio x lamp flux, IES lumens per lamp x lamps, a ``[_ABSOLUTELUMENS]``
keyword), a downward flux fraction (EULUMDAT), and one intensity at each pole that every
plane shares; real files get these wrong (one lamp's lumens declared for a 60-LED set, a
symmetry flag that triples the flux, nadir values 28% apart between planes). Each check
gives a :class:`~usdies.profile.Diagnostic` of severity WARNING with its code:

============================== ==========================================================
``declared-flux-mismatch``     the integrated flux differs from the declared luminaire
                               flux (EULUMDAT LORL x lamp flux, ``[_ABSOLUTELUMENS]``) by
                               more than :data:`FLUX_TOLERANCE`
``flux-above-lamp-flux``       relative photometry (IES) emits more than its lamps: the
                               integrated flux exceeds lamps x lumens per lamp by more than
                               :data:`FLUX_TOLERANCE` (no luminaire does)
``flux-far-below-lamp-flux``   relative photometry emits under :data:`LAMP_FLOOR` of its
                               lamps' flux (the lumens per lamp are likely a module's, or
                               wrong)
``pole-inconsistent``          the planes disagree at gamma 0 or 180 by more than
                               :data:`POLE_TOLERANCE` of the pole's largest value (one
                               direction, several intensities)
``downward-fraction-mismatch`` EULUMDAT's DFF differs from the data's downward share by
                               more than :data:`DFF_TOLERANCE` percentage points
``lamp-flux-zero``             relative photometry with 0 lumens (per lamp, or a 0 flux
                               lamp set): nothing to scale by
============================== ==========================================================

Numpy only: the flux is the exact integral of the bilinear interpolant
(:func:`usdies.photometry.luminous_flux`).
"""

from __future__ import annotations

import numpy as np

from .photometry import lamp_flux, luminaire_flux, luminous_flux, mean_over_c
from .profile import Diagnostic, PhotometricProfile, PhotometricType, Severity

__all__ = ["DFF_TOLERANCE", "FLUX_TOLERANCE", "LAMP_FLOOR", "POLE_TOLERANCE", "check_claims",
           "downward_fraction"]

FLUX_TOLERANCE = 0.02
"""Relative difference between a declared and the integrated flux that is reported (2%)."""
LAMP_FLOOR = 0.10
"""Relative photometry passing less than this share of its lamps' flux is reported."""
POLE_TOLERANCE = 0.05
"""Spread of the planes' values at a pole, as a share of the largest, that is reported; poles
whose largest value is under 1% of the profile's peak are not judged (noise)."""
DFF_TOLERANCE = 2.0
"""Percentage points between EULUMDAT's downward flux fraction and the data's."""


def downward_fraction(profile: PhotometricProfile) -> float | None:
    """The share of the flux emitted below the horizontal (gamma 0 to 90 degrees), percent,
    of the bilinear interpolant (type C only; None for other types or a dark profile)."""
    if profile.photometric_type is not PhotometricType.C:
        return None
    mean = mean_over_c(profile)
    g = np.linspace(0.0, 180.0, 36001)
    m = np.interp(g, profile.vertical_angles, mean, left=0.0, right=0.0)
    f = m * np.sin(np.radians(g))
    step = np.radians(g[1] - g[0])
    half = 18000
    down = float(np.sum(f[:half] + f[1:half + 1]) * step / 2)
    total = float(np.sum(f[:-1] + f[1:]) * step / 2)
    return None if total <= 0 else 100.0 * down / total


def _note(code: str, message: str) -> Diagnostic:
    return Diagnostic(code, Severity.WARNING, None, None, message)


def _absolute_lumens(profile: PhotometricProfile) -> float | None:
    for key, value in profile.keywords:
        if key.upper() == "_ABSOLUTELUMENS":
            try:
                v = float(value.split()[0])
            except (ValueError, IndexError):
                return None
            return v if v > 0 else None
    return None


def check_claims(profile: PhotometricProfile, flux: float | None = None
                 ) -> tuple[Diagnostic, ...]:
    """The file's claims that its data contradict (see the module notes), in the order of
    the table there. `flux`: the profile's integrated flux, lumens, when already known."""
    found: list[Diagnostic] = []
    if flux is None:
        flux = luminous_flux(profile).value
    lum = profile.luminaire
    relative = profile.lumens_per_lamp is not None
    lamps = lamp_flux(profile)
    if relative and (lamps is None or lamps <= 0):
        # a flux declared for the lamp set as a whole (EULUMDAT), else per lamp (IES)
        by_set = bool(lum.lamp_sets) and lum.lamp_sets[0].lumens_per_lamp is None
        found.append(_note("lamp-flux-zero", "relative photometry with 0 lumens "
                           + ("in its first lamp set" if by_set else
                              f"({profile.lamp_count} lamp(s) x {profile.lumens_per_lamp:g} "
                              "lm)") + ": the candela have nothing to be relative to"))
    declared = luminaire_flux(profile)
    source = "LORL x lamp flux" if lum.light_output_ratio is not None else \
        "the luminaire's declared flux"
    if declared is None:
        declared, source = _absolute_lumens(profile), "[_ABSOLUTELUMENS]"
    if declared is not None and declared > 0 and flux > 0 \
            and abs(flux / declared - 1) > FLUX_TOLERANCE:
        found.append(_note("declared-flux-mismatch",
                           f"the data integrate to {flux:.6g} lm, {flux / declared:.3g} x the "
                           f"{declared:.6g} lm the file declares ({source}); beyond "
                           f"{FLUX_TOLERANCE:.0%}"))
    # the lamps are what the data answer to where no luminaire flux is declared (IES)
    if lum.luminaire_flux is None and relative and lamps is not None and lamps > 0 \
            and flux > 0:
        ratio = flux / lamps
        if ratio > 1 + FLUX_TOLERANCE:
            found.append(_note("flux-above-lamp-flux",
                               f"the data integrate to {flux:.6g} lm, {ratio:.3g} x the "
                               f"{lamps:.6g} lm of its lamps ({profile.lamp_count} x "
                               f"{profile.lumens_per_lamp:g} lm): a luminaire cannot emit more "
                               "than its lamps"))
        elif ratio < LAMP_FLOOR:
            found.append(_note("flux-far-below-lamp-flux",
                               f"the data integrate to {flux:.6g} lm, {ratio:.3g} x the "
                               f"{lamps:.6g} lm of its lamps: under {LAMP_FLOOR:.0%}, the "
                               "lumens per lamp may be wrong"))
    found.extend(_poles(profile))
    if lum.downward_flux_fraction is not None:
        share = downward_fraction(profile)
        if share is not None and abs(share - lum.downward_flux_fraction) > DFF_TOLERANCE:
            found.append(_note("downward-fraction-mismatch",
                               f"the file's downward flux fraction is "
                               f"{lum.downward_flux_fraction:g}%, the data's {share:.1f}%"))
    return tuple(found)


def _poles(profile: PhotometricProfile) -> list[Diagnostic]:
    if profile.photometric_type is not PhotometricType.C or profile.candela.shape[0] < 2:
        return []
    peak = float(profile.candela.max())
    out = []
    for pole in (0.0, 180.0):
        at = np.nonzero(profile.vertical_angles == pole)[0]
        if at.size == 0:
            continue
        values = profile.candela[:, at[0]]
        top = float(values.max())
        if top <= 0.01 * peak:
            continue
        spread = (top - float(values.min())) / top
        if spread > POLE_TOLERANCE:
            lo = float(profile.horizontal_angles[int(np.argmin(values))])
            hi = float(profile.horizontal_angles[int(np.argmax(values))])
            out.append(_note("pole-inconsistent",
                             f"at gamma {pole:g} (one direction) the planes give "
                             f"{float(values.min()):.6g} cd (C{lo:g}) to {top:.6g} cd "
                             f"(C{hi:g}), {spread:.1%} apart; beyond {POLE_TOLERANCE:.0%}"))
    return out
