"""postproc.cdfs, function by function: the documented grids, the pooled histogram's CDF table, its edges
and empties, and the IFC curves (expected values by hand or from numpy written here)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from postproc import cdfs, kernels


def test_fine_and_output_grids_are_the_documented_ones():
    """Reason: 0.005 in A on [-5, 3], 0.05 deg on [0, 90] for the angles, 0.005 in log10 f_n on [-8, 8];
    cdfs.csv keeps every 10th edge (0.05 in A, 0.5 deg)."""
    for q, lo, hi, step in (
        ("A", -5.0, 3.0, 0.005),
        ("delta", 0.0, 90.0, 0.05),
        ("alpha", 0.0, 90.0, 0.05),
        ("beta", 0.0, 90.0, 0.05),
        ("log10_fn", -8.0, 8.0, 0.005),
    ):
        e = cdfs.FINE_EDGES[q]
        assert (e[0], e[-1]) == (lo, hi), q
        np.testing.assert_allclose(np.diff(e), step, rtol=1e-6, err_msg=q)
    assert cdfs.OUTPUT_STRIDE == {"A": 10, "delta": 10, "alpha": 10, "beta": 10}
    assert cdfs.QUANTITIES == ("A", "delta", "alpha", "beta")


def test_table_rows_on_the_output_grid():
    """Reason: the table has one row per output edge (181 for an angle, 161 for A) with the case and
    quantity named, x = 0, 0.5, ... and cdf = the ECDF there (hand: [5, 20, 20, 80] -> 0.25 at 19.5,
    0.75 at 20, 1 from 80)."""
    pc = cdfs.PooledCDF("alpha")
    pc.add(np.array([5.0, 20.0, 20.0, 80.0]))
    t = pc.table("hand", n_boot=20)
    assert list(t.columns) == ["case", "quantity", "x", "cdf", "lo", "hi"]
    assert len(t) == 181 and (t.case == "hand").all() and (t.quantity == "alpha").all()
    np.testing.assert_allclose(t.x, np.arange(0, 90.01, 0.5))
    c = t.set_index("x").cdf
    assert (c[4.5], c[5.0], c[19.5], c[20.0], c[79.5], c[80.0]) == (0.0, 0.25, 0.25, 0.75, 0.75, 1.0)
    # one block: every replicate is the sample, so the band is the cdf itself
    np.testing.assert_allclose(t.lo, t.cdf)
    np.testing.assert_allclose(t.hi, t.cdf)
    a = cdfs.PooledCDF("A")
    a.add(np.array([-1.0]))
    ta = a.table("a", n_boot=5)
    assert len(ta) == 161 and ta.x.iloc[0] == -5.0 and ta.x.iloc[-1] == 3.0


def test_cdf_at_an_edge_and_refusal_off_the_grid():
    """Reason: P(alpha <= 20) = 3/4 for [5, 20, 20, 80]; 20.01 is no grid edge and is refused by name;
    counts given explicitly are used instead of the pooled ones."""
    pc = cdfs.PooledCDF("alpha")
    pc.add(np.array([5.0, 20.0, 20.0, 80.0]))
    assert pc.cdf_at(20.0) == pytest.approx(0.75)
    assert pc.cdf_at(0.0) == 0.0 and pc.cdf_at(90.0) == 1.0
    with pytest.raises(ValueError, match="20.01 is not an edge of the alpha grid"):
        pc.cdf_at(20.01)
    other = cdfs.fine_counts(np.array([30.0]), "alpha")
    assert pc.cdf_at(20.0, other) == 0.0


def test_empty_pooled_cdf():
    """Reason: nothing added -> n = 0, zero counts of the grid's length, zero bootstrap histograms, NaN
    quantile and KS."""
    pc = cdfs.PooledCDF("delta")
    assert pc.n == 0 and pc.counts.shape == (1802,) and not pc.counts.any()
    bc = pc.bootstrap_counts(n_boot=7)
    assert bc.shape == (7, 1802) and not bc.any()
    assert math.isnan(pc.quantile(0.5))
    assert math.isnan(pc.ks(lambda x: x / 90))


def test_blocks_are_snapshots_and_counts_add_up():
    """Reason: each add() is one block; the pooled counts are their sum; the bootstrap draws whole blocks
    (a replicate's total is a sum of block sizes: hand, sizes 1 and 3 -> totals in {2, 4, 6})."""
    pc = cdfs.PooledCDF("alpha")
    pc.add(np.array([10.0]))
    pc.add(np.array([20.0, 30.0, 40.0]))
    assert len(pc.blocks) == 2 and pc.n == 4
    tot = pc.bootstrap_counts(n_boot=200, seed=1).sum(axis=1)
    assert set(np.unique(tot)) == {2.0, 4.0, 6.0}
    boot = pc.bootstrap(n_boot=50, seed=2)
    assert boot.shape == (50, 1801)
    np.testing.assert_allclose(boot[:, -1], 1.0)


@pytest.mark.parametrize("compiled", [True, False])
def test_add_parts_equals_add_of_the_masked_concatenation(monkeypatch, compiled):
    """Reason: add_parts((values, mask, take_abs), ...) counts |values|[mask] (or values[mask]) of every part
    as one block, with and without the compiled loop; NaN is skipped."""
    if not compiled:
        monkeypatch.setattr(kernels, "available", lambda: False)
    elif not kernels.available():
        pytest.skip("compiled loops not built")
    v1 = np.array([-30.0, 10.0, np.nan, 45.0])
    m1 = np.array([True, True, True, False])
    v2 = np.array([-89.0, 5.0])
    pc = cdfs.PooledCDF("beta")
    pc.add_parts([(v1, m1, True), (v2, None, True)])
    want = np.histogram([30.0, 10.0, 89.0, 5.0], bins=[0, 7.5, 20, 40, 90])[0]
    got = np.add.reduceat(pc.counts[1:-1], [0, 150, 400, 800])
    np.testing.assert_array_equal(got, want)
    assert len(pc.blocks) == 1 and pc.n == 4
    d = cdfs.PooledCDF("delta")
    d.add_parts([(np.array([3.0, 4.0]), np.array([False, True]), False)])
    assert d.n == 1 and d.cdf_at(4.0) == 1.0 and d.cdf_at(3.95) == 0.0


def test_ks_without_a_model_is_undefined():
    """Reason: no model curve (A has no uniform-beta baseline) -> NaN, not 0."""
    pc = cdfs.PooledCDF("A")
    pc.add(np.array([-1.0, 0.5]))
    assert math.isnan(pc.ks(None))


def _ifc_table(path=None):
    e = np.arange(0.0, 91.0, 1.0)
    df = pd.DataFrame(
        {
            "constraint": "both",
            "quantity": "alpha",
            "bin_lo": e[:-1],
            "bin_hi": e[1:],
            "pdf": np.diff((e / 90) ** 2),
            "cdf": (e[1:] / 90) ** 2,
        }
    )
    other = df.assign(constraint="angles", cdf=e[1:] / 90)
    df = pd.concat([other, df])
    if path is not None:
        df.to_csv(path, index=False)
    return df


def test_ifc_cdf_is_piecewise_linear_through_the_bin_edges(tmp_path):
    """Reason: the IFC CDF is 0 at the first bin_lo, the tabulated cdf at each bin_hi and linear between
    (hand: at 10.5 deg, halfway between (10/90)^2 and (11/90)^2), 0 below and 1 above the table; the
    constraint set is selected; a missing set or quantity gives None (load_ifc refuses such a table for
    the analysis: it needs 'both' for A, delta and alpha)."""
    _ifc_table(tmp_path / "ifc.csv")
    with pytest.raises(ValueError, match="no rows for constraint 'both' and quantity A, delta"):
        cdfs.load_ifc(str(tmp_path / "ifc.csv"))
    df = pd.read_csv(tmp_path / "ifc.csv")
    F = cdfs.ifc_cdf(df, "alpha", "both")
    assert F(10.5) == pytest.approx(0.5 * ((10 / 90) ** 2 + (11 / 90) ** 2))
    assert F(0.0) == 0.0 and F(-3.0) == 0.0 and F(90.0) == pytest.approx(1.0) and F(200.0) == 1.0
    assert cdfs.ifc_cdf(df, "alpha", "angles")(45.0) == pytest.approx(0.5)
    assert cdfs.ifc_cdf(df, "delta", "both") is None
    assert cdfs.ifc_cdf(None, "alpha") is None


def test_load_ifc_refuses_a_table_without_its_columns(tmp_path):
    """Reason: a malformed IFC table is an error naming the file and the missing columns, not a silent None."""
    p = tmp_path / "bad.csv"
    _ifc_table().drop(columns=["cdf", "pdf"]).to_csv(p, index=False)
    with pytest.raises(ValueError, match=r"bad.csv: IFC table lacks columns \['pdf', 'cdf'\]"):
        cdfs.load_ifc(str(p))


def test_load_ifc_names_the_first_malformed_line(tmp_path):
    """Reason: file line = data row + 2 (line 1 is the header): a non-numeric pdf in data row 2 (line 4) and a
    missing cdf in data row 5 (line 7) name line 4, the first one."""
    t = _ifc_table().astype({"pdf": object, "cdf": object})
    t.iloc[2, t.columns.get_loc("pdf")] = "abc"
    t.iloc[5, t.columns.get_loc("cdf")] = None
    p = tmp_path / "trunc.csv"
    t.to_csv(p, index=False)
    with pytest.raises(ValueError) as e:
        cdfs.load_ifc(str(p))
    assert str(e.value) == (
        f"{p}, line 4: IFC table row with a missing or non-numeric bin_lo/bin_hi/pdf/cdf (truncated or malformed file)"
    )


def test_load_ifc_without_a_table_calls_ifc_distributions(monkeypatch):
    """Reason: with no CSV the table is ifc.distributions(**kwargs), the package's entry point, and its errors
    name that source."""
    import ifc

    seen = []
    table = pd.concat([_ifc_table()] + [_ifc_table().assign(quantity=q) for q in ("A", "delta")])

    def fake(**kw):
        seen.append(kw)
        return table

    monkeypatch.setattr(ifc, "distributions", fake)
    assert cdfs.load_ifc(None, step=15.0) is table and seen == [{"step": 15.0}]
    monkeypatch.setattr(ifc, "distributions", lambda **kw: table.drop(columns=["pdf"]))
    with pytest.raises(ValueError, match=r"^ifc\.distributions\(\): IFC table lacks columns \['pdf'\]$"):
        cdfs.load_ifc(None)


def test_load_ifc_without_a_table_runs_the_model():
    """Reason: with no CSV the IFC package's distributions() (here on a coarse 15-deg grid) gives the table:
    every column, the four quantities, and each 'both' CDF ending at 1."""
    df = cdfs.load_ifc(None, step=15.0)
    assert set(cdfs.IFC_COLUMNS) <= set(df.columns)
    both = df[df.constraint == "both"]
    assert set(both.quantity) == {"beta", "A", "delta", "alpha"}
    for q, d in both.groupby("quantity"):
        assert d.sort_values("bin_hi").cdf.iloc[-1] == pytest.approx(1.0), q


def _two_blocks():
    pc = cdfs.PooledCDF("alpha")
    rng = np.random.default_rng(11)
    for k in range(12):
        pc.add(rng.uniform(0, 90, 30) * (0.6 if k % 2 else 1.0))
    return pc


def test_bootstrap_defaults_and_seeds():
    """Reason: 200 replicates and seed 0 by default (the pipeline's n_boot and seed), the same replicates for
    a seed, other ones for another seed, in the counts, the CDFs and the table's band."""
    pc = _two_blocks()
    assert pc.bootstrap_counts().shape == (200, 1802)
    np.testing.assert_array_equal(pc.bootstrap_counts(), pc.bootstrap_counts(200, 0))
    np.testing.assert_array_equal(pc.bootstrap_counts(30, 3), pc.bootstrap_counts(30, 3))
    assert not np.array_equal(pc.bootstrap_counts(30, 3), pc.bootstrap_counts(30, 0))
    assert pc.bootstrap().shape == (200, 1801)
    np.testing.assert_array_equal(pc.bootstrap(), pc.bootstrap(200, 0))
    np.testing.assert_array_equal(pc.bootstrap(30, 3), pc.bootstrap(30, 3))
    assert not np.array_equal(pc.bootstrap(30, 3), pc.bootstrap(30, 0))
    pd.testing.assert_frame_equal(pc.table("c"), pc.table("c", 200, 0))
    pd.testing.assert_frame_equal(pc.table("c", 30, 3), pc.table("c", 30, 3))
    assert not pc.table("c", 30, 3).lo.equals(pc.table("c", 30, 0).lo)


def test_table_band_is_the_2p5_and_97p5_percentiles_of_the_replicates():
    """Reason: lo / hi are the 2.5th / 97.5th percentiles (numpy, here) of the replicate CDFs at each output
    edge; an empty table's band is float NaN (as cdfs.csv stores it), not None."""
    pc = _two_blocks()
    t = pc.table("c", 100, 4)
    k = np.arange(0, 1801, 10)
    bs = pc.bootstrap(100, 4)[:, k]
    np.testing.assert_allclose(t.lo, np.percentile(bs, 2.5, axis=0), atol=1e-15)
    np.testing.assert_allclose(t.hi, np.percentile(bs, 97.5, axis=0), atol=1e-15)
    e = cdfs.PooledCDF("alpha").table("e")
    assert e.lo.dtype == float and e.hi.dtype == float


def test_cdf_at_tolerance_is_relative_above_one():
    """Reason: x within 1e-9 x max(1, |x|) of an edge is that edge (20 + 5e-9 is the edge 20); 0.05 + 1.5e-9
    is not an edge (tolerance 1e-9 below 1)."""
    pc = cdfs.PooledCDF("alpha")
    pc.add(np.array([5.0, 20.0, 20.0, 80.0]))
    assert pc.cdf_at(20.0 + 5e-9) == pytest.approx(0.75)
    with pytest.raises(ValueError, match="not an edge"):
        pc.cdf_at(0.05 + 1.5e-9)


def test_quantile_of_a_given_cdf_and_ks_of_one_value():
    """Reason: quantile(p, cdf) uses the CDF it is given (hand: all mass at 30 -> 29.975), not the pooled
    one; one value at 45 against x/90 has KS 1/2 (hand: the jump 0 -> 1 at 45 against 0.5)."""
    pc = cdfs.PooledCDF("alpha")
    pc.add(np.array([5.0, 20.0, 20.0, 80.0]))
    other = cdfs.PooledCDF("alpha")
    other.add(np.array([30.0]))
    assert pc.quantile(0.5, other.cdf_at_edges()) == pytest.approx(29.975)
    one = cdfs.PooledCDF("alpha")
    one.add(np.array([45.0]))
    assert one.ks(lambda x: np.asarray(x) / 90.0) == pytest.approx(0.5)


def test_add_parts_without_the_compiled_loop_never_calls_it(monkeypatch):
    """Reason: with the compiled loop unavailable the numpy path runs (the loop is never called), and it
    takes |v| only where asked: A = -2 stays -2."""
    monkeypatch.setattr(kernels, "available", lambda: False)

    def refuse(*a, **k):
        raise AssertionError("compiled loop called")

    monkeypatch.setattr(kernels, "fine_counts", refuse)
    a = cdfs.PooledCDF("A")
    a.add_parts([(np.array([-2.0, 0.5]), None, False)])
    assert a.cdf_at(-2.0) == pytest.approx(0.5) and a.cdf_at(-2.005) == 0.0


def test_ifc_cdf_default_set_first_bin_and_clipping():
    """Reason: the default constraint set is 'both'; the curve starts at 0 at the first bin's lower edge (hand:
    at 0.5 deg it is half of (1/90)^2); above the table it is 1 even when the table stops short of 1."""
    df = _ifc_table()
    F = cdfs.ifc_cdf(df, "alpha")
    assert F(45.0) == pytest.approx(0.25)
    assert F(0.5) == pytest.approx(0.5 * (1 / 90) ** 2, rel=1e-9)
    short = df[df.constraint == "both"].assign(cdf=lambda d: 0.98 * d.cdf)
    assert cdfs.ifc_cdf(short, "alpha")(200.0) == 1.0


def test_numpy_fine_counts_have_the_documented_shape_and_type(monkeypatch):
    """Reason: without the compiled loop, fine_counts returns (len(edges) + 1,) int64 counts (underflow first,
    overflow last) even when the last bins are empty, equal to the compiled loop's."""
    want = cdfs.fine_counts(np.array([10.0, -1.0, 95.0]), "alpha") if kernels.available() else None
    monkeypatch.setattr(kernels, "available", lambda: False)
    c = cdfs.fine_counts(np.array([10.0]), "alpha")
    assert c.shape == (1802,) and c.dtype == np.int64 and c[200] == 1 and c.sum() == 1
    c3 = cdfs.fine_counts(np.array([10.0, -1.0, 95.0]), "alpha")
    assert (c3[0], c3[200], c3[-1]) == (1, 1, 1)
    if want is not None:
        np.testing.assert_array_equal(c3, want)
