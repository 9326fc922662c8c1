"""Progress lines of the long pipelines (``ksaven quickstart``, ``ksaven experiments``)."""

from __future__ import annotations

import time


class StepTimer:
    """A line as each step starts (numbered ``[i/total]`` when ``total`` is given) and one when it is done, with
    its seconds and the seconds since the first (the grid's and the quickstart's progress lines)."""

    def __init__(self, total: int | None = None):
        self.total, self.index = total, 0
        self.started = self._t = time.perf_counter()

    def start(self, text: str) -> None:
        self.index += 1
        print(f"\n[{self.index}/{self.total}] {text}" if self.total else text, flush=True)
        self._t = time.perf_counter()

    def done(self, text: str = "") -> float:
        now = time.perf_counter()
        print(f"    {text + ' ' if text else ''}[{now - self._t:.0f} s; {now - self.started:.0f} s in all]", flush=True)
        return now - self._t
