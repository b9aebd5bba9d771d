"""postproc.stats, function by function, on inputs whose answer is known by hand or from numpy / scipy
written here (the statistics every comparison rests on; mutation testing showed which edges need pinning)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy import stats as sps

from postproc import stats


def test_block_weights_are_multinomial_resamples_of_whole_blocks():
    """Reason: each replicate draws n_blocks blocks with replacement: integer weights summing to n_blocks,
    reproducible for a seed, different between seeds, each block's mean weight 1."""
    w = stats.block_weights(5, 4000, seed=3)
    assert w.shape == (4000, 5) and w.dtype == float
    assert np.array_equal(w, np.round(w)) and (w >= 0).all()
    np.testing.assert_array_equal(w.sum(axis=1), 5.0)
    np.testing.assert_allclose(w.mean(axis=0), 1.0, atol=0.06)  # sd of a mean weight: sqrt(0.8/4000)
    assert np.array_equal(w, stats.block_weights(5, 4000, seed=3))
    assert np.array_equal(stats.block_weights(5, 50), stats.block_weights(5, 50, seed=0))  # default seed 0
    assert not np.array_equal(w, stats.block_weights(5, 4000, seed=4))
    one = stats.block_weights(3, 1)
    assert one.shape == (1, 3) and one.sum() == 3.0
    assert stats.block_weights(0, 7).shape == (7, 0)
    with pytest.raises(ValueError, match=r"n_boot must be >= 1, got 0"):
        stats.block_weights(3, 0)


def test_bootstrap_ks_by_hand():
    """Reason: blocks (2, 0) and (0, 2), pooled ECDF (0.5, 1).  A replicate draws k ~ Bin(2, 1/2) copies of the
    first block: k = 1 gives the pooled ECDF (distance 0), k = 0 or 2 the ECDF (0, 1) or (1, 1) (distance 0.5),
    each half of the time.  So the 95th percentile of the distance is 0.5 and the 25th is 0; identical blocks
    give 0; one block gives NaN; the seed defaults to 0 (5 unequal blocks: the value depends on the seed)."""
    b = np.array([[2.0, 0.0], [0.0, 2.0]])
    assert stats.bootstrap_ks(b, 2000) == 0.5 == stats.bootstrap_ks(b, 2000, level=0.995)
    assert stats.bootstrap_ks(b.tolist(), 2000, seed=5, level=0.25) == 0.0
    assert stats.bootstrap_ks([[1, 2, 3], [2, 4, 6]], 300) == 0.0
    assert math.isnan(stats.bootstrap_ks([[1.0, 2.0]], 100))
    r = np.random.default_rng(1).integers(0, 20, (5, 8))
    f0 = stats.bootstrap_ks(r, 200)
    assert f0 == stats.bootstrap_ks(r, 200, seed=0) != stats.bootstrap_ks(r, 200, seed=1)
    assert 0 < stats.bootstrap_ks(r, 200, level=0.5) < f0 < 1


def test_interval_is_the_central_percentile_interval():
    """Reason: values 0..100: the 95 % interval is [2.5, 97.5], the 90 % one [5, 95]; NaNs are ignored; no
    finite value gives [None, None]."""
    v = np.arange(101.0)
    assert stats.interval(v) == pytest.approx([2.5, 97.5])
    assert stats.interval(v, level=0.9) == pytest.approx([5.0, 95.0])
    assert stats.interval(np.r_[v, np.nan, np.nan]) == pytest.approx([2.5, 97.5])
    assert stats.interval([np.nan, np.inf]) == [None, None]
    assert stats.interval([]) == [None, None]
    lo, hi = stats.interval([4.0, 4.0, 4.0])
    assert (lo, hi) == (4.0, 4.0) and isinstance(lo, float)
    assert stats.LEVEL == 0.95


def test_cdf_from_counts_includes_under_and_overflow():
    """Reason: counts [1, 2, 0, 1] on 3 edges (underflow first, overflow last): F = [1, 3, 3] / 4; a zero
    total gives NaN; batches of histograms are handled row by row."""
    np.testing.assert_allclose(stats.cdf_from_counts(np.array([1, 2, 0, 1])), [0.25, 0.75, 0.75])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an empty histogram is NaN without a RuntimeWarning
        assert np.isnan(stats.cdf_from_counts(np.zeros(4))).all()
    F = stats.cdf_from_counts(np.array([[1, 2, 0, 1], [0, 0, 2, 2]]))
    np.testing.assert_allclose(F, [[0.25, 0.75, 0.75], [0.0, 0.0, 0.5]])


