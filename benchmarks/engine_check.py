"""Do two runs of one scene agree (e.g. the LAMMPS and the LIGGGHTS shear)?  KS distances of P(A),
P(delta), P(alpha) against the two-sample block-bootstrap floor, with the state of each run.

    .venv/bin/python benchmarks/engine_check.py --run LABEL SIM_DIR ANALYSIS_DIR [--run ...]
        [--n-boot 200] [--out results/speed_accuracy/engines.csv]

Each ``--run`` names a simulation directory (its meta.json gives the analysis window, e.g. the
LIGGGHTS shear's rough-wall grains are left out; its stress.txt the pressure) and the postproc
analysis of it (particles.parquet, contacts.parquet, summary.json).  Every pair of runs is compared
with :mod:`postproc.samples` (stressed particles and the contacts between them; floor =
sqrt(q95_a^2 + q95_b^2), q95 = 95th percentile of the KS of a snapshot-resampled replicate to its own
run).  Per run it prints the medians, alpha at P = 0.5, P(A < -1.01), contacts per grain, the rattler
fraction and the mean 2D pressure of the sampled window (:func:`postproc.scene.shear_state`).  A
missing file is an error naming it.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

import pandas as pd

from postproc import samples, scene
from postproc.samples import QUANTITIES


def _need(path: Path) -> Path:
    if not path.exists():
        raise SystemExit(f"engine_check: {path} is missing")
    return path


def run_state(label: str, sim: Path, adir: Path, n_boot: int) -> dict:
    meta = json.loads(_need(sim / "meta.json").read_text())
    deck = meta.get("deck_meta") or {}
    window = scene.analysis_window(deck)
    smp = samples.load_samples(adir, window)
    summ = json.loads(_need(adir / "summary.json").read_text())
    P = pd.read_parquet(_need(adir / "particles.parquet"), columns=["y", "A", "rattler"])
    if window is not None:
        P = P[(P["y"] >= window[0]) & (P["y"] <= window[1])]
    stressed = P[~P["rattler"].astype(bool)]
    c = summ["counts"]
    rec = {
        "label": label,
        "sim": str(sim),
        "analysis": str(adir),
        "snapshots": len(smp.snapshots),
        "contacts_per_grain": c["contacts"] / max(c["particles"], 1),
        "rattler_fraction": float(P["rattler"].astype(bool).mean()) if len(P) else float("nan"),
        "P_A_below_m1.01": float((stressed["A"] < -1.01).mean()) if len(stressed) else float("nan"),
        "pressure_2d": scene.shear_state(sim)["pressure_2d"],
        "samples": smp,
    }
    for q in QUANTITIES:
        rec[f"{q}50"] = smp.quantile(q, 0.5)
        rec[f"q95_{q}"] = smp.boot_q95(q, n_boot, seed=0)
    return rec


def compare(a: dict, b: dict) -> dict:
    row = {"a": a["label"], "b": b["label"]}
    for q in QUANTITIES:
        c = samples.compare(a["samples"], b["samples"], q, a[f"q95_{q}"], b[f"q95_{q}"])
        row.update({f"ks_{q}": c["ks"], f"floor_{q}": c["floor"], f"inside_{q}": c["inside"]})
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", nargs=3, action="append", metavar=("LABEL", "SIM_DIR", "ANALYSIS_DIR"), required=True)
    ap.add_argument("--n-boot", type=int, default=200)
    ap.add_argument("--out", type=Path, default=None, help="CSV of the pairwise comparisons")
    a = ap.parse_args(argv)
    if len(a.run) < 2:
        ap.error("give at least two --run")
    runs = [run_state(lab, Path(s), Path(d), a.n_boot) for lab, s, d in a.run]
    print(
        f"{'run':24s} {'snaps':>5s} {'P_2d':>8s} {'Z/2':>6s} {'ratt':>6s} {'A<-1.01':>8s} "
        f"{'A50':>7s} {'delta50':>8s} {'alpha50':>8s}"
    )
    for r in runs:
        print(
            f"{r['label']:24s} {r['snapshots']:5d} {r['pressure_2d']:8.1f} {r['contacts_per_grain']:6.2f} "
            f"{r['rattler_fraction']:6.2f} {r['P_A_below_m1.01']:8.3f} {r['A50']:7.3f} {r['delta50']:8.2f} "
            f"{r['alpha50']:8.2f}"
        )
    rows = [compare(x, y) for x, y in itertools.combinations(runs, 2)]
    print(f"\n{'pair':44s} " + " ".join(f"{'KS ' + q:>9s} {'floor':>6s}" for q in QUANTITIES))
    for r in rows:
        print(
            f"{r['a'] + ' vs ' + r['b']:44s} "
            + " ".join(f"{r['ks_' + q]:9.3f} {r['floor_' + q]:6.3f}" for q in QUANTITIES)
        )
    if a.out:
        a.out.parent.mkdir(parents=True, exist_ok=True)
        state = pd.DataFrame([{k: v for k, v in r.items() if k != "samples"} for r in runs])
        tmp = a.out.with_suffix(".tmp")
        pd.DataFrame(rows).merge(state.add_prefix("a_"), left_on="a", right_on="a_label").to_csv(tmp, index=False)
        tmp.replace(a.out)
        print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
