"""The experiment's statistics, numpy only (spec/experiment.md section 4): Wilson intervals for
rates, percentile-bootstrap intervals for medians, 90th percentiles and paired differences.

Every bootstrap resamples missions, with indices drawn from a generator of its own
(:func:`resamples`), so an interval depends on the seed and the slice and on nothing else: not on
the order the cells are computed in, nor on which other cells are.
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np
import numpy.typing as npt

Z: Final = 1.959963984540054
"""The standard normal quantile of 0.975: every interval is a 95% one."""
RESAMPLES: Final = 1000
LEVEL: Final = 0.95
BOOTSTRAP_STREAM: Final = 2
"""The second word of every bootstrap generator's seed, after the experiment's seed: mission
generators take ``[seed, i]`` with one word after the seed, so no bootstrap shares one."""

Floats = npt.NDArray[np.float64]


def wilson(successes: int, n: int, z: float = Z) -> tuple[float, float]:
    """The Wilson score interval of a rate ``successes / n`` (n >= 1)."""
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def resamples(seed: int, key: int, n: int, count: int = RESAMPLES) -> npt.NDArray[np.intp]:
    """``count`` bootstrap resamples of ``n`` missions, as rows of indices; ``key`` names the
    slice, so each slice has its own stream and every cell of one slice resamples the same
    missions (which is what pairs the conditions)."""
    rng = np.random.default_rng([seed, BOOTSTRAP_STREAM, key])
    return rng.integers(0, n, size=(count, n))


def quantiles(rows: Floats, q: float) -> Floats:
    """The ``q`` quantile of each row, NaN left out (numpy's 'linear' method); NaN for a row
    with no value. Vectorised: ``np.nanquantile`` goes row by row."""
    ordered = np.sort(rows, axis=1)  # NaN sorts last
    count = np.sum(~np.isnan(rows), axis=1)
    pos = q * np.maximum(count - 1, 0)
    lo = np.floor(pos).astype(np.intp)
    hi = np.minimum(lo + 1, np.maximum(count - 1, 0))
    r = np.arange(rows.shape[0])
    low, high = ordered[r, lo], ordered[r, hi]
    value = low + (high - low) * (pos - lo)
    return np.asarray(np.where(count > 0, value, np.nan), dtype=np.float64)


def means(rows: Floats) -> Floats:
    """The mean of each row, NaN left out; NaN for a row with no value."""
    count = np.sum(~np.isnan(rows), axis=1)
    total = np.nansum(rows, axis=1)
    out = np.full(rows.shape[0], np.nan)
    np.divide(total, count, out=out, where=count > 0)
    return out


def interval(estimates: Floats) -> tuple[float, float]:
    """The percentile interval of bootstrap estimates (resamples without a value left out)."""
    kept = estimates[~np.isnan(estimates)]
    if kept.size == 0:
        return math.nan, math.nan
    tail = (1 - LEVEL) / 2
    return float(np.quantile(kept, tail)), float(np.quantile(kept, 1 - tail))


def quantile_interval(
    values: Floats, q: float, idx: npt.NDArray[np.intp]
) -> tuple[float, float, float]:
    """The ``q`` quantile of ``values`` (NaN: no value) and its bootstrap interval over the
    resamples ``idx``."""
    estimate = float(quantiles(values[np.newaxis, :], q)[0])
    return (estimate, *interval(quantiles(values[idx], q)))


def mean_interval(values: Floats, idx: npt.NDArray[np.intp]) -> tuple[float, float, float]:
    """The mean of ``values`` (NaN: no value) and its bootstrap interval over ``idx``."""
    estimate = float(means(values[np.newaxis, :])[0])
    return (estimate, *interval(means(values[idx])))
