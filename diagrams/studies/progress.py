"""A study's progress on one line: done/total, failures, runs per minute, time left."""

import math
import sys
import time


def duration_text(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    seconds = int(round(seconds))
    if seconds >= 3600:
        return f"{seconds // 3600}h{seconds % 3600 // 60:02d}m"
    if seconds >= 60:
        return f"{seconds // 60}m{seconds % 60:02d}s"
    return f"{seconds}s"


class Progress:
    """done/total, failures, runs per minute and time left on one line of `stream`,
    redrawn in place on a terminal; elsewhere a line at every 5 % and at the end."""

    WIDTH = 24  # characters of bar

    def __init__(self, total: int, stream=None, enabled: bool = True):
        self.total, self.done, self.not_ok = total, 0, 0
        self.stream = stream or sys.stderr
        self.enabled = enabled and total > 0
        self.tty = self.enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.start = time.perf_counter()
        self._printed_step = -1
        self._closed = False
        if self.enabled:
            self._draw()

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        rate = 60.0 * self.done / elapsed if self.done and elapsed > 0 else float("nan")
        left = (self.total - self.done) * 60.0 / rate if self.done else float("nan")
        filled = int(self.WIDTH * self.done / self.total) if self.total else self.WIDTH
        bar = "#" * filled + "." * (self.WIDTH - filled)
        rate_text = f"{rate:.1f}" if math.isfinite(rate) else "?"
        return (
            f"[{bar}] {self.done}/{self.total} runs, {self.not_ok} not ok, "
            f"{rate_text} runs/min, {duration_text(elapsed)} elapsed, "
            f"ETA {duration_text(left)}"
        )

    def _draw(self) -> None:
        if self.tty:
            self.stream.write("\r" + self.line() + "\x1b[K")
            self.stream.flush()
            return
        step = 20 * self.done // self.total
        if step != self._printed_step:
            self._printed_step = step
            print(self.line(), file=self.stream, flush=True)

    def update(self, status: str) -> None:
        self.done += 1
        self.not_ok += status != "ok"
        if self.enabled:
            self._draw()

    def close(self) -> None:
        """Ends the bar's line on a terminal; again, nothing (a stopped study closes it
        before saying what it kept)."""
        if self.tty and not self._closed:
            self.stream.write("\n")
            self.stream.flush()
        self._closed = True
