"""ifc.model's pieces with hand-computed expectations: the red region, the tidy block, the CDF crossing,
the single-disk histograms, the pair-count pooling over the signs of c, the defaults and the summary."""

import time
import warnings

import numpy as np
import pytest

from ifc import constraints as cs
from ifc import model
from ifc.pairs import DEFAULT_DELTA_RESOLUTION, pair_histograms_bruteforce


# ------------------------------------------------------------------ red region ----
@pytest.mark.parametrize(
    "t2, t3, inside",
    [
        (90.0, 200.0, True),  # interior
        (0.0, 180.0, True),  # corner theta2 = 0, theta3 = 180 = theta2 + 180
        (180.0, 360.0, True),  # corner theta2 = 180, theta3 = 360 = theta2 + 180
        (90.0, 180.0, True),  # on theta3 = 180
        (90.0, 270.0, True),  # on theta3 = theta2 + 180
        (0.0, 100.0, False),  # theta3 < 180
        (90.0, 170.0, False),  # theta3 < 180 only (theta3 <= theta2 + 180 holds)
        (190.0, 200.0, False),  # theta2 > 180 only (theta3 in [180, theta2 + 180])
        (180.5, 300.0, False),
        (90.0, 180.5, True),
        (90.0, 270.5, False),  # theta3 > theta2 + 180
        (90.0, 271.0, False),
        (-0.5, 179.0, False),  # theta2 < 0
    ],
)
def test_red_region_is_the_papers_closed_region(t2, t3, inside):
    """Paper: 0 <= theta2 <= 180 <= theta3 <= theta2 + 180, boundaries included."""
    assert bool(model._red_region(np.array([t2]), np.array([t3]))[0]) is inside


# ------------------------------------------------------------------ tidy block ----
def test_tidy_block_by_hand():
    """counts (2, 1, 1) on edges (0, 2, 3, 7): total 4, pdf = counts / (4 width) = (1/4, 1/4, 1/16),
    cdf = (2, 3, 4) / 4."""
    b = model._tidy("none", "beta", np.array([0.0, 2.0, 3.0, 7.0]), [2, 1, 1])
    np.testing.assert_allclose(b["pdf"], [0.25, 0.25, 0.0625], rtol=1e-15)
    np.testing.assert_allclose(b["cdf"], [0.5, 0.75, 1.0], rtol=1e-15)
    np.testing.assert_array_equal(b["bin_lo"], [0, 2, 3])
    np.testing.assert_array_equal(b["bin_hi"], [2, 3, 7])
    assert list(b["constraint"]) == ["none"] * 3 and list(b["quantity"]) == ["beta"] * 3
    one = model._tidy("x", "A", np.array([0.0, 1.0, 2.0, 3.0]), [0, 1, 0])  # a single count
    np.testing.assert_array_equal(one["pdf"], [0.0, 1.0, 0.0])
    np.testing.assert_array_equal(one["cdf"], [0.0, 1.0, 1.0])


