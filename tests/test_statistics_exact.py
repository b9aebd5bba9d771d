"""Exact expectations for every statistic summary.json and cdfs.csv report, from inputs whose answer
is known by hand (or from a closed form, scipy.stats or a direct numpy computation written here),
next to seeded-noise cases with a stated tolerance.

Named inputs (each a one-line reason):
* ``ALPHA_HAND`` = [5, 20, 20, 80] deg: the ECDF jumps from 1/4 to 3/4 across the grid edge 20, so
  alpha50 is the linear interpolation 19.95 + (0.5 - 0.25) / 0.5 * 0.05 = 19.975 deg;
* ``DELTA_HAND`` = [10.01, 10.02, 50] deg: two values inside one 0.05-deg grid step, so delta50 is
  10 + (0.5 / (2/3)) * 0.05 = 10.0375 deg;
* ``PEAK_HAND``: 5 values at 37.3, 3 at 12.2, 4 at 60.9 deg: the 1-deg bin (37, 38] holds most, peak 37.5;
* ``A_HAND`` = [-5.5, -3.5, -3, -2, -1, -1, -1, -0.5, 0.2, 4]: 3/10 at A <= -3, 4/10 at A <= -1.01,
  3/10 in (-1.01, -0.99] (under- and overflow count: the CDF is over every grain);
* ``KS_HAND`` = [10, 20, 30, 40] deg against P = x/90: sup |F_n - F| = 1 - 40/90 = 5/9 at x = 40.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

sys.path.insert(0, str(Path(__file__).parent / "fixtures" / "postproc"))
import cases  # noqa: E402

from postproc import cdfs, pipeline, stats  # noqa: E402
from postproc.dumpwrite import ATOM_COLUMNS, atoms_array, format_snapshot  # noqa: E402
from postproc.geometry import Box  # noqa: E402
from postproc.pipeline import Options, analyse  # noqa: E402
from postproc.readers import LAMMPS_PAIR_COLUMNS, DumpFormatError, liggghts_pair_columns  # noqa: E402

ALPHA_HAND = [5.0, 20.0, 20.0, 80.0]
DELTA_HAND = [10.01, 10.02, 50.0]
PEAK_HAND = [37.3] * 5 + [12.2] * 3 + [60.9] * 4
A_HAND = [-5.5, -3.5, -3.0, -2.0, -1.0, -1.0, -1.0, -0.5, 0.2, 4.0]
KS_HAND = [10.0, 20.0, 30.0, 40.0]
BOX = Box(np.array([-50.0, -50.0, -0.5]), np.array([50.0, 50.0, 0.5]))


def pooled(quantity, *blocks):
    """A PooledCDF of ``quantity`` with one block (snapshot) per argument."""
    pc = cdfs.PooledCDF(quantity)
    for b in blocks:
        pc.add(np.asarray(b, float))
    return pc


def summarise(pooled_by_q, pooled_fn=None, sliding=None, n_boot=200, **opt):
    """pipeline._summarise on hand-made pooled histograms (no dumps), with empty counts."""
    tot = dict(
        snapshots=1,
        contacts=0,
        contacts_with_angles=0,
        particles=0,
        rattlers=0,
        chains=0,
        chain_members=0,
        near_isotropic=0,
        complex_pairs=0,
        particles_outside_window=0,
        contacts_outside_window=0,
    )
    o = Options(n_boot=n_boot, **opt).resolved()
    return pipeline._summarise(pooled_by_q, tot, [], [], [], [], o, {}, pooled_fn, sliding)


# ------------------------------------------------------------------ quantiles and peak ----
def test_alpha50_and_delta50_by_linear_interpolation_of_a_hand_sample():
    """Reason: alpha50 / delta50 are the ECDF's 0.5 crossing, linear between grid edges (19.975, 10.0375)."""
    q = summarise({"alpha": pooled("alpha", ALPHA_HAND), "delta": pooled("delta", DELTA_HAND)})["quantities"]
    assert q["alpha"]["alpha50_deg"] == pytest.approx(19.975, abs=1e-9)
    assert q["delta"]["delta50_deg"] == pytest.approx(10.0 + 0.75 * 0.05, abs=1e-9)
    assert q["alpha"]["n"] == 4 and q["delta"]["n"] == 3
    # one block: every bootstrap replicate is the sample itself, so the 95 % interval is the point
    assert q["alpha"]["alpha50_ci95_deg"] == pytest.approx([19.975, 19.975], abs=1e-9)
    assert q["delta"]["delta50_ci95_deg"] == pytest.approx([10.0375, 10.0375], abs=1e-9)


