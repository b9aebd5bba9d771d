"""``compare``: the paper's Fig. 4(b)-(f) from several analysis directories.

(b) P(A) per case with the IFC curve; (c) p(delta); (d) p(alpha); (e) P(delta) and
(f) P(alpha) with the IFC curves, the uniform-beta baselines (dotted / dash-dotted) and a
dashed line at 0.5.  Case curves are the pooled CDFs of ``cdfs.csv`` with their 95 %
block-bootstrap bands; densities are 2-degree differences of the same CDFs.  A table of KS
distances (to IFC 'both' and to the uniform-beta baseline) and alpha50 per case is written
next to the figure.  IFC curves come from ``--ifc CSV`` or ``ifc.distributions()``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from . import cdfs

CDF_COLUMNS = ["case", "quantity", "x", "cdf", "lo", "hi"]
SUMMARY_KEYS = {
    "A": ("n", "ks_ifc_both"),
    "delta": ("n", "ks_ifc_both", "ks_uniform_beta"),
    "alpha": ("n", "ks_ifc_both", "ks_uniform_beta", "alpha50_deg", "alpha_peak_deg", "atan_mu_deg"),
}


def _load_summary(path: Path) -> dict:
    """An analysis' summary.json, checked for the keys compare reads (ValueError naming the file)."""
    text = path.read_text()
    try:
        s = json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(
            f"{path}, line {e.lineno}, column {e.colno}: not valid JSON ({e.msg}"
            f"{'; the file is empty' if not text.strip() else ''}): rerun the analysis"
        ) from None
    if not isinstance(s, dict) or not isinstance(s.get("quantities"), dict) or "case" not in s:
        raise ValueError(f"{path}: not an analysis summary (no 'case' and 'quantities'): rerun the analysis")
    for q, keys in SUMMARY_KEYS.items():
        missing = [k for k in keys if k not in (s["quantities"].get(q) or {})]
        if missing:
            raise ValueError(f"{path}: quantities.{q} lacks {', '.join(missing)}: rerun the analysis")
    return s