def test_tidy_block_of_no_counts_is_float_zeros_without_warnings():
    """An empty set: pdf and cdf are 0.0 (floats, one per bin), not 0/0."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        b = model._tidy("x", "delta", np.array([0.0, 1.0, 2.0]), np.array([0, 0]))
    for c in ("pdf", "cdf"):
        assert b[c].shape == (2,) and b[c].dtype == np.float64
        np.testing.assert_array_equal(b[c], [0.0, 0.0])
    assert model.tidy_csv(model._concat([b])).splitlines()[1] == "x,delta,0.0,1.0,0.0,0.0"


# ------------------------------------------------------------------ crossing and edges ----
def test_crossing_by_hand():
    """CDF 0 at 0, 0.8 at 1, 1 at 2: 0.5 is reached at 0.5 / 0.8 = 0.625; CDF (0, 0.25, 1): at 1 + 0.25/0.75."""
    assert model.crossing([0.0, 1.0, 2.0], np.array([0.8, 1.0])) == pytest.approx(0.625, rel=1e-15)
    assert model.crossing([0.0, 1.0, 2.0], np.array([0.25, 1.0])) == pytest.approx(4.0 / 3.0, rel=1e-15)
    assert model.crossing([0.0, 1.0, 2.0], np.array([0.25, 1.0]), 0.25) == pytest.approx(1.0, rel=1e-15)


def test_A_edges_by_hand():
    np.testing.assert_allclose(model.A_edges(0.5), np.arange(-3.0, 3.25, 0.5), atol=1e-15)
    e = model.A_edges()  # 0.02 bins on [-3, 3]: 300 bins
    assert e.size == 301 and e[0] == -3.0 and e[-1] == 3.0


# ------------------------------------------------------------------ single-disk histograms ----
def _samples(beta, A, beta_ok):
    n = len(beta)
    return model.SetSamples(
        cs.standard_sets()["none"],
        np.full(n, 90.0),
        np.full(n, 200.0),
        np.ones(n, np.int8),
        np.array(beta, float),
        np.array(A, float),
        np.array(beta_ok, bool),
        grid=cs.angle_grid(10.0),
    )


def test_single_histograms_by_hand():
    """|beta| 10.5, 20.25, 45 in the 1 deg bins 10, 20, 45 (90 bins, the last ones empty); an isotropic
    point (beta undefined) only in p(A); A = -3 and 3 (the triangle vertices) in the first and last 0.02 bin,
    0.11 in bin (3.11 / 0.02) = 155, 0 in bin 150."""
    s = _samples([10.5, -20.25, 45.0, np.nan], [-3.0, 3.0, 0.11, 0.0], [True, True, True, False])
    bc, ac = model.single_histograms(s)
    assert bc.shape == (90,) and ac.shape == (300,)
    np.testing.assert_array_equal(np.flatnonzero(bc), [10, 20, 45])
    assert bc.sum() == 3
    np.testing.assert_array_equal(np.flatnonzero(ac), [0, 150, 155, 299])
    assert ac.sum() == 4


def test_single_histograms_reject_A_beyond_3():
    with pytest.raises(RuntimeError, match=r"^A outside \[-3, 3\]: the histogram range assumption is violated$"):
        model.single_histograms(_samples([10.0], [3.5], [True]))


# ------------------------------------------------------------------ pair counts over the signs of c ----
def _spy(monkeypatch):
    """Record (bin_width, delta_resolution, delta_method) of every pair_histograms_exact call of ifc.model."""
    calls, real = [], model.pair_histograms_exact

    def spy(ps, bin_width=1.0, delta_resolution=DEFAULT_DELTA_RESOLUTION, return_fine=False, delta_method="exact"):
        calls.append((bin_width, delta_resolution, delta_method))
        return real(ps, bin_width, delta_resolution, return_fine, delta_method)

    monkeypatch.setattr(model, "pair_histograms_exact", spy)
    return calls


CONF10 = None


def _conf10():
    global CONF10
    if CONF10 is None:
        CONF10 = cs.configurations(10.0, "centred")
    return CONF10


def test_pair_counts_pool_both_signs_and_count_every_pair():
    """'none' on the 10 deg centred grid: 612 configurations per sign (1224 in all), so 2 x 612**2 ordered pairs
    of the same sign, each in exactly one delta and one alpha bin; the default method is 'exact'."""
    s = model.set_samples(_conf10(), cs.standard_sets()["none"])
    assert s.A.size == 1224 and np.count_nonzero(s.sign == 1) == 612
    d, a = model.pair_counts(s)
    assert d.shape == a.shape == (90,)
    assert d.sum() == a.sum() == 2 * 612**2
    r = model.run_model(10.0, "centred", sets=["none"])
    assert r.summary["none"]["n_pairs"] == 2 * 612**2


def test_pair_counts_reuse_the_positive_delta_only_for_mirrored_samples(monkeypatch):
    """pair_counts' docstring: with the exact method, c < 0 reuses the c > 0 delta counts when both signs have
    the same configurations (alpha only is computed for c < 0); 'fft' computes both; a cohesive force set
    (tensile cap 1.5: c = -1 admitted with other configurations) counts each sign's delta itself."""
    calls = _spy(monkeypatch)
    none = model.set_samples(_conf10(), cs.standard_sets()["none"])
    model.pair_counts(none, 5.0, "exact", 0.5)
    assert calls == [(5.0, 0.5, "exact"), (5.0, 0.5, None)]
    calls.clear()
    model.pair_counts(none, 5.0, "fft", 0.5)
    assert calls == [(5.0, 0.5, "fft"), (5.0, 0.5, "fft")]
    calls.clear()
    coh = model.set_samples(_conf10(), cs.ConstraintSet("coh", angles=False, forces=True, tensile_cap=1.5))
    pos, neg = coh.pair_samples(1), coh.pair_samples(-1)
    assert not np.array_equal(pos.theta2, neg.theta2) or not np.array_equal(pos.theta3, neg.theta3)
    d, a = model.pair_counts(coh, 5.0)
    assert calls == [(5.0, DEFAULT_DELTA_RESOLUTION, "exact"), (5.0, DEFAULT_DELTA_RESOLUTION, "exact")]
    # the 4D brute force of each sign, summed (an independent count)
    (dp, ap), (dn, an) = pair_histograms_bruteforce(pos, 5.0), pair_histograms_bruteforce(neg, 5.0)
    np.testing.assert_array_equal(d, dp + dn)
    np.testing.assert_array_equal(a, ap + an)
    assert d.sum() == pos.beta.size**2 + neg.beta.size**2