def test_quantile_on_an_edge_and_outside_the_range():
    """Reason: a crossing exactly at an edge returns that edge; p below the first / above the last value
    returns the first / last edge (hand: [10, 20, 30, 40] has F(20) = 0.5 exactly)."""
    pc = pooled("alpha", KS_HAND)
    assert pc.quantile(0.5) == pytest.approx(19.95 + 0.05, abs=1e-9)
    assert pc.quantile(0.75) == pytest.approx(30.0, abs=1e-9)
    assert pc.quantile(0.0) == 0.0
    assert stats.quantile(np.array([0.0, 1.0, 2.0]), np.array([0.2, 0.6, 1.0]), 0.4) == pytest.approx(0.5)
    assert stats.quantile(np.array([0.0, 1.0, 2.0]), np.array([0.2, 0.6, 0.9]), 0.95) == 2.0
    assert math.isnan(stats.quantile(np.array([0.0, 1.0]), np.array([np.nan, np.nan]), 0.5))


def test_alpha_peak_of_a_known_histogram():
    """Reason: the peak of p(alpha) is the centre of the fullest 1-deg bin (37, 38] -> 37.5; a tie goes
    to the first bin; identical blocks give a zero-width interval at the peak."""
    q = summarise({"alpha": pooled("alpha", PEAK_HAND, PEAK_HAND)})["quantities"]["alpha"]
    assert q["alpha_peak_deg"] == pytest.approx(37.5, abs=1e-12)
    assert q["alpha_peak_bin_deg"] == 1.0
    assert q["alpha_peak_ci95_deg"] == pytest.approx([37.5, 37.5], abs=1e-12)
    tie = pooled("alpha", [12.2] * 4 + [60.9] * 4)
    assert tie.peak() == pytest.approx(12.5)
    assert tie.peak(width=2.0) == pytest.approx(13.0)  # 2-deg bins (12, 14] -> centre 13
    assert math.isnan(pooled("alpha", []).peak())
    # alpha = 0 exactly (a straight load path) lies in the first bin [0, 1], not outside the histogram
    assert pooled("alpha", [0.0, 0.0, 0.4, 1.5]).peak() == pytest.approx(0.5)


def test_alpha_peak_interval_spans_both_modes_of_a_two_type_sample():
    """Reason: 11 blocks peak at 37.5 and 9 at 12.5; a resample has the pooled peak at 12.5 iff it
    draws <= 10 blocks of the first type (P = binom.cdf(10, 20, 0.55) = 0.41), so the 95 % interval is
    [12.5, 37.5] and the point is 37.5 (hand count: 64 at 37.3 against 56 at 12.2)."""
    a = [37.3] * 5 + [12.2]
    b = [12.2] * 5 + [37.3]
    assert sps.binom.cdf(10, 20, 0.55) > 0.3
    q = summarise({"alpha": pooled("alpha", *([a] * 11 + [b] * 9))})["quantities"]["alpha"]
    assert q["alpha_peak_deg"] == pytest.approx(37.5)
    assert q["alpha_peak_ci95_deg"] == pytest.approx([12.5, 37.5])


# ----------------------------------------------------------------- P(A) fractions ----
def test_A_fractions_of_a_hand_sample():
    """Reason: P(A <= -1.01) = 4/10, the jump in (-1.01, -0.99] = 3/10, P(A <= -3) = 3/10 (A_HAND), and
    two identical blocks give zero-width intervals at those values."""
    q = summarise({"A": pooled("A", A_HAND, A_HAND)})["quantities"]["A"]
    assert q["n"] == 20
    for key, want in (("P_A_below_m1.01", 0.4), ("jump_at_m1", 0.3), ("P_A_below_m3", 0.3)):
        assert q[key] == pytest.approx(want, abs=1e-12), key
        assert q[key + "_ci95"] == pytest.approx([want, want], abs=1e-12), key
    assert q["ks_uniform_beta"] is None  # no uniform-beta baseline for A


