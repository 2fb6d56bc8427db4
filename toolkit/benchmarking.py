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


def interleaved_medians(functions: dict[str, Callable[[], object]],
                        repeats: int = 11) -> dict[str, float]:
    """Median wall time in s of each function, the calls interleaved round by round.

    Each round calls every function once, so that a change of the machine's load during the
    measurement affects all of them alike (the ratios are then steadier than those of separate
    :func:`median_time` calls). One untimed round first.

    Examples
    --------
    >>> times = interleaved_medians({"a": lambda: sum(range(10)), "b": lambda: None}, repeats=3)
    >>> sorted(times), all(t >= 0 for t in times.values())
    (['a', 'b'], True)
    """
    for function in functions.values():
        function()
    samples: dict[str, list[float]] = {name: [] for name in functions}
    for _ in range(max(1, repeats)):
        for name, function in functions.items():
            start = time.perf_counter()
            function()
            samples[name].append(time.perf_counter() - start)
    return {name: statistics.median(values) for name, values in samples.items()}
