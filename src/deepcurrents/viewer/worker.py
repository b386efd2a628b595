"""The viewer's background worker: staged jobs on one thread, where a newer job replaces an older one.

Meshing a current takes from a fraction of a second (48³) to seconds (128³); the page must stay responsive and
show the surface of the *latest* slider position, not replay every position the slider passed. A job is a list
of stages (coarse, then fine), each a (compute, deliver) pair: `compute()` runs on the worker thread and
`deliver(result)` is called with its result, but only while the job is still its key's newest. Submitting a job
under a key drops the stages of that key's older job that have not started; a stage already running finishes
and its result is dropped. Jobs of different keys (the surface, the slice, a held-out fit) all run, coarse
stages before fine ones.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass

log = logging.getLogger(__name__)

Stage = tuple[Callable[[], object], Callable[[object], None]]


@dataclass
class _Job:
    generation: int
    stages: list[Stage]
    done: int = 0


class LatestWins:
    """One daemon thread running staged jobs, newest job per key only.

    on_error(key, exception) is called (on the worker thread) when a stage raises; the job's later stages are
    dropped, the worker carries on."""

    def __init__(self, on_error: Callable[[str, BaseException], None] | None = None):
        self._jobs: dict[str, _Job] = {}
        self._generation = 0
        self._cond = threading.Condition()
        self._running: str | None = None
        self._closed = False
        self._on_error = on_error or (lambda key, e: log.exception("viewer job %s failed", key, exc_info=e))
        self._thread = threading.Thread(target=self._loop, name="viewer-worker", daemon=True)
        self._thread.start()

    def submit(self, key: str, stages: list[Stage]) -> int:
        """Queue a job under `key`, replacing the key's pending one; returns its generation (increasing)."""
        with self._cond:
            self._generation += 1
            self._jobs[key] = _Job(self._generation, list(stages))
            self._cond.notify_all()
            return self._generation

    def is_current(self, key: str, generation: int) -> bool:
        with self._cond:
            job = self._jobs.get(key)
            return job is not None and job.generation == generation

    def wait_idle(self, timeout: float | None = None) -> bool:
        """Block until no stage is pending or running; False on timeout."""
        with self._cond:
            return self._cond.wait_for(lambda: self._running is None and not self._pending(), timeout)

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        self._thread.join(timeout=5)

    def _pending(self) -> list[tuple[int, int, str]]:
        """(stage index, generation, key) of every job with a stage left: the lowest stage first, then oldest."""
        return sorted((j.done, j.generation, k) for k, j in self._jobs.items() if j.done < len(j.stages))

    def _loop(self) -> None:
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._closed or self._pending())
                if self._closed:
                    return
                _, generation, key = self._pending()[0]
                job = self._jobs[key]
                compute, deliver = job.stages[job.done]
                job.done += 1
                self._running = key
            try:
                result = compute()
                if self.is_current(key, generation):
                    deliver(result)
            except Exception as e:  # noqa: BLE001 - a failed stage must not stop the viewer
                with self._cond:
                    if key in self._jobs and self._jobs[key].generation == generation:
                        self._jobs[key].done = len(self._jobs[key].stages)
                self._on_error(key, e)
            finally:
                with self._cond:
                    self._running = None
                    self._cond.notify_all()
