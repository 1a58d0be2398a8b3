"""Types A and B resampled to type C (what the bake and the renderer-facing files take), and
what that costs against the original. Numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..profile import PhotometricProfile, PhotometricType, make_profile
from .flux import luminous_flux, sphere_from_unit_square
from .grid import mirrored_v
from .interpolation import intensity_at

__all__ = ["ResamplingCost", "as_type_c", "resampling_error"]


def as_type_c(profile: PhotometricProfile, *, step: float = 0.5,
              interpolation: str = "linear") -> PhotometricProfile:
    """A type C profile resampled from a type A or B one (the same profile if already C).

    The exact coordinate change (:func:`native_angles`) maps each point of a type C grid with
    `step`-degree spacing in gamma and C (0-360, no symmetry assumed) to the file's own angles,
    where the intensity is interpolated (`interpolation`, see :func:`intensity_at`).
    :func:`resampling_error` measures what this costs (a :class:`ResamplingCost`).
    """
    if profile.photometric_type is PhotometricType.C:
        return profile
    g = np.arange(0.0, 180.0 + step / 2, step)
    c = np.arange(0.0, 360.0 + step / 2, step)
    # The measured region of a type A/B file ends on great circles: V = +-90 is the horizon
    # (gamma 90), V = 0 the plane across the polar axis (C90-C270 for type B, C0-C180 for A).
    # A node just past each edge keeps the drop sharp instead of a ramp one step wide.
    eps = 1e-6 * step
    v = profile.vertical_angles
    g = np.union1d(g, [90.0 + eps]) if abs(abs(v[-1]) - 90.0) < 1e-9 or abs(v[0] + 90.0) < 1e-9 \
        else g
    if (abs(v[0]) < 1e-9 and not mirrored_v(profile)) or abs(v[-1]) < 1e-9:
        edges = (90.0, 270.0) if profile.photometric_type is PhotometricType.B else (0.0, 180.0)
        extra = [(e + s) % 360.0 for e in edges for s in (-eps, eps)]
        c = np.union1d(c, extra)
        g = np.union1d(g, [eps])  # that plane passes through nadir: keep its edge sharp there
    table = intensity_at(profile, c[:, None], g[None, :], interpolation=interpolation)
    return make_profile(g, c, table, lamp_count=profile.lamp_count,
                        lumens_per_lamp=profile.lumens_per_lamp,
                        input_watts=profile.input_watts, opening=profile.opening.signed,
                        keywords=profile.keywords, tilt=profile.tilt,
                        luminaire=profile.luminaire)


@dataclass(frozen=True)
class ResamplingCost:
    """What converting a type A/B profile to type C costs (a measurement, not an exception:
    what :func:`resampling_error` returns)."""

    rms: float
    """RMS intensity difference over lit directions, fraction of the peak candela."""
    max: float
    """Largest intensity difference on the test directions, fraction of the peak candela."""
    flux: float
    """Relative difference of the exact fluxes, (converted - original) / original."""


def resampling_error(profile: PhotometricProfile, converted: PhotometricProfile, *,
                     samples: int = 200_000, seed: int = 0,
                     interpolation: str = "linear") -> ResamplingCost:
    """Compare a converted profile with its original at `samples` uniform random directions
    (the same `seed` gives the same result): how far the intensities and the flux moved, both
    read with `interpolation` (see :func:`intensity_at`)."""
    rng = np.random.default_rng(seed)
    c, g = sphere_from_unit_square(rng.random(samples), rng.random(samples))
    a = intensity_at(profile, c, g, interpolation=interpolation)
    b = intensity_at(converted, c, g, interpolation=interpolation)
    peak = profile.max_candela or 1.0
    lit = (a > 0.01 * peak) | (b > 0.01 * peak)
    d = (b - a)[lit]
    rms = float(np.sqrt(np.mean(d * d))) / peak if d.size else 0.0
    f0 = luminous_flux(profile, interpolation=interpolation).value
    f1 = luminous_flux(converted, interpolation=interpolation).value
    return ResamplingCost(rms, float(np.abs(b - a).max()) / peak,
                           (f1 - f0) / f0 if f0 else 0.0)
