"""Long work off the main thread: the engine runs in a worker (it releases the GIL), the modal
operator polls it on a timer, and Blender's data is touched only on the main thread."""
import threading
import time


class EngineJob:
    """Runs `work()` in a daemon thread; `result` or `error` is set when `done`."""

    def __init__(self, work):
        self.result = None
        self.error = None
        self.done = False
        self.started = time.monotonic()
        self._thread = threading.Thread(target=self._run, args=(work,), daemon=True)
        self._thread.start()

    def _run(self, work):
        try:
            self.result = work()
        except Exception as error:  # handed to the main thread, which reports it
            self.error = error
        finally:
            self.done = True

    def elapsed(self):
        return time.monotonic() - self.started
