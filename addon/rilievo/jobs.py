"""Long work off the main thread: the engine runs in a worker (it releases the GIL), the modal
operator polls it on a timer, and Blender's data is touched only on the main thread."""
import threading
import time

import bpy

from .engine import engine

# Jobs whose worker still runs: a file load or undo makes their results stale, unregistering
# stops them.
RUNNING = set()


class EngineJob:
    """Runs `work(progress, cancel)` in a daemon thread; `result` or `error` is set when `done`.

    The engine calls `progress(stage, seconds)` from the worker as each stage starts (seconds None)
    and ends, and `progress(stage, None, step=, fraction=)` on the way through a long one; it stops
    at the next of those once `cancel` is set.
    """

    def __init__(self, work):
        self.result = None
        self.error = None
        self.done = False
        self.stage = None  # the stage running now
        self.events = []  # (stage, seconds or None, monotonic time, step, fraction), as the engine told them
        self.cancel = threading.Event()
        self.stopped_at = None  # when stop() was called
        self.ended = None  # when the worker ended
        self.scene_changed = False  # an undo or a file load while it ran: its result no longer applies
        self.handled = False  # the operator polling it is done with it: applied, reported or stopped
        self.progress = None  # a core.StageProgress the main thread feeds with the events (hear())
        self._heard = 0
        self.started = time.monotonic()
        self._thread = threading.Thread(target=self._run, args=(work,), daemon=True)
        RUNNING.add(self)
        self._thread.start()

    def _progress(self, stage, seconds, step=None, fraction=None):
        self.events.append((stage, seconds, time.monotonic(), step, fraction))
        if seconds is None and fraction is None:
            self.stage = stage

    def _run(self, work):
        try:
            result = work(self._progress, self.cancel)
            if self.cancel.is_set():
                # Told to stop after the engine's last boundary (while its result was converted):
                # stopped all the same, as a stop at a boundary would have, the result dropped.
                raise engine.Cancelled("stopped after the last stage")
            self.result = result
        except Exception as error:  # handed to the main thread, which reports it
            self.error = error
        finally:
            self.ended = time.monotonic()
            self.done = True
            RUNNING.discard(self)

    def hear(self):
        """On the main thread: the events the worker reported since the last call, into `progress`."""
        events = self.events[self._heard:]  # the worker only appends: a slice is a consistent copy
        self._heard += len(events)
        if self.progress is not None:
            for stage, seconds, when, step, fraction in events:
                self.progress.heard(stage, seconds, when, step, fraction)

    def stop(self):
        """Tells the worker to stop at the engine's next stage boundary or step."""
        if self.stopped_at is None:
            self.stopped_at = time.monotonic()
        self.cancel.set()


@bpy.app.handlers.persistent
def scene_changed(*_):
    """Handler for undo, redo and file loads: what running jobs read from the scene is stale."""
    for job in list(RUNNING):
        job.scene_changed = True


def running():
    """The job whose progress the panel shows: the newest still running, or None."""
    jobs = [job for job in list(RUNNING) if job.progress is not None]  # a worker may leave it meanwhile
    return max(jobs, key=lambda job: job.started) if jobs else None


def stop_all():
    for job in list(RUNNING):
        job.stop()
