"""Build ``<results>/report.md``: the verdict on each of the paper's statements, every figure,
and each number the paper states next to the reproduced one.

Run by the workflow's ``report`` rule (``script:`` directive, inputs/params from Snakemake) or by hand::

    python rules/scripts/report.py --results results/tiny --out results/tiny/report.md [--settings s.json]

Reads only the stages' documented outputs, never the parquet tables: ``ifc/{distributions.csv,
summary.json,fig2.png,fig3.png}``, ``analysis/<engine>/<case>/seed<k>/summary.json`` (the main
convention), ``fidelity/{statements.md}`` and ``fidelity/analysis/<convention>/...`` (the other
conventions), ``compare/{fig4.png,table.csv}`` and ``sim/<engine>/<case>/seed<k>/meta.json``.
Every interval is the analysis' own 95 % block bootstrap over snapshots (``analysis.n_boot``
replicas, :mod:`postproc.stats`); IFC numbers are exact on their grid.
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

from postproc import cdfs, stats, steady


# ---------------------------------------------------------------- formatting
def fmt(v, digits=3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return f"{v:.{digits}g}"


def with_ci(v, ci, unit="") -> str:
    if v is None:
        return "n/a"
    if ci and ci[0] is not None and ci[1] is not None:
        return f"{fmt(v)}{unit} [{fmt(ci[0])}, {fmt(ci[1])}]"
    return f"{fmt(v)}{unit}"


def md_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def git_commit(root: Path) -> str:
    try:
        return (
            subprocess.run(
                ["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=10
            ).stdout.strip()
            or "unknown"
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"


# ---------------------------------------------------------------- inputs
def discover(folder: Path) -> list[tuple[str, str, str, dict]]:
    """(engine, case, seed, summary) of every analysis below ``folder`` (<engine>/<case>/seed<k>)."""
    out = []
    for path in sorted(folder.glob("*/*/seed*/summary.json")):
        d = path.parent
        out.append((d.parents[1].name, d.parent.name, d.name.removeprefix("seed"), json.loads(path.read_text())))
    return out


def ifc_rows(dist: pd.DataFrame, summary: dict, step) -> list[list[str]]:
    """The IFC model's numbers against the paper's Results paragraph (exact on the grid)."""
    rows = []
    sets = {c: summary.get(c) or {} for c in ("none", "angles", "forces", "both")}
    g = f"grid {fmt(step)}°"
    rows.append(
        [
            "IFC 'angles': range of A",
            "±2",
            f"[{fmt(sets['angles'].get('A_min'))}, {fmt(sets['angles'].get('A_max'))}]",
            g,
        ]
    )
    rows.append(
        [
            "IFC 'none': range of A",
            "→ ±3",
            f"[{fmt(sets['none'].get('A_min'))}, {fmt(sets['none'].get('A_max'))}]",
            g + "; the limit needs vanishing separations",
        ]
    )
    rows.append(["IFC 'both': peak of p(α)", "≈ 5°", f"{fmt(sets['both'].get('alpha_peak_deg'))}°", g])
    both_a = dist[(dist.constraint == "both") & (dist.quantity == "alpha")]
    plateau = both_a[both_a.bin_lo >= 30.0].pdf.to_numpy()
    if len(plateau):
        rows.append(
            [
                "IFC 'both': p(α) plateau for α ≳ 30°",
                "flat",
                f"max abs(p/⟨p⟩ − 1) = {fmt(float(np.max(np.abs(plateau / plateau.mean() - 1))))}",
                g,
            ]
        )
    x = cdfs.FINE_EDGES["delta"]
    none_d, both_d, angles_d = (cdfs.ifc_cdf(dist, "delta", c) for c in ("none", "both", "angles"))
    if none_d is not None:
        rows.append(
            [
                "IFC 'none': p(δ) roughly equiprobable",
                "≈ uniform",
                f"KS to δ/90 = {fmt(stats.ks_distance(none_d(x), cdfs.uniform_beta_cdf('delta', x)))}",
                g,
            ]
        )
    if both_d is not None and angles_d is not None:
        rows.append(
            [
                "IFC: p(δ) 'both' ≈ 'angles'",
                "closely matches",
                f"KS = {fmt(stats.ks_distance(both_d(x), angles_d(x)))}",
                g,
            ]
        )
    return rows


def case_rows(analyses) -> list[list[str]]:
    """One row per analysis: the numbers the paper's Simulation paragraph speaks of."""
    rows = []
    for engine, case, seed, s in analyses:
        q, f = s["quantities"], s.get("forces") or {}
        a, d, A = q["alpha"], q["delta"], q["A"]
        rows.append(
            [
                case,
                engine,
                seed,
                with_ci(a.get("alpha50_deg"), a.get("alpha50_ci95_deg"), "°"),
                with_ci(a.get("alpha_peak_deg"), a.get("alpha_peak_ci95_deg"), "°")
                + f" (atan μ {fmt(a.get('atan_mu_deg'))}°)",
                with_ci(d.get("delta50_deg"), d.get("delta50_ci95_deg"), "°"),
                with_ci(A.get("P_A_below_m1.01"), A.get("P_A_below_m1.01_ci95")),
                with_ci(A.get("jump_at_m1"), A.get("jump_at_m1_ci95")),
                with_ci(f.get("fn_median"), f.get("fn_median_ci95")),
                with_ci(f.get("sliding_fraction"), f.get("sliding_fraction_ci95")),
                f"{fmt(d.get('ks_ifc_both'))} / {fmt(a.get('ks_ifc_both'))}",
                f"{fmt(d.get('ks_uniform_beta'))} / {fmt(a.get('ks_uniform_beta'))}",
            ]
        )
    return rows


