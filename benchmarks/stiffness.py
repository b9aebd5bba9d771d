"""The stiffness lever: how soft can k_n be before the statistics of Fig. 4 move?

    nice -n 10 .venv/bin/python benchmarks/stiffness.py [--only lammps:hopper60] [--simulate]
        [--csv benchmarks/results/stiffness.csv] [--chart results/speed_accuracy/stiffness.png]

The runs are config.yaml's ``speed_accuracy.stiffness`` (rules/schemas/config.schema.yaml
``$defs/speed_accuracy``): per (case, engine) of the preset ``preset`` (default quick) one run at
each ``kn_hat``, the others made from the preset's run by :class:`inputs.physics.StiffnessLever`
(same restitution e, same physical times, shear rate and shaking period; the decks scale the
preparation and the overlap guard themselves, inputs/common/physics.in).  The reference of each
(case, engine) is its run at ``reference_kn_hat`` AT THE SAME (preset) SCALE, not the paper-scale run.

Per run: CPU s of the simulation (one rank; children's rusage), the stiffness number kappa
(shear: k_n / (P d_p), P the 2D pressure (P_xx + P_yy)/2 of stress.txt over the sampled window;
hoppers: k_n / median |f_n|, i.e. the median contact force over k_n taken as the mean overlap / d_p),
mean and max overlap |f_n| / k_n over the analysed contacts, and the KS distance of P(A), P(delta),
P(alpha) to the reference against the two-sample block-bootstrap floor (postproc.samples: the same
functions as benchmarks/preset_check.py).  Every simulation runs through inputs/run.py from a frozen
copy of inputs/ (benchmarks/run_cache.freeze_inputs); every analysis through rules/scripts/analyse_sim.py
with the workflow's main convention (rules/scripts/workflow_lib.analyse_options).

Writes ``--csv`` (one row per case x engine x k_n, runs not yet made are left out), the JSON beside it
(command, date, machine, rule, per-run deck variables) and the chart ``--chart`` (KS / floor against
CPU s and against kappa; generated, not committed).  ``--simulate`` makes the missing runs of the
selection (``--only``), one at a time; without it only what exists is read.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shlex
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import yaml
from machine import cpu_model
from run_cache import children_cpu, freeze_inputs, write_json

import rules.scripts.workflow_lib as wl
from inputs.physics import ContactPhysics, StiffnessLever
from inputs.run import DeckError, run_deck
from postproc import atomic, samples, scene
from postproc.samples import QUANTITIES
from rules.scripts.configcheck import resolve, speed_accuracy_config

ROOT = Path(__file__).resolve().parent.parent
SEED = 1
RULE = (
    "inside for a quantity when KS(run, reference) <= floor = sqrt(q95_run^2 + q95_ref^2), q95 = 95th percentile "
    "of the KS of a snapshot-block bootstrap replicate to its own run ({n_boot} replicates, seeds 0 reference / 1 run); "
    "the reference is the run of the same case and engine at reference_kn_hat at the SAME preset scale; A over "
    "non-rattler particles, delta and alpha over the analysed contacts (postproc.samples.load_samples), main convention "
    "{convention}"
)


def kn_tag(kn: float) -> str:
    return f"kn{kn:.0e}".replace("+0", "").replace("+", "")


def stiffness_runs(config: dict, preset: str | None = None) -> tuple[dict, dict, list[dict]]:
    """(section, resolved preset C, runs): one run per (case, engine, kn_hat) of
    ``speed_accuracy.stiffness``, each {engine, case, scene, kn_hat, vars} with the deck variables
    of the preset's run made over by :class:`StiffnessLever`."""
    section = speed_accuracy_config(config)["stiffness"]
    C = resolve(config, preset=preset or section["preset"], inputs_dir=ROOT / "inputs")
    runs = []
    for entry in section["runs"]:
        engine, case = entry["engine"], entry["case"]
        base = wl.deck_vars(C, engine, case, SEED)
        kn_base = float(base["kn_hat"])
        for kn in entry.get("kn_hat") or section["kn_hat"]:
            lever = StiffnessLever(kn_hat=float(kn), kn_base=kn_base)
            v = lever.scene_vars(base)
            v.update({k: lever.physics(base)[k] for k in wl.PHYSICS_DECK_KEYS})
            runs.append(
                {
                    "engine": engine,
                    "case": case,
                    "scene": wl.scene_of(C, case),
                    "kn_hat": float(kn),
                    "factor": lever.factor,
                    "vars": v,
                }
            )
    return section, C, runs


