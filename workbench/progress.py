"""Progress on stderr (no dependency): label, count, rate and the time still to go.

On a terminal one live line is redrawn in place; in a log (stderr not a terminal) a plain
line is written every `log_interval` seconds and at the end, so a long job piped to a file
still says what it is doing.
"""

from __future__ import annotations

import sys
import time

LOG_INTERVAL = 10.0
"""[s] Between two progress lines in a log."""


def clock(seconds: float) -> str:
    """A duration as people read it: 42 s, 3 min 05 s, 1 h 02 min."""
    seconds = max(0.0, seconds)
    if seconds < 60:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        return f"{seconds // 60:.0f} min {seconds % 60:02.0f} s"
    return f"{seconds // 3600:.0f} h {seconds % 3600 // 60:02.0f} min"


class Progress:
    """`update(done)` reports "label  42%  3/7 cases  0.5 cases/s  ETA 8 s  [elapsed 6 s]".

    Args:
        label: what is running.
        total: the amount of work, in `unit`s.
        unit: "cases", "s" (simulated seconds), ...
        enabled: None (default): a live line on a terminal, a line every `log_interval`
            seconds in a log; True: the live line even off a terminal; False: silent.
        log_interval: seconds between two lines in a log.
        start: work already done before this job (e.g. cases taken from a cache): counted
            in `done`, left out of the rate, so the time still to go stays honest.
    """

    def __init__(
        self,
        label: str,
        total: float,
        unit: str = "",
        enabled: bool | None = None,
        log_interval: float = LOG_INTERVAL,
        start: float = 0.0,
    ):
        self._label = label
        self._total = max(float(total), 1e-12)
        self._unit = unit
        self._live = sys.stderr.isatty() if enabled is None else enabled
        self._log = enabled is None and not self._live
        self._interval = log_interval
        self._start = time.perf_counter()
        self._last = -1.0 if self._live else self._start
        self._done = 0.0
        self._offset = float(start)
        self._written = False

    def _line(self, done: float, now: float) -> str:
        elapsed = now - self._start
        pct = 100.0 * done / self._total
        text = f"{self._label}  {pct:5.1f}%  {done:.4g}/{self._total:.4g} {self._unit}"
        if done > self._offset and elapsed > 0:
            rate = (done - self._offset) / elapsed
            text += f"  {rate:.3g} {self._unit}/s  ETA {clock((self._total - done) / rate)}"
        return text + f"  [elapsed {clock(elapsed)}]"

    def update(self, done: float) -> None:
        self._done = done
        if not (self._live or self._log):
            return
        now = time.perf_counter()
        finished = done >= self._total
        if self._live:
            if now - self._last < 0.1 and not finished:
                return
            sys.stderr.write("\r" + self._line(done, now))
        else:
            if now - self._last < self._interval and not (finished and self._written):
                return
            sys.stderr.write(self._line(done, now) + "\n")
            self._written = True
        self._last = now
        sys.stderr.flush()

    def close(self) -> None:
        if self._live:
            sys.stderr.write("\n")
            sys.stderr.flush()
