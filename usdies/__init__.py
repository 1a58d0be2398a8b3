"""usdies: measured light distributions (IES LM-63, EULUMDAT) for USD pipelines.

Data flows one way: file -> :func:`read_profile` -> :class:`PhotometricProfile` -> (sampled,
integrated, baked) -> USD attributes. Importing usdies needs numpy only, and so do reading,
sampling and integrating profiles (tests/formats/test_install.py holds it to that in an
environment of numpy alone). Of the other dependencies, two are tried at import where
installed: pxr.Plug, to register the USD schema before any stage is opened, and fastnumbers,
the readers' faster number conversion; scipy, colour-science, OpenImageIO, tqdm and the rest of
pxr are imported by the functions that use them (writing an image and the Sobol flux method
name the missing package in an errors.MissingDependencyError)."""

from __future__ import annotations

from ._version import __version__
from .bake import BakeChoice, BakeResult, bake_profile, choose_bake
from .errors import (
    FormatError,
    FormatPluginError,
    FormatPluginWarning,
    LimitError,
    ParseError,
    UsdiesError,
    WriteError,
)
from .formats import (
    FORMATS,
    format_for_path,
    format_names,
    read_profile,
    write_ies,
    write_ldt,
    write_profile,
)
from .luminaire import Colour, Emitter, Luminaire
from .photometry import (
    INTERPOLATIONS,
    BeamAngles,
    FluxResult,
    beam_angles,
    intensity,
    intensity_at,
    lamp_flux,
    luminaire_flux,
    luminous_flux,
    max_intensity,
)
from .profile import (
    Diagnostic,
    EulumdatHeader,
    LampSet,
    LengthUnit,
    LuminousOpening,
    Multipliers,
    PhotometricProfile,
    PhotometricType,
    Severity,
    Symmetry,
    Tilt,
    make_profile,
)


def _register_usd_schema() -> None:
    """Register PhotometricLightAPI with USD now, before any stage builds the schema registry.

    Only pxr.Plug is imported here; the check that USD really knows the schema (it cannot if
    the registry was built before this ran) happens on first use of usdies.usd, so importing
    usdies never builds the registry itself. Without pxr, parsing and photometry still work.
    """
    try:
        import pxr.Plug  # noqa: F401
    except ImportError:
        return
    from .usd.schema import register

    register()


_register_usd_schema()

__all__ = [
    "FORMATS",
    "INTERPOLATIONS",
    "BakeChoice",
    "BakeResult",
    "BeamAngles",
    "Colour",
    "Diagnostic",
    "Emitter",
    "EulumdatHeader",
    "FluxResult",
    "FormatError",
    "FormatPluginError",
    "FormatPluginWarning",
    "LampSet",
    "LengthUnit",
    "LimitError",
    "Luminaire",
    "LuminousOpening",
    "Multipliers",
    "ParseError",
    "PhotometricProfile",
    "PhotometricType",
    "Severity",
    "Symmetry",
    "Tilt",
    "UsdiesError",
    "WriteError",
    "__version__",
    "bake_profile",
    "beam_angles",
    "choose_bake",
    "format_for_path",
    "format_names",
    "intensity",
    "intensity_at",
    "lamp_flux",
    "luminaire_flux",
    "luminous_flux",
    "make_profile",
    "max_intensity",
    "read_profile",
    "write_ies",
    "write_ldt",
    "write_profile",
]