def test_A_fraction_interval_lies_between_the_block_fractions():
    """Reason: with equal block sizes a resampled fraction is a mean of block fractions, so its 95 %
    interval lies inside [min, max] of them (hand: 1/4 and 3/4 of each block below -1.01), and with
    10 + 10 blocks it is wider than zero."""
    lo_block = [-2.0, 0.0, 0.1, 0.2]  # 1/4 below -1.01
    hi_block = [-2.0, -3.0, -1.5, 0.2]  # 3/4 below -1.01
    q = summarise({"A": pooled("A", *([lo_block, hi_block] * 10))})["quantities"]["A"]
    assert q["P_A_below_m1.01"] == pytest.approx(0.5)
    lo, hi = q["P_A_below_m1.01_ci95"]
    assert 0.25 <= lo < 0.5 < hi <= 0.75
    assert q["jump_at_m1"] == 0.0 and q["P_A_below_m3"] == pytest.approx(10 / 80)


def test_empty_A_gives_null_fractions():
    """Reason: no grains -> every fraction and interval is null, never 0 (nothing was measured)."""
    q = summarise({"A": pooled("A")})["quantities"]["A"]
    assert q["n"] == 0 and q["P_A_below_m1.01"] is None and q["jump_at_m1_ci95"] == [None, None]


# ------------------------------------------------------------------------ forces ----
def test_fn_median_of_a_hand_sample_and_sliding_fraction():
    """Reason: log10 f_n = [0, 1, 1, 2] crosses 0.5 between edges 0.995 and 1.0 (F = 1/4 -> 3/4), so
    fn_median = 10^(0.995 + 0.5 * 0.005) = 10^0.9975; sliding 3 of 12 contacts (blocks 1/4, 1/4, 1/4)
    gives 0.25 with a zero-width interval."""
    fn = pooled("log10_fn", np.log10([1.0, 10.0, 10.0, 100.0]))
    f = summarise({}, pooled_fn=fn, sliding=([1, 1, 1], [4, 4, 4]))["forces"]
    assert f["fn_median"] == pytest.approx(10**0.9975, rel=1e-12)
    assert f["fn_median_ci95"] == pytest.approx([10**0.9975] * 2, rel=1e-12)
    assert f["n_loaded_contacts"] == 4
    assert f["sliding_fraction"] == pytest.approx(0.25) and f["sliding_fraction_ci95"] == pytest.approx([0.25, 0.25])
    assert f["sliding_ratio"] == 0.99
    none = summarise({}, sliding=([0, 0], [0, 0]))["forces"]
    assert none["sliding_fraction"] is None and none["fn_median"] is None


def test_sliding_contacts_counted_at_the_coulomb_cap_less_one_percent(tmp_path):
    """Reason: in a 7-disk chain with mu = 0.5 the four inner contacts carry |f_t| / f_n = 0.1, 0.496,
    0.6, 0.3: two of them (0.496 >= 0.99 mu = 0.495, and 0.6) slide -> sliding_fraction 0.5; every
    f_n is 10, so the median is 10^(0.995 + 0.0025) on the 0.005-wide log10 grid."""
    pos, R, pairs, f = cases.straight_chain(7, F=10.0)
    ratio = np.array([0.0, 0.1, 0.496, 0.6, 0.3, 0.0])  # per contact 1-2 ... 6-7
    f = f + np.c_[np.zeros(6), 10.0 * ratio, np.zeros(6)]  # tangential (y) part on i
    p, a = cases.write_case(tmp_path / "slide", pos, R, pairs, f, meta={"mu": 0.5})
    s = analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=20))
    assert s["forces"]["n_loaded_contacts"] == 4
    assert s["forces"]["sliding_fraction"] == pytest.approx(0.5)
    assert s["forces"]["mu"] == 0.5
    assert s["forces"]["fn_median"] == pytest.approx(10**0.9975, rel=1e-9)
    con = pd.read_parquet(tmp_path / "o" / "contacts.parquet")
    np.testing.assert_allclose(con["fn"], 10.0, rtol=1e-12)
    np.testing.assert_allclose(con["ft"], 10.0 * ratio, atol=1e-12)


# ------------------------------------------------------------ bootstrap bands, noise ----
def _block_normal(rng, k=40, m=50, mean=45.0, sd_block=4.0, sd_within=10.0):
    """K blocks of m values, v = mean + c_k + e, c_k ~ N(0, sd_block), e ~ N(0, sd_within): the pooled
    CDF has the closed form Phi((x - mean) / sqrt(sd_block^2 + sd_within^2))."""
    return [mean + rng.normal(0, sd_block) + rng.normal(0, sd_within, m) for _ in range(k)]


