"""Declared fluxes: what the file says of its lamps and its luminaire, beside what the table
integrates to (:func:`usdies.photometry.luminous_flux`). Lumens; no arithmetic on the table.
"""

from __future__ import annotations

from ..profile import PhotometricProfile

__all__ = ["lamp_flux", "luminaire_flux"]


def lamp_flux(profile: PhotometricProfile) -> float | None:
    """The flux of the bare lamps as the file declares it, lumens (before the luminaire's
    losses; what relative photometry is normalised to): the luminaire metadata's
    (:attr:`~usdies.luminaire.Luminaire.lamp_flux`: EULUMDAT the first lamp set's total
    flux, its magnitude, further lamp sets being alternative equipment for the same
    luminaire, never summed, as the reader converts cd/klm with the first set only; IES lamp
    count x lumens per lamp), else lamp count x lumens per lamp. None for absolute
    photometry (IES lumens per lamp -1, a negative EULUMDAT lamp count) and whenever the file
    gives no lumens per lamp (a EULUMDAT file without lamp sets or with 0 lamps).
    """
    if profile.lumens_per_lamp is None:
        return None
    declared = profile.luminaire.lamp_flux
    return profile.lamp_count * profile.lumens_per_lamp if declared is None else declared


def luminaire_flux(profile: PhotometricProfile) -> float | None:
    """The luminaire's output as the file declares it, lumens (the luminaire metadata's
    :attr:`~usdies.luminaire.Luminaire.luminaire_flux`): for EULUMDAT, the light output
    ratio LORL (percent) / 100 x the first lamp set's flux (its magnitude), the flux that
    :func:`luminous_flux` of the table should come close to. None for EULUMDAT files without
    lamp sets and for IES files: LM-63 has no keyword for a luminaire's lumens (vendor
    keywords such as ``[_TOTALLUMINAIRELUMENS]`` are kept in ``profile.keywords`` but not read
    as one; in the corpus they appear in radiometric files, where the figure is not lumens).
    """
    return profile.luminaire.luminaire_flux
