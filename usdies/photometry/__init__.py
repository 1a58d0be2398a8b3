"""Photometry on the sphere: sample a profile in any direction and integrate its luminous flux.

Convention (the light's frame, as UsdLux lights emit along -Z): vertical angle gamma = 0 is
-Z (nadir), gamma = 180 is +Z; the C0 half-plane points to +X and C90 to +Y, so

    d(C, gamma) = (sin gamma cos C, sin gamma sin C, -cos gamma).

The intensity between the stored angles is bilinear in (C, gamma) on the file's own (uneven)
grid, after expanding the stored half or quadrant by the profile's symmetry. It is zero outside
the measured vertical range and, for a PARTIAL horizontal range, outside the measured planes:
never clamp-extended, never extrapolated. Bilinear is what an engine sampling a texture sees,
so it is the default everywhere; ``interpolation="cubic"`` (:func:`intensity_at`,
:func:`intensity`, :func:`luminous_flux`, the bake) reads the same table with a separable
monotone cubic instead, nearer a smooth beam on a coarse grid (and what Cycles' cubic reading
of an IES file is closer to). Beam and field angles are found on that smooth reading.

One module per job, each importing only numpy and its neighbours here:

* ``grid``: the file's grid shared by every reading (folding by symmetry, planes closed at 360,
  cells and fractions, native angles of types A and B, blocks of rows, the TILT factor);
* ``interpolation``: the bilinear reading (:func:`intensity_at`, :func:`intensity_grid`,
  :func:`intensity`, :func:`max_intensity`);
* ``cubic``: the cubic reading and its integrals (:class:`~usdies.photometry.cubic.Cubic`);
* ``flux``: :func:`luminous_flux` four ways, :func:`projected_flux`, :func:`mean_over_c`;
* ``declared``: the fluxes the file declares (:func:`lamp_flux`, :func:`luminaire_flux`);
* ``beam``: :func:`beam_angles`;
* ``resample``: types A and B to type C (:func:`as_type_c`, :func:`resampling_error`).

This package re-exports the names other code uses (``from usdies.photometry import ...``);
the shared steps other modules need (the bake's) are public names of the modules above.

Cost: every function here takes time and memory proportional to the candela table (plus its
own fixed number of sample directions): large tables are processed in blocks of rows
(:data:`usdies.photometry.grid.BLOCK_VALUES` values at a time, read there), so no temporary is
ever a multiple of the table.

Needs numpy only, the cubic reading included (scipy for the Sobol method, imported when used).
"""

from __future__ import annotations

# public before the split but not in __all__ (re-exported all the same, by the "as" form)
from .beam import BEAM_LIT as BEAM_LIT
from .beam import BeamAngles, beam_angles
from .declared import lamp_flux, luminaire_flux
from .flux import FLUX_METHODS as FLUX_METHODS
from .flux import FluxResult, luminous_flux, mean_over_c, projected_flux
from .grid import BLOCK_VALUES as BLOCK_VALUES
from .grid import INTERPOLATIONS, closed_planes, interp_axis, native_angles, tilt_factor
from .interpolation import intensity, intensity_grid, max_intensity
from .interpolation import intensity_at as intensity_at
from .resample import ResamplingCost, as_type_c, resampling_error

__all__ = [
    "INTERPOLATIONS",
    "BeamAngles",
    "FluxResult",
    "ResamplingCost",
    "as_type_c",
    "beam_angles",
    "closed_planes",
    "intensity",
    "intensity_grid",
    "interp_axis",
    "lamp_flux",
    "luminaire_flux",
    "luminous_flux",
    "max_intensity",
    "mean_over_c",
    "native_angles",
    "projected_flux",
    "resampling_error",
    "tilt_factor",
]