def test_pair_counts_bruteforce_method_and_bad_method():
    """'bruteforce' is the 4D reference loop: on 10 deg 'angles' (5 deg bins) it gives the exact method's
    integer counts; an unknown method is refused."""
    s = model.set_samples(_conf10(), cs.standard_sets()["angles"])
    d_bf, a_bf = model.pair_counts(s, 5.0, "bruteforce")
    d_ex, a_ex = model.pair_counts(s, 5.0, "exact")
    assert d_bf.shape == (18,) and d_bf.sum() > 0
    np.testing.assert_array_equal(a_bf, a_ex)
    np.testing.assert_array_equal(d_bf, np.rint(d_ex))
    with pytest.raises(ValueError, match=r"^method must be 'exact', 'fft' or 'bruteforce', got 'bogus'$"):
        model.pair_counts(s, 5.0, "bogus")


# ------------------------------------------------------------------ run_model: parameters and summary ----
class _Stop(Exception):
    pass


def test_run_model_and_distributions_defaults(monkeypatch):
    """Defaults (ifc/README.md, the paper): a 1 deg cell-centred grid, s = 60 deg (equal disks), no tensile
    force (tensile cap 0); distributions passes its keywords on."""
    seen = {}

    def configurations(step, sampling="centred"):
        seen["grid"] = (step, sampling)

    def standard_sets(min_separation=60.0, tensile_cap=0.0):
        seen["sets"] = (min_separation, tensile_cap)
        raise _Stop

    monkeypatch.setattr(cs, "configurations", configurations)
    monkeypatch.setattr(cs, "standard_sets", standard_sets)
    with pytest.raises(_Stop):
        model.run_model()
    assert seen == {"grid": (1.0, "centred"), "sets": (60.0, 0.0)}

    calls = []

    class Res:
        table = "T"

    def run_model(step, sampling, **kw):
        calls.append((step, sampling, kw))
        return Res()

    monkeypatch.setattr(model, "run_model", run_model)
    assert model.distributions() == "T"
    assert model.distributions(5.0, "nodes", sets=["none"]) == "T"
    assert calls == [(1.0, "centred", {}), (5.0, "nodes", {"sets": ["none"]})]


