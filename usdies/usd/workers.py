"""The batch's workers: the progress bars on a terminal, and the worker processes of
``usdies process -j N`` (one texture store per output folder in each, their progress sent to
the parent, and a watchdog that ends a worker when its parent ends, killed or not).
"""

from __future__ import annotations

import os
from typing import Any

from .reports import PROGRESS_EVERY, Progress, StageReport
from .store import TextureStore

__all__ = ["Bars", "WorkItem", "init_worker", "process_one", "worker_progress", "worker_stores"]

WorkItem = tuple[str, str, tuple[str, ...], str, frozenset[str], str, bool, bool]
"""One stage's work: (stage, output folder, allowed roots, target, the batch's outputs, layer
format, strict, overwrite)."""


class Bars:
    """The progress bars on a terminal: stages done, and the lights of the stage under way
    (shown for stages of more than :data:`PROGRESS_EVERY` lights)."""

    def __init__(self, stages: int) -> None:
        import sys

        from tqdm import tqdm

        self._tqdm = tqdm
        self.stages = tqdm(total=stages, unit="stage", file=sys.stderr, position=0)
        self.bar: Any = None
        self.desc = ""

    def lights(self, stage: str, phase: str, done: int, total: int) -> None:
        import sys

        if max(done, total) < PROGRESS_EVERY:
            return
        if self.bar is None:
            self.bar = self._tqdm(unit="light", file=sys.stderr, position=1, leave=False)
        desc = f"{os.path.basename(stage)}: {phase}"
        if desc != self.desc:
            self.desc = desc
            self.bar.reset(total=total or None)
            self.bar.set_description(desc, refresh=False)
        self.bar.n = done
        self.bar.refresh()

    def stage_done(self) -> None:
        self.stages.update()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        self.stages.close()


worker_stores: dict[str, TextureStore] = {}


worker_progress: list[Progress] = []
"""In a worker process: where its stages' progress goes (the parent's queue), if anywhere."""


def init_worker(queue: Any) -> None:
    worker_progress[:] = [lambda *event: queue.put(event)] if queue is not None else []
    _end_with_parent()


def _end_with_parent() -> None:
    """Make this worker end when the process that started it ends, killed or not: on Linux
    the kernel sends SIGKILL (prctl PR_SET_PDEATHSIG); everywhere, a thread waits on the
    parent's sentinel (multiprocessing's handle on it) and exits the process."""
    import multiprocessing
    import sys
    import threading

    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL)   # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    parent = multiprocessing.parent_process()
    if parent is None:
        return

    def watch() -> None:
        parent.join()      # returns once the parent has ended
        os._exit(70)

    threading.Thread(target=watch, name="usdies-parent-watch", daemon=True).start()


def process_one(args: WorkItem) -> StageReport:
    """Process one stage of the batch (in a worker, or in the parent for one job); an
    exception escaping the processor (a bug, a USD crash) fails that stage alone."""
    from .process import process_stage

    stage_path, outdir, roots, target, outputs, layer_format, strict, overwrite = args
    store = worker_stores.setdefault(outdir, TextureStore(os.path.abspath(outdir)))
    try:
        return process_stage(stage_path, outdir, store=store, allow_roots=roots, target=target,
                             batch_outputs=outputs, layer_format=layer_format,
                             progress=worker_progress[0] if worker_progress else None,
                             strict=strict, overwrite=overwrite)
    except Exception as exc:  # a bug or a USD crash in one stage must not lose the others
        return StageReport(stage=stage_path, output=None,
                           error=f"{stage_path}: internal error: {type(exc).__name__}: {exc}")