CASE_HEADER = [
    "case",
    "engine",
    "seed",
    "α50",
    "peak of p(α), 1° bins",
    "δ50",
    "P(A < −1.01)",
    "jump P(−1.01 < A ≤ −0.99)",
    "median f_n / mg",
    "sliding share",
    "KS δ / α to IFC 'both'",
    "KS δ / α to uniform β",
]


def convention_text(s: dict) -> str:
    c = s.get("conventions") or {}
    return (
        f"tensor {c.get('tensor')}, σ1 {c.get('sigma1')}, lever {c.get('lever')}, stressed = "
        f"≥ {c.get('min_contacts')} loaded contacts, sample {c.get('sample', 'stressed')}"
    )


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


def steady_rows(results: Path, main) -> list[list[str]]:
    """One row per run: how its transient ended (the deck's steady-state test, inputs/common/steady.in) and
    where the same test first passes over the whole run (postproc.steady.series_onset)."""
    rows = []
    for engine, case, seed, _ in main:
        sim = results / "sim" / engine / case / f"seed{seed}"
        try:
            rec = steady.series_onset(sim)
        except (OSError, ValueError, KeyError) as exc:
            rows.append([case, engine, seed, "—", "—", f"not read: {exc}", "—"])
            continue
        if rec is None:
            rows.append([case, engine, seed, "—", "—", "no deck record (fixed transient)", "—"])
            continue
        deck = rec["deck"]
        ended = f"{'level' if int(deck['reached']) else 'cap'} at {int(deck['transient_steps'])}"
        if rec.get("missing"):
            rows.append([case, engine, seed, str(rec["block_steps"]), ended, rec["missing"], "—"])
            continue
        onset = rec["onset_step"]
        level = "never" if onset is None else str(onset - rec["start_step"])
        rows.append(
            [case, engine, seed, str(rec["block_steps"]), ended, level, f"{100 * rec['sample_before_onset']:.0f} %"]
        )
    return rows


def steady_section(results: Path, main) -> list[str]:
    return [
        "## Steady state",
        "",
        "Each transient runs in blocks and ends when every watched quantity (hoppers: grains in the funnel and "
        "discharged per block; shear: 2D pressure and contact number) changes by less than its tolerance across "
        "the last four blocks (least-squares drift), or at the cap `steps_transient` (inputs/common/steady.in). "
        "The same test over the whole run says when the run became level, and how much of the sample lies "
        "before that. Steps count from the transient's start.",
        "",
        md_table(
            ["case", "engine", "seed", "block steps", "transient ended", "level after", "sample before level"],
            steady_rows(results, main),
        ),
        "",
    ]