def test_quantile_interpolates_linearly_between_edges():
    """Reason: F = [0.2, 0.6, 1.0] on edges [0, 1, 2]: p = 0.4 -> 0.5, p = 0.8 -> 1.5, p = 0.6 -> 1 exactly,
    p <= 0.2 -> the first edge, p above every F -> the last edge; an undefined or empty ECDF -> NaN."""
    e, F = np.array([0.0, 1.0, 2.0]), np.array([0.2, 0.6, 1.0])
    assert stats.quantile(e, F, 0.4) == pytest.approx(0.5)
    assert stats.quantile(e, F, 0.8) == pytest.approx(1.5)
    assert stats.quantile(e, F, 0.6) == pytest.approx(1.0)
    assert stats.quantile(e, F, 0.1) == 0.0 and stats.quantile(e, F, 0.2) == 0.0
    assert stats.quantile(e, np.array([0.2, 0.6, 0.9]), 0.95) == 2.0
    assert math.isnan(stats.quantile(e, np.array([0.2, np.nan, 1.0]), 0.5))
    assert math.isnan(stats.quantile(np.array([]), np.array([]), 0.5))
    # a flat stretch: the first edge where F reaches p
    assert stats.quantile(np.array([0.0, 1.0, 2.0, 3.0]), np.array([0.0, 0.5, 0.5, 1.0]), 0.5) == pytest.approx(1.0)


def test_peak_bins_from_the_first_edge():
    """Reason: 0.5-wide fine steps grouped into 1-wide bins from edges[0] = 10: the fullest bin (11, 12]
    -> 11.5; a tie goes to the first bin; 2-wide bins; a width that is no multiple of the step, or
    narrower than it, is refused naming both; overflow never counts; nothing in the bins -> NaN."""
    e = np.arange(10.0, 14.01, 0.5)  # 9 edges, 8 fine steps
    c = np.zeros(len(e) + 1)
    c[1 : len(e)] = [1, 0, 3, 2, 1, 1, 0, 0]  # fine steps (10, 10.5], ..., (13.5, 14]
    c[-1] = 50  # overflow
    assert stats.peak(e, c, 1.0) == pytest.approx(11.5)
    assert stats.peak(e, c, 2.0) == pytest.approx(11.0)
    c2 = c.copy()
    c2[1 : len(e)] = [2, 0, 1, 1, 0, 0, 0, 0]  # bins 10-11 and 11-12 both hold 2
    assert stats.peak(e, c2, 1.0) == pytest.approx(10.5)
    with pytest.raises(ValueError, match=r"peak bin width 0.75 is not a multiple of the grid step 0.5"):
        stats.peak(e, c, 0.75)
    with pytest.raises(ValueError, match="not a multiple"):
        stats.peak(e, c, 0.25)
    empty = np.zeros(len(e) + 1)
    empty[-1] = 9
    assert math.isnan(stats.peak(e, empty, 1.0))
    # bins one grid step wide: the underflow (values equal to edges[0]) is the first step's, (10, 10.5] -> 10.25
    c4 = np.zeros(len(e) + 1)
    c4[0], c4[2] = 2, 3  # 2 at 10 exactly, 3 in (10.5, 11]
    assert stats.peak(e, c4, 0.5) == pytest.approx(10.75)
    c4[1] = 2  # 2 more in (10, 10.5]: the first step holds 4
    assert stats.peak(e, c4, 0.5) == pytest.approx(10.25)
    # a last partial bin is dropped: 1.5-wide bins over 8 steps of 0.5 -> 2 full bins of 3 steps
    c3 = np.zeros(len(e) + 1)
    c3[1 : len(e)] = [0, 0, 0, 1, 0, 0, 5, 5]
    assert stats.peak(e, c3, 1.5) == pytest.approx(10 + 1.5 * 1.5)


def test_ks_distance_is_the_sup_of_the_difference():
    """Reason: sup |F_a - F_b| over the grid, symmetric; NaN when either CDF is undefined or empty."""
    assert stats.ks_distance([0.0, 0.4, 1.0], [0.1, 0.1, 0.9]) == pytest.approx(0.3)
    assert stats.ks_distance([0.1, 0.1, 0.9], [0.0, 0.4, 1.0]) == pytest.approx(0.3)
    assert math.isnan(stats.ks_distance([0.0, np.nan], [0.0, 1.0]))
    assert math.isnan(stats.ks_distance([0.0, 1.0], [np.nan, 1.0]))
    assert math.isnan(stats.ks_distance([0.0, np.inf], [0.0, 1.0]))  # undefined, not an infinite distance
    assert math.isnan(stats.ks_distance([0.0, 1.0], [0.0, -np.inf]))
    assert math.isnan(stats.ks_distance([], []))


