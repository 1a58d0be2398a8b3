"""What a run says of each stage and light: the reports ``usdies process`` prints and writes
(``--report``), and the progress calls a long stage makes."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

__all__ = ["PROGRESS_EVERY", "LightReport", "Progress", "StageReport", "no_progress"]

Progress = Callable[[str, str, int, int], None]
"""``progress(stage, phase, done, total)``: how far a stage is, in lights. `phase` is
``"reading"`` (the lights' controls; `total` 0 while they are still being found),
``"computing"`` (results per light), ``"authoring"`` (the override layer) or ``"writing"``
(the layers, `done` 0 until written). Called at each phase's start and end and every
:data:`PROGRESS_EVERY` lights."""

PROGRESS_EVERY = 1000
"""Lights between two progress calls."""

def no_progress(_stage: str, _phase: str, _done: int, _total: int) -> None:
    return None

@dataclass
class LightReport:
    """What happened to one photometric light."""

    path: str
    """Prim path (an instance-proxy path for lights inside instances)."""
    file: str | None
    """The profile as authored (asset path), or None if not authored."""
    status: str
    """``"baked"`` (results authored) or ``"error"``."""
    message: str = ""
    """For errors: what is wrong and what was expected."""
    texture: str | None = None
    """Texture path relative to the output folder."""
    intensity: float | None = None
    """photometric:baked:intensity, candela."""
    warnings: list[str] = field(default_factory=list)
    """What the results cannot do or what the processor changed (processed all the same)."""
    animated: list[str] = field(default_factory=list)
    """The controls that are time-sampled (their results are authored as time samples)."""
    samples: int = 0
    """The number of times the results are authored at (0: not animated)."""

@dataclass
class StageReport:
    """What happened to one stage."""

    stage: str
    """The input stage's path."""
    output: str | None
    """The output root layer written, or None when the stage could not be processed."""
    lights: list[LightReport] = field(default_factory=list)
    """One entry per photometric light found."""
    profiles_baked: int = 0
    """Textures baked in this run (a texture already in the output folder is not re-baked)."""
    profiles_distinct: int = 0
    """Distinct (profile content, bake settings) pairs among the stage's lights."""
    error: str | None = None
    """A stage-level error that stopped processing (cannot open, cannot write), or None."""
    problems: list[str] = field(default_factory=list)
    """Stage-level problems that did not stop it (e.g. references that do not resolve)."""
    layers: list[str] = field(default_factory=list)
    """Real paths of every layer the input stage uses (the run never writes over one)."""
    variant_switches: int = 0
    """Variant selections switched to read lights in every variant (each recomposes only the
    switched prim's subtree)."""
    instances_kept: int = 0
    """Instances holding photometric lights that stay instanced (through a wrapper of their
    asset that carries the results)."""
    instances_deinstanced: int = 0
    """Instances made non-instanceable to author their lights' results (their results differ
    from the other instances' of the same asset, or they are nested or made otherwise)."""
    unchanged: bool = False
    """Nothing the stage's last clean run depended on has changed and its outputs are as it
    wrote them (:mod:`.state`): they were kept, not computed again."""
    notes: list[str] = field(default_factory=list)
    """What the run did with the stage that is no problem (the same stage given twice,
    processed once)."""

    @property
    def ok(self) -> bool:
        """True when the stage and every light in it were processed without a problem."""
        return (self.error is None and not self.problems
                and all(lr.status != "error" for lr in self.lights))

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (for ``usdies process --report``)."""
        d = asdict(self)
        d["ok"] = self.ok
        d["errors"] = [{"path": lr.path, "file": lr.file, "message": lr.message}
                       for lr in self.lights if lr.status == "error"]
        d["errors"] += [{"path": None, "file": self.stage, "message": m} for m in self.problems]
        d["warnings"] = [{"path": lr.path, "file": lr.file, "message": m}
                         for lr in self.lights for m in lr.warnings]
        return d
