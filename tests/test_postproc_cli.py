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

from postproc import cdfs  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FIX = Path(__file__).parent / "fixtures" / "postproc" / "lammps_chain"


def _cli(*args):
    """Run the CLI as a subprocess (used once, for the exit status of a failing run)."""
    return subprocess.run([sys.executable, "-m", "postproc", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)


class _R:
    def __init__(self, rc, err):
        self.returncode, self.stderr = rc, err


def _main(capsys, *args):
    """The same CLI in-process (saves interpreter start-up and imports per call)."""
    from postproc.__main__ import main
    rc = main(list(args))
    return _R(rc, capsys.readouterr().err)


def _fake_ifc(path):
    """Uniform-beta curves dressed as an IFC table (a stand-in; values are not the model's)."""
    rows = []
    e = np.arange(0, 91, 1.0)
    for q in ("delta", "alpha", "beta"):
        F = cdfs.uniform_beta_cdf(q, e[1:])
        rows.append(pd.DataFrame({"constraint": "both", "quantity": q, "bin_lo": e[:-1], "bin_hi": e[1:],
                                  "pdf": np.diff(np.r_[0, F]), "cdf": F}))
    a = np.linspace(-3, 3, 61)
    rows.append(pd.DataFrame({"constraint": "both", "quantity": "A", "bin_lo": a[:-1], "bin_hi": a[1:],
                              "pdf": 1 / 6, "cdf": (a[1:] + 3) / 6}))
    pd.concat(rows).to_csv(path, index=False)


def test_analyse_and_compare(tmp_path, capsys):
    """Reason: the interface other tools read -- file names, columns, summary keys -- and the
    KS of the uniform-beta baseline to itself is ~0 (tests the KS code path)."""
    r = _main(capsys, "analyse", "--pairs", str(FIX / "pairs.dump"), "--atoms", str(FIX / "atoms.dump"),
             "--out", str(tmp_path / "a1"), "--case", "chain", "--alpha-max", "90")
    assert r.returncode == 0, r.stderr
    part = pd.read_parquet(tmp_path / "a1" / "particles.parquet")
    con = pd.read_parquet(tmp_path / "a1" / "contacts.parquet")
    for c in ["snapshot", "id", "x", "y", "z", "radius", "n_contacts", "sigma1", "sigma2", "A",
              "minor_x", "minor_y", "minor_z", "minor_stress", "chain_id"]:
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
    r = _main(capsys, "compare", "--analyses", str(tmp_path / "a1"), str(tmp_path / "a2"), "--labels", "chain", "random",
             "--ifc", str(ifc), "--out", str(tmp_path / "fig" / "fig4.png"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "fig" / "fig4.png").stat().st_size > 10_000
    t = pd.read_csv(tmp_path / "fig" / "fig4_table.csv")
    assert list(t.case) == ["chain", "random"]
    # the stand-in IFC equals the uniform baseline, so both KS columns must agree
    np.testing.assert_allclose(t.ks_alpha_ifc_both, t.ks_alpha_uniform_beta, atol=0.02)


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