def test_run_model_passes_its_parameters_on(monkeypatch):
    """min_separation, tensile_cap, A_bin, angle_bin, method and delta_resolution reach the sets, the histograms
    and the pair code, and are reported: tensile cap 1.5 admits c = -1 in 'forces' (cap >= 1 |f1|); A bins of
    0.5 on [-3, 3] are 12 rows; 10 deg angle bins 9 rows."""
    calls = _spy(monkeypatch)
    r = model.run_model(
        10.0,
        "centred",
        sets=["forces", "angles"],
        angle_bin=10.0,
        A_bin=0.5,
        min_separation=30.0,
        tensile_cap=1.5,
        method="fft",
        delta_resolution=0.5,
    )
    assert calls == [(10.0, 0.5, "fft")] * 4
    f, a = r.summary["forces"], r.summary["angles"]
    assert f["signs_of_c"] == [1, -1] and f["tensile_cap"] == 1.5 and a["min_separation_deg"] == 30.0
    t = r.table
    for name in ("forces", "angles"):
        assert (t[(t.constraint == name) & (t.quantity == "A")].shape[0], t[t.constraint == name].shape[0]) == (
            12,
            12 + 3 * 9,
        )
    for k, v in (("step", 10.0), ("sampling", "centred"), ("method", "fft"), ("delta_resolution_deg", 0.5)):
        assert r.summary[k] == v
    assert r.summary["angle_bin_deg"] == 10.0 and r.summary["A_bin"] == 0.5
    assert isinstance(r.samples["forces"], model.SetSamples) and r.samples["forces"].cset.name == "forces"
    assert r.samples["angles"].A.size == a["n_configs"]


def test_run_model_timings_lie_within_the_call():
    t0 = time.perf_counter()
    r = model.run_model(10.0, "centred", sets=["none", "both"])
    wall = time.perf_counter() - t0
    assert 0 <= r.summary["none"]["seconds"] <= r.summary["seconds"] <= wall
    assert 0 <= r.summary["both"]["seconds"] <= r.summary["seconds"]


def test_run_model_of_an_empty_set():
    """s = 119 deg on the 10 deg centred grid: theta2 >= 125 needs theta3 >= 244 > 360 - 119, so no
    configuration: no A range, no pairs, pdf and cdf zero."""
    e = cs.ConstraintSet("empty", angles=True, forces=False, min_separation=119.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = model.run_model(10.0, "centred", sets=[e])
    s = r.summary["empty"]
    assert s["A_min"] is None and s["A_max"] is None
    assert s["n_configs"] == s["n_configs_beta"] == s["n_pairs"] == 0
    assert r.columns["pdf"].size == 90 + 300 + 90 + 90  # beta, A, delta, alpha
    np.testing.assert_array_equal(r.columns["pdf"], 0.0)
    np.testing.assert_array_equal(r.columns["cdf"], 0.0)


# ------------------------------------------------------------------ uniform-beta baseline ----
def test_uniform_beta_baseline_default_is_exact_on_degree_edges():
    """Default n = 3600 cell-centred beta values: 20 per degree on each side of 0, so 40 a of them have |beta| <= a
    for an integer a, and P(alpha <= a) = (40 a / 3600)^2 = (a / 90)^2 exactly."""
    b = model.uniform_beta_baseline()
    a = b[b.quantity == "alpha"]
    assert a.shape[0] == 90
    np.testing.assert_allclose(a.cdf, (a.bin_hi / 90.0) ** 2, rtol=0, atol=1e-12)


def test_uniform_beta_baseline_layout():
    """90 delta rows then 90 alpha rows (1 deg bins), 18 + 18 with 5 deg bins, constraint 'uniform_beta';
    alpha's CDF is (alpha / 90)^2 exactly on 5 deg edges (beta on a 0.25 deg grid, n = 720)."""
    b = model.uniform_beta_baseline(720)
    assert list(b.constraint) == ["uniform_beta"] * 180
    assert list(b.quantity) == ["delta"] * 90 + ["alpha"] * 90
    b5 = model.uniform_beta_baseline(720, angle_bin=5.0)
    assert list(b5.quantity) == ["delta"] * 18 + ["alpha"] * 18
    a = b5[b5.quantity == "alpha"]
    np.testing.assert_allclose(a.cdf, (a.bin_hi / 90.0) ** 2, atol=1e-9)
    np.testing.assert_allclose(a.bin_hi - a.bin_lo, 5.0)