def test_bootstrap_band_of_one_sample_brackets_its_cdf():
    """Reason: one seeded sample of 40 correlated blocks: wherever 0 < cdf < 1 the 95 % band (200
    replicates) has lo <= cdf <= hi and hi > lo, the band is NaN-free, and at x = 45 its width is within a
    factor 2 of 2 x 1.96 x the sd of F_n(45) over blocks (computed here from the block fractions)."""
    rng = np.random.default_rng(7)
    blocks = _block_normal(rng)
    t = pooled("alpha", *blocks).table("c", n_boot=200, seed=3).set_index("x")
    inner = t[(t.cdf > 0) & (t.cdf < 1)]
    assert len(inner) > 50 and (inner.hi > inner.lo).all()
    assert (inner.lo <= inner.cdf).all() and (inner.cdf <= inner.hi).all()
    assert np.isfinite(t[["lo", "hi"]].to_numpy()).all()
    # sd of the pooled F_n(45) over blocks: sd of the block fractions / sqrt(K) (the block bootstrap's target)
    frac = np.array([(b <= 45.0).mean() for b in blocks])
    sd = frac.std(ddof=0) / math.sqrt(len(blocks))
    width = t.loc[45.0, "hi"] - t.loc[45.0, "lo"]
    assert 0.5 * 2 * 1.96 * sd < width < 2.0 * 2 * 1.96 * sd, (width, sd)


def test_bootstrap_bands_are_wide_and_cover_the_truth_at_the_stated_rate():
    """Reason: over 150 seeded samples of 40 correlated blocks the 95 % block-bootstrap band of the CDF
    (100 replicates) is wider than zero and covers the closed-form truth at x = 35 and 45 deg in 85-99 %
    of the seeds (measured 91-92 %: the percentile bootstrap with 40 blocks under-covers a little;
    binomial sd of the rate over 150 seeds 2.3 %)."""
    sd = math.hypot(4.0, 10.0)
    xs = (35.0, 45.0)
    truth = {x: sps.norm.cdf((x - 45.0) / sd) for x in xs}
    hits = {x: 0 for x in xs}
    n_seeds = 150
    for seed in range(n_seeds):
        pc = pooled("alpha", *_block_normal(np.random.default_rng(seed)))
        t = pc.table("c", n_boot=100, seed=seed).set_index("x")
        inner = t[(t.cdf > 0) & (t.cdf < 1)]
        assert (inner.hi - inner.lo > 0).all(), seed
        assert (t.lo <= t.cdf + 1e-12).all() and (t.cdf <= t.hi + 1e-12).all()
        for x in xs:
            hits[x] += bool(t.loc[x, "lo"] <= truth[x] <= t.loc[x, "hi"])
    for x in xs:
        assert 0.85 <= hits[x] / n_seeds <= 0.99, (x, hits[x] / n_seeds)


def test_median_intervals_cover_the_true_median_at_the_stated_rate():
    """Reason: alpha50_ci95_deg and delta50_ci95_deg (100 replicates) of the same kind of correlated
    blocks cover the true median 45 deg in 85-99 % of 100 seeds, and are never of zero width."""
    hits = {"alpha": 0, "delta": 0}
    n_seeds = 100
    for seed in range(n_seeds):
        blocks = _block_normal(np.random.default_rng(1000 + seed), k=40, m=30)
        q = summarise({"alpha": pooled("alpha", *blocks), "delta": pooled("delta", *blocks)}, seed=seed, n_boot=100)[
            "quantities"
        ]
        for name, key in (("alpha", "alpha50_ci95_deg"), ("delta", "delta50_ci95_deg")):
            lo, hi = q[name][key]
            assert hi > lo
            hits[name] += bool(lo <= 45.0 <= hi)
    for name in hits:
        assert 0.85 <= hits[name] / n_seeds <= 0.99, (name, hits[name] / n_seeds)


def test_empty_pooled_table_has_bands_equal_to_its_undefined_cdf():
    """Reason: no values -> no bootstrap; the band is the (NaN) CDF itself, never invented numbers."""
    t = cdfs.PooledCDF("delta").table("c")
    assert t.cdf.isna().all() and t.lo.isna().all() and t.hi.isna().all()


