#!/usr/bin/env python3
"""Speed against accuracy: one sweep per lever, cost (CPU seconds, measured) against accuracy
(KS distance of P(A), P(delta), P(alpha) to a reference run, with a block-bootstrap noise floor).

    python benchmarks/speed_accuracy.py [--levers timestep,timestep_x10,particles,window,rate,engine,seed,
                                                  ifc,stability]  [--reference affordable|paper] [--np 1]
        [--ref-n 400] [--reference-seeds 1,2] [--strain-transient 0.25] [--strain-sample 0.1] [--snapshots 20]
        [--out results/speed_accuracy] [--work work/speed_accuracy] [--n-boot 200] [--dry-run] [--table]
    python benchmarks/speed_accuracy.py --levers quick --fixture tests/fixtures/speed_accuracy/quick_vs_reference.json
        [--quick-n 5000 --quick-dt 0.02 --quick-rate 1 ...]

Every default is the config schema's ``$defs/speed_accuracy`` (rules/schemas/config.schema.yaml), the
same as rule speed_accuracy's.  Writes, for each lever, ``<out>/<lever>.csv`` and ``<out>/<lever>.png``
(temp name + rename), and ``<out>/reference.json`` (the reference's summary numbers); ``--table``
prints/writes ``<out>/summary.md``.  Runs and analyses go through the run cache (benchmarks/run_cache.py:
``inputs/run.py`` and ``postproc.pipeline.analyse``, cached under ``--work``, decks frozen into
``<work>/inputs/<hash>/inputs``; ``--inputs-snapshot`` reuses a frozen copy, ``--live-inputs`` skips it),
the statistics through :mod:`postproc.samples` and :mod:`postproc.stats`.

Scene.  Every DEM lever uses the simple-shear scene (no gravity, Lees-Edwards in LAMMPS, the cheapest scene
with a steady state), with run lengths set in strain (:mod:`inputs.shear`), so a larger timestep or rate
really is cheaper for the same sampled strain.

Reference.  ``--reference paper`` = the paper's scale (N = 5000, dt = 0.01 t_c, gdot_hat = 8.23e-6,
2e6 + 2e6 steps = strain 0.266 + 0.266, 20 snapshots; ~2500 CPU s per packing here) -- one command for a
machine that can afford it.  ``--reference affordable`` keeps the paper's dt and rate with N = --ref-n
and the given strains, labelled "affordable reference (NOT paper scale)" everywhere.  With
``--reference-seeds 1,2`` the reference samples pool both packings (seed 1 is the base of every lever).

Accuracy.  KS = sup_x |F_case(x) - F_ref(x)| on postproc's fine grids (0.005 in A, 0.05 deg in delta,
alpha), pooled over snapshots (A over non-rattler particles, delta/alpha over contacts with both particles
stressed).  Bootstrap floor: for a run, q95 = 95th percentile of KS(block-bootstrap replicate, pooled
ECDF) (whole snapshots resampled, --n-boot replicates); a case is ``inside_band`` when KS <=
sqrt(q95_case^2 + q95_ref^2) for all three quantities.  Snapshots of one run are correlated and, at
N ~ 400, a run sits in one phase (jammed or flowing) for its whole window, so the bootstrap floor misses
the run-to-run scatter: ``seed_scatter_q`` = KS(seed 1, seed 2) at the reference settings, and
``inside_seed_band`` = KS <= max(floor, seed_scatter).  ``jammed_fraction`` = fraction of the sampled
window with 2D pressure > 100 m g/d_p; ``inertial_number`` I = gdot d sqrt(rho_2D / P_2D), rho_2D = 4/pi
m/d_p^2 (mass per area of a d_p disk), P_2D the mean (P_xx + P_yy)/2 of stress.txt over the window.

Cost.  ``cpu_s`` = user + system CPU of the engine processes (resource.getrusage of children around
run_deck), ``wall_s`` = elapsed (the machine is shared); ``analysis_cpu_s`` = CPU of postproc.  Window /
snapshot rows are subsets of the reference run: their cost is PRORATED from its measured CPU by steps
(``cost_kind = prorated``).  IFC rows are timed runs of ``python -m ifc --no-figures`` against the finest
grid (deterministic: no floor).

Failure (timestep, stability levers).  A run that the deck or run.py rejects is kept as a row with
``status = failed`` and ``failure`` = which detector fired (LAMMPS guard.in ``fix halt``: KE per particle,
overlap, lost atoms -> DECK_FAILED; LIGGGHTS run_checked.in: overlap, speed, lost atoms; the static
dt_max_frac guard; run.py: NaN thermo, engine ERROR, missing DECK_DONE).  ``stability`` scans dt/t_c in
tiny packings of both engines (same physical time at every dt) and the two-body collision (restitution).
Near-isotropic stress: reference.json reports the fraction of stressed particles that
:func:`postproc.stress.near_isotropic` flags.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd
from run_cache import (
    ROOT,
    RunCache,
    children_cpu,
    failure_kind,
    freeze_inputs,
    jammed_fraction,
    mean_pressure,
    write_json,
)

from ifc.figures import save_figure
from inputs.physics import contact_physics
from inputs.shear import ShearRun, paper_run
from postproc import atomic, samples, scene, stress
from postproc.samples import QUANTITIES, Samples
from rules.scripts.configcheck import speed_accuracy_config

_PHYS = contact_physics()
KN_HAT, GN_HAT, TC = _PHYS.kn_hat, _PHYS.gn_hat, _PHYS.tc
LEVERS = (
    "timestep",
    "timestep_x10",
    "particles",
    "particles_x3",
    "window",
    "rate",
    "engine",
    "seed",
    "ifc",
    "stability",
    "quick",
)
DEFAULTS = speed_accuracy_config({})  # the schema's $defs/speed_accuracy
PROBS = (0.1, 0.25, 0.5, 0.75, 0.9)  # quantiles stored in reference.json and the fixture


# ------------------------------------------------------------------------------- context ----
@dataclass
class Context:
    cache: RunCache
    out: Path
    ref: ShearRun
    ref_label: str
    n_boot: int
    seed_scatter: dict = field(default_factory=dict)  # q -> KS(reference, same settings with seed 2)
    base: ShearRun | None = None  # lever base settings when they differ from the comparison target
    pooled: bool = False  # the reference samples pool several seeds

    @property
    def dry(self) -> bool:
        return self.cache.dry

    def floors(self, smp: Samples, seed: int = 0) -> dict:
        """{q: the run's bootstrap floor q95} of every quantity."""
        return {q: smp.boot_q95(q, self.n_boot, seed=seed) for q in QUANTITIES}


def isotropic_fraction(adir: Path) -> float:
    """Fraction of the stressed particles of an analysis whose principal stresses are too close for
    an axis (:func:`postproc.stress.near_isotropic`)."""
    P = pd.read_parquet(adir / "particles.parquet", columns=["sigma1", "sigma2", "rattler"])
    P = P[~P["rattler"].astype(bool)]
    if not len(P):
        return float("nan")
    return float(stress.near_isotropic(P["sigma1"].to_numpy(), P["sigma2"].to_numpy()).mean())


# --------------------------------------------------------------------------------- rows ----
def _run_columns(ctx: Context, lever, label, value, st: ShearRun, rec: dict, cost_kind, cpu, note) -> dict:
    """The run's settings, status, cost and, for a finished run, its pressure state."""
    row = {
        "lever": lever,
        "label": label,
        "value": value,
        "engine": st.engine,
        "scene": "shear",
        "n_particles": st.n_particles,
        "dt_frac": st.dt_frac,
        "rate_factor": st.rate_factor,
        "gdot": st.gdot,
        "strain_transient": st.strain_transient,
        "strain_sample": st.strain_sample,
        "n_snapshots": st.n_snapshots,
        "steps_total": st.steps_total(),
        "status": rec.get("status", "?"),
        "failure": failure_kind(rec["failure"]) if rec.get("failure") else "",
        "failure_message": rec.get("failure", ""),
        "cpu_s": rec.get("cpu_s", float("nan")) if cpu is None else cpu,
        "cost_kind": cost_kind,
        "wall_s": rec.get("wall_s", float("nan")) if cost_kind == "measured" else float("nan"),
        "analysis_cpu_s": ctx.cache.analysis_cpu(rec) if rec.get("status") == "ok" else float("nan"),
        "reference": ctx.ref_label,
        "note": note,
    }
    if rec.get("status") == "ok":
        P = mean_pressure(rec)
        row.update(
            pressure_2d=P, inertial_number=scene.inertial_number(st.gdot, P), jammed_fraction=jammed_fraction(rec)
        )
    return row


def _row(
    ctx: Context,
    lever: str,
    label: str,
    value,
    st: ShearRun,
    rec: dict,
    smp: Samples | None,
    ref_smp: Samples | None,
    ref_q95: dict,
    cost_kind="measured",
    cpu=None,
    note="",
) -> dict:
    """One CSV row: the run and, per quantity, KS to the reference, the two-sample floor, inside."""
    row = _run_columns(ctx, lever, label, value, st, rec, cost_kind, cpu, note)
    inside = smp is not None
    for q in QUANTITIES:
        if smp is None or ref_smp is None:
            row.update({f"ks_{q}": float("nan"), f"floor_{q}": float("nan"), f"ref_floor_{q}": ref_q95.get(q)})
            continue
        qc = smp.boot_q95(q, ctx.n_boot, seed=1)
        c = (
            samples.compare(smp, ref_smp, q, qc, ref_q95[q])
            if np.isfinite(qc)
            else {"ks": samples.ks(smp, ref_smp, q), "floor": ref_q95[q]}
        )
        row.update(
            {
                f"ks_{q}": c["ks"],
                f"floor_{q}": c["floor"],
                f"ref_floor_{q}": ref_q95[q],
                f"n_{q}": smp.n(q),
                f"{q}50": smp.quantile(q, 0.5),
            }
        )
        inside = inside and c["ks"] <= c["floor"]
    row["inside_band"] = bool(inside) if smp is not None else False
    if ctx.seed_scatter and smp is not None and ref_smp is not None:
        ok = True
        for q in QUANTITIES:
            row[f"seed_scatter_{q}"] = ctx.seed_scatter[q]
            ok = ok and row[f"ks_{q}"] <= max(row[f"floor_{q}"], ctx.seed_scatter[q])
        row["inside_seed_band"] = bool(ok)
    return row


def _quantities(smp: Samples, q95: dict) -> dict:
    """{q: n, q95_boot_ks, quantiles} of a run (reference.json, the fixture)."""
    return {
        q: {"n": smp.n(q), "q95_boot_ks": q95[q], "quantiles": {str(p): smp.quantile(q, p) for p in PROBS}}
        for q in QUANTITIES
    }


# ---------------------------------------------------------------------------- reference ----
def reference(ctx: Context):
    rec = ctx.cache.run(ctx.ref)
    if ctx.dry:
        return rec, None, {}
    if rec["status"] != "ok":
        raise SystemExit(f"speed_accuracy: the reference run failed: {rec.get('failure')}")
    smp = ctx.cache.samples(rec)
    return rec, smp, ctx.floors(smp)


def write_reference_json(ctx: Context, rec, smp: Samples, q95: dict) -> None:
    summ = {
        "label": ctx.ref_label,
        "settings": asdict(ctx.ref),
        "deck_vars": rec["vars"],
        "cpu_s": rec["cpu_s"],
        "wall_s": rec["wall_s"],
        "snapshots": int(len(smp.snapshots)),
        "pressure_2d": mean_pressure(rec),
        "inertial_number": scene.inertial_number(ctx.ref.gdot, mean_pressure(rec)),
        "jammed_fraction": jammed_fraction(rec),
        "near_isotropic_fraction": isotropic_fraction(ctx.cache.work / "analysis" / rec["key"]),
        "near_isotropic_rule": f"|sigma1 - sigma2| <= {stress.ISOTROPIC_TOL} (|sigma1| + |sigma2|) "
        f"(postproc.stress.near_isotropic)",
        "seed_scatter_ks": ctx.seed_scatter or None,
        "quantities": _quantities(smp, q95),
    }
    write_json(ctx.out / "reference.json", summ)


def _seed_scatter(ctx: Context, ref_smp: Samples) -> None:
    """KS between the reference and the same settings with seed 2, when that run exists."""
    rec2 = ctx.cache.record(replace(ctx.ref, seed=2))
    if rec2 is not None and rec2["status"] == "ok":
        smp2 = ctx.cache.samples(rec2)
        ctx.seed_scatter = {q: samples.ks(ref_smp, smp2, q) for q in QUANTITIES}
        print(f"[speed_accuracy] run-to-run scatter (seed 1 vs 2): {ctx.seed_scatter}", flush=True)


def _pooled_reference(ctx: Context, ref_smp: Samples, seeds: list[int]):
    """The reference samples of every seed in ``seeds`` (the first is ``ref_smp``) as one sample."""
    pooled = [ref_smp]
    for sd in seeds[1:]:
        rec_s = ctx.cache.run(replace(ctx.ref, seed=sd))
        if rec_s["status"] != "ok":
            raise SystemExit(f"speed_accuracy: reference seed {sd} failed: {rec_s.get('failure')}")
        pooled.append(ctx.cache.samples(rec_s))
    smp = samples.pool(pooled)
    ctx.ref_label = ctx.ref_label.replace(
        "affordable reference", "affordable reference, pooled seeds " + "+".join(str(x) for x in seeds)
    )
    ctx.pooled = True
    return smp, ctx.floors(smp)


def _compare_seed_target(ctx: Context, seed: int, label: str):
    """Every run compared with the reference settings at another packing (e.g. the jammed seed 2):
    the lever settings stay the reference's, only the target changes (the run must exist)."""
    tgt = replace(ctx.ref, seed=seed)
    rec_t = json.loads((ctx.cache.work / "runs" / f"{ctx.cache.key(tgt)}.record.json").read_text())
    ctx.base, ctx.ref = ctx.ref, tgt
    smp = ctx.cache.samples(rec_t)
    ctx.ref_label = label.replace("affordable reference", f"comparison target seed {seed} of the affordable reference")
    return rec_t, smp, ctx.floors(smp)


def prepare_reference(ctx: Context, a, label: str):
    """(record, samples, floors) of the comparison target, reference.json written."""
    ref_rec, ref_smp, ref_q95 = reference(ctx)
    if ctx.dry:
        return ref_rec, ref_smp, ref_q95
    _seed_scatter(ctx, ref_smp)
    if len(a.reference_seeds) > 1:
        ref_smp, ref_q95 = _pooled_reference(ctx, ref_smp, a.reference_seeds)
    if a.compare_seed:
        ref_rec, ref_smp, ref_q95 = _compare_seed_target(ctx, a.compare_seed, label)
    write_reference_json(ctx, ref_rec, ref_smp, ref_q95)
    return ref_rec, ref_smp, ref_q95


# ------------------------------------------------------------------------------- levers ----
def sweep_settings(ctx: Context, lever: str, args) -> list[tuple[str, float, ShearRun]]:
    r = ctx.base or ctx.ref
    if lever == "timestep":
        return [(f"dt={v:g} t_c", v, replace(r, dt_frac=v)) for v in args.dt_values]
    if lever == "timestep_x10":
        base = replace(r, rate_factor=args.engine_rate)
        return [
            (f"dt={v:g} t_c (rate x{args.engine_rate:g})", v, replace(base, dt_frac=v)) for v in args.dt_values_fast
        ]
    if lever == "particles":
        return [(f"N={n}", n, replace(r, n_particles=n)) for n in args.particles]
    if lever == "rate":
        return [(f"rate x{f:g}", f, replace(r, rate_factor=f)) for f in args.rates]
    if lever == "particles_x3":
        return [
            (f"N={n} (rate x{args.particles_rate:g})", n, replace(r, n_particles=n, rate_factor=args.particles_rate))
            for n in args.particles_fast
        ]
    if lever == "seed":
        return [(f"seed {k}", k, replace(r, seed=k)) for k in args.seeds]
    if lever == "engine":
        base = replace(r, rate_factor=args.engine_rate)
        return [
            (f"LAMMPS 2D (Lees-Edwards), rate x{args.engine_rate:g}", 0, base),
            (f"LIGGGHTS monolayer (rough walls), rate x{args.engine_rate:g}", 1, replace(base, engine="liggghts")),
        ]
    raise ValueError(lever)


def _note(ctx: Context, lever: str, st: ShearRun, is_base: bool, args) -> str:
    note = ("seed 1 of the pooled reference" if ctx.pooled else "the reference itself") if is_base else ""
    if lever == "timestep_x10" and not is_base:
        note = f"compared with dt=0.01 t_c at rate x{args.engine_rate:g}"
    if lever == "seed" and st != ctx.ref:
        note = "same settings, another random packing: the run-to-run scatter the bootstrap floor should cover"
    if lever == "engine" and st.engine == "liggghts":
        note = (
            "LIGGGHTS shear is driven by rough walls (its Lees-Edwards loses particles), LAMMPS by "
            "Lees-Edwards; wall grains excluded"
        )
    return note


def _pair_row(ctx: Context, lever: str, label: str, value, sts, note: str) -> dict:
    """The last of ``sts`` against the first at the same settings (not against the reference)."""
    rec_a, rec_b = ctx.cache.run(sts[0]), ctx.cache.run(sts[-1])
    smp_a, smp_b = ctx.cache.samples(rec_a), ctx.cache.samples(rec_b)
    return _row(ctx, lever, label, value, sts[-1], rec_b, smp_b, smp_a, ctx.floors(smp_a), note=note)


def lever_runs(ctx: Context, lever: str, args, ref_rec, ref_smp, ref_q95) -> list[dict]:
    rows = []
    if lever == "timestep_x10":
        # compared with the dt = 0.01 t_c run at the same (faster) rate, not with the x1 reference
        ref_rec = ctx.cache.run(replace(ctx.base or ctx.ref, rate_factor=args.engine_rate))
        ref_smp = None if ctx.dry else ctx.cache.samples(ref_rec)
        ref_q95 = {} if ctx.dry else ctx.floors(ref_smp)
    for label, value, st in sweep_settings(ctx, lever, args):
        if lever == "timestep" and sum(1 for x in rows if x["status"] == "failed" and x["value"] < value) >= 2:
            rows.append(
                {
                    "lever": lever,
                    "label": label,
                    "value": value,
                    "status": "skipped",
                    "note": "two smaller timesteps already failed",
                    "cpu_s": float("nan"),
                }
            )
            continue
        is_base = st == ctx.ref or (lever == "timestep_x10" and st.dt_frac == 0.01)
        rec = ref_rec if (is_base and ctx.base is None) else ctx.cache.run(st)
        if ctx.dry:
            continue
        smp = ctx.cache.samples(rec) if rec["status"] == "ok" else None
        rows.append(
            _row(ctx, lever, label, value, st, rec, smp, ref_smp, ref_q95, note=_note(ctx, lever, st, is_base, args))
        )
    sts = [x[2] for x in sweep_settings(ctx, lever, args)]
    if lever == "particles_x3" and len(rows) >= 2 and all(x["status"] == "ok" for x in rows):
        rows.append(
            _pair_row(
                ctx,
                lever,
                f"N={sts[-1].n_particles} vs N={sts[0].n_particles} (same rate)",
                -1,
                sts,
                "KS between the two particle counts at the same settings",
            )
        )
    if lever == "engine" and len(rows) == 2 and rows[1]["status"] == "ok" and rows[0]["status"] == "ok":
        rows[1]["speed_ratio_vs_lammps"] = rows[1]["cpu_s"] / rows[0]["cpu_s"]
        pair = _pair_row(
            ctx,
            "engine",
            "LIGGGHTS vs LAMMPS (same settings)",
            2,
            sts,
            "KS between the two engines; floor = both runs' bootstrap q95 combined",
        )
        pair["speed_ratio_vs_lammps"] = rows[1]["speed_ratio_vs_lammps"]
        rows.append(pair)
    return rows


def window_rows(ctx: Context, ref_rec, ref_smp: Samples, ref_q95) -> list[dict]:
    """Analysis window (first k snapshots) and number of snapshots (every m-th) from the reference run."""
    rows = []
    own = ctx.cache.samples(ref_rec)  # subsets of the (first) reference run itself
    S = len(own.snapshots)
    st = ctx.ref
    s = st.steps()
    per_snap = s["dump_every"]
    fixed = s["steps_compress"] + s["steps_relax"] + s["steps_transient"]
    tot = fixed + s["steps_sample"]
    for k in sorted({1, 2, 3, 5, 10, S // 2, S}):
        if k < 1 or k > S:
            continue
        steps = fixed + (k - 1) * per_snap
        strain = (k - 1) * per_snap * st.gdot * st.dt
        rows.append(
            _row(
                ctx,
                "window",
                f"first {k} snapshots (strain {strain:.3g})",
                k,
                replace(st, strain_sample=strain, n_snapshots=k),
                ref_rec,
                own.subset(np.arange(k)),
                ref_smp,
                ref_q95,
                cost_kind="prorated",
                cpu=ref_rec["cpu_s"] * steps / tot,
                note="subset of the (first) reference run, which is part of the reference: KS biased low",
            )
        )
    for m in (2, 4, 5, 10):
        idx = np.arange(0, S, m)
        if len(idx) < 2 or m >= S:
            continue
        rows.append(
            _row(
                ctx,
                "snapshots",
                f"every {m}th snapshot ({len(idx)} of {S})",
                len(idx),
                replace(st, n_snapshots=len(idx)),
                ref_rec,
                own.subset(idx),
                ref_smp,
                ref_q95,
                cost_kind="prorated",
                cpu=ref_rec["cpu_s"],
                note="same window, thinned; dumps cost little, so CPU = the reference's",
            )
        )
    return rows


def _ifc_runs(ctx: Context, steps) -> list[tuple[str, float, Path]]:
    """(method, step, folder) of every timed ``python -m ifc --no-figures`` run (made when missing)."""
    runs = []
    for method in ("exact", "bruteforce"):
        for s in steps:
            if method == "bruteforce" and s < 2:
                continue
            d = ctx.cache.work / "ifc" / f"{method}-{s:g}"
            if not (d / "record.json").exists():
                if ctx.dry:
                    print(f"[dry] ifc {method} step {s}")
                    continue
                tmp = d.with_name(d.name + ".tmp")
                shutil.rmtree(tmp, ignore_errors=True)
                tmp.mkdir(parents=True)
                c0, t0 = children_cpu(), time.time()
                subprocess.run(
                    [
                        sys.executable,
                        "-m",
                        "ifc",
                        "--step",
                        str(s),
                        "--out",
                        str(tmp),
                        "--method",
                        method,
                        "--no-figures",
                    ],
                    check=True,
                    cwd=ROOT,
                    stdout=subprocess.DEVNULL,
                )
                write_json(tmp / "record.json", {"cpu_s": children_cpu() - c0, "wall_s": time.time() - t0})
                shutil.rmtree(d, ignore_errors=True)
                tmp.replace(d)
            runs.append((method, s, d))
    return runs


def _ifc_ks(t: pd.DataFrame, ref: pd.DataFrame, q: str) -> float:
    """KS between two IFC tables' 'both' CDFs of ``q``, each interpolated on the union of bin edges."""
    a = t[(t.constraint == "both") & (t.quantity == q)]
    b = ref[(ref.constraint == "both") & (ref.quantity == q)]
    grid = np.union1d(a.bin_hi.to_numpy(), b.bin_hi.to_numpy())
    return float(
        np.abs(
            np.interp(grid, a.bin_hi, a.cdf, left=0, right=1) - np.interp(grid, b.bin_hi, b.cdf, left=0, right=1)
        ).max()
    )


def ifc_rows(ctx: Context, steps=(5.0, 2.0, 1.0, 0.5), ref_step=0.5) -> list[dict]:
    """IFC grid step and method: time `python -m ifc` and KS of the 'both' CDFs to the finest grid
    (the model is deterministic: no bootstrap floor), then benchmarks/ifc_bench.py's rows."""
    runs = _ifc_runs(ctx, steps)
    if ctx.dry:
        return []
    tables = {(m, s): pd.read_csv(d / "distributions.csv") for m, s, d in runs}
    ref = tables.get(("exact", ref_step))
    rows = []
    for (m, s), t in tables.items():
        rec = json.loads((ctx.cache.work / "ifc" / f"{m}-{s:g}" / "record.json").read_text())
        row = {
            "lever": "ifc",
            "label": f"{m} step {s:g} deg",
            "value": s,
            "method": m,
            "status": "ok",
            "cpu_s": rec["cpu_s"],
            "wall_s": rec["wall_s"],
            "cost_kind": "measured",
            "reference": f"IFC exact, step {ref_step:g} deg (nodes/centred default of python -m ifc)",
            "note": "deterministic model: no bootstrap floor; KS on the histogram CDFs of set 'both'",
        }
        for q in QUANTITIES:
            row[f"ks_{q}"] = _ifc_ks(t, ref, q)
            row[f"floor_{q}"] = float("nan")
        rows.append(row)
    return rows + ifc_bench_rows()


def _histogram_ks(a, b) -> float:
    """KS between the CDFs of two histograms of one binning (the shorter length)."""
    fa = np.cumsum(a) / max(np.sum(a), 1e-300)
    fb = np.cumsum(b) / max(np.sum(b), 1e-300)
    n = min(len(fa), len(fb))
    return float(np.abs(fa[:n] - fb[:n]).max())


def ifc_bench_rows(
    path: Path = ROOT / "benchmarks" / "out" / "ifc_bench.json", ref_key: str | None = None
) -> list[dict]:
    """Rows from benchmarks/ifc_bench.py's output: set 'both', CPU s per method and grid (exact,
    FFT, brute force -- extrapolated where marked -- and Monte Carlo sampling), KS of P(delta), P(alpha)
    (1 deg bins) against its finest exact grid.  Empty when the benchmark has not been run."""
    try:
        d = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return []
    exact = sorted((float(k.split("_")[0]), k) for k in d if k.endswith("_exact"))
    if ref_key is None and exact:
        ref_key = exact[0][1]
    ref = d.get(ref_key, {}).get("both", {})
    if "delta" not in ref:
        return []
    rows = []
    for key, sets in d.items():
        b = sets.get("both") if isinstance(sets, dict) else None
        if not isinstance(b, dict) or "cpu" not in b:
            continue
        method = key.split("_", 1)[1] if not key.startswith("mc_") else "montecarlo"
        row = {
            "lever": "ifc",
            "label": f"ifc_bench {key}",
            "value": key,
            "method": f"{method} (ifc_bench)",
            "status": "ok",
            "cpu_s": float(b["cpu"]),
            "cost_kind": "measured (ifc_bench.py)" + (", extrapolated" if b.get("extrapolated") else ""),
            "reference": f"ifc_bench {ref_key}",
            "ks_A": float("nan"),
            "floor_A": float("nan"),
            "note": "from benchmarks/out/ifc_bench.json, set 'both', 1 deg bins",
        }
        for q in ("delta", "alpha"):
            row[f"ks_{q}"] = _histogram_ks(b[q], ref[q]) if q in b and q in ref else float("nan")
            row[f"floor_{q}"] = float("nan")
        rows.append(row)
    return rows


STABILITY_DT = (0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7)
COLLISION_DT = (0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.62, 0.64, 0.66, 0.7, 0.8)


def _stability_shear_rows(ctx: Context, engine: str, n: int) -> list[dict]:
    """A tiny packing (n grains) over the same physical time at each dt, guard off, until a little
    past the first failure."""
    rows, first_fail = [], None
    for dt in STABILITY_DT:
        st = ShearRun(
            engine=engine, n_particles=n, dt_frac=dt, strain_transient=0.004, strain_sample=0.002, n_snapshots=2
        )
        if first_fail is not None and dt > first_fail + 0.11:
            break
        rec = ctx.cache.run(st)
        if ctx.dry:
            continue
        if rec["status"] == "failed" and first_fail is None:
            first_fail = dt
        rows.append(
            {
                "lever": "stability",
                "label": f"{engine} shear N={n} dt={dt:g} t_c",
                "engine": engine,
                "scene": "shear",
                "n_particles": n,
                "dt_frac": dt,
                "value": dt,
                "steps_total": st.steps_total(),
                "status": rec["status"],
                "failure": failure_kind(rec["failure"]) if rec.get("failure") else "",
                "failure_message": rec.get("failure", ""),
                "cpu_s": rec.get("cpu_s"),
                "wall_s": rec.get("wall_s"),
                "cost_kind": "measured",
                "note": "same physical time (compression + relaxation + strain 0.006 at the paper rate) at every dt",
            }
        )
    return rows


def stability_rows(ctx: Context, engines=("lammps", "liggghts"), n: int = 100) -> list[dict]:
    """Where each engine's shear deck fails (:func:`_stability_shear_rows`), plus the two-body
    collision (restitution against dt)."""
    rows = []
    for engine in engines:
        rows += _stability_shear_rows(ctx, engine, n)
        for dt in COLLISION_DT:
            if ctx.dry:
                break
            rec = ctx.cache.collision(engine, dt)
            rows.append(
                {
                    "lever": "stability",
                    "label": f"{engine} collision dt={dt:g} t_c",
                    "engine": engine,
                    "scene": "collision",
                    "n_particles": 2,
                    "dt_frac": dt,
                    "value": dt,
                    "status": rec["status"],
                    "failure": rec.get("failure_kind", ""),
                    "failure_message": rec.get("failure", ""),
                    "cpu_s": rec.get("cpu_s"),
                    "restitution": rec.get("restitution"),
                    "contact_time_tc": rec.get("contact_time_tc"),
                    "steps_in_contact": rec.get("steps_in_contact"),
                    "cost_kind": "measured",
                    "note": f"theory e = exp(-gamma_n t_c / 2) = {math.exp(-GN_HAT * TC / 2):.5f}, contact time 1 t_c",
                }
            )
    return rows


def quick_settings(a) -> ShearRun:
    return ShearRun(
        n_particles=a.quick_n,
        dt_frac=a.quick_dt,
        rate_factor=a.quick_rate,
        strain_transient=a.quick_strain_transient,
        strain_sample=a.quick_strain_sample,
        n_snapshots=a.quick_snapshots,
    )


QUICK_RULE = (
    "the quick CDFs are accepted when KS(quick, reference) <= band = max(floor, seed_scatter) for A, "
    "delta and alpha; floor = sqrt(q95_quick^2 + q95_ref^2) (q95 = 95th percentile of the "
    "block-bootstrap KS of a run to itself), seed_scatter = KS between the reference and the same "
    "settings with another packing (seed 2): the run-to-run scatter the bootstrap misses"
)


def _quick_fixture(ctx: Context, st: ShearRun, rec, qrow, smp, ref_rec, ref_smp, ref_q95) -> dict:
    """The fixture of tests/test_quick_preset.py: the command, the reference's and the quick run's numbers."""

    def quick_q(q):
        return {
            "ks_to_reference": qrow.get(f"ks_{q}"),
            "floor": qrow.get(f"floor_{q}"),
            "seed_scatter": ctx.seed_scatter.get(q),
            "band": max(qrow.get(f"floor_{q}") or 0.0, ctx.seed_scatter.get(q) or 0.0),
            "q95_boot_ks": (smp.boot_q95(q, ctx.n_boot, seed=1) if smp else None),
            "quantiles": ({str(p): smp.quantile(q, p) for p in PROBS} if smp else None),
        }

    return {
        "command": ("python benchmarks/speed_accuracy.py " + " ".join(sys.argv[1:]))
        if sys.argv[1:]
        else "python benchmarks/speed_accuracy.py --levers quick --fixture tests/fixtures/speed_accuracy/quick_vs_reference.json",
        "decks": {
            "inputs_hash": ctx.cache.inputs_hash,
            "note": "decks frozen under --work/inputs/<hash>/inputs for the sweep",
        },
        "workflow_target": "snakemake --cores 2 speed_accuracy_fixture",
        "generated_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "reference": {
            "label": ctx.ref_label,
            "settings": asdict(ctx.ref),
            "lammps_deck_vars": ref_rec["vars"],
            "cpu_s": ref_rec["cpu_s"],
            "quantities": _quantities(ref_smp, ref_q95),
        },
        "quick": {
            "settings": asdict(st),
            "lammps_deck_vars": rec["vars"],
            "cpu_s": rec.get("cpu_s"),
            "status": rec["status"],
            "inside_band": qrow.get("inside_band"),
            "inside_seed_band": qrow.get("inside_seed_band"),
            "quantities": {q: quick_q(q) for q in QUANTITIES},
        },
        "rule": QUICK_RULE,
        "jammed_fraction": {
            "reference": jammed_fraction(ref_rec),
            "quick": jammed_fraction(rec) if rec["status"] == "ok" else None,
        },
    }


def quick_rows(ctx: Context, a, ref_rec, ref_smp, ref_q95) -> tuple[list[dict], dict]:
    """Run the quick settings and compare with the reference; returns (rows, fixture dict)."""
    st = quick_settings(a)
    rec = ctx.cache.run(st)
    if ctx.dry:
        return [], {}
    smp = ctx.cache.samples(rec) if rec["status"] == "ok" else None
    rows = [
        _row(
            ctx,
            "quick",
            "reference" + (" (pooled seeds)" if ctx.pooled else ""),
            0,
            ctx.ref,
            ref_rec,
            ref_smp,
            ref_smp,
            ref_q95,
            note="the reference",
        ),
        _row(ctx, "quick", "quick", 1, st, rec, smp, ref_smp, ref_q95, note="the quick preset (shear)"),
    ]
    return rows, _quick_fixture(ctx, st, rec, rows[1], smp, ref_rec, ref_smp, ref_q95)


# ------------------------------------------------------------------------------- output ----
def write_csv(df: pd.DataFrame, path: Path) -> None:
    atomic.write_text(path, df.to_csv(index=False))


def plot_stability(df: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    for k, (engine, g) in enumerate(df[df.scene == "shear"].groupby("engine")):
        okm = g.status == "ok"
        a1.scatter(g.dt_frac[okm], np.full(okm.sum(), k), marker="o", c="g", label="ran" if k == 0 else None)
        a1.scatter(
            g.dt_frac[~okm],
            np.full((~okm).sum(), k),
            marker="x",
            c="r",
            s=60,
            label="stopped by deck check" if k == 0 else None,
        )
        a1.text(0.05, k + 0.15, engine, fontsize=8)
    a1.axvline(2 / math.sqrt(2 * KN_HAT) / TC, ls="--", c="k", lw=0.8, label="2/omega_0 (two equal grains)")
    a1.set_yticks([])
    a1.set_ylim(-0.5, 1.8)
    a1.set_xlabel("dt / t_c")
    a1.set_title("tiny sheared packing (N=100): run or stopped")
    a1.legend(fontsize=7)
    c = df[(df.scene == "collision") & (df.status == "ok")]
    for engine, g in c.groupby("engine"):
        a2.plot(g.dt_frac, g.restitution, "o-", label=engine)
    a2.axhline(math.exp(-GN_HAT * TC / 2), c="k", ls=":", lw=0.8, label="theory e")
    a2.axvline(2 / math.sqrt(2 * KN_HAT) / TC, ls="--", c="k", lw=0.8)
    a2.set_xlabel("dt / t_c")
    a2.set_ylabel("restitution (two-body collision)")
    a2.set_yscale("log")
    a2.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)


def _lines(df: pd.DataFrame, col: str):
    """The first finite value of a constant column (a reference line), None when there is none."""
    v = pd.to_numeric(df.get(col), errors="coerce") if col in df else None
    return float(v.dropna().iloc[0]) if v is not None and np.isfinite(v).any() else None


def _plot_quantity(ax, df: pd.DataFrame, ok: pd.DataFrame, is_ref, key: str, q: str) -> None:
    """One panel of :func:`plot_lever`: KS of P(q) against CPU seconds, floors, references, failures."""
    ymax = 0.0
    for name, g in ok.groupby(key):
        g = g.sort_values("cpu_s")
        ax.plot(g["cpu_s"], g[f"ks_{q}"], "o-", label=f"{name}: KS to reference")
        ymax = max(ymax, float(np.nanmax(g[f"ks_{q}"])))
        for _, r in g.iterrows():
            ax.annotate(
                str(r["label"]).split(" (")[0],
                (r["cpu_s"], r[f"ks_{q}"]),
                fontsize=7,
                xytext=(3, 3),
                textcoords="offset points",
            )
        fl = pd.to_numeric(g.get(f"floor_{q}"), errors="coerce")
        if fl is not None and np.isfinite(fl).any():
            ax.fill_between(g["cpu_s"], 0, fl, alpha=0.2, label="bootstrap noise floor (95 %, two-sample)")
            ymax = max(ymax, float(np.nanmax(fl)))
    rf, ss = _lines(df, f"ref_floor_{q}"), _lines(df, f"seed_scatter_{q}")
    if rf is not None:
        ax.axhline(rf, ls="--", c="k", lw=0.8, label="reference's own q95")
    if ss is not None:
        ax.axhline(ss, ls=":", c="r", lw=1.0, label="run-to-run scatter (seed 1 vs 2)")
        ymax = max(ymax, ss)
    ref_rows = df[is_ref & np.isfinite(df["cpu_s"])]
    if len(ref_rows):
        ax.axvline(float(ref_rows["cpu_s"].iloc[0]), c="grey", lw=0.8, ls="-.", label="reference's cost")
    bad = df[df["status"] == "failed"]
    top = max(ymax, 0.05) * 1.15
    for k, (_, r) in enumerate(bad.iterrows()):
        ax.plot([r["cpu_s"]], [top], "rx", ms=9)
        ax.annotate(
            f"{str(r['label']).split(' (')[0]} FAILED",
            (r["cpu_s"], top),
            color="r",
            fontsize=6,
            xytext=(4, -10 - 8 * k),
            textcoords="offset points",
            ha="left",
        )
    if len(bad):
        ax.plot([], [], "rx", label="stopped by the deck's checks (see CSV 'failure')")
    ax.set_xscale("log")
    ax.set_ylim(0, top * 1.1)
    ax.set_xlabel("CPU seconds (measured; window rows prorated)")
    ax.set_ylabel(f"KS distance of P({q}) to the reference")
    ax.set_title(f"P({q})")


def plot_lever(df: pd.DataFrame, lever: str, path: Path, ref_label: str) -> None:
    """Three panels (A, delta, alpha): KS to the reference against CPU seconds, the combined
    bootstrap floor as a shaded band, the reference's own q95 dashed, failed runs as red crosses."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 4.4))
    df = df.copy()
    df["cpu_s"] = pd.to_numeric(df.get("cpu_s"), errors="coerce")
    is_ref = df.get("note", pd.Series("", index=df.index)).astype(str).str.contains("the reference")
    ok = df[(df["status"] == "ok") & ~is_ref & np.isfinite(df["cpu_s"])]
    for ax, q in zip(axes, QUANTITIES):
        _plot_quantity(ax, df, ok, is_ref, "method" if lever == "ifc" else "lever", q)
    axes[0].legend(fontsize=6, loc="best")
    fig.suptitle(f"speed vs accuracy: {lever} -- reference: {ref_label}", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)


def _yes_no(r, col, lv) -> str:
    v = r.get(col)
    if lv == "ifc" or r.get("status") != "ok" or v is None or (isinstance(v, float) and not np.isfinite(v)):
        return ""
    return "yes" if v is True or str(v) == "True" else "no"


def _fmt(x, fmt="{:.3f}") -> str:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return ""
    return fmt.format(x) if np.isfinite(x) else ""


def markdown_table(out: Path) -> str:
    """One markdown table of every lever CSV under ``out`` (the README's measured table)."""
    lines = [
        "| lever | setting | CPU s | KS P(A) | KS P(delta) | KS P(alpha) | floor A/delta/alpha | inside floor | inside seed band | I | jammed | status |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for lv in LEVERS:
        path = out / f"{lv}.csv"
        if not path.exists() or lv in ("stability",):
            continue
        for _, r in pd.read_csv(path).iterrows():
            floors = "/".join(_fmt(r.get(f"floor_{q}"), "{:.3f}") for q in QUANTITIES)
            lines.append(
                f"| {r['lever']} | {r['label']} | {_fmt(r.get('cpu_s'), '{:.1f}')}"
                f"{'*' if r.get('cost_kind') == 'prorated' else ''} | {_fmt(r.get('ks_A'))} | "
                f"{_fmt(r.get('ks_delta'))} | {_fmt(r.get('ks_alpha'))} | {floors} | "
                f"{_yes_no(r, 'inside_band', lv)} | {_yes_no(r, 'inside_seed_band', lv)} | "
                f"{_fmt(r.get('inertial_number'), '{:.1e}')} | {_fmt(r.get('jammed_fraction'), '{:.2f}')} | "
                f"{r.get('status', '')}"
                f"{(': ' + str(r['failure'])) if isinstance(r.get('failure'), str) and r.get('failure') else ''} |"
            )
    return "\n".join(lines) + "\n\n(* prorated from the reference run's measured CPU by steps)\n"


# --------------------------------------------------------------------------------- main ----
def _csv(values) -> str:
    return ",".join(str(v) for v in values)


def parse_args(argv=None) -> argparse.Namespace:
    """The command line; every default is the schema's (:data:`DEFAULTS`)."""
    D, Q = DEFAULTS, DEFAULTS["quick"]
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--levers", default=_csv(D["levers"]), help=f"comma-separated, of {', '.join(LEVERS)}")
    ap.add_argument("--out", type=Path, default=ROOT / D["out"])
    ap.add_argument("--work", type=Path, default=ROOT / D["work"])
    ap.add_argument("--reference", choices=("affordable", "paper"), default=D["reference"])
    ap.add_argument("--ref-n", type=int, default=D["ref_n"])
    ap.add_argument("--strain-transient", type=float, default=D["strain_transient"])
    ap.add_argument("--strain-sample", type=float, default=D["strain_sample"])
    ap.add_argument("--snapshots", type=int, default=D["snapshots"])
    ap.add_argument("--dt-values", default=_csv(D["dt_values"]))
    ap.add_argument(
        "--dt-values-fast",
        default=_csv(D["dt_values_fast"]),
        help="dt/t_c of the timestep_x10 lever (at --engine-rate; affordable 0.005 t_c)",
    )
    ap.add_argument("--particles", default=_csv(D["particles"]))
    ap.add_argument(
        "--particles-fast", default=_csv(D["particles_fast"]), help="particle counts of the particles_x3 lever"
    )
    ap.add_argument(
        "--particles-rate", type=float, default=D["particles_rate"], help="rate factor of the particles_x3 lever"
    )
    ap.add_argument("--rates", default=_csv(D["rates"]))
    ap.add_argument("--seeds", default=_csv(D["seeds"]), help="seeds of the seed lever (1 = the reference)")
    ap.add_argument(
        "--reference-seeds",
        default=_csv(D["reference_seeds"]),
        help="seeds pooled into the reference samples (the first is the lever base); '1' = one run",
    )
    ap.add_argument(
        "--compare-seed",
        type=int,
        default=None,
        help="compare every run with the reference settings run at this seed (must exist; no new runs "
        "for it), e.g. 2 = the jammed packing; write to a separate --out",
    )
    ap.add_argument(
        "--engine-rate",
        type=float,
        default=D["engine_rate"],
        help="rate factor of the engine lever (both engines at the same settings; x10 keeps it affordable)",
    )
    ap.add_argument("--ifc-steps", default=_csv(D["ifc_steps"]))
    ap.add_argument("--n-boot", type=int, default=D["n_boot"])
    ap.add_argument("--quick-n", type=int, default=Q["n"], help="quick setting: particles")
    ap.add_argument("--quick-dt", type=float, default=Q["dt"], help="quick setting: dt / t_c")
    ap.add_argument("--quick-rate", type=float, default=Q["rate"], help="quick setting: gdot / gdot_paper")
    ap.add_argument("--quick-strain-transient", type=float, default=Q["strain_transient"])
    ap.add_argument("--quick-strain-sample", type=float, default=Q["strain_sample"])
    ap.add_argument("--quick-snapshots", type=int, default=Q["snapshots"])
    ap.add_argument("--fixture", default=None, help="with --levers quick: write the test fixture JSON here")
    ap.add_argument(
        "--inputs-snapshot",
        type=Path,
        default=None,
        help="run from this frozen copy of inputs/ (default: freeze the current inputs/ under --work)",
    )
    ap.add_argument("--live-inputs", action="store_true", help="run the live inputs/ (no frozen copy)")
    ap.add_argument("--dry-run", action="store_true", help="print the runs (steps x particles) and stop")
    ap.add_argument("--np", type=int, default=D["np"], help="MPI ranks per simulation (paper scale: 2)")
    ap.add_argument("--table", action="store_true", help="print the markdown table of the CSVs under --out and stop")
    a = ap.parse_args(argv)
    for name, kind in (
        ("dt_values", float),
        ("dt_values_fast", float),
        ("particles", int),
        ("particles_fast", int),
        ("rates", float),
        ("seeds", int),
        ("reference_seeds", int),
    ):
        setattr(a, name, [kind(x) for x in getattr(a, name).split(",")])
    a.levers = [x.strip() for x in a.levers.split(",") if x.strip()]
    for lv in a.levers:
        if lv not in LEVERS:
            ap.error(f"unknown lever {lv!r}; known: {', '.join(LEVERS)}")
    return a


def make_context(a) -> Context:
    """The run cache (decks frozen unless --live-inputs) and the reference settings and label."""
    if a.reference == "paper":
        ref = paper_run()
        label = "paper scale (N=5000, dt=0.01 t_c, paper rate, strain 0.266+0.266)"
        if "particles" in a.levers:
            a.particles = sorted(set(a.particles) | {500, 1000, 2000, 5000})
    else:
        ref = ShearRun(
            n_particles=a.ref_n,
            strain_transient=a.strain_transient,
            strain_sample=a.strain_sample,
            n_snapshots=a.snapshots,
        )
        label = (
            f"affordable reference (NOT paper scale): LAMMPS 2D shear N={a.ref_n}, dt=0.01 t_c, paper rate, "
            f"strain {a.strain_transient:g}+{a.strain_sample:g}, {a.snapshots} snapshots"
        )
    cache = RunCache(a.work, ntasks=a.np, dry=a.dry_run)
    if not a.live_inputs:
        cache.inputs = freeze_inputs(a.work, a.inputs_snapshot)
        cache.inputs_hash = cache.inputs.parent.name
        print(
            f"[speed_accuracy] decks from the frozen copy {cache.inputs} (inputs hash {cache.inputs_hash})", flush=True
        )
    return Context(cache, a.out, ref, label + f"; decks {cache.inputs_hash}", a.n_boot)


def lever_rows(ctx: Context, a, lv: str, ref_rec, ref_smp, ref_q95) -> list[dict]:
    """The rows of one lever (the quick lever also writes its --fixture)."""
    if lv == "ifc":
        steps = tuple(float(x) for x in a.ifc_steps.split(","))
        return ifc_rows(ctx, steps, ref_step=min(steps))
    if lv == "quick":
        rows, fix = quick_rows(ctx, a, ref_rec, ref_smp, ref_q95)
        if a.fixture and fix:
            write_json(Path(a.fixture), fix)
            print(f"[speed_accuracy] wrote {a.fixture}")
        return rows
    if lv == "stability":
        return stability_rows(ctx)
    if lv == "window":
        return [] if ctx.dry else window_rows(ctx, ref_rec, ref_smp, ref_q95)
    return lever_runs(ctx, lv, a, ref_rec, ref_smp, ref_q95)


def report_lever(ctx: Context, lv: str, rows: list[dict]) -> None:
    """``<out>/<lever>.csv`` and ``.png``, and the lever's table on stdout."""
    df = pd.DataFrame(rows)
    write_csv(df, ctx.out / f"{lv}.csv")
    if lv == "stability":
        plot_stability(df, ctx.out / f"{lv}.png")
    else:
        plot_lever(df, lv, ctx.out / f"{lv}.png", ctx.ref_label if lv != "ifc" else "IFC finest grid")
    cols = [
        c
        for c in (
            "label",
            "status",
            "cpu_s",
            "ks_A",
            "ks_delta",
            "ks_alpha",
            "floor_A",
            "floor_delta",
            "floor_alpha",
            "inside_band",
            "inside_seed_band",
            "inertial_number",
            "jammed_fraction",
            "restitution",
            "failure",
        )
        if c in df
    ]
    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.precision", 4):
        print(f"\n== {lv} ==\n{df[cols].to_string(index=False)}", flush=True)


def main(argv=None) -> int:
    a = parse_args(argv)
    if a.table:
        text = markdown_table(a.out)
        print(text)
        atomic.write_text(a.out / "summary.md", text)
        return 0
    a.out.mkdir(parents=True, exist_ok=True)
    ctx = make_context(a)
    ref_rec = ref_smp = None
    ref_q95 = {}
    if any(lv not in ("ifc", "stability") for lv in a.levers):
        ref_rec, ref_smp, ref_q95 = prepare_reference(ctx, a, ctx.ref_label)
    for lv in a.levers:
        rows = lever_rows(ctx, a, lv, ref_rec, ref_smp, ref_q95)
        if not a.dry_run and rows:
            report_lever(ctx, lv, rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
