"""Terminal progress of a study: cases done, simulated seconds per wall second, ETA.

Running cases report their simulated time (Dask worker events, about once a wall second), so the
rate and the ETA move between case completions too. On a terminal the bar is redrawn in place;
otherwise one line is printed per finished case.
"""

import sys
import threading
import time


def _hms(s):
    if s != s or s == float("inf"):
        return "--:--:--"
    s = int(round(s))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


class Progress:
    """Progress of ``total`` cases of ``sim_total`` simulated seconds."""

    def __init__(self, total, sim_total, stream=None, width=28, enabled=True):
        self.total, self.sim_total = total, sim_total
        self.stream = stream or sys.stderr
        self.width, self.enabled = width, enabled
        self.tty = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.done, self.errors, self.sim_done = 0, 0, 0.0
        self.running = {}
        self.t0 = time.monotonic()
        self._lock = threading.Lock()
        self._last_draw = 0.0

    def simulated(self):
        """Simulated seconds so far (finished cases and the running ones' progress)."""
        return self.sim_done + sum(self.running.values())

    def rate(self):
        """Simulated seconds per wall second since the start."""
        el = time.monotonic() - self.t0
        return self.simulated() / el if el > 0 else 0.0

    def line(self):
        """The progress line."""
        frac = self.simulated() / self.sim_total if self.sim_total > 0 else 1.0
        n = int(round(self.width * min(frac, 1.0)))
        r = self.rate()
        eta = (self.sim_total - self.simulated()) / r if r > 0 else float("inf")
        err = f", {self.errors} errors" if self.errors else ""
        return (f"[{'#' * n}{'.' * (self.width - n)}] {self.done}/{self.total} cases{err} · "
                f"{r:.2f} simulated s per wall s · ETA {_hms(eta)}")

    def report(self, key, t):
        """A running case ``key`` has reached simulated time ``t`` (called from Dask's event thread)."""
        with self._lock:
            self.running[key] = t
        now = time.monotonic()
        if self.tty and now - self._last_draw > 0.5:
            self._draw()

    def finish_case(self, key, sim_s, ok, label=""):
        """Case ``key`` ended (``sim_s`` simulated seconds of the plan)."""
        with self._lock:
            self.running.pop(key, None)
            self.done += 1
            self.errors += 0 if ok else 1
            self.sim_done += sim_s
        if self.tty:
            self._draw()
        elif self.enabled:
            print(f"{label} {'ok' if ok else 'ERROR'} — {self.line()}", file=self.stream, flush=True)

    def _draw(self):
        self._last_draw = time.monotonic()
        print("\r" + self.line(), end="", file=self.stream, flush=True)

    def close(self):
        if self.tty:
            self._draw()
            print(file=self.stream, flush=True)
