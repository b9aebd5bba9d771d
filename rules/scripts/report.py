"""Build ``results/report.md``: every figure, and each number the paper states next to the reproduced one.

Run by the workflow's ``report`` rule (``script:`` directive, inputs/params from Snakemake) or by hand::

    python rules/scripts/report.py --results results/tiny --out results/tiny/report.md [--settings s.json]

Reads only the stages' documented outputs: ``ifc/{distributions.csv,summary.json,fig2.png,fig3.png}``,
``analysis/<engine>/<case>/seed<k>/{particles,contacts}.parquet``, ``compare/{fig4.png,table.csv}``
and ``sim/<engine>/<case>/seed<k>/meta.json``.

Confidence bands are 95 % percentile intervals of a block bootstrap over snapshots (the snapshots of
one run are resampled with replacement, ``N_BOOT`` times; pooled over seeds), so they show the
sampling noise of the finite run; with few snapshots (the ``tiny`` preset) they are wide by design.
IFC numbers are deterministic on their grid; their "band" is the grid step.
"""

import argparse
import datetime as _dt
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

N_BOOT = 1000
SEED = 12345
ALPHA_EDGES = np.linspace(0.0, 90.0, 901)      # 0.1 deg bins for CDF statistics [deg]
DELTA_EDGES = ALPHA_EDGES
PEAK_EDGES = np.linspace(0.0, 90.0, 46)        # 2 deg bins for the peak of p(alpha) [deg]
A_WINDOW = 0.01                                 # |A + 1| <= A_WINDOW counts as the jump at A = -1 [-]


# ---------------------------------------------------------------- small statistics helpers
def crossing(x: np.ndarray, cdf: np.ndarray, level: float = 0.5) -> float:
    """First x where a non-decreasing ``cdf`` (same shape as x) reaches ``level``; linear interpolation."""
    cdf = np.asarray(cdf, float)
    if len(cdf) == 0 or not np.all(np.isfinite(cdf)):
        return float("nan")  # no data (e.g. a run without contacts)
    k = int(np.searchsorted(cdf, level, side="left"))
    if k >= len(x):
        return float("nan")
    if k == 0:
        return float(x[0])
    x0, x1, c0, c1 = x[k - 1], x[k], cdf[k - 1], cdf[k]
    return float(x0 + (x1 - x0) * (level - c0) / (c1 - c0)) if c1 > c0 else float(x1)


