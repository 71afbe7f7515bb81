"""An honest ETA for a long run: from the rate observed after a warm-up, not a guess.

The first unit of work of a run (a sweep's first batch) carries its start-up: worker
processes, imports, the first plants' caches. An ETA from the rate since the start, or
from tqdm's smoothed rate of the first updates, then says minutes for a run of seconds
(28 min for an 8 s sweep). :class:`WarmEta` ignores the work done until the first update
(the warm-up) and estimates the rest from the rate since then; until a second update it
says nothing.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field


@dataclass
class WarmEta:
    """Remaining time of ``total`` units of work, from the rate after the first update.

    ``clock``: the time source (seconds), injectable for tests.
    """

    total: int
    clock: object = time.monotonic
    _t0: float | None = field(default=None, init=False)
    _n0: int = field(default=0, init=False)
    _t: float | None = field(default=None, init=False)
    _n: int = field(default=0, init=False)

    def update(self, done: int) -> None:
        """``done`` units finished in all (not the increment)."""
        now = self.clock()
        if self._t0 is None:  # the end of the warm-up
            self._t0, self._n0 = now, done
        self._t, self._n = now, done

    def remaining(self) -> float | None:
        """Seconds left, or None before the rate after the warm-up is known."""
        if self._t0 is None or self._t is None or self._n <= self._n0 or self._t <= self._t0:
            return None
        rate = (self._n - self._n0) / (self._t - self._t0)
        return max(0.0, (self.total - self._n) / rate)

    def text(self) -> str:
        """``ETA 1:23`` (or ``ETA warming up``) for a progress line."""
        left = self.remaining()
        if left is None:
            return "ETA warming up"
        m, s = divmod(int(round(left)), 60)
        h, m = divmod(m, 60)
        return f"ETA {h}:{m:02d}:{s:02d}" if h else f"ETA {m}:{s:02d}"
