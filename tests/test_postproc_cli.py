"""CLI end to end: `python -m postproc analyse` output layout and `compare` (Fig. 4 + table)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).parent / "fixtures" / "postproc"))
import cases  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FIX = Path(__file__).parent / "fixtures" / "postproc" / "lammps_chain"


def _cli(*args):
    """Run the CLI as a subprocess (used once, for the exit status of a failing run)."""
    return subprocess.run(
        [sys.executable, "-m", "postproc", *args], cwd=ROOT, capture_output=True, text=True, timeout=120
    )


class _R:
    def __init__(self, rc, err):
        self.returncode, self.stderr = rc, err


def _main(capsys, *args):
    """The same CLI in-process (saves interpreter start-up and imports per call)."""
    from postproc.__main__ import main

    rc = main(list(args))
    return _R(rc, capsys.readouterr().err)


IFC_POWER = 3  # the stand-in IFC: P(x) = (x / 90)^3 for delta, alpha, beta; P(A) = (A + 3) / 6 on [-3, 3]


def _fake_ifc(path):
    """A stand-in IFC table written from closed forms (1-deg bins; not the model's values, and unlike
    every baseline the pipeline computes, so a KS against it is an independent number)."""
    rows = []
    e = np.arange(0, 91, 1.0)
    for q in ("delta", "alpha", "beta"):
        F = (e[1:] / 90.0) ** IFC_POWER
        rows.append(
            pd.DataFrame(
                {
                    "constraint": "both",
                    "quantity": q,
                    "bin_lo": e[:-1],
                    "bin_hi": e[1:],
                    "pdf": np.diff(np.r_[0, F]),
                    "cdf": F,
                }
            )
        )
    a = np.linspace(-3, 3, 61)
    rows.append(
        pd.DataFrame(
            {
                "constraint": "both",
                "quantity": "A",
                "bin_lo": a[:-1],
                "bin_hi": a[1:],
                "pdf": 1 / 6,
                "cdf": (a[1:] + 3) / 6,
            }
        )
    )
    pd.concat(rows).to_csv(path, index=False)


def _grid_stats(alpha: np.ndarray):
    """From the contacts' alpha values, computed here with numpy: the ECDF on the 0.05-deg grid, its KS to
    the uniform-beta baseline (alpha/90)^2, alpha50 (linear between the grid edges around the 0.5
    crossing; the first edge when F there is already >= 0.5) and the centre of the fullest 1-deg bin."""
    e = np.round(np.linspace(0.0, 90.0, 1801), 10)
    F = (alpha[:, None] <= e[None, :]).mean(axis=0)
    k = int(np.argmax(F >= 0.5))
    a50 = e[0] if k == 0 else e[k - 1] + (0.5 - F[k - 1]) / (F[k] - F[k - 1]) * (e[k] - e[k - 1])
    hist, _ = np.histogram(alpha, bins=np.arange(0.0, 91.0, 1.0))
    return np.max(np.abs(F - (e / 90.0) ** 2)), a50, int(np.argmax(hist)) + 0.5


def test_analyse_and_compare(tmp_path, capsys, monkeypatch):
    """Reason: the interface other tools read -- file names, columns, summary keys -- and Fig. 4's table
    and axes hold numbers computed here independently from the parquet and cdfs.csv outputs."""
    r = _main(
        capsys,
        "analyse",
        "--pairs",
        str(FIX / "pairs.dump"),
        "--atoms",
        str(FIX / "atoms.dump"),
        "--out",
        str(tmp_path / "a1"),
        "--case",
        "chain",
        "--alpha-max",
        "90",
    )
    assert r.returncode == 0, r.stderr
    part = pd.read_parquet(tmp_path / "a1" / "particles.parquet")
    con = pd.read_parquet(tmp_path / "a1" / "contacts.parquet")
    for c in [
        "snapshot",
        "id",
        "x",
        "y",
        "z",
        "radius",
        "n_contacts",
        "sigma1",
        "sigma2",
        "A",
        "minor_x",
        "minor_y",
        "minor_z",
        "minor_stress",
        "chain_id",
    ]:
        assert c in part.columns
    for c in ["snapshot", "i", "j", "fn", "ft", "beta_i", "beta_j", "delta", "alpha"]:
        assert c in con.columns
    assert (con["fn"] > 0).all()
    tab = pd.read_csv(tmp_path / "a1" / "cdfs.csv")
    assert list(tab.columns) == ["case", "quantity", "x", "cdf", "lo", "hi"]
    assert set(tab.case) == {"chain", "uniform_beta"}
    s = json.loads((tmp_path / "a1" / "summary.json").read_text())
    assert s["counts"]["rattlers"] == 8 and s["counts"]["chains"] == 4
    assert s["quantities"]["alpha"]["alpha50_deg"] == pytest.approx(0.0, abs=0.05)

    # a second case: random contacts (seeded) -> broad alpha distribution
    rng = np.random.default_rng(0)
    n = 80
    pos = np.c_[rng.uniform(0, 9, n), rng.uniform(0, 9, n), np.zeros(n)]
    dist = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    i, j = np.nonzero(np.triu(dist < 1.3, 1))
    f = -(pos[j] - pos[i]) + rng.normal(0, 0.4, (len(i), 3)) * [1, 1, 0]
    p, a = cases.write_case(tmp_path / "rand", pos, 0.65, np.c_[i, j], f, snapshots=3)
    r = _main(capsys, "analyse", "--pairs", p, "--atoms", a, "--out", str(tmp_path / "a2"), "--case", "random")
    assert r.returncode == 0, r.stderr
    ifc = tmp_path / "ifc.csv"
    _fake_ifc(ifc)
    import matplotlib.pyplot as plt

    figures = []
    monkeypatch.setattr(plt, "close", lambda fig=None: figures.append(fig))  # keep Fig. 4 for inspection
    r = _main(
        capsys,
        "compare",
        "--analyses",
        str(tmp_path / "a1"),
        str(tmp_path / "a2"),
        "--labels",
        "chain",
        "random",
        "--ifc",
        str(ifc),
        "--out",
        str(tmp_path / "fig" / "fig4.png"),
    )
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "fig" / "fig4.png").stat().st_size > 10_000
    t = pd.read_csv(tmp_path / "fig" / "fig4_table.csv").set_index("case")
    assert list(t.index) == ["chain", "random"]
    cdf = {c: pd.read_csv(tmp_path / d / "cdfs.csv") for c, d in (("chain", "a1"), ("random", "a2"))}
    e = np.arange(0, 91, 1.0)
    for case, d in (("chain", "a1"), ("random", "a2")):
        alpha = pd.read_parquet(tmp_path / d / "contacts.parquet")["alpha"].dropna().to_numpy()
        ks_u, a50, peak = _grid_stats(alpha)
        row = t.loc[case]
        assert row.n_contacts == len(alpha)
        assert row.ks_alpha_uniform_beta == pytest.approx(ks_u, abs=1e-12)
        assert row.alpha50_deg == pytest.approx(a50, abs=1e-9)
        assert row.alpha_peak_deg == pytest.approx(peak)
        assert row.atan_mu_deg == pytest.approx(np.degrees(np.arctan(0.5)))
        # the analyses ran without IFC curves: compare takes KS to the stand-in from cdfs.csv (0.5-deg rows)
        for q in ("delta", "alpha"):
            c = cdf[case][(cdf[case].case == case) & (cdf[case].quantity == q)]
            want = np.max(np.abs(c.cdf - np.interp(c.x, e, (e / 90.0) ** IFC_POWER)))
            assert row[f"ks_{q}_ifc_both"] == pytest.approx(want, abs=1e-12), (case, q)
        c = cdf[case][(cdf[case].case == case) & (cdf[case].quantity == "A")]
        want = np.max(np.abs(c.cdf - np.clip((c.x + 3) / 6, 0, 1)))
        assert row.ks_A_ifc_both == pytest.approx(want, abs=1e-12)
    assert t.loc["chain", "alpha50_deg"] == pytest.approx(0.0, abs=0.05)
    assert t.loc["random", "ks_alpha_ifc_both"] > 0.05  # the random case is not the stand-in
    # Fig. 4 itself: five panels (b)-(f) with the case curves, baselines, IFC curves and the 0.5 line
    (fig,) = figures
    ax = fig.axes
    assert [a.get_title(loc="left") for a in ax] == ["(b)", "(c)", "(d)", "(e)", "(f)"]
    assert ax[0].get_xlim() == (-3.0, 1.0) and all(a.get_xlim() == (0.0, 90.0) for a in ax[1:])
    lines = {a: {ln.get_label(): ln for ln in ax[a].get_lines()} for a in range(5)}
    x = np.linspace(0, 90, 181)
    np.testing.assert_allclose(lines[4][r"uniform $\beta$"].get_ydata(), (x / 90) ** 2, atol=1e-15)
    np.testing.assert_allclose(lines[3][r"uniform $\beta$"].get_ydata(), x / 90, atol=1e-15)
    np.testing.assert_allclose(lines[4]["IFC (both)"].get_xdata(), e[:-1] + 0.5)
    np.testing.assert_allclose(lines[4]["IFC (both)"].get_ydata(), (e[1:] / 90) ** IFC_POWER)
    for a, q in ((0, "A"), (3, "delta"), (4, "alpha")):
        for case in ("chain", "random"):
            c = cdf[case][(cdf[case].case == case) & (cdf[case].quantity == q)]
            np.testing.assert_allclose(lines[a][case].get_ydata(), c.cdf, err_msg=f"{case} {q}")
    # p(alpha): 2-deg differences of the 0.5-deg CDF rows
    c = cdf["random"][(cdf["random"].case == "random") & (cdf["random"].quantity == "alpha")]
    F4 = c.cdf.to_numpy()[::4]
    np.testing.assert_allclose(lines[2]["random"].get_ydata(), np.diff(F4) / 2.0, atol=1e-12)
    assert any(np.allclose(ln.get_ydata(), 0.5) for ln in ax[4].get_lines() if ln.get_label().startswith("_"))


def test_failed_run_leaves_no_outputs(tmp_path):
    """Reason: an error exits non-zero with file/snapshot/line and writes nothing that looks complete."""
    bad = tmp_path / "pairs.dump"
    txt = (FIX / "pairs.dump").read_text().splitlines(keepends=True)
    bad.write_text("".join(txt[:-1]))
    (tmp_path / "meta.json").write_text((FIX / "meta.json").read_text())
    r = _cli("analyse", "--pairs", str(bad), "--atoms", str(FIX / "atoms.dump"), "--out", str(tmp_path / "o"))
    assert r.returncode == 2
    assert "snapshot 1 (timestep 1)" in r.stderr and "truncated" in r.stderr
    out = tmp_path / "o"
    assert not out.exists() or not any(out.iterdir()), sorted(out.iterdir())
