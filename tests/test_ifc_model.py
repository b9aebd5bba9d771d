"""CLI outputs, tidy-table contract, degenerate-point bookkeeping and the gravity limit."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ifc import constraints as cs
from ifc.gravity import gravity_free_limit
from ifc.model import distributions, run_model

ROOT = Path(__file__).resolve().parents[1]


def test_cli_writes_complete_outputs(tmp_path):
    out = tmp_path / "ifc5"
    r = subprocess.run(
        [sys.executable, "-m", "ifc", "--step", "5", "--out", str(out), "--sampling", "nodes", "--map-step", "2"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    for f in ("distributions.csv", "summary.json", "fig2.png", "fig3.png"):
        assert (out / f).stat().st_size > 0
    assert not list(out.glob(".tmp_*"))
    t = pd.read_csv(out / "distributions.csv")
    assert list(t.columns) == ["constraint", "quantity", "bin_lo", "bin_hi", "pdf", "cdf"]
    assert set(t.constraint) == {"none", "angles", "forces", "both"}
    assert set(t.quantity) == {"beta", "A", "delta", "alpha"}
    assert t.notna().all().all()
    for (_, _), g in t.groupby(["constraint", "quantity"]):
        assert np.sum(g.pdf * (g.bin_hi - g.bin_lo)) == pytest.approx(1.0, abs=1e-9)
        assert g.cdf.iloc[-1] == pytest.approx(1.0, abs=1e-9)
    s = json.loads((out / "summary.json").read_text())
    assert s["step"] == 5.0 and s["sampling"] == "nodes" and s["seconds"] > 0
    for name in ("none", "angles", "forces", "both"):
        for k in ("A_min", "A_max", "alpha_peak_deg", "alpha50_deg", "delta50_deg", "n_configs", "n_excluded"):
            assert k in s[name]
    # node sampling hits every degenerate point: each is counted, none is silently dropped
    assert s["none"]["n_excluded"]["zero_stress"] > 0
    assert s["angles"]["n_excluded"]["isotropic"] == 2  # (120, 240) for c = +1 and c = -1
    assert s["angles"]["n_excluded"]["singular"] > 0  # theta3 = theta2 + 180 inside 'angles'


def test_cli_rejects_bad_step_before_work(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "ifc", "--step", "7", "--out", str(tmp_path / "x")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode != 0 and "step must divide 360" in r.stderr
    assert not (tmp_path / "x").exists()


def test_degenerate_counts_on_node_grid():
    """5 deg nodes: 'none' has 73 theta2=0 and 73 theta3=360 points minus the singular ones."""
    r = run_model(5.0, "nodes", sets=["none"])
    conf = r.conf
    t2, t3 = conf.theta2, conf.theta3
    singular = np.abs(np.sin(np.deg2rad(t3 - t2))) < 1e-9
    zero = ((t2 == 0) | (t3 == 360)) & ~singular
    exc = r.summary["none"]["n_excluded"]
    assert exc["zero_stress"] == 2 * np.count_nonzero(zero)  # both signs of c
    assert exc["singular"] == 2 * np.count_nonzero(singular)
    assert r.summary["none"]["n_configs"] == 2 * (t2.size - np.count_nonzero(zero | singular))


def test_c_sign_symmetries_of_distributions():
    t = distributions(5.0, "centred", sets=["none", "forces"])
    A = t[(t.constraint == "none") & (t.quantity == "A")].pdf.to_numpy()
    np.testing.assert_allclose(A, A[::-1], atol=1e-12)  # symmetric with c < 0
    b = t[(t.constraint == "none") & (t.quantity == "beta")].pdf.to_numpy()
    np.testing.assert_allclose(b, b[::-1], atol=1e-12)  # symmetric about 45
    Af = t[(t.constraint == "forces") & (t.quantity == "A")]
    assert Af[Af.bin_lo >= 0].pdf.sum() == 0  # c > 0 only: A <= 0


def test_tensile_cap_interpolates_between_forces_and_none():
    big = run_model(5.0, "centred", sets=[cs.ConstraintSet("f", False, True, tensile_cap=1e9)]).table
    none = run_model(5.0, "centred", sets=["none"]).table
    np.testing.assert_allclose(big.pdf.to_numpy(), none.pdf.to_numpy(), atol=1e-12)


def test_gravity_recovers_gravity_free_for_large_CL():
    res = gravity_free_limit(cs.standard_sets()["both"], (1.0, 10.0, 100.0, 1000.0), step=5.0)
    tv_b = [r["tv_beta"] for r in res]
    tv_a = [r["tv_A"] for r in res]
    assert all(x > y for x, y in zip(tv_b, tv_b[1:])) and all(x > y for x, y in zip(tv_a, tv_a[1:]))
    assert tv_b[0] > 0.2 and tv_b[-1] < 0.05 and tv_a[-1] < 0.05
