"""Timing shared by the benchmarks: wall seconds of a call, over several runs."""

from __future__ import annotations

import statistics
import time


def median_seconds(function, runs: int) -> tuple[float, float]:
    """(median, best) wall seconds of ``function()`` over ``runs`` calls."""
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times), min(times)