# ------------------------------------------------------------- uniform-beta baselines ----
def test_uniform_beta_baselines_against_their_formulas():
    """Reason: P(delta) = delta/90, P(alpha) = (alpha/90)^2, P(|beta|) = |beta|/90, clipped to [0, 1]."""
    x = np.array([-5.0, 0.0, 22.5, 45.0, 60.0, 90.0, 100.0])
    xc = np.clip(x, 0, 90) / 90
    np.testing.assert_allclose(cdfs.uniform_beta_cdf("delta", x), xc, atol=1e-15)
    np.testing.assert_allclose(cdfs.uniform_beta_cdf("alpha", x), xc**2, atol=1e-15)
    np.testing.assert_allclose(cdfs.uniform_beta_cdf("beta", x), xc, atol=1e-15)
    assert cdfs.uniform_beta_cdf("alpha", 45.0) == pytest.approx(0.25)
    assert cdfs.uniform_beta_cdf("A", x) is None


def test_uniform_beta_baselines_against_a_simulated_uniform_beta():
    """Reason: beta_1, beta_2 ~ U[-90, 90) (seeded, n = 40000), delta = |beta_1 + beta_2| folded to <= 90,
    alpha = max |beta|: the baselines pass scipy's KS test and the pooled KS is below the 99.9 %
    critical value 1.949 / sqrt(n)."""
    rng = np.random.default_rng(2026)
    n = 40_000
    b1, b2 = rng.uniform(-90, 90, n), rng.uniform(-90, 90, n)
    s = np.abs(b1 + b2)
    sample = {"delta": np.where(s > 90, 180 - s, s), "alpha": np.maximum(np.abs(b1), np.abs(b2)), "beta": np.abs(b1)}
    crit = 1.949 / math.sqrt(n)
    for q, v in sample.items():
        model = lambda x, q=q: cdfs.uniform_beta_cdf(q, x)  # noqa: E731
        d = sps.kstest(v, model).statistic
        assert d < crit, (q, d)
        assert pooled(q, v).ks(model) < crit, q
    # the wrong baseline is far outside that tolerance
    assert sps.kstest(sample["alpha"], lambda x: np.asarray(x) / 90).statistic > 10 * crit


def test_ks_against_a_closed_form():
    """Reason: KS_HAND against x/90: sup |F_n - F| = 5/9 (hand), equal to scipy's exact statistic."""
    pc = pooled("delta", KS_HAND)
    assert pc.ks(lambda x: np.asarray(x) / 90.0) == pytest.approx(5 / 9, abs=1e-12)
    assert sps.kstest(KS_HAND, sps.uniform(0, 90).cdf).statistic == pytest.approx(5 / 9, abs=1e-12)
    assert stats.ks_distance([0.1, 0.5, 1.0], [0.2, 0.2, 1.0]) == pytest.approx(0.3)
    assert math.isnan(pooled("delta").ks(lambda x: x / 90))


def test_summary_ks_values_against_a_hand_ifc_table(tmp_path):
    """Reason: ks_uniform_beta of KS_HAND is 5/9 for delta (x/90) and 1 - (40/90)^2 = 65/81 for alpha;
    ks_ifc_both against an IFC table whose CDF is (x/90)^3 (1-deg bins) is 1 - (40/90)^3."""
    e = np.arange(0.0, 91.0, 1.0)
    rows = [
        pd.DataFrame(
            {
                "constraint": "both",
                "quantity": q,
                "bin_lo": e[:-1],
                "bin_hi": e[1:],
                "pdf": np.diff((e / 90) ** 3),
                "cdf": (e[1:] / 90) ** 3,
            }
        )
        for q in ("delta", "alpha")
    ]
    a = np.linspace(-1.0, 0.0, 11)  # the analysis needs an A curve too: uniform on [-1, 0]
    rows.append(
        pd.DataFrame(
            {"constraint": "both", "quantity": "A", "bin_lo": a[:-1], "bin_hi": a[1:], "pdf": 1.0, "cdf": a[1:] + 1.0}
        )
    )
    csv = tmp_path / "ifc.csv"
    pd.concat(rows).to_csv(csv, index=False)
    q = summarise({"delta": pooled("delta", KS_HAND), "alpha": pooled("alpha", KS_HAND)}, ifc_csv=str(csv))[
        "quantities"
    ]
    assert q["delta"]["ks_uniform_beta"] == pytest.approx(5 / 9, abs=1e-12)
    assert q["alpha"]["ks_uniform_beta"] == pytest.approx(65 / 81, abs=1e-12)
    assert q["alpha"]["ks_ifc_both"] == pytest.approx(1 - (40 / 90) ** 3, abs=1e-12)
    assert q["delta"]["ks_ifc_both"] == pytest.approx(1 - (40 / 90) ** 3, abs=1e-12)


