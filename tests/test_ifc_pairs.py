"""Pair statistics: exact class prefix-sum method vs the plain 4D brute force, baselines."""

import numpy as np
import pytest

from ifc import constraints as cs
from ifc.model import run_model, set_samples, uniform_beta_baseline
from ifc.pairs import PairSamples, misalignment, pair_histograms_bruteforce, pair_histograms_exact, screening_angle


def _tv(p, q):
    return 0.5 * np.abs(p / p.sum() - q / q.sum()).sum()


def _compare(step, sampling, cset):
    s = set_samples(cs.configurations(step, sampling), cset)
    for sign in cset.signs():
        ps = s.pair_samples(sign)
        d_ex, a_ex = pair_histograms_exact(ps)
        d_bf, a_bf = pair_histograms_bruteforce(ps)
        np.testing.assert_array_equal(a_ex, a_bf)
        assert _tv(d_ex, d_bf) <= 1e-4
        # the exact method is exact: identical integer counts
        np.testing.assert_array_equal(np.rint(d_ex), d_bf)


@pytest.mark.parametrize("sampling", ["nodes", "centred"])
@pytest.mark.parametrize("name", ["none", "angles", "forces", "both"])
def test_exact_equals_bruteforce_5deg(name, sampling):
    _compare(5.0, sampling, cs.standard_sets()[name])


@pytest.mark.parametrize("name", ["angles", "both"])
def test_exact_equals_bruteforce_2deg_region_rules(name):
    """2 deg grid, the sets where the RI-RIV rules couple P1 and P2 (nodes: all degenerate lines)."""
    _compare(2.0, "nodes", cs.standard_sets()[name])


def test_exact_equals_bruteforce_reduced_separation_and_cohesion():
    """Generality: s = 30 deg (soft particles) and a tensile cap of 1.5 |f1| (cohesion)."""
    _compare(5.0, "centred", cs.ConstraintSet("soft", angles=True, forces=False, min_separation=30.0))
    _compare(5.0, "centred", cs.ConstraintSet("coh", angles=True, forces=True, tensile_cap=1.5))


def test_fft_delta_close_to_exact():
    s = set_samples(cs.configurations(2.0, "centred"), cs.standard_sets()["angles"])
    ps = s.pair_samples(1)
    d_ex, a_ex = pair_histograms_exact(ps)
    d_ff, a_ff = pair_histograms_exact(ps, delta_method="fft")
    np.testing.assert_array_equal(a_ex, a_ff)
    assert _tv(d_ex, d_ff) < 2e-3


def test_delta_alpha_definitions():
    assert misalignment(80.0, 30.0) == 70.0  # |110| > 90 -> 180 - 110
    assert misalignment(-40.0, 10.0) == 30.0
    assert misalignment(90.0, 90.0) == 0.0  # same vertical axis
    assert screening_angle(-70.0, 20.0) == 70.0


def test_region_rule_RIV_example():
    """P1 in RIV at (100, 260): P2 needs theta2' >= 80 and theta3' <= 280 (paper, Fig. 1(c,d))."""
    lo, hi = cs.pair_bounds(100.0, 260.0)
    assert (lo, hi) == (80.0, 280.0)
    assert cs.region(100.0, 260.0) == 4 and cs.region(130.0, 200.0) == 2
    # a two-configuration toy: P2 at (70, 250) violates theta2' >= 80, P2 at (80, 280) is allowed
    g = np.arange(0, 361, 10.0)
    ps = PairSamples(
        np.array([100.0, 70.0, 80.0]),
        np.array([260.0, 250.0, 280.0]),
        np.array([10.0, 20.0, 30.0]),
        g,
        region_rules=True,
    )
    d_bf, a_bf = pair_histograms_bruteforce(ps, 10.0)
    d_ex, a_ex = pair_histograms_exact(ps, 10.0)
    np.testing.assert_array_equal(a_ex, a_bf)
    np.testing.assert_array_equal(np.rint(d_ex), d_bf)
    # P1 #0 (bounds 80, 280) allows P2 {0, 2}; #1 (bounds 110, 290) none; #2 (100, 260) only {0}
    np.testing.assert_array_equal(a_bf, [0, 1, 0, 2, 0, 0, 0, 0, 0])


def test_uniform_beta_baselines():
    n = 720
    b = uniform_beta_baseline(n)
    d = b[b.quantity == "delta"]
    np.testing.assert_allclose(d.cdf, d.bin_hi / 90.0, atol=2.0 / n)
    a = b[b.quantity == "alpha"]
    np.testing.assert_allclose(a.cdf, (a.bin_hi / 90.0) ** 2, atol=1e-9)