def build_report(
    results: Path,
    out: Path,
    settings: dict | None = None,
    preset: str = "?",
    root: Path | None = None,
    beside: str | None = None,
) -> str:
    """Write ``out`` (atomically) and return its text.  ``beside``: a convention of the fidelity
    study whose per-case table is shown next to the main analysis'."""
    settings = settings or {}
    ifc_dir, compare_dir = results / "ifc", results / "compare"
    dist = pd.read_csv(ifc_dir / "distributions.csv") if (ifc_dir / "distributions.csv").exists() else None
    ifc_summary = json.loads((ifc_dir / "summary.json").read_text()) if (ifc_dir / "summary.json").exists() else {}
    main = discover(results / "analysis")
    if not main:
        raise SystemExit(f"report.py: no analyses found under {results}/analysis")
    rel = lambda p: os.path.relpath(p, out.parent)  # noqa: E731
    step = ifc_summary.get("step", settings.get("ifc_step"))
    n_boot = settings.get("n_boot", "?")
    L = [
        "# Reproduction report: Gupta, Ness & Haeri, *Alignment and anisotropy of stresses in disordered granular media*",
        "",
        f"Preset **{preset}** · generated {_dt.datetime.now(_dt.UTC):%Y-%m-%d %H:%M UTC} · "
        f"commit {git_commit(root or Path(__file__).resolve().parents[2])} · "
        f"{len(main)} simulations ({', '.join(sorted({e for e, *_ in main}))})",
        "",
        f"Intervals are 95 % block-bootstrap intervals over snapshots ({n_boot} replicas); IFC numbers are "
        f"exact on their grid (step {fmt(step)}°). With few snapshots (small presets) the intervals are wide: "
        "they are the sampling noise of the run.",
        "",
    ]
    fidelity = results / "fidelity" / "statements.md"
    if fidelity.exists():
        L += [fidelity.read_text().rstrip(), ""]
    L += ["## Figures", ""]
    for title, path in [
        ("Fig. 2 — IFC: β and A over the θ2–θ3 space", ifc_dir / "fig2.png"),
        ("Fig. 3 — IFC: p(β), p(A), p(δ), p(α) for the four constraint sets", ifc_dir / "fig3.png"),
        ("Fig. 4 — simulations against the IFC model: P(A), p(δ), p(α), P(δ), P(α)", compare_dir / "fig4.png"),
    ]:
        L += [f"### {title}", "", f"![{title}]({rel(path)})" if path.exists() else "(missing)", ""]
    L += scene_pictures(results, rel)
    if dist is not None:
        L += [
            "## The IFC model against the paper's Results",
            "",
            md_table(["quantity", "paper", "reproduced", "resolution"], ifc_rows(dist, ifc_summary, step)),
            "",
        ]
    L += [
        "## The simulations, per case",
        "",
        f"Main convention: {convention_text(main[0][3])}. The paper: α50 33–46°, peak of p(α) ≈ atan μ, "
        "P(A < −1) low except in simple shear and ≈ 0 for the shaken hopper, a jump of P(A) at −1, "
        "contact forces an order of magnitude above mg.",
        "",
        md_table(CASE_HEADER, case_rows(main)),
        "",
    ]
    if beside:
        other = discover(results / "fidelity" / "analysis" / beside)
        if other:
            L += [
                f"Beside it, convention `{beside}`: {convention_text(other[0][3])}.",
                "",
                md_table(CASE_HEADER, case_rows(other)),
                "",
            ]
    settings_rows = []
    for what, paper, key in [
        ("k_n [mg/d_p]", "1e6", "kn_hat"),
        ("γ_n [m√(g/d_p)]", "317", "gn_hat"),
        ("μ", "0.5", "mu"),
        ("timestep / t_c", "0.01", "dt_frac"),
        ("particles", "~5×10³", "n_particles"),
        ("hopper ψ [deg]", "30, 45, 60", "psi"),
        ("hopper edge length [d_p]", "90", "wall_length"),
        ("opening [d_p]", "30", "opening"),
        ("SHM amplitude [d_p]", "8", "amplitude"),
        ("SHM period [t_c]", "640", "period_tc"),
        ("shear rate γ̇/(k_n/ρd_p³)^½", "8.23e-6", "gdot_hat"),
        ("area fraction φ", "0.82", "phi"),
        ("α_max [deg]", "90", "alpha_max"),
    ]:
        if key in settings:
            settings_rows.append([what, paper, str(settings[key])])
    if settings_rows:
        L += [
            "## Settings: the paper's and this preset's",
            "",
            md_table(["setting", "paper", "this preset"], settings_rows),
            "",
        ]
    table = compare_dir / "table.csv"
    if table.exists():
        t = pd.read_csv(table)
        L += [
            "## Fig. 4 comparison table (postproc compare)",
            "",
            md_table(
                list(t.columns),
                [[fmt(v) if isinstance(v, float) else str(v) for v in r] for r in t.itertuples(index=False)],
            ),
            "",
        ]
    rrows = []
    for engine, case, seed, s in main:
        meta_path = results / "sim" / engine / case / f"seed{seed}" / "meta.json"
        meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
        rrows.append(
            [
                case,
                engine,
                seed,
                meta.get("ntasks", "?"),
                fmt(meta.get("seconds")),
                s["counts"]["snapshots"],
                s["counts"]["contacts"],
            ]
        )
    L += [
        "## Runs",
        "",
        md_table(["case", "engine", "seed", "MPI ranks", "engine seconds", "snapshots", "contacts"], rrows),
        "",
    ]
    L += steady_section(results, main)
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
    ap.add_argument("--beside", default=None, help="a fidelity convention shown next to the main one")
    args = ap.parse_args(argv)
    settings = json.loads(args.settings.read_text()) if args.settings else {}
    build_report(args.results, args.out, settings, args.preset, beside=args.beside)
    print(f"report.py: wrote {args.out}")
    return 0


if "snakemake" in globals():  # run by the workflow's `script:` directive
    _sm = globals()["snakemake"]
    with open(_sm.log[0], "w") as _log:
        sys.stdout = sys.stderr = _log
        build_report(
            Path(_sm.params.results),
            Path(_sm.output.report),
            dict(_sm.params.settings),
            _sm.params.preset,
            Path(_sm.scriptdir).parents[1],
            _sm.params.beside,
        )
elif __name__ == "__main__":
    sys.exit(main())
