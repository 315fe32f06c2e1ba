"""Progress in a log (stderr that is not a terminal: CI, ``nohup``, a batch queue): plain lines, so a long
command always shows that it is alive and how far it is.

* at the start: ``<what>: started (N steps)``;
* at least every :data:`INTERVAL_S` while it runs (a heartbeat thread, so a single long step such as a
  modal basis still reports): ``<what>: k/N (p %), 1 min 05 s elapsed, ETA 2 min 10 s``; without a known
  total ``<what>: k done, 1 min 05 s elapsed`` (``<what>: running, 1 min 05 s elapsed`` while the work has
  no steps to count, e.g. one modal basis);
* at the end: ``<what>: done in 3 min 15 s``.

The ETA is the elapsed time per completed step times the steps left (steps of one kind take alike);
it is left out until one step is complete.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

#: Longest silence in a log while a command works, s.
INTERVAL_S = 10.0


def format_duration(seconds: float) -> str:
    """``8.3 s``, ``45 s``, ``2 min 15 s``, ``1 h 02 min``."""
    if seconds < 10:
        return f"{seconds:.1f} s"
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {(s % 3600) // 60:02d} min"


class LogProgress:
    """Progress lines for a log.

    Parameters
    ----------
    description : str
        What runs (``"passage"``, ``"study (12 runs)"``).
    total : int or None
        Number of steps, or None if unknown.
    write : callable
        Writes one line (without the newline).
    interval : float
        Longest time between two lines, s.
    clock : callable
        Monotonic time, s (injectable for tests).
    heartbeat : bool
        Start a thread that writes a line whenever ``interval`` passed without one.
    """

    def __init__(self, description: str, total: int | None, write: Callable[[str], None],
                 interval: float = INTERVAL_S, clock: Callable[[], float] = time.monotonic, heartbeat: bool = True):
        self.description, self.total, self.write, self.interval, self.clock = description, total, write, interval, clock
        self.done = 0
        self.t0 = self.last = clock()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.write(f"{description}: started" + (f" ({total} steps)" if total else ""))
        self._thread = None
        if heartbeat:
            self._thread = threading.Thread(target=self._beat, name="slabtrack-progress", daemon=True)
            self._thread.start()

    def line(self) -> str:
        """The progress line of now."""
        elapsed = self.clock() - self.t0
        if not self.total:
            count = f"{self.done} done" if self.done else "running"
            return f"{self.description}: {count}, {format_duration(elapsed)} elapsed"
        text = (f"{self.description}: {self.done}/{self.total} ({100 * self.done / self.total:.0f} %), "
                f"{format_duration(elapsed)} elapsed")
        if 0 < self.done < self.total:
            text += f", ETA {format_duration(elapsed / self.done * (self.total - self.done))}"
        return text

    def tick(self) -> None:
        """Write the progress line if ``interval`` has passed since the last line."""
        with self._lock:
            now = self.clock()
            if now - self.last >= self.interval:
                self.last = now
                self.write(self.line())

    def advance(self, n: int = 1) -> None:
        """``n`` more steps are complete."""
        with self._lock:
            self.done += n
        self.tick()

    def stop(self) -> None:
        """Stop the heartbeat (the work failed or was interrupted: no ``done`` line)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)

    def close(self) -> None:
        """Stop the heartbeat and write ``done in …``."""
        self.stop()
        with self._lock:
            self.write(f"{self.description}: done in {format_duration(self.clock() - self.t0)}")

    def _beat(self) -> None:
        while not self._stop.wait(min(1.0, self.interval)):
            self.tick()