# ------------------------------------------------------------------ stress magnitude ----
def test_disk_stress_magnitude_of_a_straight_chain(tmp_path):
    """Reason: an inner disk of a chain pushed by F on both sides has sigma = -2 F R u u / (pi R^2), so
    sigma2 = -2 F / (pi R) = -40/pi for F = 10, R = 0.5 (the disk AREA pi R^2, not 2 pi R^2), sigma1 = 0;
    all alpha are 0, so alpha50 is within the first 0.05-deg grid step and the alpha peak is the centre 0.5 of the first bin [0, 1]."""
    pos, R, pairs, f = cases.straight_chain(7, F=10.0, angle_deg=30.0)
    p, a = cases.write_case(tmp_path / "c", pos, R, pairs, f)
    s = analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=10))
    part = pd.read_parquet(tmp_path / "o" / "particles.parquet").set_index("id")
    inner = part.loc[2:6]
    np.testing.assert_allclose(inner["sigma2"], -2 * 10.0 / (np.pi * 0.5), rtol=1e-12)
    np.testing.assert_allclose(inner["sigma1"], 0.0, atol=1e-12)
    # an end disk has one contact: sigma2 = -F R / (pi R^2) (half, reported though it is a rattler)
    assert part.loc[1, "sigma2"] == pytest.approx(-10.0 / (np.pi * 0.5), rel=1e-12)
    assert s["conventions"]["volume"] == "disk"
    # every contact's alpha is 0 up to rounding (at or just above 0): alpha50 lies in the first grid step and
    # the peak is the first bin's centre
    assert 0.0 <= s["quantities"]["alpha"]["alpha50_deg"] <= 0.05
    assert s["quantities"]["alpha"]["alpha_peak_deg"] == pytest.approx(0.5)


@pytest.mark.parametrize("t2,t3", [(100.0, 230.0), (135.0, 250.0)])
def test_disk_stress_of_a_four_disk_cluster_against_numpy(tmp_path, t2, t3):
    """Reason: P1 of the IFC cluster: sigma = -(1/(pi R)) sum_c F_c n_c n_c; its eigenvalues from
    numpy's eigvalsh written here must equal the pipeline's sigma1, sigma2."""
    pos, R, pairs, f, _ = cases.ifc_cluster(t2, t3)
    p, a = cases.write_case(tmp_path / "c", pos, R, pairs, f)
    analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=10))
    p1 = pd.read_parquet(tmp_path / "o" / "particles.parquet").set_index("id").loc[1]
    n = pos[1:, :2] / np.linalg.norm(pos[1:, :2], axis=1, keepdims=True)
    F = np.linalg.norm(f[:, :2], axis=1)
    sig = -np.einsum("c,ca,cb->ab", F, n, n) / (np.pi * R)
    w = np.linalg.eigvalsh(sig)
    assert (p1.sigma2, p1.sigma1) == pytest.approx(tuple(w), rel=1e-9)
    assert p1.A == pytest.approx((w[1] - w[0]) / (w[1] + w[0]), rel=1e-9)


# ------------------------------------------------------------------------ levers ----
R_I, R_J, OVERLAP = 0.5, 0.3, 0.02
CP_OFFSET = np.array([0.45, 0.1, 0.0])  # contact point - x_i: away from R_i n = (0.5, 0, 0)