def test_ratio_interval_of_per_block_counts():
    """Reason: pooled ratio = sum(num) / sum(den) (hand: 6 / 20); equal block ratios give a zero-width
    interval; unequal ones an interval inside [min, max] of the block ratios that is wider than zero; a
    zero denominator gives (None, [None, None]); the level is honoured (90 % inside 95 %)."""
    r, ci = stats.ratio_interval([1, 2, 3], [4, 8, 8], n_boot=500)
    assert r == pytest.approx(6 / 20)
    assert 0.25 <= ci[0] < ci[1] <= 0.375
    r90, ci90 = stats.ratio_interval([1, 2, 3], [4, 8, 8], n_boot=500, level=0.9)
    assert ci[0] <= ci90[0] <= ci90[1] <= ci[1] and ci90[1] - ci90[0] < ci[1] - ci[0]
    # reproducible for a seed, the default seed is 0, and another seed draws other replicates
    num, den = [1, 5, 0, 3, 2, 7], [6, 9, 4, 8, 5, 9]
    assert stats.ratio_interval(num, den, n_boot=300) == stats.ratio_interval(num, den, n_boot=300, seed=0)
    assert stats.ratio_interval(num, den, n_boot=300, seed=5) == stats.ratio_interval(num, den, n_boot=300, seed=5)
    assert stats.ratio_interval(num, den, n_boot=300, seed=5)[1] != stats.ratio_interval(num, den, n_boot=300)[1]
    r, ci = stats.ratio_interval([2, 2, 2], [8, 8, 8], n_boot=50)
    assert r == pytest.approx(0.25) and ci == pytest.approx([0.25, 0.25])
    assert stats.ratio_interval([0, 0], [0, 0], n_boot=10) == (None, [None, None])
    assert stats.ratio_interval([1], [1], n_boot=10)[0] == 1.0


def test_ratio_interval_is_silent_when_a_replicate_has_no_denominator():
    """Reason: a replicate drawing only empty blocks divides by 0 (1/0 and 0/0); that replicate is dropped
    from the interval without a RuntimeWarning (warnings are errors here)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r, ci = stats.ratio_interval([1, 0, 1], [2, 0, 0], n_boot=400)
        r2, ci2 = stats.ratio_interval([1, 0], [2, 0], n_boot=400)
    assert r == pytest.approx(1.0) and r2 == pytest.approx(0.5)
    assert all(v is not None and math.isfinite(v) for v in ci + ci2)


def test_two_sample_floor_is_the_quadrature_sum():
    """Reason: half-widths 0.03 and 0.04 give a floor of 0.05 (hand)."""
    assert stats.two_sample_floor(0.03, 0.04) == pytest.approx(0.05)


def test_fit_slope_against_scipy_linregress():
    """Reason: an exact line has its slope and a zero standard error; seeded noisy points give scipy's
    linregress slope and stderr; NaNs are dropped; two points give the slope with a NaN error; one point
    or a constant x gives NaN for both."""
    assert stats.fit_slope([0, 1, 2, 3], [1, 3, 5, 7]) == pytest.approx((2.0, 0.0), abs=1e-12)
    rng = np.random.default_rng(4)
    x = np.linspace(0, 10, 30)
    y = 0.7 * x - 2 + rng.normal(0, 0.5, 30)
    ref = sps.linregress(x, y)
    s, se = stats.fit_slope(np.r_[x, np.nan], np.r_[y, 1.0])
    assert (s, se) == pytest.approx((ref.slope, ref.stderr), rel=1e-9)
    x3, y3 = [0.0, 1.0, 2.0], [0.0, 2.0, 1.0]  # three points: the first with a standard error
    ref3 = sps.linregress(x3, y3)
    assert stats.fit_slope(x3, y3) == pytest.approx((ref3.slope, ref3.stderr), rel=1e-12)
    s2, se2 = stats.fit_slope([0, 2], [1, 5])
    assert s2 == pytest.approx(2.0) and math.isnan(se2)
    assert all(math.isnan(v) for v in stats.fit_slope([1.0], [2.0]))
    assert all(math.isnan(v) for v in stats.fit_slope([1.0, 1.0, 1.0], [2.0, 3.0, 4.0]))