def _dirs(work: Path, run: dict) -> tuple[Path, Path]:
    tail = Path(run["engine"]) / run["case"] / kn_tag(run["kn_hat"])
    return work / "sim" / tail, work / "analysis" / tail


def simulate(work: Path, run: dict, inputs_dir: Path) -> dict:
    """One deck run (skipped when its record exists with the same variables); the record with CPU s."""
    sim, _ = _dirs(work, run)
    rec_f = sim.with_name(sim.name + ".record.json")
    variables = {k: wl.format_value(x) for k, x in run["vars"].items()}
    if rec_f.exists():
        rec = json.loads(rec_f.read_text())
        if rec.get("variables") == variables and (sim / "meta.json").exists():
            return rec
    print(f"[stiffness] simulate {run['engine']} {run['case']} k_n {run['kn_hat']:g}", flush=True)
    c0, t0 = children_cpu(), time.time()
    try:
        run_deck(run["engine"], run["scene"], sim, variables, ntasks=1, quiet=True, inputs_dir=inputs_dir)
        status, failure = "ok", None
    except DeckError as exc:
        status, failure = "failed", str(exc)[:600]
    rec = {
        "engine": run["engine"],
        "case": run["case"],
        "kn_hat": run["kn_hat"],
        "status": status,
        "failure": failure,
        "cpu_s": children_cpu() - c0,
        "wall_s": time.time() - t0,
        "load_average_after": [round(x, 2) for x in os.getloadavg()],
        "variables": variables,
        "inputs": str(inputs_dir),
    }
    write_json(rec_f, rec)
    print(f"[stiffness]   -> {status}, cpu {rec['cpu_s']:.1f} s" + (f": {failure}" if failure else ""), flush=True)
    return rec


def analyse(C: dict, work: Path, run: dict) -> Path:
    """The main-convention analysis of one run (cached): rules/scripts/analyse_sim.py, as rule analyse."""
    sim, adir = _dirs(work, run)
    if (adir / "summary.json").exists() and (adir / "contacts.parquet").exists():
        return adir
    wc = SimpleNamespace(engine=run["engine"], case=f"{run['case']}_{kn_tag(run['kn_hat'])}", seed=SEED)
    tmp = adir.with_name(adir.name + f".tmp-{os.getpid()}")
    cmd = [
        sys.executable,
        str(ROOT / "rules" / "scripts" / "analyse_sim.py"),
        str(sim),
        *wl.analyse_options(C, wc),
        "--out",
        str(tmp),
    ]
    print(f"[stiffness] analyse {run['engine']} {run['case']} k_n {run['kn_hat']:g}", flush=True)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
    if adir.exists():
        import shutil

        shutil.rmtree(adir)
    os.replace(tmp, adir)
    return adir


def sampled_pressure(sim: Path, run: dict) -> float:
    """Mean 2D pressure (P_xx + P_yy)/2 [m g / d_p] of a shear run's stress.txt over the sampled
    window: LAMMPS rows after step steps_transient (kinetic part included), LIGGGHTS rows after the
    strain of the transient (gdot steps_transient dt)."""
    f = sim / "stress.txt"
    arr = np.loadtxt(f, comments="#", ndmin=2)
    v = run["vars"]
    if run["engine"] == "lammps":  # step strain phi Pc_xx Pc_yy Pc_xy P_xx P_yy ...
        sel = arr[arr[:, 0] > int(v["steps_transient"])]
        return float(np.mean(0.5 * (sel[:, 6] + sel[:, 7])))
    cp = ContactPhysics(kn_hat=v["kn_hat"], gn_hat=v["gn_hat"], mu=v["mu"], dt_frac=v["dt_frac"])
    strain_tr = cp.shear_rate(float(v["gdot_hat"])) * int(v["steps_transient"]) * cp.dt
    sel = arr[arr[:, 2] > strain_tr * 0.999]  # step time strain pxx pyy pxy ...
    return float(np.mean(0.5 * (sel[:, 3] + sel[:, 4])))