def _two_disk_case(d: Path):
    """Two unequal disks (R 0.5 and 0.3, overlap 0.02 along x) with a force having a tangential part
    and a dumped contact point off the line of centres; LIGGGHTS layout with delta and contactPoint."""
    xi = np.array([1.0, 2.0, 0.0])
    dist = R_I + R_J - OVERLAP
    xj = xi + np.array([dist, 0.0, 0.0])
    force = np.array([-8.0, 3.0, 0.0])  # on i: compressive normal + tangential
    kw = ["pos", "id", "force", "delta", "contactPoint"]
    cols = liggghts_pair_columns(kw)
    row = np.r_[xi, xj, 1, 2, 0, force, OVERLAP, xi + CP_OFFSET][None, :]
    d.mkdir(parents=True, exist_ok=True)
    (d / "pairs.dump").write_text(format_snapshot(0, BOX, cols, row, kind="entries"))
    (d / "atoms.dump").write_text(
        format_snapshot(0, BOX, ATOM_COLUMNS, atoms_array([1, 2], np.vstack([xi, xj]), [R_I, R_J]))
    )
    (d / "meta.json").write_text(json.dumps({"pair_keywords": kw, "dimension": 2}))
    return xi, xj, force


def _expected_levers(lever, xi, xj):
    n = (xj - xi) / np.linalg.norm(xj - xi)
    b = xj - xi
    if lever == "radius":
        return R_I * n, -R_J * n
    if lever == "split":
        return R_I / (R_I + R_J) * b, -R_J / (R_I + R_J) * b
    if lever == "overlap":
        return (R_I - OVERLAP / 2) * n, -(R_J - OVERLAP / 2) * n
    cp = xi + CP_OFFSET
    return cp - xi, cp - xj


@pytest.mark.parametrize("lever", ["contact", "overlap", "split", "radius"])
def test_lever_conventions_with_the_contact_point_away_from_R_n(tmp_path, lever):
    """Reason: sigma_i = f (x) r_i / (pi R_i^2) and sigma_j = -f (x) r_j / (pi R_j^2) with r from the
    lever rule (contact: cp - x; overlap: (R - delta/2) n; split: R/(R_i + R_j) of the branch; radius:
    R n), computed here with numpy; the four rules give four different tensors for this contact."""
    xi, xj, force = _two_disk_case(tmp_path / "d")
    analyse(
        [str(tmp_path / "d" / "pairs.dump")],
        [str(tmp_path / "d" / "atoms.dump")],
        tmp_path / "o",
        Options(layout="liggghts", lever=lever, n_boot=5),
    )
    part = pd.read_parquet(tmp_path / "o" / "particles.parquet").set_index("id")
    ri, rj = _expected_levers(lever, xi, xj)
    for pid, f, r, R in ((1, force, ri, R_I), (2, -force, rj, R_J)):
        sig = np.outer(f[:2], r[:2]) / (np.pi * R**2)
        w = np.linalg.eigvalsh(0.5 * (sig + sig.T))
        asym = abs(sig[0, 1] - sig[1, 0]) * math.sqrt(0.5) / np.linalg.norm(sig)
        got = part.loc[pid]
        assert (got.sigma2, got.sigma1) == pytest.approx(tuple(w), rel=1e-9, abs=1e-12), (lever, pid)
        assert got.asym == pytest.approx(asym, rel=1e-9, abs=1e-12), (lever, pid)
    # the levers differ between the rules, so the tensors do
    others = {k: _expected_levers(k, xi, xj)[0] for k in ("contact", "overlap", "split", "radius")}
    assert all(np.abs(others[lever] - v).max() > 1e-3 for k, v in others.items() if k != lever)


# ---------------------------------------------------------------- --above-mean ----
def _two_strength_chain():
    """10 disks on a line: contacts 1-2 ... 5-6 push with F = 1, 6-7 ... 9-10 with F = 10.  Inner |sigma2|
    (x pi R) = 2, 2, 2, 2, 11, 20, 20, 20 for disks 2..9: mean 79/8 = 9.875, so disks 6..9 are above it."""
    pos, R, pairs, f = cases.straight_chain(10, F=1.0)
    f = f * np.r_[np.ones(5), np.full(4, 10.0)][:, None]
    return pos, R, pairs, f


@pytest.mark.parametrize("above_mean,members,ids", [(False, 8, set(range(2, 10))), (True, 4, {6, 7, 8, 9})])
def test_above_mean_filter_changes_the_chains(tmp_path, above_mean, members, ids):
    """Reason: without the filter the 8 stressed disks form one chain; with --above-mean only the 4 disks
    whose |sigma2| exceeds the mean (hand count in _two_strength_chain) do."""
    p, a = cases.write_case(tmp_path / "c", *_two_strength_chain())
    s = analyse([p], [a], tmp_path / "o", Options(layout="liggghts", above_mean=above_mean, n_boot=5))
    part = pd.read_parquet(tmp_path / "o" / "particles.parquet")
    assert s["counts"]["chains"] == 1 and s["counts"]["chain_members"] == members
    assert set(part.loc[part.chain_id >= 0, "id"]) == ids
    assert s["conventions"]["above_mean_filter"] is above_mean


