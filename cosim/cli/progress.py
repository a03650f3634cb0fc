"""A one-line progress bar on stderr for commands of several runs."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """``total`` steps, one :meth:`step` each; the line ends when the last is done."""

    def __init__(self, total: int) -> None:
        self.total, self.done, self.started = total, 0, time.perf_counter()

    def step(self, label: str) -> None:
        """One more step done, ``label`` saying which."""
        self.done += 1
        width = 24
        filled = round(width * self.done / self.total)
        bar = "#" * filled + "-" * (width - filled)
        elapsed = time.perf_counter() - self.started
        end = "\n" if self.done == self.total else ""
        print(f"\r[{bar}] {self.done}/{self.total} {label:<28} {elapsed:6.1f} s", end=end,
              file=sys.stderr, flush=True)