def run_facts(C: dict, work: Path, run: dict) -> dict:
    """kappa, overlaps and the samples of one analysed run."""
    sim, adir = _dirs(work, run)
    meta = scene.read_run_meta(sim)
    window = scene.analysis_window(meta.get("deck_meta") or {})
    smp = samples.load_samples(adir, window)
    fn = pd.read_parquet(adir / "contacts.parquet", columns=["fn"])["fn"].to_numpy()
    overlap = np.abs(fn) / run["kn_hat"]
    if run["scene"] == "shear":
        pressure = sampled_pressure(sim, run)
        kappa, kappa_from = run["kn_hat"] / pressure, "k_n / (P d_p), P = 2D pressure of the sampled window"
    else:
        pressure = float("nan")
        kappa, kappa_from = 1.0 / float(np.median(overlap)), "k_n / median |f_n| (median overlap / d_p as 1/kappa)"
    return {
        "samples": smp,
        "pressure": pressure,
        "kappa": kappa,
        "kappa_from": kappa_from,
        "overlap_mean": float(np.mean(overlap)),
        "overlap_median": float(np.median(overlap)),
        "overlap_max": float(np.max(overlap)),
        "snapshots": len(smp.snapshots),
        "contacts": int(len(fn)),
    }


def build_rows(C: dict, work: Path, runs: list[dict], section: dict) -> tuple[list[dict], list[dict]]:
    """CSV rows (and per-run JSON entries) of every run that exists, the reference of each
    (case, engine) first."""
    rows, entries = [], []
    ref_kn = float(section["reference_kn_hat"])
    n_boot = int(section["n_boot"])
    groups: dict = {}
    for r in runs:
        groups.setdefault((r["case"], r["engine"]), []).append(r)
    for (case, engine), group in groups.items():
        ref = next((r for r in group if math.isclose(r["kn_hat"], ref_kn)), None)
        if ref is None or not _analysed(work, ref):
            print(f"[stiffness] {engine} {case}: no analysed reference at k_n {ref_kn:g} yet, left out", flush=True)
            continue
        fr = run_facts(C, work, ref)
        q95_ref = {q: fr["samples"].boot_q95(q, n_boot, seed=0) for q in QUANTITIES}
        for r in sorted(group, key=lambda r: -r["kn_hat"]):
            if not _analysed(work, r):
                continue
            f = fr if r is ref else run_facts(C, work, r)
            rec = json.loads(_dirs(work, r)[0].with_name(_dirs(work, r)[0].name + ".record.json").read_text())
            row = {
                "scene": r["case"],
                "engine": engine,
                "kn_hat": r["kn_hat"],
                "reference": "yes" if r is ref else "no",
                "cpu_s": round(rec["cpu_s"], 1),
                "kappa": round(f["kappa"], 1),
                "pressure": round(f["pressure"], 1) if math.isfinite(f["pressure"]) else "",
                "overlap_mean": f"{f['overlap_mean']:.3e}",
                "overlap_max": f"{f['overlap_max']:.3e}",
                "snapshots": f["snapshots"],
                "contacts_per_snapshot": round(f["contacts"] / max(f["snapshots"], 1), 1),
                "delta50": round(f["samples"].quantile("delta", 0.5), 2),
                "alpha50": round(f["samples"].quantile("alpha", 0.5), 2),
            }
            inside = True
            for q in QUANTITIES:
                q95 = q95_ref[q] if r is ref else f["samples"].boot_q95(q, n_boot, seed=1)
                c = samples.compare(f["samples"], fr["samples"], q, q95, q95_ref[q])
                row[f"ks_{q}"] = round(c["ks"], 4)
                row[f"floor_{q}"] = round(c["floor"], 4)
                inside = inside and c["inside"]
            row["inside"] = "yes" if inside else "no"
            rows.append(row)
            entries.append(
                {
                    "scene": r["case"],
                    "engine": engine,
                    "kn_hat": r["kn_hat"],
                    "factor": r["factor"],
                    "kappa_from": f["kappa_from"],
                    "overlap_median": f["overlap_median"],
                    "medians": {q: f["samples"].quantile(q, 0.5) for q in QUANTITIES},
                    "contacts": f["contacts"],
                    "wall_s": rec["wall_s"],
                    "load_average_after": rec.get("load_average_after"),
                    "deck_vars": rec["variables"],
                }
            )
    return rows, entries


def _analysed(work: Path, run: dict) -> bool:
    return (_dirs(work, run)[1] / "summary.json").exists()


def machine() -> dict:
    model = cpu_model()
    return {
        "nproc": os.cpu_count(),
        "cpu_model": model,
        "load_average": [round(x, 2) for x in os.getloadavg()],
        "python": platform.python_version(),
    }


