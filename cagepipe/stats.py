"""Interval estimates and paired tests for rates: Wilson, clustered bootstrap, McNemar.

Rates here are ratios of counts over trials. Trials of one object are not independent (the
same shape, the same planner quirks), so intervals of the robustness experiment resample
objects, not trials (`cluster_bootstrap`); Wilson intervals are for independent trials.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import binomtest

Z_95 = 1.959963984540054
"""Standard normal quantile of a two-sided 95 % interval."""

N_BOOT_MAX = 100_000
"""Most bootstrap resamples an interval takes: at 10⁵ the Monte Carlo error of a 95 % bound is
a small fraction of its width, and the resample index (n_boot × objects int64) stays in MiB;
10⁹ would need hundreds of GiB."""


def wilson(k: np.ndarray, n: np.ndarray, z: float = Z_95) -> tuple[np.ndarray, np.ndarray]:
    """Wilson score interval (low, high) of k successes in n trials; (0, 1) where n = 0."""
    k = np.asarray(k, dtype=np.float64)
    n = np.asarray(n, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = k / n
        denom = 1 + z**2 / n
        centre = (p + z**2 / (2 * n)) / denom
        half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / denom
    low = np.where(n > 0, np.clip(centre - half, 0, 1), 0.0)
    high = np.where(n > 0, np.clip(centre + half, 0, 1), 1.0)
    return low, high


def cluster_bootstrap(
    numerator: np.ndarray,
    denominator: np.ndarray,
    clusters: np.ndarray,
    *,
    n_boot: int = 2000,
    level: float = 0.95,
    seed: int = 0,
) -> tuple[float, float, float]:
    """Ratio Σ numerator / Σ denominator over trials, and its percentile interval from a
    bootstrap that resamples whole clusters (objects) with replacement.

    Parameters
    ----------
    numerator, denominator : (N,) array_like of {0, 1} or counts
        Per trial, e.g. success and accepted for "success given accepted".
    clusters : (N,) array_like
        Cluster label of each trial (the object id).

    Returns
    -------
    (rate, low, high); NaN for all three when the denominator sums to zero. Resamples whose
    denominator is zero are left out of the interval.
    """
    num = np.asarray(numerator, dtype=np.float64)
    den = np.asarray(denominator, dtype=np.float64)
    if not (num.shape == den.shape == np.shape(clusters)):
        raise ValueError("numerator, denominator and clusters must have the same length")
    if den.sum() <= 0:
        return float("nan"), float("nan"), float("nan")
    _, index = np.unique(np.asarray(clusters), return_inverse=True)
    num_c = np.bincount(index, weights=num)
    den_c = np.bincount(index, weights=den)
    rng = np.random.default_rng(seed)
    draw = rng.integers(0, len(num_c), size=(n_boot, len(num_c)))
    boot_den = den_c[draw].sum(axis=1)
    keep = boot_den > 0
    ratios = num_c[draw].sum(axis=1)[keep] / boot_den[keep]
    alpha = (1 - level) / 2
    low, high = np.quantile(ratios, [alpha, 1 - alpha])
    return float(num.sum() / den.sum()), float(low), float(high)


@dataclass(frozen=True)
class McNemar:
    """Exact McNemar test of two methods scored on the same trials.

    Attributes
    ----------
    only_a, only_b : int
        Trials that method A got right and B wrong, and the reverse (the discordant pairs).
    p_value : float
        Two-sided exact binomial p-value of only_a vs only_b under p = 1/2 (1 with no
        discordant pair).
    """

    only_a: int
    only_b: int
    p_value: float


def mcnemar(a: np.ndarray, b: np.ndarray) -> McNemar:
    """Paired exact McNemar test of boolean outcomes `a` and `b` (same trials, same order)."""
    a = np.asarray(a, dtype=bool)
    b = np.asarray(b, dtype=bool)
    if a.shape != b.shape:
        raise ValueError(f"paired outcomes must have the same length, got {a.size} and {b.size}")
    only_a, only_b = int(np.sum(a & ~b)), int(np.sum(~a & b))
    n = only_a + only_b
    p = 1.0 if n == 0 else float(binomtest(min(only_a, only_b), n, 0.5).pvalue)
    return McNemar(only_a, only_b, p)
