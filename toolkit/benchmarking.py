"""The timing helper the scripts in ``benchmarks/`` share (wall time, median of repeats)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import TypeVar

Result = TypeVar("Result")


def median_time(function: Callable[[], Result], repeats: int = 5,
                warmup: bool = True) -> tuple[float, Result]:
    """Median wall time in s of ``function()`` over ``repeats`` calls, and the last result.

    With ``warmup`` one call is made first and not timed (builds, caches, JIT).

    Examples
    --------
    >>> seconds, value = median_time(lambda: sum(range(10)), repeats=3)
    >>> value, seconds >= 0
    (45, True)
    """
    result = function() if warmup else None
    samples = []
    for _ in range(max(1, repeats)):
        start = time.perf_counter()
        result = function()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples), result