def plot(df: pd.DataFrame, path: Path) -> None:
    """KS / floor of each quantity against CPU s and against kappa: one colour per (scene, engine),
    one marker per quantity; below 1 = inside the floor."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.ticker import NullFormatter

    from ifc.figures import save_figure

    fig = Figure(figsize=(12, 4.6))
    axes = fig.subplots(1, 2)
    markers = {"A": "o", "delta": "s", "alpha": "^"}
    handles = []
    for k, ((case, engine), g) in enumerate(df.groupby(["scene", "engine"], sort=False)):
        g = g[g["reference"] == "no"].sort_values("kn_hat")
        if g.empty:
            continue
        colour = f"C{k % 10}"
        handles.append(Line2D([], [], color=colour, label=f"{engine} {case}"))
        for q in QUANTITIES:
            ratio = g[f"ks_{q}"] / g[f"floor_{q}"]
            for ax, x in zip(axes, (g["cpu_s"], g["kappa"])):
                ax.plot(x, ratio, marker=markers[q], color=colour, ls="-", lw=1, alpha=0.85)
    handles += [Line2D([], [], color="k", ls="none", marker=m, label=f"P({q})") for q, m in markers.items()]
    for ax, xl in zip(axes, ("CPU s of the run (one rank)", "stiffness number kappa")):
        ax.axhline(1.0, c="k", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(xl)
        ax.set_ylabel("KS to the k_n = 1e6 run / two-sample floor")
        ax.set_ylim(bottom=0)
    axes[1].legend(handles=handles, fontsize=7, ncol=2)
    fig.suptitle(
        "stiffness lever at the quick scale (reference: k_n = 1e6 at the same scale); below 1 = inside", fontsize=9
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path, dpi=120)


def _rel(p: Path) -> str:
    p = Path(p).resolve()
    return str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", type=Path, default=ROOT / "config.yaml")
    ap.add_argument("--only", default="", help="comma-separated engine:case pairs to simulate (default: all)")
    ap.add_argument("--simulate", action="store_true", help="make the missing runs of the selection")
    ap.add_argument("--work", type=Path, default=ROOT / "work" / "stiffness")
    ap.add_argument("--csv", type=Path, default=ROOT / "benchmarks" / "results" / "stiffness.csv")
    ap.add_argument("--chart", type=Path, default=ROOT / "results" / "speed_accuracy" / "stiffness.png")
    a = ap.parse_args(argv)
    config = yaml.safe_load(a.config.read_text())
    section, C, runs = stiffness_runs(config)
    only = {tuple(s.split(":", 1)) for s in a.only.split(",") if s.strip()}
    chosen = [r for r in runs if not only or (r["engine"], r["case"]) in only]
    if a.simulate:
        inputs_dir = freeze_inputs(a.work)
        for r in chosen:
            rec = simulate(a.work, r, inputs_dir)
            if rec["status"] == "ok":
                analyse(C, a.work, r)
    rows, entries = build_rows(C, a.work, runs, section)
    if not rows:
        print("[stiffness] nothing analysed yet", flush=True)
        return 1
    df = pd.DataFrame(rows)
    a.csv.parent.mkdir(parents=True, exist_ok=True)
    atomic.write_text(a.csv, df.to_csv(index=False))
    argv_used = sys.argv[1:] if argv is None else list(argv)
    doc = {
        "command": " ".join(["nice -n 10 python benchmarks/stiffness.py", *map(shlex.quote, argv_used)]),
        "reproduce": (
            "nice -n 10 python benchmarks/stiffness.py --simulate: every run of config.yaml speed_accuracy.stiffness, "
            "one at a time on one rank (or --only ENGINE:CASE scene by scene, as measured here); the table is rebuilt "
            "from every cached run under --work at each invocation, 'command' is the last one"
        ),
        "generated_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "machine": machine(),
        "machine_note": (
            "load_average is the machine's when this file was written; CPU s are the run's own (children's rusage), "
            "measured while the 2 cores were shared with other work (load averages 2.3-6 during the runs here)"
        ),
        "preset": section["preset"],
        "reference": f"k_n = {float(section['reference_kn_hat']):g} at the {section['preset']} preset's scale (NOT paper scale)",
        "rule": RULE.format(n_boot=section["n_boot"], convention=C["analysis"]["convention"]),
        "runs": entries,
    }
    write_json(a.csv.with_suffix(".json"), doc)
    plot(df, a.chart)
    with pd.option_context("display.width", 250, "display.max_columns", 30):
        print(df.to_string(index=False))
    print(f"[stiffness] wrote {_rel(a.csv)}, {_rel(a.csv.with_suffix('.json'))}, {_rel(a.chart)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