def _load_cdfs(path: Path, case, counts: dict) -> pd.DataFrame:
    """The rows of one case in an analysis' cdfs.csv, checked: the columns, the full x grid of every
    quantity (a truncated file misses rows) and finite values wherever the quantity has samples
    (``counts``: quantity -> n from summary.json); ValueError naming the file and line."""
    try:
        c = pd.read_csv(path)
    except (ValueError, pd.errors.EmptyDataError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: cannot read the CDF table ({str(e).strip().splitlines()[-1]})") from None
    if list(c.columns) != CDF_COLUMNS:
        raise ValueError(f"{path}: columns {list(c.columns)}, expected {CDF_COLUMNS}")
    values = c[["x", "cdf", "lo", "hi"]].apply(pd.to_numeric, errors="coerce").to_numpy(float)
    sampled = (c["case"] == case) & c["quantity"].map(lambda q: bool(counts.get(q, 1))).to_numpy(bool)
    bad = np.nonzero(np.isnan(values[:, 0]) | (np.isnan(values[:, 1:]).any(axis=1) & sampled))[0]
    if len(bad):
        raise ValueError(f"{path}, line {int(bad[0]) + 2}: missing or non-numeric values (truncated file?)")
    mine = c[c["case"] == case]
    for q in cdfs.QUANTITIES:
        grid = cdfs.FINE_EDGES[q][:: cdfs.OUTPUT_STRIDE[q]]
        x = mine.loc[mine["quantity"] == q, "x"].to_numpy(float)
        if len(x) != len(grid) or not np.allclose(x, grid, rtol=0, atol=1e-9):
            raise ValueError(
                f"{path}: case {case!r}, quantity {q}: {len(x)} rows where the analysis writes "
                f"{len(grid)} (x = {grid[0]:g} .. {grid[-1]:g}): truncated or edited file; rerun the analysis"
            )
    return mine


def _load_case(d: Path) -> dict:
    for f in ("cdfs.csv", "summary.json"):
        if not (d / f).is_file():
            raise FileNotFoundError(f"{d / f}: missing (run `python -m postproc analyse --out {d}` first)")
    s = _load_summary(d / "summary.json")
    counts = {q: (v or {}).get("n", 1) for q, v in s["quantities"].items()}
    return {"summary": s, "cdfs": _load_cdfs(d / "cdfs.csv", s["case"], counts)}


def density_from_cdf(d: pd.DataFrame, width: float = 2.0):
    """Histogram density (bin ``width``, x units) from a tabulated pooled CDF
    (rows of cdfs.csv for one case/quantity).  Returns (bin centres, density)."""
    x = d["x"].to_numpy(float)
    F = d["cdf"].to_numpy(float)
    step = x[1] - x[0]
    m = max(1, int(round(width / step)))
    xe, Fe = x[::m], F[::m]
    return 0.5 * (xe[1:] + xe[:-1]), np.diff(Fe) / np.diff(xe)


def compare(
    analyses: Sequence[str],
    labels: Sequence[str] | None,
    out: str,
    ifc_csv: str | None = None,
    table: str | None = None,
) -> pd.DataFrame:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dirs = [Path(a) for a in analyses]
    if labels and len(labels) != len(dirs):
        raise ValueError(f"--labels has {len(labels)} entries for {len(dirs)} --analyses")
    cases = [_load_case(d) for d in dirs]
    labels = list(labels) if labels else [c["summary"]["case"] for c in cases]
    ifc_df = cdfs.load_ifc(ifc_csv)
    fig, ax = plt.subplots(1, 5, figsize=(20, 4))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    rows = []
    for k, (c, lab) in enumerate(zip(cases, labels)):
        col = colors[k % len(colors)]
        for a, q in ((ax[0], "A"), (ax[3], "delta"), (ax[4], "alpha")):
            d = c["cdfs"][c["cdfs"]["quantity"] == q]
            a.plot(d["x"], d["cdf"], color=col, label=lab)
            a.fill_between(d["x"], d["lo"], d["hi"], color=col, alpha=0.25, lw=0)
        for a, q in ((ax[1], "delta"), (ax[2], "alpha")):
            x, p = density_from_cdf(c["cdfs"][c["cdfs"]["quantity"] == q], width=2.0)
            a.plot(x, p, color=col, label=lab)
        s = c["summary"]["quantities"]
        rows.append(
            {
                "case": lab,
                "n_contacts": s["alpha"]["n"],
                "ks_A_ifc_both": s["A"]["ks_ifc_both"],
                "ks_delta_ifc_both": s["delta"]["ks_ifc_both"],
                "ks_delta_uniform_beta": s["delta"]["ks_uniform_beta"],
                "ks_alpha_ifc_both": s["alpha"]["ks_ifc_both"],
                "ks_alpha_uniform_beta": s["alpha"]["ks_uniform_beta"],
                "alpha50_deg": s["alpha"]["alpha50_deg"],
                "alpha_peak_deg": s["alpha"]["alpha_peak_deg"],
                "atan_mu_deg": s["alpha"]["atan_mu_deg"],
            }
        )
        # KS to IFC recomputed here when the analysis ran without IFC curves
        if ifc_df is not None:
            for q in ("A", "delta", "alpha"):
                d = c["cdfs"][c["cdfs"]["quantity"] == q]
                F = cdfs.ifc_cdf(ifc_df, q, "both")
                if F is not None and rows[-1][f"ks_{q}_ifc_both"] is None:
                    rows[-1][f"ks_{q}_ifc_both"] = float(np.nanmax(np.abs(d["cdf"] - F(d["x"].to_numpy()))))
    if ifc_df is not None:
        for a, q, kind in (
            (ax[0], "A", "cdf"),
            (ax[1], "delta", "pdf"),
            (ax[2], "alpha", "pdf"),
            (ax[3], "delta", "cdf"),
            (ax[4], "alpha", "cdf"),
        ):
            d = ifc_df[(ifc_df["constraint"] == "both") & (ifc_df["quantity"] == q)]
            if len(d):
                a.plot(0.5 * (d["bin_lo"] + d["bin_hi"]), d[kind], "k-", lw=2, label="IFC (both)")
    x = np.linspace(0, 90, 181)
    ax[3].plot(x, cdfs.uniform_beta_cdf("delta", x), "k:", label=r"uniform $\beta$")
    ax[4].plot(x, cdfs.uniform_beta_cdf("alpha", x), "k-.", label=r"uniform $\beta$")
    for a in (ax[3], ax[4]):
        a.axhline(0.5, color="grey", ls="--", lw=1)
    names = [
        ("(b)", "$A$", "$P(A)$"),
        ("(c)", r"$\delta$ (deg)", r"$p(\delta)$"),
        ("(d)", r"$\alpha$ (deg)", r"$p(\alpha)$"),
        ("(e)", r"$\delta$ (deg)", r"$P(\delta)$"),
        ("(f)", r"$\alpha$ (deg)", r"$P(\alpha)$"),
    ]
    for a, (t, xl, yl) in zip(ax, names):
        a.set_title(t, loc="left")
        a.set_xlabel(xl)
        a.set_ylabel(yl)
    ax[0].set_xlim(-3, 1)
    for a in ax[1:]:
        a.set_xlim(0, 90)
    ax[4].legend(fontsize=8)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(".tmp." + out.name)
    fig.savefig(tmp, dpi=120, format=out.suffix.lstrip(".") or "png")
    plt.close(fig)
    tab = pd.DataFrame(rows)
    tpath = Path(table) if table else out.with_name(out.stem + "_table.csv")
    ttmp = tpath.with_name(".tmp." + tpath.name)
    tab.to_csv(ttmp, index=False)
    os.replace(tmp, out)
    os.replace(ttmp, tpath)
    print(tab.to_string(index=False))
    return tab