def test_alpha_under_both_peaks_low_then_plateaus():
    """Paper: p(alpha) under angle and force constraints peaks at ~5 and plateaus for alpha >~ 30.
    5 deg alpha bins on a 2 deg grid (bins wider than the grid step, so grid aliasing does not
    dominate); measured: peak bin [5, 10), plateau within -24 %/+21 % of its mean."""
    t = run_model(2.0, "centred", sets=["both"], angle_bin=5.0).table
    a = t[t.quantity == "alpha"]
    x = (0.5 * (a.bin_lo + a.bin_hi)).to_numpy()
    p = a.pdf.to_numpy()
    assert x[np.argmax(p)] < 10.0
    plateau = p[a.bin_lo.to_numpy() >= 30]
    assert np.all(np.abs(plateau / plateau.mean() - 1) <= 0.25)


def test_exact_chunked_equals_unchunked(monkeypatch):
    """Blocking of P1 configurations (memory bound) does not change the counts."""
    import ifc.pairs as pairs

    s = set_samples(cs.configurations(5.0, "nodes"), cs.standard_sets()["angles"])
    ps = s.pair_samples(1)
    ref = pair_histograms_exact(ps)[0]
    monkeypatch.setattr(pairs, "P1_CHUNK", 7)
    np.testing.assert_array_equal(pair_histograms_exact(ps)[0], ref)


@pytest.mark.parametrize("n_buckets, band_chunk", [(4, 1 << 22), (1024, 5000)])
def test_lattice_bucket_extremes_equal_bruteforce(monkeypatch, n_buckets, band_chunk):
    """The RIV corner term with 4 remainder buckets (a quarter of its pairs listed and compared)
    and with 1024 buckets and small listing blocks: still identical to the brute force
    (node grids: on-lattice ties such as beta = 45, 90 and r = 0 remainders)."""
    import ifc.pairs as pairs

    monkeypatch.setattr(pairs, "MIN_BUCKETS", n_buckets)
    monkeypatch.setattr(pairs, "MAX_BUCKETS", n_buckets)
    monkeypatch.setattr(pairs, "BAND_CHUNK", band_chunk)
    for name in ("none", "both"):
        s = set_samples(cs.configurations(5.0 if name == "none" else 2.0, "nodes"), cs.standard_sets()[name])
        ps = s.pair_samples(1)
        np.testing.assert_array_equal(pairs.pair_histograms_exact(ps)[0], pairs.pair_histograms_bruteforce(ps)[0])


def test_lattice_split_is_exact_and_off_lattice_falls_back():
    """beta * 2**24 = n W + r with 0 <= r < W exactly.  beta off the 2**-24 lattice (uniform
    baseline with n = 3600, beta on multiples of 0.05) uses the binary-search path; there the
    brute force's rounded float sums settle bin-edge ties differently (measured: up to 64 of
    ~3000 per bin, before and after the lattice method), so only totals and TV are compared."""
    from ifc.pairs import _lattice, uniform_beta_samples

    beta = np.array([-89.5, -45.0, 0.0, 0.25, 44.999999940395355, 90.0])
    n, r, W = _lattice(beta, 1.0)
    assert W == 2**24 and np.all((r >= 0) & (r < W))
    np.testing.assert_array_equal(n * W + r, beta * 2**24)
    assert _lattice(np.array([0.05]), 1.0) is None
    ps = uniform_beta_samples(360 * 10)
    assert _lattice(ps.beta, 1.0) is None
    sub = PairSamples(ps.theta2[::7], ps.theta3[::7], ps.beta[::7], ps.grid, False)
    d_ex, d_bf = pair_histograms_exact(sub)[0], pair_histograms_bruteforce(sub)[0]
    assert d_ex.sum() == d_bf.sum() == sub.beta.size**2
    assert _tv(d_ex, d_bf) < 0.01


def test_fallback_chunked_equals_unchunked(monkeypatch):
    """P1 blocking of the binary-search fallback (beta off the 2**-24 lattice): same counts."""
    import ifc.pairs as pairs

    ps = pairs.uniform_beta_samples(900)  # beta on multiples of 0.2: off the lattice
    assert pairs._lattice(ps.beta, 1.0) is None
    ref = pairs.pair_histograms_exact(ps)[0]
    monkeypatch.setattr(pairs, "P1_CHUNK", 7)
    np.testing.assert_array_equal(pairs.pair_histograms_exact(ps)[0], ref)
