"""Progress of long work: a tqdm bar on a terminal, a line every few seconds in a log.

tqdm redraws its bar on every update; written to a file or a CI log, each redraw is a new
line (hundreds of kilobytes for one study). Where standard error is not a terminal, a
plain line with the count, the rate and the postfix goes out every ``LOG_INTERVAL_S``
seconds instead, and once at the end.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

LOG_INTERVAL_S = 6.0
"""Seconds between log lines, at least: a line goes out at the first update after it, and updates from
inside a batch (training.executor, every 2 s per batch) arrived up to 4 s apart here, so no gap reaches 10 s."""


class LogProgress:
    """tqdm's ``update``/``set_postfix``/context-manager interface, as occasional log lines."""

    def __init__(self, *, total: int, desc: str, unit: str, file: TextIO, interval_s: float = LOG_INTERVAL_S,
                 clock=time.monotonic):
        self.total, self.desc, self.unit, self.file = total, desc, unit, file
        self.interval_s, self.clock = interval_s, clock
        self.n, self.postfix = 0, ""
        self.started = self.clock()
        self.last_line = self.started

    def update(self, n: int = 1) -> None:
        self.n += n
        now = self.clock()
        if now - self.last_line >= self.interval_s:
            self.last_line = now
            self._line(now)

    def set_postfix(self, **values) -> None:
        self.postfix = ", ".join(f"{key}={value}" for key, value in values.items())

    def _line(self, now: float) -> None:
        elapsed = now - self.started
        rate = f", {self.n / elapsed:.1f} {self.unit}/s" if elapsed > 0 else ""
        postfix = f", {self.postfix}" if self.postfix else ""
        print(f"{self.desc}: {self.n}/{self.total} {self.unit}s, {elapsed:.0f} s{rate}{postfix}", file=self.file,
              flush=True)

    def __enter__(self) -> LogProgress:
        return self

    def __exit__(self, *exc) -> None:
        if exc[0] is None:
            self._line(self.clock())


def progress_bar(*, total: int, desc: str, unit: str = "episode", disable: bool = False, file: TextIO | None = None):
    """A tqdm bar on a terminal, :class:`LogProgress` elsewhere, nothing with ``disable``."""
    from tqdm import tqdm

    file = file or sys.stderr
    if disable or file.isatty():
        return tqdm(total=total, desc=desc, unit=unit, dynamic_ncols=True, file=file, disable=disable)
    return LogProgress(total=total, desc=desc, unit=unit, file=file)
