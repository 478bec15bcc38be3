"""Progress of a long command: a bar on a terminal, plain lines otherwise (logs, CI, pipes).

    bar = Progress(60.0, "launch", unit="s")
    bar.update(12.0)          # terminal: "\\rlaunch [#####...............]  20 %  12.0 / 60.0 s"
    bar.close()               # plain: a line at every 10 %, then "launch: done"

On a terminal (``stream.isatty()``) the bar is redrawn in place at most 10 times a second;
otherwise one line is printed each time another tenth of the total is reached, so a log
stays short. ``integer=True`` counts whole things (``bench: 40 % (6 / 15 sections)``);
:meth:`Progress.write` prints a line of its own without breaking the bar (on a terminal
the bar is cleared, the line written and the bar drawn again below it).

Used by ``space-docking launch`` (the plant's sim time), ``sweep`` (sim time of the batched
cases), ``bench`` (sections) and ``report`` on a long bag (its stages).
"""
from __future__ import annotations

import sys
import time

WIDTH = 30  # [characters] of the bar


class Progress:
    def __init__(self, total: float, label: str, unit: str = "", stream=None,
                 min_interval: float = 0.1, integer: bool = False):
        self.total = float(total) if total else 0.0
        self.label = label
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.min_interval = min_interval
        self._last_draw = -1e9
        self._tenths = -1
        self.integer = integer
        self.done = 0.0
        self._line = ""  # the bar as last drawn (terminal)

    def _text(self, value: float) -> str:
        u = f" {self.unit}" if self.unit else ""
        if self.integer:
            return f"{int(round(value))} / {int(round(self.total))}{u}"
        return f"{value:.1f} / {self.total:.1f}{u}"

    def write(self, line: str) -> None:
        """A line of its own (a log line) between updates; the bar stays the last line."""
        if self.tty and self._line:
            self.stream.write("\r\033[K" + line + "\n" + self._line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def update(self, value: float, note: str = "") -> None:
        self.done = value
        share = min(1.0, value / self.total) if self.total > 0 else 0.0
        if self.tty:
            now = time.monotonic()
            if now - self._last_draw < self.min_interval and share < 1.0:
                return
            self._last_draw = now
            n = int(round(share * WIDTH))
            self._line = (f"{self.label} [{'#' * n}{'.' * (WIDTH - n)}] "
                          f"{share * 100:3.0f} %  {self._text(value)}"
                          + (f"  {note}" if note else ""))
            self.stream.write("\r" + self._line + "\033[K")
            self.stream.flush()
            return
        tenths = int(share * 10 + 1e-9)
        if tenths > self._tenths:
            self._tenths = tenths
            self.stream.write(f"{self.label}: {share * 100:.0f} % ({self._text(value)})"
                              + (f" {note}" if note else "") + "\n")
            self.stream.flush()

    def close(self, note: str = "done") -> None:
        if self.tty:
            self.stream.write("\n" if self._line else "")
        else:
            self.stream.write(f"{self.label}: {note}\n")
        self.stream.flush()


def parse_progress(line: str) -> tuple[float, float] | None:
    """``(t, total)`` from the plant's ``progress: t = 48.0 / 60.0 s`` line, or None."""
    import re
    m = re.search(r"t = ([-\d.eE+]+) / ([-\d.eE+]+)", line)
    return (float(m.group(1)), float(m.group(2))) if m else None


__all__ = ["Progress", "parse_progress"]