def snapshot_counts(values: np.ndarray, snapshots: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Histogram counts per snapshot: shape (n_snapshots, len(edges) - 1).

    Values outside the edges are clipped into the end bins; NaN values (contacts of rattlers, which
    have no principal axes) are left out, but their snapshot still counts as a block.
    """
    values = np.asarray(values, float)
    snaps, inverse = np.unique(snapshots, return_inverse=True)
    ok = np.isfinite(values)
    values, inverse = values[ok], inverse[ok]
    b = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, len(edges) - 2)
    counts = np.zeros((len(snaps), len(edges) - 1))
    np.add.at(counts, (inverse, b), 1.0)
    return counts


def bootstrap_rows(counts: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Block-bootstrap replicas of the pooled histogram: shape (N_BOOT, n_bins)."""
    n = counts.shape[0]
    idx = rng.integers(0, n, size=(N_BOOT, n))
    return counts[idx].sum(axis=1)


def stat_with_band(counts: np.ndarray, fn, rng) -> tuple[float, float, float]:
    """``fn(pooled histogram)`` and its 95 % block-bootstrap interval."""
    value = fn(counts.sum(axis=0))
    reps = np.array([fn(row) for row in bootstrap_rows(counts, rng)])
    reps = reps[np.isfinite(reps)]
    if len(reps) == 0:
        return value, float("nan"), float("nan")
    lo, hi = np.percentile(reps, [2.5, 97.5])
    return value, float(lo), float(hi)


def cdf_of(hist: np.ndarray) -> np.ndarray:
    total = hist.sum()
    return np.cumsum(hist) / total if total > 0 else np.full(len(hist), np.nan)


def ks_to(cdf: np.ndarray, reference: np.ndarray) -> float:
    """Kolmogorov-Smirnov distance of two CDFs on the same grid (NaN when either has no data)."""
    diff = np.abs(np.asarray(cdf, float) - np.asarray(reference, float))
    return float(np.max(diff)) if np.all(np.isfinite(diff)) else float("nan")


def ifc_cdf(dist: pd.DataFrame, constraint: str, quantity: str, x: np.ndarray) -> np.ndarray:
    """IFC cumulative distribution of one (constraint, quantity) evaluated at x (bin upper edges)."""
    d = dist[(dist.constraint == constraint) & (dist.quantity == quantity)].sort_values("bin_hi")
    if d.empty:
        return np.full(len(x), np.nan)
    xs = np.concatenate([[d.bin_lo.iloc[0]], d.bin_hi.to_numpy()])
    cs = np.concatenate([[0.0], d.cdf.to_numpy()])
    return np.interp(x, xs, cs)


# ---------------------------------------------------------------- per-run statistics
def run_statistics(contacts: pd.DataFrame, particles: pd.DataFrame, dist: pd.DataFrame | None,
                   rng: np.random.Generator) -> dict:
    """Numbers of one case (pooled over its seeds): each as (value, lo, hi)."""
    out = {}
    x = ALPHA_EDGES[1:]
    a_counts = snapshot_counts(contacts.alpha.to_numpy(), contacts.snapshot.to_numpy(), ALPHA_EDGES)
    d_counts = snapshot_counts(contacts.delta.to_numpy(), contacts.snapshot.to_numpy(), DELTA_EDGES)
    out["alpha50"] = stat_with_band(a_counts, lambda h: crossing(x, cdf_of(h)), rng)
    out["delta50"] = stat_with_band(d_counts, lambda h: crossing(x, cdf_of(h)), rng)
    centres = 0.5 * (PEAK_EDGES[1:] + PEAK_EDGES[:-1])
    p_counts = snapshot_counts(contacts.alpha.to_numpy(), contacts.snapshot.to_numpy(), PEAK_EDGES)
    out["alpha_peak"] = stat_with_band(p_counts, lambda h: float(centres[np.argmax(h)]) if h.sum() else np.nan, rng)
    out["ks_uniform_delta"] = stat_with_band(d_counts, lambda h: ks_to(cdf_of(h), x / 90.0), rng)
    out["ks_uniform_alpha"] = stat_with_band(a_counts, lambda h: ks_to(cdf_of(h), (x / 90.0) ** 2), rng)
    if dist is not None:
        ref_d, ref_a = ifc_cdf(dist, "both", "delta", x), ifc_cdf(dist, "both", "alpha", x)
        out["ks_ifc_delta"] = stat_with_band(d_counts, lambda h: ks_to(cdf_of(h), ref_d), rng)
        out["ks_ifc_alpha"] = stat_with_band(a_counts, lambda h: ks_to(cdf_of(h), ref_a), rng)
    # anisotropy: mass below -1 and the jump at -1 (sigma1 = 0), per particle
    # over stressed particles only, as postproc's P(A): a rattler's single frictional contact has one
    # tensile and one compressive principal stress and would count as A < -1
    if "rattler" in particles:
        particles = particles[~particles.rattler.to_numpy(bool)]
    a_edges = np.array([-np.inf, -1.0 - A_WINDOW, -1.0 + A_WINDOW, np.inf])
    A_counts = snapshot_counts(np.clip(particles.A.to_numpy(float), -1e6, 1e6), particles.snapshot.to_numpy(),
                               a_edges)
    out["P_A_below_-1"] = stat_with_band(A_counts, lambda h: h[0] / h.sum() if h.sum() else np.nan, rng)
    out["jump_A_-1"] = stat_with_band(A_counts, lambda h: h[1] / h.sum() if h.sum() else np.nan, rng)
    # contact forces in units of mg (m = mass of a d_p particle, g = 1): median
    fn = np.abs(contacts.fn.to_numpy(float))
    f_edges = np.concatenate([[0.0], np.geomspace(1e-3, max(1e-2, fn.max() * 1.001 if len(fn) else 1.0), 400)])
    f_counts = snapshot_counts(fn, contacts.snapshot.to_numpy(), f_edges)
    out["median_fn"] = stat_with_band(f_counts, lambda h: crossing(f_edges[1:], cdf_of(h)), rng)
    out["n_snapshots"] = int(contacts.snapshot.nunique())
    out["n_contacts"] = int(len(contacts))
    out["n_particles_per_snapshot"] = float(particles.groupby("snapshot").size().mean()) if len(particles) else 0.0
    out["delta_cdf"] = cdf_of(d_counts.sum(axis=0))
    return out


def ifc_statistics(dist: pd.DataFrame, summary: dict) -> dict:
    """Deterministic IFC numbers (paper: Results)."""
    out = {}
    for c in ("none", "angles", "forces", "both"):
        s = summary.get(c, {}) if isinstance(summary.get(c), dict) else {}
        out[c] = {k: s.get(k) for k in ("A_min", "A_max", "alpha_peak_deg", "alpha50_deg", "delta50_deg")}
    both_a = dist[(dist.constraint == "both") & (dist.quantity == "alpha")]
    if not both_a.empty:
        plateau = both_a[both_a.bin_lo >= 30.0].pdf.to_numpy()
        out["plateau_dev"] = float(np.max(np.abs(plateau / plateau.mean() - 1))) if len(plateau) else float("nan")
        out["alpha_bin"] = float((both_a.bin_hi - both_a.bin_lo).median())
    x = np.linspace(0.5, 90.0, 180)
    out["none_delta_vs_uniform"] = ks_to(ifc_cdf(dist, "none", "delta", x), x / 90.0)
    out["both_vs_angles_delta"] = ks_to(ifc_cdf(dist, "both", "delta", x), ifc_cdf(dist, "angles", "delta", x))
    return out


# ---------------------------------------------------------------- formatting
def fmt(v, digits=3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return f"{v:.{digits}g}"


def band(t) -> str:
    if t is None or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in t[1:]):
        return ""
    return f"[{fmt(t[1])}, {fmt(t[2])}]"


def md_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def git_commit(root: Path) -> str:
    try:
        return subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, timeout=10).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def discover_runs(results: Path) -> list[tuple[str, str, str, Path]]:
    """(engine, case, seed, analysis dir) of every analysis under results/analysis."""
    runs = []
    for summary in sorted(results.glob("analysis/*/*/seed*/summary.json")):
        d = summary.parent
        runs.append((d.parents[1].name, d.parent.name, d.name.removeprefix("seed"), d))
    return runs