# ------------------------------------------------------------------- validations ----
def _write(d: Path, atoms_rows, pair_rows, t_atoms=0, t_pairs=0, layout="lammps", kw=None):
    d.mkdir(parents=True, exist_ok=True)
    ids, pos, rad = atoms_rows
    (d / "atoms.dump").write_text(format_snapshot(t_atoms, BOX, ATOM_COLUMNS, atoms_array(ids, pos, rad)))
    if layout == "lammps":
        cols, meta = LAMMPS_PAIR_COLUMNS, {"pair_columns": LAMMPS_PAIR_COLUMNS, "dimension": 2}
    else:
        cols, meta = liggghts_pair_columns(kw), {"pair_keywords": kw, "dimension": 2}
    (d / "pairs.dump").write_text(format_snapshot(t_pairs, BOX, cols, np.atleast_2d(pair_rows), kind="entries"))
    (d / "meta.json").write_text(json.dumps(meta))
    return [str(d / "pairs.dump")], [str(d / "atoms.dump")]


def _run(tmp_path, pairs, atoms, layout="lammps"):
    analyse(pairs, atoms, tmp_path / "o", Options(layout=layout, n_boot=5))


def test_timestep_mismatch_between_pair_and_atom_snapshots_is_refused(tmp_path):
    """Reason: a pair snapshot analysed with the particles of another timestep gives wrong branch vectors;
    the message names both timesteps, and nothing is written."""
    pos = np.array([[0.0, 0.0, 0.0], [0.99, 0.0, 0.0]])
    pr, at = _write(
        tmp_path / "d", ([1, 2], pos, [0.5, 0.5]), [1, 2, -0.99, 0, 0, -5, 0, 0, 0, 0, 0], t_atoms=100, t_pairs=200
    )
    with pytest.raises(DumpFormatError, match=r"timestep 200 does not match particle snapshot .*\(timestep 100\)"):
        _run(tmp_path, pr, at)
    assert not (tmp_path / "o" / "summary.json").exists()


@pytest.mark.parametrize(
    "layout,kw", [("lammps", None), ("liggghts", ["pos", "id", "force"]), ("liggghts", ["id", "force"])]
)
def test_coincident_centres_are_refused(tmp_path, layout, kw):
    """Reason: a contact between two particles at the same place has no normal; each route to the branch
    vector (dumped dx, dumped positions, particle-file positions) stops with 'coincident centres'."""
    pos = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [3.0, 1.0, 0.0]])
    if layout == "lammps":
        row = [1, 2, 0, 0, 0, -5, 0, 0, 0, 0, 0]
    elif "pos" in kw:
        row = np.r_[pos[0], pos[1], 1, 2, 0, -5, 0, 0]
    else:
        row = [1, 2, 0, -5, 0, 0]
    pr, at = _write(tmp_path / "d", ([1, 2, 3], pos, [0.5] * 3), row, layout=layout, kw=kw)
    with pytest.raises(DumpFormatError, match="coincident centres for contact 1-2"):
        _run(tmp_path, pr, at, layout)


@pytest.mark.parametrize("ids,dup", [([1, 2, 2, 3], 2), ([1, 10**9, 10**9, 7], 10**9)])
def test_duplicate_particle_ids_are_refused(tmp_path, ids, dup):
    """Reason: two particles with one id make every contact of that id ambiguous; dense and sparse ids
    (the two lookup paths) both stop with 'duplicate particle id N'."""
    pos = np.array([[0.0, 0.0, 0.0], [0.99, 0.0, 0.0], [5.0, 5.0, 0.0], [9.0, 9.0, 0.0]])
    row = [ids[0], ids[1], -0.99, 0, 0, -5, 0, 0, 0, 0, 0]
    pr, at = _write(tmp_path / "d", (ids, pos, [0.5] * 4), row)
    with pytest.raises(DumpFormatError, match=f"duplicate particle id {dup}"):
        _run(tmp_path, pr, at)
