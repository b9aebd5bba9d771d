"""Does the `quick` preset stay inside the noise band of the paper-scale run, scene by scene?

    .venv/bin/python benchmarks/preset_check.py [--paper results] [--quick results/quick]
        [--cases hopper60,shaken,shear] [--engines lammps] [--out results/speed_accuracy/presets]

Reads what the workflow itself produced for the two presets (run `make reproduce PRESET=quick` and the
paper-scale cases first, e.g. `.venv/bin/snakemake --cores 2 results/analysis/lammps/hopper60/seed1/summary.json`):
``<preset dir>/analysis/<engine>/<case>/seed<k>/{particles,contacts}.parquet`` and the CPU time of each
simulation from ``<preset dir>/benchmarks/simulate/<engine>/<case>/seed<k>.tsv``.

Per case and quantity (A, delta, alpha; stressed particles and contacts between them, as in
benchmarks/speed_accuracy.py): KS(quick, paper), the two-sample block-bootstrap floor
sqrt(q95_quick^2 + q95_paper^2) (q95 = 95th percentile of the KS of a snapshot-resampled replicate to its
own run), whether KS <= floor, the medians, the contacts per grain and the fraction of rattlers (a dilute
scene is not the paper's), and the CPU cost of both runs.  Writes ``<out>.csv`` and ``<out>.png``
(one panel per quantity: KS against the cost ratio, floor as an error bar).  A missing analysis is an
error naming the file; nothing is written then.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
import speed_accuracy as sa  # noqa: E402  (Samples, load_samples, ks: one implementation of the statistics)

QUANTITIES = sa.QUANTITIES


def _cpu_seconds(preset_dir: Path, engine: str, case: str, seed: int) -> float:
    f = preset_dir / "benchmarks" / "simulate" / engine / case / f"seed{seed}.tsv"
    if not f.exists():
        return float("nan")
    return float(pd.read_csv(f, sep="\t")["cpu_time"].iloc[0])


def _samples(preset_dir: Path, engine: str, case: str, seed: int) -> tuple[sa.Samples, dict]:
    adir = preset_dir / "analysis" / engine / case / f"seed{seed}"
    for name in ("particles.parquet", "contacts.parquet", "summary.json"):
        if not (adir / name).exists():
            raise SystemExit(f"preset_check: {adir / name} is missing: run the workflow for this preset and case "
                             f"first (e.g. .venv/bin/snakemake --cores 2 {adir / 'summary.json'} with that preset)")
    meta_f = preset_dir / "sim" / engine / case / f"seed{seed}" / "meta.json"
    excl = None
    if meta_f.exists():
        wy = json.loads(meta_f.read_text()).get("deck_meta", {}).get("wall_inner_y")
        if engine == "liggghts" and wy is not None and case == "shear":
            excl = float(wy)                  # rough-wall grains of the LIGGGHTS shear are not sampled
    summ = json.loads((adir / "summary.json").read_text())
    return sa.load_samples(adir, excl), summ


def compare(paper: Path, quick: Path, engine: str, case: str, seed: int = 1, n_boot: int = 200) -> dict:
    sp, summ_p = _samples(paper, engine, case, seed)
    sq, summ_q = _samples(quick, engine, case, seed)
    cost_p, cost_q = _cpu_seconds(paper, engine, case, seed), _cpu_seconds(quick, engine, case, seed)
    row = {"engine": engine, "case": case, "seed": seed, "cpu_s_paper": cost_p, "cpu_s_quick": cost_q,
           "cost_ratio": cost_p / cost_q if cost_q > 0 else float("nan"),
           "snapshots_paper": len(sp.snapshots), "snapshots_quick": len(sq.snapshots)}
    for tag, s in (("paper", summ_p), ("quick", summ_q)):
        c = s["counts"]
        row[f"contacts_per_grain_{tag}"] = c["contacts"] / max(c["particles"], 1)
        row[f"rattler_fraction_{tag}"] = c["rattlers"] / max(c["particles"], 1)
    inside = True
    for q in QUANTITIES:
        qp, qq = sp.boot_q95(q, n_boot, seed=0), sq.boot_q95(q, n_boot, seed=1)
        k = sa.ks(sq, sp, q)
        floor = math.sqrt(qp**2 + qq**2)
        row.update({f"ks_{q}": k, f"floor_{q}": floor, f"inside_{q}": bool(k <= floor),
                    f"n_{q}_paper": sp.n(q), f"n_{q}_quick": sq.n(q),
                    f"{q}50_paper": sp.quantile(q, 0.5), f"{q}50_quick": sq.quantile(q, 0.5)})
        inside = inside and k <= floor
    row["inside_band"] = bool(inside)
    return row


def plot(df: pd.DataFrame, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ifc.figures import save_figure
    fig, axes = plt.subplots(1, len(QUANTITIES), figsize=(13, 4.2))
    for ax, q in zip(axes, QUANTITIES):
        for _, r in df.iterrows():
            ax.plot([r["cost_ratio"]], [r[f"ks_{q}"]], "o", c="C0")
            ax.plot([r["cost_ratio"]] * 2, [0, r[f"floor_{q}"]], "-", lw=6, alpha=0.25, c="grey")
            ax.annotate(f"{r['engine']} {r['case']}", (r["cost_ratio"], r[f"ks_{q}"]), fontsize=7,
                        xytext=(4, 3), textcoords="offset points")
        ax.plot([], [], "-", lw=6, alpha=0.25, c="grey", label="bootstrap floor (95 %, two-sample)")
        ax.plot([], [], "o", c="C0", label="KS(quick, paper scale)")
        ax.set_xscale("log")
        ax.set_xlabel("CPU cost of the paper-scale run / quick run (measured)")
        ax.set_ylabel(f"KS distance of P({q})")
        ax.set_title(f"P({q})")
        ax.set_ylim(bottom=0)
    axes[0].legend(fontsize=7)
    fig.suptitle("quick preset against the paper-scale run of the same case (the workflow's own outputs)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--paper", type=Path, default=ROOT / "results", help="results dir of the paper preset")
    ap.add_argument("--quick", type=Path, default=ROOT / "results" / "quick", help="results dir of the quick preset")
    ap.add_argument("--cases", default="hopper60", help="comma-separated cases (config.yaml cases)")
    ap.add_argument("--engines", default="lammps", help="comma-separated engines")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--n-boot", type=int, default=200)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "speed_accuracy" / "presets",
                    help="output stem: <out>.csv and <out>.png")
    a = ap.parse_args(argv)
    pairs = [(e.strip(), c.strip()) for e in a.engines.split(",") for c in a.cases.split(",") if e.strip() and c.strip()]
    rows = [compare(a.paper, a.quick, e, c, a.seed, a.n_boot) for e, c in pairs]   # all inputs checked first
    df = pd.DataFrame(rows)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    sa.write_csv(df, a.out.with_suffix(".csv"))
    plot(df, a.out.with_suffix(".png"))
    cols = ["engine", "case", "cpu_s_paper", "cpu_s_quick", "contacts_per_grain_paper", "contacts_per_grain_quick"] + \
           [f"{p}_{q}" for q in QUANTITIES for p in ("ks", "floor")] + ["inside_band"]
    with pd.option_context("display.width", 220, "display.max_columns", 30, "display.precision", 3):
        print(df[cols].to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