# ---------------------------------------------------------------- the report
def scene_pictures(results: Path, rel) -> list[str]:
    """Markdown lines linking every picture under ``pictures/<engine>/<case>/seed<k>/`` (scene.png,
    profile.png); ``rel`` maps a path to the link target."""
    pictures = sorted(results.glob("pictures/*/*/seed*/*.png"))
    if not pictures:
        return []
    lines = ["## Scenes (Fig. 4(a)) and hopper profiles", ""]
    for p in pictures:
        engine, case, seed = p.parts[-4], p.parts[-3], p.parts[-2]
        what = "scene" if p.stem == "scene" else "height profile"
        lines += [f"### {case} / {engine} / {seed}: {what}", "", f"![{case} {engine} {what}]({rel(p)})", ""]
    return lines


def build_report(results: Path, out: Path, settings: dict | None = None, preset: str = "?",
                 root: Path | None = None) -> str:
    """Write ``out`` (atomically) and return its text."""
    settings = settings or {}
    rng = np.random.default_rng(SEED)
    mu = float(settings.get("mu", 0.5))
    ifc_dir, compare_dir = results / "ifc", results / "compare"
    dist = pd.read_csv(ifc_dir / "distributions.csv") if (ifc_dir / "distributions.csv").exists() else None
    ifc_summary = json.loads((ifc_dir / "summary.json").read_text()) if (ifc_dir / "summary.json").exists() else {}
    runs = discover_runs(results)
    if not runs:
        raise SystemExit(f"report.py: no analyses found under {results}/analysis")

    # pool seeds per (engine, case); snapshots of different seeds stay different blocks
    grouped: dict[tuple[str, str], list[tuple[str, Path]]] = {}
    for engine, case, seed, d in runs:
        grouped.setdefault((engine, case), []).append((seed, d))
    stats = {}
    for (engine, case), items in grouped.items():
        cs, ps = [], []
        for seed, d in items:
            c = pd.read_parquet(d / "contacts.parquet", columns=["snapshot", "fn", "delta", "alpha"])
            p = pd.read_parquet(d / "particles.parquet", columns=["snapshot", "A", "rattler"])
            c["snapshot"] = c.snapshot.astype(str) + f"/s{seed}"
            p["snapshot"] = p.snapshot.astype(str) + f"/s{seed}"
            cs.append(c)
            ps.append(p)
        stats[(engine, case)] = run_statistics(pd.concat(cs), pd.concat(ps), dist, rng)

    rel = lambda p: os.path.relpath(p, out.parent)  # noqa: E731
    step = ifc_summary.get("step", settings.get("ifc_step"))
    ifc = ifc_statistics(dist, ifc_summary) if dist is not None else {}
    L = [f"# Reproduction report: Gupta, Ness & Haeri, *Alignment and anisotropy of stresses in disordered granular media*",
         "",
         f"Preset **{preset}** · generated {_dt.datetime.now(_dt.timezone.utc):%Y-%m-%d %H:%M UTC} · "
         f"commit {git_commit(root or Path(__file__).resolve().parents[2])} · "
         f"{len(runs)} simulations ({', '.join(sorted({e for e, *_ in runs}))})",
         "",
         "Bands are 95 % block-bootstrap intervals over snapshots (" + str(N_BOOT) + " replicas); "
         "IFC numbers are exact on their grid (step " + fmt(step) + "°). "
         "With few snapshots (small presets) the bands are wide: they are the honest sampling noise.",
         ""]
    fidelity = results / "fidelity" / "statements.md"
    if fidelity.exists():
        L += [fidelity.read_text().rstrip(), ""]
    L += ["## Figures", ""]
    for title, path in [("Fig. 2 — IFC: β and A over the θ2–θ3 space", ifc_dir / "fig2.png"),
                        ("Fig. 3 — IFC: p(β), p(A), p(δ), p(α) for the four constraint sets", ifc_dir / "fig3.png"),
                        ("Fig. 4 — simulations against the IFC model: P(A), p(δ), p(α), P(δ), P(α)",
                         compare_dir / "fig4.png")]:
        L += [f"### {title}", "", f"![{title}]({rel(path)})" if path.exists() else "(missing)", ""]
    L += scene_pictures(results, rel)

    # --- the paper's numbers
    rows = []
    def add(what, paper, reproduced, bnd, note=""):
        rows.append([what, paper, reproduced, bnd, note])
    if ifc:
        g = f"grid {fmt(step)}°"
        add("IFC 'angles': range of A", "±2", f"[{fmt(ifc['angles']['A_min'])}, {fmt(ifc['angles']['A_max'])}]", g)
        add("IFC 'none': range of A", "→ ±3", f"[{fmt(ifc['none']['A_min'])}, {fmt(ifc['none']['A_max'])}]", g,
            "limit reached only as angular separations vanish")
        add("IFC 'both': peak of p(α)", "≈ 5°", fmt(ifc["both"]["alpha_peak_deg"]) + "°",
            f"± {fmt(ifc.get('alpha_bin', float('nan')) / 2)}° (bin)")
        add("IFC 'both': p(α) plateau for α ≳ 30°", "flat", f"max abs(p/⟨p⟩ − 1) = {fmt(ifc.get('plateau_dev'))}", g)
        add("IFC 'none': p(δ) roughly equiprobable", "≈ uniform", f"KS to δ/90 = {fmt(ifc['none_delta_vs_uniform'])}", g)
        add("IFC: p(δ) 'both' ≈ 'angles'", "closely matches", f"KS = {fmt(ifc['both_vs_angles_delta'])}", g)
    a50 = [(k, v["alpha50"]) for k, v in stats.items()]
    if a50:
        lo = min(v[0] for _, v in a50)
        hi = max(v[0] for _, v in a50)
        add("Simulations: α where P(α) = 0.5, range over cases", "33–46°", f"{fmt(lo)}–{fmt(hi)}°",
            f"[{fmt(min(v[1] for _, v in a50))}, {fmt(max(v[2] for _, v in a50))}]°", "per case below")
    if len(stats) > 1:
        cdfs = [s["delta_cdf"] for s in stats.values() if np.all(np.isfinite(s["delta_cdf"]))]
        worst = max((ks_to(a, b) for i, a in enumerate(cdfs) for b in cdfs[i + 1:]), default=float("nan"))
        add("p(δ) collapses across all cases", "collapse", f"max pairwise KS of P(δ) = {fmt(worst)}", "—",
            f"over the {len(cdfs)} runs with contacts")
    # settings the paper states, next to the values this preset used
    for what, paper, key in [("k_n [mg/d_p]", "1e6", "kn_hat"), ("γ_n [m√(g/d_p)]", "317", "gn_hat"),
                             ("μ", "0.5", "mu"), ("timestep / t_c", "0.01", "dt_frac"),
                             ("particles", "~5×10³", "n_particles"), ("hopper ψ [deg]", "30, 45, 60", "psi"),
                             ("hopper edge length [d_p]", "90", "wall_length"), ("opening [d_p]", "30", "opening"),
                             ("SHM amplitude [d_p]", "8", "amplitude"), ("SHM period [t_c]", "640", "period_tc"),
                             ("shear rate γ̇/(k_n/ρd_p³)^½", "8.23e-6", "gdot_hat"), ("area fraction φ", "0.82", "phi"),
                             ("α_max [deg]", "90", "alpha_max")]:
        if key in settings:
            add(f"setting: {what}", paper, str(settings[key]), "input")
    L += ["## The paper's numbers next to the reproduced ones", "",
          md_table(["quantity", "paper", "reproduced", "95 % band", "note"], rows), ""]

    # --- the paper's per-case statements, one column each
    atan_mu = math.degrees(math.atan(mu))
    crow = [["**paper**", "", "33–46°", f"≈ atan μ = {atan_mu:.1f}°", "low; ≈ 0 for shaken; larger for shear",
             "present", "≈ 10 (an order of magnitude above mg)"]]
    for (engine, case), s in sorted(stats.items()):
        cell = lambda t, unit="": (f"{fmt(t[0])}{unit} {band(t)}" if math.isfinite(t[0]) else "n/a (no data)")  # noqa: E731
        crow.append([case, engine, cell(s["alpha50"], "°"), cell(s["alpha_peak"], "°"), cell(s["P_A_below_-1"]),
                     cell(s["jump_A_-1"]), cell(s["median_fn"])])
    L += ["## The paper's statements per case (value and 95 % band)", "",
          f"Jump at A = −1: fraction of particles with abs(A + 1) ≤ {A_WINDOW}; peak of p(α) on 2° bins; "
          "contact force in units of mg (m = mass of a d_p particle).", "",
          md_table(["case", "engine", "α at P(α) = 0.5", "peak of p(α)", "P(A < −1)", "jump of P(A) at −1",
                    "median contact force / mg"], crow), ""]
    prow = []
    for (engine, case), s in sorted(stats.items()):
        prow.append([case, engine, s["n_snapshots"], fmt(s["n_particles_per_snapshot"]), s["n_contacts"],
                     f"{fmt(s['delta50'][0])} {band(s['delta50'])}",
                     f"{fmt(s['ks_ifc_delta'][0])} {band(s['ks_ifc_delta'])}" if "ks_ifc_delta" in s else "n/a",
                     f"{fmt(s['ks_ifc_alpha'][0])} {band(s['ks_ifc_alpha'])}" if "ks_ifc_alpha" in s else "n/a",
                     f"{fmt(s['ks_uniform_delta'][0])}", f"{fmt(s['ks_uniform_alpha'][0])}"])
    L += ["## Agreement with the IFC model and the uniform-β baselines (pooled over seeds)", "",
          "KS = Kolmogorov–Smirnov distance of the case's CDF to IFC 'both' and to the uniform-β baselines "
          "P(δ) = δ/90, P(α) = (α/90)² (the paper reports agreement in figures only, without a number).", "",
          md_table(["case", "engine", "snapshots", "particles", "contacts", "δ50 [deg]",
                    "KS P(δ) vs IFC", "KS P(α) vs IFC", "KS P(δ) vs uniform", "KS P(α) vs uniform"], prow), ""]

    table = compare_dir / "table.csv"
    if table.exists():
        t = pd.read_csv(table)
        L += ["## Fig. 4 comparison table (postproc compare)", "",
              md_table(list(t.columns), [[fmt(v) if isinstance(v, float) else str(v) for v in r]
                                         for r in t.itertuples(index=False)]), ""]

    # --- runs and their cost
    rrows = []
    for engine, case, seed, d in runs:
        meta_path = results / "sim" / engine / case / f"seed{seed}" / "meta.json"
        meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
        rrows.append([case, engine, seed, meta.get("ntasks", "?"), fmt(meta.get("seconds"))])
    L += ["## Runs", "", md_table(["case", "engine", "seed", "MPI ranks", "engine seconds"], rrows), ""]
    text = "\n".join(L) + "\n"
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, out)
    return text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, required=True, help="results folder of one preset")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--settings", type=Path, default=None, help="JSON of the preset's settings")
    ap.add_argument("--preset", default="?")
    args = ap.parse_args(argv)
    settings = json.loads(args.settings.read_text()) if args.settings else {}
    build_report(args.results, args.out, settings, args.preset)
    print(f"report.py: wrote {args.out}")
    return 0


if "snakemake" in globals():  # run by the workflow's `script:` directive
    _sm = globals()["snakemake"]
    with open(_sm.log[0], "w") as _log:
        sys.stdout = sys.stderr = _log
        build_report(Path(_sm.params.results), Path(_sm.output.report), dict(_sm.params.settings),
                     _sm.params.preset, Path(_sm.scriptdir).parents[1])
elif __name__ == "__main__":
    sys.exit(main())
