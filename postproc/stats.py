"""The statistics every comparison in the pipeline rests on, defined once.

* ECDFs on a fixed grid of edges, their quantiles (linear interpolation between edges) and
  KS distances (sup over the grid);
* the peak of a density from binned counts;
* block bootstrap over snapshots: multinomial weights of whole blocks (snapshots), percentile
  intervals of any statistic, and ratios of per-block counts;
* the noise floor of one run's KS distance (:func:`bootstrap_ks`) and the two-sample floor of
  a KS distance between two runs from their floors (:func:`two_sample_floor`);
* a least-squares slope with its standard error.

Angles are in degrees wherever a caller passes angles; nothing here knows units.  A
``level`` is a central probability (0.95 = the 95 % interval, 2.5 and 97.5 percentiles).
"""

from __future__ import annotations

import math

import numpy as np

LEVEL = 0.95  # the pipeline's confidence level for every interval [-]
PEAK_BIN_DEG = 1.0  # bin width of the peak of p(alpha) [deg], everywhere it is reported


def block_weights(n_blocks: int, n_boot: int, seed: int = 0) -> np.ndarray:
    """(n_boot, n_blocks) float multinomial weights: each replicate draws ``n_blocks`` blocks
    with replacement (the block bootstrap; a block is one snapshot)."""
    if n_boot < 1:
        raise ValueError(f"n_boot must be >= 1, got {n_boot}")
    if n_blocks < 1:
        return np.zeros((n_boot, 0))
    rng = np.random.default_rng(seed)
    return rng.multinomial(n_blocks, np.full(n_blocks, 1.0 / n_blocks), size=n_boot).astype(float)


def interval(values, level: float = LEVEL) -> list:
    """Central percentile interval [lo, hi] of bootstrap ``values`` (NaNs ignored); [None, None]
    when no value is finite."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if not len(v):
        return [None, None]
    tail = 50.0 * (1.0 - level)
    lo, hi = np.percentile(v, [tail, 100.0 - tail])
    return [float(lo), float(hi)]


def cdf_from_counts(counts: np.ndarray) -> np.ndarray:
    """ECDF at each edge from histogram ``counts`` (..., n_edges + 1) with underflow first and
    overflow last: F[k] = #{v <= e_k} / total; NaN where the total is 0."""
    c = np.asarray(counts, float)
    tot = c.sum(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.cumsum(c, axis=-1)[..., :-1] / tot


def quantile(edges: np.ndarray, cdf: np.ndarray, p: float) -> float:
    """x where the ECDF ``cdf`` (on ``edges``) first reaches ``p``, linear between the two
    edges around it; the first edge when cdf[0] >= p, the last when it never does; NaN for an
    undefined ECDF."""
    f = np.asarray(cdf, float)
    if not len(f) or not np.isfinite(f).all():
        return float("nan")
    k = int(np.searchsorted(f, p, side="left"))
    if k == 0:
        return float(edges[0])
    if k >= len(edges):
        return float(edges[-1])
    f0, f1 = f[k - 1], f[k]
    if f1 <= f0:
        return float(edges[k])
    return float(edges[k - 1] + (p - f0) / (f1 - f0) * (edges[k] - edges[k - 1]))


def peak(edges: np.ndarray, counts: np.ndarray, width: float) -> float:
    """Centre of the most populated bin of ``width`` (units of the edges) from fine ``counts``
    (n_edges + 1, under/overflow at the ends); bins start at edges[0] and the first one is closed
    there: the underflow count, which holds the values equal to edges[0] (the fine histogram files
    v <= edges[0] there), counts in it, so the quantity must not lie below edges[0] (angles from 0:
    alpha = 0 exactly is in the bin [0, width]); overflow never counts; the first of equal maxima
    wins; NaN when the bins hold nothing."""
    step = edges[1] - edges[0]
    m = int(round(width / step))
    if m < 1 or abs(m * step - width) > 1e-9 * width:
        raise ValueError(f"peak bin width {width} is not a multiple of the grid step {step}")
    c = np.asarray(counts)
    inner = c[1 : len(edges)].copy()
    inner[0] += c[0]
    nb = len(inner) // m
    binned = inner[: nb * m].reshape(nb, m).sum(axis=1)
    if binned.sum() == 0:
        return float("nan")
    return float(edges[0] + (int(np.argmax(binned)) + 0.5) * width)


def ks_distance(cdf_a: np.ndarray, cdf_b: np.ndarray) -> float:
    """sup |F_a - F_b| over the common grid; NaN when either is undefined."""
    a, b = np.asarray(cdf_a, float), np.asarray(cdf_b, float)
    if not len(a) or not (np.isfinite(a).all() and np.isfinite(b).all()):
        return float("nan")
    return float(np.max(np.abs(a - b)))


def ratio_interval(numerators, denominators, n_boot: int, seed: int = 0, level: float = LEVEL):
    """Pooled ratio sum(num) / sum(den) of per-block counts and its block-bootstrap interval:
    (ratio, [lo, hi]); (None, [None, None]) when the denominators sum to 0."""
    num, den = np.asarray(numerators, float), np.asarray(denominators, float)
    if den.sum() <= 0:
        return None, [None, None]
    w = block_weights(len(num), n_boot, seed)
    with np.errstate(invalid="ignore", divide="ignore"):
        reps = (w @ num) / (w @ den)
    return float(num.sum() / den.sum()), interval(reps, level)


def bootstrap_ks(blocks, n_boot: int, seed: int = 0, level: float = LEVEL) -> float:
    """One run's noise floor of a KS distance: the ``level`` quantile (0.95: the 95th percentile)
    of sup |F_replicate - F| between the ECDF of a block-bootstrap replicate and the pooled ECDF.
    ``blocks``: (n_blocks, n_edges + 1) histogram counts per block (snapshot), under/overflow at
    the ends; NaN with fewer than two blocks."""
    c = np.asarray(blocks, float)
    if len(c) < 2:
        return float("nan")
    pooled = cdf_from_counts(c.sum(axis=0))
    reps = cdf_from_counts(block_weights(len(c), n_boot, seed) @ c)
    return float(np.percentile(np.abs(reps - pooled[None, :]).max(axis=1), 100.0 * level))


def two_sample_floor(half_width_a: float, half_width_b: float) -> float:
    """Noise floor of a KS distance between two independent estimates, from their bootstrap
    half-widths or one-run floors (:func:`bootstrap_ks`): their quadrature sum."""
    return math.hypot(half_width_a, half_width_b)


def fit_slope(x, y) -> tuple[float, float]:
    """Least-squares slope of y on x and its standard error (NaN with fewer than 3 points)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if len(x) < 2 or np.ptp(x) == 0:
        return float("nan"), float("nan")
    slope, icpt = np.polyfit(x, y, 1)
    if len(x) < 3:
        return float(slope), float("nan")
    resid = y - (slope * x + icpt)
    se = math.sqrt(float(resid @ resid) / (len(x) - 2) / float(((x - x.mean()) ** 2).sum()))
    return float(slope), se
