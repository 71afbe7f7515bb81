"""The sweep's ETA (slides.sweep.progress.WarmEta): from the rate after the warm-up, so a
slow first batch (start-up) does not make a run of seconds say minutes (issue 25)."""

from __future__ import annotations

import pytest

from slides.sweep.progress import WarmEta


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def _run(warmup: float, per_case: float, batch: int, total: int):
    """(done, shown remaining, true remaining) after each batch of a run whose first batch
    also carries ``warmup`` seconds of start-up."""
    clock = Clock()
    eta = WarmEta(total, clock=clock)
    out, done = [], 0
    while done < total:
        clock.t += batch * per_case + (warmup if done == 0 else 0.0)
        done = min(total, done + batch)
        eta.update(done)
        out.append((done, eta.remaining(), (total - done) * per_case))
    return out


@pytest.mark.parametrize("warmup", [0.0, 5.0, 60.0])
def test_the_eta_at_a_quarter_and_a_half_is_within_2x(warmup):
    """An 8 s sweep (1008 cases at 8 ms, batches of 48) whose first batch carries up to a
    minute of start-up: the ETA shown at 25 % and 50 % of the work is within 2x of the
    remaining time (tqdm's smoothed rate said 28 min for such a run)."""
    for done, shown, true in _run(warmup, 0.008, 48, 1008):
        if done >= 1008 * 0.25 and shown is not None:
            assert true / 2 <= shown <= 2 * true, (done, shown, true)


def test_nothing_is_claimed_before_the_rate_after_the_warm_up_is_known():
    clock = Clock()
    eta = WarmEta(100, clock=clock)
    assert eta.remaining() is None and eta.text() == "ETA warming up"
    clock.t = 30.0
    eta.update(10)  # the first batch: start-up and work, not a rate
    assert eta.remaining() is None
    clock.t = 31.0
    eta.update(20)  # 10 cases per second since then
    assert eta.remaining() == pytest.approx(8.0)
    assert eta.text() == "ETA 0:08"
