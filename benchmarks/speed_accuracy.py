#!/usr/bin/env python3
"""Speed against accuracy: one sweep per lever, cost (CPU seconds, measured) against accuracy
(KS distance of P(A), P(delta), P(alpha) to a reference run, with a block-bootstrap noise floor).

    python benchmarks/speed_accuracy.py [--levers timestep,timestep_x10,particles,window,rate,engine,seed,
                                                  ifc,stability]  [--reference affordable|paper] [--np 1]
        [--ref-n 400] [--reference-seeds 1,2] [--strain-transient 0.25] [--strain-sample 0.1] [--snapshots 20]
        [--out results/speed_accuracy] [--work work/speed_accuracy] [--n-boot 200] [--dry-run] [--table]
    python benchmarks/speed_accuracy.py --levers quick --fixture tests/fixtures/speed_accuracy/quick_vs_reference.json
        [--quick-n 400 --quick-dt 0.02 --quick-rate 3 ...]

Writes, for each lever, ``<out>/<lever>.csv`` and ``<out>/<lever>.png`` (temp name + os.replace), and
``<out>/reference.json`` (the reference's summary numbers); ``--table`` prints/writes ``<out>/summary.md``.
Every simulation goes through ``inputs/run.py`` (``run_deck``) and every analysis through
``postproc.pipeline.analyse``; both are cached under ``--work`` (a run is keyed by engine, deck variables
and the hash of the frozen inputs), so a re-run only runs what is new.  The decks are FROZEN into
``<work>/inputs/<hash>/inputs`` at the start of a sweep (they are edited while sweeps run, and an engine
reads its main input lazily); ``--inputs-snapshot`` reuses a frozen copy, ``--live-inputs`` skips it.

Scene.  Every DEM lever uses the simple-shear scene (no gravity, Lees-Edwards in LAMMPS, the cheapest scene
with a steady state).  Run lengths are set in STRAIN: ``steps = strain / (gdot dt)``, gdot = gdot_hat x
rate_factor x (k_n/(rho d_p^3))^(1/2), dt = dt_frac t_c; compression and relaxation keep the decks' default
physical durations -- so a larger timestep or rate really is cheaper for the same sampled strain.

Reference.  ``--reference paper`` = the paper's scale (N = 5000, dt = 0.01 t_c, gdot_hat = 8.23e-6,
2e6 + 2e6 steps = strain 0.266 + 0.266, 20 snapshots; ~2500 CPU s per packing here) -- one command for a
machine that can afford it.  ``--reference affordable`` (default) keeps the paper's dt and rate with
N = --ref-n and the given strains, labelled "affordable reference (NOT paper scale)" everywhere.  With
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
Near-isotropic stress: ``near_isotropic`` flags |A| <= 0.01 (postproc has no flag); reference.json
reports the fraction.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "inputs"))
sys.path.insert(0, str(ROOT / "rules" / "scripts"))

from postproc.scene import analysis_window  # noqa: E402  (the workflow's rule: which grains a scene analyses)
from ifc.figures import save_figure  # noqa: E402
from postproc import cdfs  # noqa: E402

INPUTS = ROOT / "inputs"        # replaced by a frozen copy (freeze_inputs) for a consistent sweep
NTASKS = 1                      # MPI ranks per simulation (--np); CPU seconds count every rank
INPUTS_HASH = "live"


def tree_hash(folder: Path) -> str:
    h = hashlib.sha1()
    for f in sorted(p for p in folder.rglob("*") if p.is_file() and "__pycache__" not in p.parts):
        h.update(str(f.relative_to(folder)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:10]


def freeze_inputs(work: Path, snapshot: Path | None = None) -> Path:
    """Copy inputs/ (decks, includes, launcher, geometry script) to work/inputs/<hash>/inputs and
    run every simulation from there: the decks are being edited while sweeps run, and an engine
    reads its main input lazily.  ``snapshot``: reuse an existing frozen copy (its inputs/ folder)."""
    global INPUTS, INPUTS_HASH
    if snapshot is None:
        hsh = tree_hash(ROOT / "inputs")
        dest = work / "inputs" / hsh / "inputs"
        if not dest.exists():
            tmp = dest.with_name(f"inputs.tmp-{os.getpid()}")
            shutil.copytree(ROOT / "inputs", tmp, ignore=shutil.ignore_patterns("__pycache__"))
            os.replace(tmp, dest)
        snapshot = dest
    snapshot = Path(snapshot).resolve()
    INPUTS, INPUTS_HASH = snapshot, snapshot.parent.name
    sys.modules.pop("run", None)
    sys.path.insert(0, str(snapshot))
    return snapshot

# ----------------------------------------------------------------------------- physics ----
from physics import contact_physics  # noqa: E402  (inputs/physics.py reads inputs/common/physics.in)

_PHYS = contact_physics()
KN_HAT, GN_HAT, MREF, DP = _PHYS.kn_hat, _PHYS.gn_hat, _PHYS.mref, _PHYS.dp
RHO_SPHERE = _PHYS.rho                           # material density of the decks [m/d_p^3]
RHO_AREAL = MREF / (math.pi * DP**2 / 4.0)       # mass per area of a d_p disk [m/d_p^2] (for 2D I)
TC = _PHYS.tc                                    # 2.2355e-3
GDOT_HAT_PAPER = 8.23e-6
GDOT_PAPER = _PHYS.shear_rate(GDOT_HAT_PAPER)    # 5.955e-3

QUANTITIES = ("A", "delta", "alpha")
LEVERS = ("timestep", "timestep_x10", "particles", "particles_x3", "window", "rate", "engine", "seed", "ifc", "stability", "quick")

# canonical (LAMMPS / config.yaml) deck variable -> the name an engine's deck uses
DECK_NAMES_FALLBACK = {
    "lammps": {},
    "liggghts": {"n_particles": "natoms", "steps_transient": "ntransient", "steps_sample": "nsteps",
                 "steps_compress": "ncompress", "gdot_hat": "shear_rate_hat",
                 "dt_max_frac": "dt_frac_max"},
}


def deck_names(engine: str) -> dict:
    """Canonical -> engine deck variable names (the workflow's table when importable)."""
    names = dict(DECK_NAMES_FALLBACK[engine])
    try:
        sys.path.insert(0, str(ROOT / "rules" / "scripts"))
        import workflow_lib  # type: ignore
        names.update(getattr(workflow_lib, "DECK_NAMES", {}).get(engine, {}))
    except Exception:  # the workflow helper is optional here
        pass
    return names


def declared_variables(engine: str, scene: str) -> set[str]:
    """`index` variables declared by inputs/<engine>/in.<scene> and the repository files it includes
    (the workflow's own parser, applied to the frozen copy of inputs/)."""
    sys.path.insert(0, str(ROOT / "rules" / "scripts"))
    import workflow_lib  # type: ignore

    return set(workflow_lib.declared_variables(INPUTS / engine / f"in.{scene}", INPUTS))


# ----------------------------------------------------------------------------- settings ----
@dataclass(frozen=True)
class Settings:
    """One shear simulation.  Strains are shear strains (gdot t); n_snapshots = dumps sampled."""

    engine: str = "lammps"
    n_particles: int = 400
    dt_frac: float = 0.01            # dt / t_c
    rate_factor: float = 1.0         # gdot / gdot_paper
    strain_transient: float = 0.25
    strain_sample: float = 0.1
    n_snapshots: int = 20
    seed: int = 1
    compress_time: float = 50000 * 0.01 * TC   # frictionless compression [sqrt(d_p/g)] (decks' default steps at 0.01 t_c)
    relax_time: float = 10000 * 0.01 * TC      # damped relaxation before shear [sqrt(d_p/g)]

    @property
    def dt(self) -> float:
        return self.dt_frac * TC

    @property
    def gdot(self) -> float:
        return self.rate_factor * GDOT_PAPER

    def steps(self) -> dict:
        per_strain = 1.0 / (self.gdot * self.dt)
        every = max(int(round(self.strain_sample * per_strain / self.n_snapshots)), 10)
        every = int(math.ceil(every / 10.0) * 10)           # LAMMPS fix ave/time samples every 10 steps
        sample = every * self.n_snapshots
        transient = int(math.ceil(self.strain_transient * per_strain / every) * every)
        compress = int(math.ceil(self.compress_time / self.dt / 100.0) * 100)
        relax = int(math.ceil(self.relax_time / self.dt / 100.0) * 100)
        return {"steps_compress": compress, "steps_relax": relax, "steps_transient": transient,
                "steps_sample": sample, "dump_every": every}

    def deck_vars(self) -> dict:
        """Canonical deck variables (renamed per engine in engine_vars)."""
        s = self.steps()
        v = {"n_particles": self.n_particles, "dt_frac": self.dt_frac,
             "gdot_hat": GDOT_HAT_PAPER * self.rate_factor, "seed": self.seed, **s}
        if self.dt_frac > 0.05:
            v["allow_large_timestep"] = "true"
            v["dt_max_frac"] = 10.0
        if self.engine == "lammps":
            v["series_every"] = min(1000, s["dump_every"])
            v["thermo_every"] = max(s["dump_every"], 1000)
        else:
            v["check_every"] = min(2000, s["dump_every"])
            v["thermo_every"] = max(s["dump_every"], 2000)
        return v

    def engine_vars(self) -> dict:
        names = deck_names(self.engine)
        declared = declared_variables(self.engine, "shear")
        out, missing = {}, []
        for k, val in self.deck_vars().items():
            name = k if k in declared else names.get(k, k)
            if name not in declared:
                missing.append(f"{k} (-> {name})")
                continue
            out[name] = val
        essential = {"n_particles", "dt_frac", "gdot_hat", "steps_transient", "steps_sample", "dump_every"}
        bad = [m for m in missing if m.split()[0] in essential]
        if bad:
            raise SystemExit(f"speed_accuracy: inputs/{self.engine}/in.shear declares no variable for "
                             f"{', '.join(bad)}; cannot set up the sweep")
        return out

    def steps_total(self) -> int:
        s = self.steps()
        return s["steps_compress"] + s["steps_relax"] + s["steps_transient"] + s["steps_sample"]

    def key(self) -> str:
        blob = json.dumps({"engine": self.engine, "scene": "shear", "vars": self.engine_vars(),
                           "inputs": INPUTS_HASH}, sort_keys=True)
        return f"{self.engine}-shear-N{self.n_particles}-{hashlib.sha1(blob.encode()).hexdigest()[:10]}"


def paper_reference() -> Settings:
    """The paper's scale: N = 5000, dt = 0.01 t_c, paper rate, 2e6 + 2e6 steps, 20 snapshots."""
    strain = 2.0e6 * GDOT_PAPER * 0.01 * TC
    return Settings(n_particles=5000, strain_transient=strain, strain_sample=strain, n_snapshots=20)


def inertial_number(gdot: float, pressure_2d: float) -> float:
    """I = gdot d sqrt(rho / P) in 2D: P = force per length [m g], rho = disk areal density 4/pi [m/d_p^2]."""
    if not (pressure_2d > 0):
        return float("nan")
    return gdot * DP * math.sqrt(RHO_AREAL / pressure_2d)


# ------------------------------------------------------------------------------- runs ----
def _atomic_json(path: Path, obj) -> None:
    """Write ``obj`` as JSON to ``path`` through a temp file in the same folder and a rename (the temp
    file is removed if writing fails)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp_", suffix=".json", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(obj, fh, indent=2, default=float)
            fh.write("\n")
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def failure_kind(message: str) -> str:
    """Which detector caught a failed run (for the CSV 'failure' column)."""
    m = message.split("; outputs kept in")[0].split(" outputs kept in")[0]
    if "Unmatched" in m or ("engine error" in m and "DECK_FAILED" not in m and "deck reported" not in m):
        return "engine ERROR: " + m.split("engine error:")[-1].strip()[:80] if "engine error" in m else "engine ERROR"
    if "timestep" in m and ("dt_max_frac" in m or "dt_frac_max" in m):
        return "static guard: dt above the deck's limit"
    if "overlap" in m and "DECK_FAILED" in m or "deck reported: overlap" in m:
        return "deck check: overlap above overlap_max"
    if "unstable run halted" in m:
        hit = []
        ke = re.search(r"KE/particle=([-+0-9.eE]+) > ke_max=([-+0-9.eE]+)", m)
        ov = re.search(r"overlap \|f_n\|/k_n=([-+0-9.eE]+) > overlap_max=([-+0-9.eE]+)", m)
        if ke and float(ke.group(1)) > float(ke.group(2)):
            hit.append(f"KE/particle {float(ke.group(1)):.3g} > {float(ke.group(2)):g}")
        if ov and float(ov.group(1)) > float(ov.group(2)):
            hit.append(f"overlap {float(ov.group(1)):.3g} d_p > {float(ov.group(2)):g}")
        at = re.search(r"halted at step (\d+)", m)
        return ("deck guard (fix halt) at step " + (at.group(1) if at else "?") + ": "
                + ("; ".join(hit) if hit else "lost atoms"))
    if "lost" in m.lower():
        return "lost particles"
    if "speed" in m:
        return "deck check: particle speed above vmax_fail"
    if "non-finite" in m:
        return "run.py: NaN/inf thermo"
    if "engine error" in m:
        return "engine ERROR"
    if "DECK_DONE" in m:
        return "run.py: no DECK_DONE"
    return "other"


def run_sim(st: Settings, work: Path, dry: bool = False) -> dict:
    """Run (or reuse) one simulation; returns its record (status, cpu_s, wall_s, dir, failure)."""
    from run import DeckError, run_deck  # inputs/run.py
    key = st.key()
    rec_path = work / "runs" / f"{key}.record.json"
    if rec_path.exists():
        return json.loads(rec_path.read_text())
    out = work / "runs" / key
    rec = {"key": key, "settings": asdict(st), "vars": st.engine_vars(), "steps_total": st.steps_total(),
           "dir": str(out)}
    if dry:
        print(f"[dry] {key}: {st.steps_total()} steps x {st.n_particles} particles")
        return {**rec, "status": "dry"}
    print(f"[speed_accuracy] run {key}: N={st.n_particles} dt={st.dt_frac} t_c rate x{st.rate_factor} "
          f"{st.steps_total()} steps", flush=True)
    rec["inputs"] = str(INPUTS)
    rec["ntasks"] = NTASKS
    rec["inputs_hash"] = INPUTS_HASH
    c0, t0 = _children_cpu(), time.time()
    try:
        meta = run_deck(st.engine, "shear", out, rec["vars"], ntasks=NTASKS, quiet=True)
        rec.update(status="ok", deck_meta=meta.get("deck_meta", {}))
    except DeckError as exc:
        msg = str(exc)
        rec.update(status="failed", failure=msg[:600], failure_kind=failure_kind(msg))
        failed = out.with_name(out.name + ".failed")
        log = failed / "log.engine"
        if log.exists():
            rec["log_tail"] = log.read_text(errors="replace").splitlines()[-6:]
        shutil.rmtree(failed, ignore_errors=True)
    rec["cpu_s"] = _children_cpu() - c0
    rec["wall_s"] = time.time() - t0
    print(f"[speed_accuracy]   -> {rec['status']} cpu {rec['cpu_s']:.1f} s wall {rec['wall_s']:.1f} s"
          + (f" ({rec['failure_kind']})" if rec["status"] == "failed" else ""), flush=True)
    _atomic_json(rec_path, rec)
    return rec


def _dump_files(d: Path, prefix: str) -> list[str]:
    files = list(d.glob(f"{prefix}.*.dump"))
    return [str(f) for f in sorted(files, key=lambda f: int(f.name.split(".")[1]))]


def analyse_run(rec: dict, work: Path) -> Path:
    """postproc analysis of one run (cached); returns the analysis dir."""
    from postproc.pipeline import Options, analyse
    adir = work / "analysis" / rec["key"]
    if (adir / "summary.json").exists():
        return adir
    d = Path(rec["dir"])
    meta = json.loads((d / "meta.json").read_text())
    dm = meta.get("deck_meta", {})
    layout = "lammps" if dm.get("pair_columns") else "liggghts"
    opts = Options(layout=layout, dim=2, case=rec["key"], n_boot=20, mu=0.5,
                   pair_keywords=dm.get("pair_keywords"), pair_columns=dm.get("pair_columns"))
    c0 = time.process_time()
    analyse(_dump_files(d, "pairs"), _dump_files(d, "atoms"), str(adir), opts)
    _atomic_json(adir / "cpu.json", {"analysis_cpu_s": time.process_time() - c0})
    return adir


# --------------------------------------------------------------------------- statistics ----
@dataclass
class Samples:
    """Per-snapshot fine-grid cumulative counts for A, delta, alpha of one run."""

    snapshots: np.ndarray                          # (S,) timesteps
    counts: dict = field(default_factory=dict)     # quantity -> (S, G+1) histogram counts

    def subset(self, idx) -> "Samples":
        idx = np.asarray(idx)
        return Samples(self.snapshots[idx], {q: c[idx] for q, c in self.counts.items()})

    def n(self, q: str) -> int:
        return int(self.counts[q].sum())

    def cdf(self, q: str) -> np.ndarray:
        c = self.counts[q].sum(axis=0)
        return np.cumsum(c)[:-1] / max(c.sum(), 1)

    def boot_q95(self, q: str, n_boot: int, seed: int = 0) -> float:
        """95th percentile of KS(bootstrap replicate, pooled ECDF), snapshots resampled as blocks."""
        C = self.counts[q].astype(float)
        S = len(C)
        if S < 2:
            return float("nan")
        w = np.random.default_rng(seed).multinomial(S, np.full(S, 1.0 / S), size=n_boot).astype(float)
        rep = w @ C                                               # (B, G+1)
        tot = rep.sum(axis=1, keepdims=True)
        F = np.cumsum(rep, axis=1)[:, :-1] / np.maximum(tot, 1)
        ks = np.abs(F - self.cdf(q)[None, :]).max(axis=1)
        return float(np.percentile(ks, 95))

    def quantile(self, q: str, p: float) -> float:
        F = self.cdf(q)
        e = cdfs.FINE_EDGES[q]
        k = int(np.searchsorted(F, p, side="left"))
        if k <= 0 or k >= len(e):
            return float(e[min(max(k, 0), len(e) - 1)])
        return float(e[k - 1] + (p - F[k - 1]) / max(F[k] - F[k - 1], 1e-300) * (e[k] - e[k - 1]))


def load_samples(adir: Path, window: tuple[float, float] | None = None) -> Samples:
    """Fine-grid counts per snapshot from particles/contacts.parquet.  ``window`` (lo, hi), from
    postproc.scene.analysis_window: drop particles with y outside it (e.g. the LIGGGHTS shear's rough-wall
    grains) and every contact touching one -- what postproc's --y-window does, applied here too so that
    analyses made without it (cached ones) give the same samples."""
    P = pd.read_parquet(adir / "particles.parquet", columns=["snapshot", "id", "y", "A", "rattler"])
    Cn = pd.read_parquet(adir / "contacts.parquet", columns=["snapshot", "i", "j", "delta", "alpha"])
    if window is not None:
        out_of = (P["y"] < window[0]) | (P["y"] > window[1])
        wall = P.loc[out_of, ["snapshot", "id"]]
        P = P[~out_of]
        for col in ("i", "j"):
            m = Cn.merge(wall, left_on=["snapshot", col], right_on=["snapshot", "id"], how="left",
                         indicator=True)["_merge"].to_numpy() == "both"
            Cn = Cn[~m]
    P = P[~P["rattler"].astype(bool)]
    snaps = np.unique(np.concatenate([P["snapshot"].unique(), Cn["snapshot"].unique()]))
    out = Samples(snaps)
    for q, df in (("A", P), ("delta", Cn), ("alpha", Cn)):
        g = {s: v[q].to_numpy() for s, v in df.groupby("snapshot")}
        out.counts[q] = np.stack([cdfs.fine_counts(g.get(s, np.zeros(0)), q) for s in snaps])
    return out


ISOTROPY_TOL = 0.01


def near_isotropic(sigma1: np.ndarray, sigma2: np.ndarray, tol: float = ISOTROPY_TOL) -> np.ndarray:
    """(n,) bool: principal stresses too close for a meaningful axis, |sigma1 - sigma2| <=
    tol |sigma1 + sigma2| (i.e. |A| <= tol).  With relative stress errors e the axis moves by
    ~e/|A| rad; tol = 0.01 matches the ~1 % error of LAMMPS' dumped tangential force (postproc
    README), so an unflagged beta is good to ~1 rad * e/tol ~ a degree or better.  postproc has no
    such flag (yet); this is the driver's own screen and the fraction is reported."""
    s1, s2 = np.asarray(sigma1, float), np.asarray(sigma2, float)
    return np.abs(s1 - s2) <= tol * np.abs(s1 + s2)


def isotropic_fraction(adir: Path, tol: float = ISOTROPY_TOL) -> float:
    P = pd.read_parquet(adir / "particles.parquet", columns=["sigma1", "sigma2", "rattler"])
    P = P[~P["rattler"].astype(bool)]
    return float(near_isotropic(P["sigma1"].to_numpy(), P["sigma2"].to_numpy(), tol).mean()) if len(P) else float("nan")


def ks(a: Samples, b: Samples, q: str) -> float:
    return float(np.abs(a.cdf(q) - b.cdf(q)).max())


def sampled_pressures(rec: dict) -> np.ndarray:
    """2D pressure rows of stress.txt inside the sampled window (see mean_pressure)."""
    f = Path(rec["dir"]) / "stress.txt"
    if not f.exists():
        return np.zeros(0)
    rows = [ln.split() for ln in f.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    arr = np.array([[float(x) for x in r] for r in rows if len(r) >= 6]) if rows else np.zeros((0, 6))
    if not len(arr):
        return np.zeros(0)
    st = Settings(**rec["settings"])
    if st.engine == "lammps":
        sel = arr[arr[:, 0] > st.steps()["steps_transient"]]
        return 0.5 * (sel[:, 6] + sel[:, 7])
    sel = arr[arr[:, 2] > st.strain_transient * 0.999]
    return 0.5 * (sel[:, 3] + sel[:, 4])


JAMMED_PRESSURE = 100.0   # [m g / d_p]: I < 1e-3 at the paper rate needs P > 41; flowing phases sit at P ~ 0.1-20


def jammed_fraction(rec: dict) -> float:
    """Fraction of the sampled window with 2D pressure above JAMMED_PRESSURE (the packing carries a
    jammed network); the shear scene at N ~ 400 alternates between jammed and flowing phases."""
    p = sampled_pressures(rec)
    return float(np.mean(p > JAMMED_PRESSURE)) if len(p) else float("nan")


def mean_pressure(rec: dict) -> float:
    """Mean 2D pressure (force per length, compression positive) over the sampled window, from
    stress.txt (LAMMPS: (P_xx+P_yy)/2 with kinetic part; LIGGGHTS: (pxx+pyy)/2)."""
    f = Path(rec["dir"]) / "stress.txt"
    if not f.exists():
        return float("nan")
    lines = [ln for ln in f.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    if not lines:
        return float("nan")
    arr = np.array([[float(x) for x in ln.split()] for ln in lines if len(ln.split()) >= 6])
    ts = rec["settings"]
    st = Settings(**ts)
    t0 = st.steps()["steps_transient"]
    if rec["settings"]["engine"] == "lammps":         # step strain phi Pc_xx Pc_yy Pc_xy P_xx P_yy ...
        sel = arr[arr[:, 0] > t0]
        return float(np.mean(0.5 * (sel[:, 6] + sel[:, 7]))) if len(sel) else float("nan")
    sel = arr[arr[:, 2] > st.strain_transient * 0.999]  # step time strain pxx pyy pxy ...
    return float(np.mean(0.5 * (sel[:, 3] + sel[:, 4]))) if len(sel) else float("nan")


# ------------------------------------------------------------------------------- levers ----
@dataclass
class Context:
    work: Path
    out: Path
    ref: Settings
    ref_label: str
    n_boot: int
    dry: bool
    _cache: dict = field(default_factory=dict)
    seed_scatter: dict = field(default_factory=dict)   # q -> KS(reference, same settings with seed 2)
    base: Settings | None = None     # lever base settings when they differ from the comparison target
    pooled: bool = False             # the reference samples pool several seeds

    def samples(self, rec: dict) -> Samples:
        k = rec["key"]
        if k not in self._cache:
            adir = analyse_run(rec, self.work)
            self._cache[k] = load_samples(adir, analysis_window(rec.get("deck_meta") or {}))
        return self._cache[k]

    def analysis_cpu(self, rec: dict) -> float:
        f = self.work / "analysis" / rec["key"] / "cpu.json"
        return json.loads(f.read_text())["analysis_cpu_s"] if f.exists() else float("nan")


def _row(ctx: Context, lever: str, label: str, value, st: Settings, rec: dict, smp: Samples | None,
         ref_smp: Samples | None, ref_q95: dict, cost_kind="measured", cpu=None, note="") -> dict:
    row = {"lever": lever, "label": label, "value": value, "engine": st.engine, "scene": "shear",
           "n_particles": st.n_particles, "dt_frac": st.dt_frac, "rate_factor": st.rate_factor,
           "gdot": st.gdot, "strain_transient": st.strain_transient, "strain_sample": st.strain_sample,
           "n_snapshots": st.n_snapshots, "steps_total": st.steps_total(),
           "status": rec.get("status", "?"), "failure": failure_kind(rec["failure"]) if rec.get("failure") else "",
           "failure_message": rec.get("failure", ""),
           "cpu_s": rec.get("cpu_s", float("nan")) if cpu is None else cpu, "cost_kind": cost_kind,
           "wall_s": rec.get("wall_s", float("nan")) if cost_kind == "measured" else float("nan"),
           "analysis_cpu_s": ctx.analysis_cpu(rec) if rec.get("status") == "ok" else float("nan"),
           "reference": ctx.ref_label, "note": note}
    if rec.get("status") == "ok":
        P = mean_pressure(rec)
        row["pressure_2d"] = P
        row["inertial_number"] = inertial_number(st.gdot, P)
        row["jammed_fraction"] = jammed_fraction(rec)
    inside = smp is not None
    for q in QUANTITIES:
        if smp is None or ref_smp is None:
            row.update({f"ks_{q}": float("nan"), f"floor_{q}": float("nan"), f"ref_floor_{q}": ref_q95.get(q)})
            continue
        qc = smp.boot_q95(q, ctx.n_boot, seed=1)
        k = ks(smp, ref_smp, q)
        fl = math.sqrt(qc**2 + ref_q95[q]**2) if np.isfinite(qc) else ref_q95[q]
        row.update({f"ks_{q}": k, f"floor_{q}": fl, f"ref_floor_{q}": ref_q95[q], f"n_{q}": smp.n(q),
                    f"{q}50": smp.quantile(q, 0.5)})
        inside = inside and k <= fl
    row["inside_band"] = bool(inside) if smp is not None else False
    if ctx.seed_scatter and smp is not None and ref_smp is not None:
        ok = True
        for q in QUANTITIES:
            row[f"seed_scatter_{q}"] = ctx.seed_scatter[q]
            ok = ok and row[f"ks_{q}"] <= max(row[f"floor_{q}"], ctx.seed_scatter[q])
        row["inside_seed_band"] = bool(ok)
    return row


def reference(ctx: Context):
    rec = run_sim(ctx.ref, ctx.work, ctx.dry)
    if ctx.dry:
        return rec, None, {}
    if rec["status"] != "ok":
        raise SystemExit(f"speed_accuracy: the reference run failed: {rec.get('failure')}")
    smp = ctx.samples(rec)
    q95 = {q: smp.boot_q95(q, ctx.n_boot, seed=0) for q in QUANTITIES}
    return rec, smp, q95


def write_reference_json(ctx: Context, rec, smp: Samples, q95: dict) -> None:
    summ = {"label": ctx.ref_label, "settings": asdict(ctx.ref), "deck_vars": rec["vars"],
            "cpu_s": rec["cpu_s"], "wall_s": rec["wall_s"], "snapshots": int(len(smp.snapshots)),
            "pressure_2d": mean_pressure(rec), "inertial_number": inertial_number(ctx.ref.gdot, mean_pressure(rec)),
            "jammed_fraction": jammed_fraction(rec),
            "near_isotropic_fraction": isotropic_fraction(ctx.work / "analysis" / rec["key"]),
            "near_isotropic_rule": f"|A| <= {ISOTROPY_TOL} (speed_accuracy.near_isotropic; postproc has no flag)",
            "seed_scatter_ks": ctx.seed_scatter or None,
            "quantities": {}}
    for q in QUANTITIES:
        summ["quantities"][q] = {"n": smp.n(q), "q95_boot_ks": q95[q],
                                 "quantiles": {str(p): smp.quantile(q, p) for p in (0.1, 0.25, 0.5, 0.75, 0.9)}}
    _atomic_json(ctx.out / "reference.json", summ)


def sweep_settings(ctx: Context, lever: str, args) -> list[tuple[str, float, Settings]]:
    r = ctx.base or ctx.ref
    if lever == "timestep":
        return [(f"dt={v:g} t_c", v, replace(r, dt_frac=v)) for v in args.dt_values]
    if lever == "timestep_x10":
        base = replace(r, rate_factor=args.engine_rate)
        return [(f"dt={v:g} t_c (rate x{args.engine_rate:g})", v, replace(base, dt_frac=v)) for v in args.dt_values_fast]
    if lever == "particles":
        return [(f"N={n}", n, replace(r, n_particles=n)) for n in args.particles]
    if lever == "rate":
        return [(f"rate x{f:g}", f, replace(r, rate_factor=f)) for f in args.rates]
    if lever == "particles_x3":
        return [(f"N={n} (rate x{args.particles_rate:g})", n, replace(r, n_particles=n, rate_factor=args.particles_rate))
                for n in args.particles_fast]
    if lever == "seed":
        return [(f"seed {k}", k, replace(r, seed=k)) for k in args.seeds]
    if lever == "engine":
        base = replace(r, rate_factor=args.engine_rate)
        return [(f"LAMMPS 2D (Lees-Edwards), rate x{args.engine_rate:g}", 0, base),
                (f"LIGGGHTS monolayer (rough walls), rate x{args.engine_rate:g}", 1, replace(base, engine="liggghts"))]
    raise ValueError(lever)


def lever_runs(ctx: Context, lever: str, args, ref_rec, ref_smp, ref_q95) -> list[dict]:
    rows = []
    if lever == "timestep_x10":
        # compared with the dt = 0.01 t_c run at the same (faster) rate, not with the x1 reference
        base = replace(ctx.base or ctx.ref, rate_factor=args.engine_rate)
        ref_rec = run_sim(base, ctx.work, ctx.dry)
        if ctx.dry:
            ref_smp, ref_q95 = None, {}
        else:
            ref_smp = ctx.samples(ref_rec)
            ref_q95 = {q: ref_smp.boot_q95(q, ctx.n_boot, seed=0) for q in QUANTITIES}
    for label, value, st in sweep_settings(ctx, lever, args):
        if lever == "timestep" and sum(1 for x in rows if x["status"] == "failed" and x["value"] < value) >= 2:
            rows.append({"lever": lever, "label": label, "value": value, "status": "skipped",
                         "note": "two smaller timesteps already failed", "cpu_s": float("nan")})
            continue
        is_base = st == ctx.ref or (lever == "timestep_x10" and st.dt_frac == 0.01)
        rec = ref_rec if (is_base and ctx.base is None) else run_sim(st, ctx.work, ctx.dry)
        if ctx.dry:
            continue
        smp = ctx.samples(rec) if rec["status"] == "ok" else None
        note = ("seed 1 of the pooled reference" if ctx.pooled else "the reference itself") if is_base else ""
        if lever == "timestep_x10" and not is_base:
            note = f"compared with dt=0.01 t_c at rate x{args.engine_rate:g}"
        if lever == "seed" and st != ctx.ref:
            note = "same settings, another random packing: the run-to-run scatter the bootstrap floor should cover"
        if lever == "engine" and st.engine == "liggghts":
            note = ("LIGGGHTS shear is driven by rough walls (its Lees-Edwards loses particles), LAMMPS by "
                    "Lees-Edwards; wall grains excluded")
        rows.append(_row(ctx, lever, label, value, st, rec, smp, ref_smp, ref_q95, note=note))
    if lever == "particles_x3" and len(rows) >= 2 and all(x["status"] == "ok" for x in rows):
        sts = [x[2] for x in sweep_settings(ctx, lever, args)]
        base_rec, big_rec = run_sim(sts[0], ctx.work), run_sim(sts[-1], ctx.work)
        smp_b, smp_g = ctx.samples(base_rec), ctx.samples(big_rec)
        q95_b = {q: smp_b.boot_q95(q, ctx.n_boot, seed=0) for q in QUANTITIES}
        rows.append(_row(ctx, lever, f"N={sts[-1].n_particles} vs N={sts[0].n_particles} (same rate)", -1, sts[-1],
                         big_rec, smp_g, smp_b, q95_b, note="KS between the two particle counts at the same settings"))
    if lever == "engine" and len(rows) == 2 and rows[1]["status"] == "ok" and rows[0]["status"] == "ok":
        rows[1]["speed_ratio_vs_lammps"] = rows[1]["cpu_s"] / rows[0]["cpu_s"]
        # LIGGGHTS against LAMMPS at the SAME settings (not against the x1 reference)
        st_l, st_g = [x[2] for x in sweep_settings(ctx, lever, args)]
        rec_l, rec_g = run_sim(st_l, ctx.work), run_sim(st_g, ctx.work)
        smp_l, smp_g = ctx.samples(rec_l), ctx.samples(rec_g)
        q95_l = {q: smp_l.boot_q95(q, ctx.n_boot, seed=0) for q in QUANTITIES}
        pair = _row(ctx, "engine", "LIGGGHTS vs LAMMPS (same settings)", 2, st_g, rec_g, smp_g, smp_l, q95_l,
                    note="KS between the two engines; floor = both runs' bootstrap q95 combined")
        pair["speed_ratio_vs_lammps"] = rows[1]["speed_ratio_vs_lammps"]
        rows.append(pair)
    return rows


def window_rows(ctx: Context, ref_rec, ref_smp: Samples, ref_q95) -> list[dict]:
    """Analysis window (first k snapshots) and number of snapshots (every m-th) from the reference run."""
    rows = []
    own = ctx.samples(ref_rec)          # subsets of the (first) reference run itself
    S = len(own.snapshots)
    st = ctx.ref
    s = st.steps()
    per_snap = s["dump_every"]
    fixed = s["steps_compress"] + s["steps_relax"] + s["steps_transient"]
    tot = fixed + s["steps_sample"]
    for k in sorted({1, 2, 3, 5, 10, S // 2, S}):
        if k < 1 or k > S:
            continue
        sub = own.subset(np.arange(k))
        steps = fixed + (k - 1) * per_snap
        cpu = ref_rec["cpu_s"] * steps / tot
        strain = (k - 1) * per_snap * st.gdot * st.dt
        stk = replace(st, strain_sample=strain, n_snapshots=k)
        rows.append(_row(ctx, "window", f"first {k} snapshots (strain {strain:.3g})", k, stk, ref_rec, sub,
                         ref_smp, ref_q95, cost_kind="prorated", cpu=cpu,
                         note="subset of the (first) reference run, which is part of the reference: KS biased low"))
    for m in (2, 4, 5, 10):
        idx = np.arange(0, S, m)
        if len(idx) < 2 or m >= S:
            continue
        sub = own.subset(idx)
        stm = replace(st, n_snapshots=len(idx))
        rows.append(_row(ctx, "snapshots", f"every {m}th snapshot ({len(idx)} of {S})", len(idx), stm, ref_rec,
                         sub, ref_smp, ref_q95, cost_kind="prorated", cpu=ref_rec["cpu_s"],
                         note="same window, thinned; dumps cost little, so CPU = the reference's"))
    return rows


def ifc_rows(ctx: Context, steps=(5.0, 2.0, 1.0, 0.5), ref_step=0.5) -> list[dict]:
    """IFC grid step and method: time `python -m ifc` and KS of the 'both' CDFs to the finest grid.
    Reuses benchmarks/out/ifc_bench results only through the same CLI (the model is deterministic:
    no bootstrap floor)."""
    runs = []
    for method in ("exact", "bruteforce"):
        for s in steps:
            if method == "bruteforce" and s < 2:
                continue
            d = ctx.work / "ifc" / f"{method}-{s:g}"
            rec_f = d / "record.json"
            if not rec_f.exists():
                if ctx.dry:
                    print(f"[dry] ifc {method} step {s}")
                    continue
                tmp = d.with_name(d.name + ".tmp")
                shutil.rmtree(tmp, ignore_errors=True)
                tmp.mkdir(parents=True)
                c0, t0 = _children_cpu(), time.time()
                subprocess.run([sys.executable, "-m", "ifc", "--step", str(s), "--out", str(tmp), "--method", method,
                                "--no-figures"], check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
                _atomic_json(tmp / "record.json", {"cpu_s": _children_cpu() - c0, "wall_s": time.time() - t0})
                shutil.rmtree(d, ignore_errors=True)
                os.replace(tmp, d)
            runs.append((method, s, d))
    if ctx.dry:
        return []
    tables = {(m, s): pd.read_csv(d / "distributions.csv") for m, s, d in runs}
    ref = tables.get(("exact", ref_step))
    rows = []
    for (m, s), t in tables.items():
        rec = json.loads((ctx.work / "ifc" / f"{m}-{s:g}" / "record.json").read_text())
        row = {"lever": "ifc", "label": f"{m} step {s:g} deg", "value": s, "method": m, "status": "ok",
               "cpu_s": rec["cpu_s"], "wall_s": rec["wall_s"], "cost_kind": "measured",
               "reference": f"IFC exact, step {ref_step:g} deg (nodes/centred default of python -m ifc)",
               "note": "deterministic model: no bootstrap floor; KS on the histogram CDFs of set 'both'"}
        for q in QUANTITIES:
            a = t[(t.constraint == "both") & (t.quantity == q)]
            b = ref[(ref.constraint == "both") & (ref.quantity == q)]
            grid = np.union1d(a.bin_hi.to_numpy(), b.bin_hi.to_numpy())
            fa = np.interp(grid, a.bin_hi, a.cdf, left=0, right=1)
            fb = np.interp(grid, b.bin_hi, b.cdf, left=0, right=1)
            row[f"ks_{q}"] = float(np.abs(fa - fb).max())
            row[f"floor_{q}"] = float("nan")
        rows.append(row)
    rows += ifc_bench_rows()
    return rows


def ifc_bench_rows(path: Path = ROOT / "benchmarks" / "out" / "ifc_bench.json", ref_key: str | None = None) -> list[dict]:
    """Reuse benchmarks/ifc_bench.py's output (issue 2): set 'both', CPU s per method and grid (exact,
    FFT, brute force -- extrapolated where marked -- and Monte Carlo sampling), KS of P(delta), P(alpha)
    (1 deg bins) against its finest exact grid.  Empty when the benchmark has not been run."""
    if not path.exists():
        return []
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
        row = {"lever": "ifc", "label": f"ifc_bench {key}", "value": key, "method": f"{method} (ifc_bench)",
               "status": "ok", "cpu_s": float(b["cpu"]), "cost_kind": "measured (ifc_bench.py)" +
               (", extrapolated" if b.get("extrapolated") else ""),
               "reference": f"ifc_bench {ref_key}", "ks_A": float("nan"), "floor_A": float("nan"),
               "note": "from benchmarks/out/ifc_bench.json (issue 2), set 'both', 1 deg bins"}
        for q in ("delta", "alpha"):
            if q in b and q in ref:
                fa = np.cumsum(b[q]) / max(np.sum(b[q]), 1e-300)
                fb = np.cumsum(ref[q]) / max(np.sum(ref[q]), 1e-300)
                n = min(len(fa), len(fb))
                row[f"ks_{q}"] = float(np.abs(fa[:n] - fb[:n]).max())
            else:
                row[f"ks_{q}"] = float("nan")
            row[f"floor_{q}"] = float("nan")
        rows.append(row)
    return rows


STABILITY_DT = (0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7)
COLLISION_DT = (0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.62, 0.64, 0.66, 0.7, 0.8)


def collision_run(engine: str, dt_frac: float, work: Path) -> dict:
    """Two-body head-on collision at dt_frac (override on): restitution and contact duration from
    collision.txt; the damped spring of one contact is stable only for dt < ~2/omega_0."""
    from run import DeckError, run_deck
    out = work / "collision" / f"{engine}-dt{dt_frac:g}"
    rec_f = out.with_name(out.name + ".record.json")
    if rec_f.exists():
        return json.loads(rec_f.read_text())
    v = {"dt_frac": dt_frac}
    declared = declared_variables(engine, "collision")
    v.update(allow_large_timestep="true", dt_max_frac=10.0, dt_frac_max=10.0)
    v = {k: x for k, x in v.items() if k in declared}
    rec = {"engine": engine, "dt_frac": dt_frac, "vars": v}
    c0 = _children_cpu()
    try:
        run_deck(engine, "collision", out, v, ntasks=1, quiet=True)
        arr = np.loadtxt(out / "collision.txt", comments="#", ndmin=2)
        vrel = arr[:, 4] - arr[:, 5]                    # v1 - v2 (> 0 approaching)
        force = arr[:, 6]
        touching = np.abs(force) > 0
        rec["status"] = "ok"
        rec["restitution"] = float(-vrel[-1] / vrel[0]) if vrel[0] != 0 else float("nan")
        rec["steps_in_contact"] = int(touching.sum())
        rec["contact_time_tc"] = float(touching.sum() * dt_frac)
    except (DeckError, OSError, ValueError) as exc:
        rec.update(status="failed", failure=str(exc)[:400], failure_kind=failure_kind(str(exc)))
        shutil.rmtree(out.with_name(out.name + ".failed"), ignore_errors=True)
    rec["cpu_s"] = _children_cpu() - c0
    shutil.rmtree(out, ignore_errors=True)
    _atomic_json(rec_f, rec)
    return rec


def stability_rows(ctx: Context, engines=("lammps", "liggghts"), n: int = 100) -> list[dict]:
    """Where each engine's shear deck fails: a tiny packing (n grains) over the same physical time
    at each dt, override on; plus the two-body collision (restitution against dt)."""
    rows = []
    for engine in engines:
        first_fail = None
        for dt in STABILITY_DT:
            st = Settings(engine=engine, n_particles=n, dt_frac=dt, strain_transient=0.004, strain_sample=0.002,
                          n_snapshots=2)
            if first_fail is not None and dt > first_fail + 0.11:
                break
            rec = run_sim(st, ctx.work, ctx.dry)
            if ctx.dry:
                continue
            if rec["status"] == "failed" and first_fail is None:
                first_fail = dt
            rows.append({"lever": "stability", "label": f"{engine} shear N={n} dt={dt:g} t_c", "engine": engine,
                         "scene": "shear", "n_particles": n, "dt_frac": dt, "value": dt,
                         "steps_total": st.steps_total(), "status": rec["status"],
                         "failure": failure_kind(rec["failure"]) if rec.get("failure") else "",
                         "failure_message": rec.get("failure", ""), "cpu_s": rec.get("cpu_s"),
                         "wall_s": rec.get("wall_s"), "cost_kind": "measured",
                         "note": "same physical time (compression + relaxation + strain 0.006 at the paper rate) at every dt"})
        for dt in COLLISION_DT:
            if ctx.dry:
                break
            rec = collision_run(engine, dt, ctx.work)
            rows.append({"lever": "stability", "label": f"{engine} collision dt={dt:g} t_c", "engine": engine,
                         "scene": "collision", "n_particles": 2, "dt_frac": dt, "value": dt,
                         "status": rec["status"], "failure": rec.get("failure_kind", ""),
                         "failure_message": rec.get("failure", ""), "cpu_s": rec.get("cpu_s"),
                         "restitution": rec.get("restitution"), "contact_time_tc": rec.get("contact_time_tc"),
                         "steps_in_contact": rec.get("steps_in_contact"), "cost_kind": "measured",
                         "note": "theory e = exp(-gamma_n t_c / 2) = %.5f, contact time 1 t_c" %
                                 math.exp(-GN_HAT * TC / 2)})
    return rows


def plot_stability(df: pd.DataFrame, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    for k, (engine, g) in enumerate(df[df.scene == "shear"].groupby("engine")):
        okm = g.status == "ok"
        a1.scatter(g.dt_frac[okm], np.full(okm.sum(), k), marker="o", c="g", label="ran" if k == 0 else None)
        a1.scatter(g.dt_frac[~okm], np.full((~okm).sum(), k), marker="x", c="r", s=60,
                   label="stopped by deck check" if k == 0 else None)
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


def quick_settings(a) -> Settings:
    return Settings(n_particles=a.quick_n, dt_frac=a.quick_dt, rate_factor=a.quick_rate,
                    strain_transient=a.quick_strain_transient, strain_sample=a.quick_strain_sample,
                    n_snapshots=a.quick_snapshots)


def quick_rows(ctx: Context, a, ref_rec, ref_smp, ref_q95) -> tuple[list[dict], dict]:
    """Run the quick settings and compare with the reference; returns (rows, fixture dict)."""
    st = quick_settings(a)
    rec = run_sim(st, ctx.work, ctx.dry)
    if ctx.dry:
        return [], {}
    smp = ctx.samples(rec) if rec["status"] == "ok" else None
    rows = [_row(ctx, "quick", "reference" + (" (pooled seeds)" if ctx.pooled else ""), 0, ctx.ref, ref_rec, ref_smp,
                 ref_smp, ref_q95, note="the reference"),
            _row(ctx, "quick", "quick", 1, st, rec, smp, ref_smp, ref_q95, note="the quick preset (shear)")]
    qrow = rows[1]
    probs = (0.1, 0.25, 0.5, 0.75, 0.9)
    fix = {
        "command": ("python benchmarks/speed_accuracy.py " + " ".join(sys.argv[1:])) if sys.argv[1:] else
                   "python benchmarks/speed_accuracy.py --levers quick --fixture tests/fixtures/speed_accuracy/quick_vs_reference.json",
        "decks": {"inputs_hash": INPUTS_HASH, "note": "decks frozen under --work/inputs/<hash>/inputs for the sweep"},
        "workflow_target": "snakemake --cores 2 speed_accuracy_fixture",
        "generated_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "reference": {"label": ctx.ref_label, "settings": asdict(ctx.ref), "lammps_deck_vars": ref_rec["vars"],
                      "cpu_s": ref_rec["cpu_s"],
                      "quantities": {q: {"n": ref_smp.n(q), "q95_boot_ks": ref_q95[q],
                                         "quantiles": {str(p): ref_smp.quantile(q, p) for p in probs}}
                                     for q in QUANTITIES}},
        "quick": {"settings": asdict(st), "lammps_deck_vars": rec["vars"], "cpu_s": rec.get("cpu_s"),
                  "status": rec["status"], "inside_band": qrow.get("inside_band"),
                  "inside_seed_band": qrow.get("inside_seed_band"),
                  "quantities": {q: {"ks_to_reference": qrow.get(f"ks_{q}"), "floor": qrow.get(f"floor_{q}"),
                                     "seed_scatter": ctx.seed_scatter.get(q),
                                     "band": max(qrow.get(f"floor_{q}") or 0.0, ctx.seed_scatter.get(q) or 0.0),
                                     "q95_boot_ks": (smp.boot_q95(q, ctx.n_boot, seed=1) if smp else None),
                                     "quantiles": ({str(p): smp.quantile(q, p) for p in probs} if smp else None)}
                                 for q in QUANTITIES}},
        "rule": ("the quick CDFs are accepted when KS(quick, reference) <= band = max(floor, seed_scatter) for A, "
                 "delta and alpha; floor = sqrt(q95_quick^2 + q95_ref^2) (q95 = 95th percentile of the "
                 "block-bootstrap KS of a run to itself), seed_scatter = KS between the reference and the same "
                 "settings with another packing (seed 2): the run-to-run scatter the bootstrap misses"),
        "jammed_fraction": {"reference": jammed_fraction(ref_rec), "quick": jammed_fraction(rec) if rec["status"] == "ok" else None},
    }
    return rows, fix


# ------------------------------------------------------------------------------- output ----
def write_csv(df: pd.DataFrame, path: Path) -> None:
    fd, tmp = tempfile.mkstemp(prefix=".tmp_", suffix=".csv", dir=path.parent)
    os.close(fd)
    df.to_csv(tmp, index=False)
    os.replace(tmp, path)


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
    key = "method" if lever == "ifc" else "lever"
    for ax, q in zip(axes, QUANTITIES):
        ymax = 0.0
        for name, g in ok.groupby(key):
            g = g.sort_values("cpu_s")
            ax.plot(g["cpu_s"], g[f"ks_{q}"], "o-", label=f"{name}: KS to reference")
            ymax = max(ymax, float(np.nanmax(g[f"ks_{q}"])))
            for _, r in g.iterrows():
                ax.annotate(str(r["label"]).split(" (")[0], (r["cpu_s"], r[f"ks_{q}"]), fontsize=7,
                            xytext=(3, 3), textcoords="offset points")
            fl = pd.to_numeric(g.get(f"floor_{q}"), errors="coerce")
            if fl is not None and np.isfinite(fl).any():
                ax.fill_between(g["cpu_s"], 0, fl, alpha=0.2, label="bootstrap noise floor (95 %, two-sample)")
                ymax = max(ymax, float(np.nanmax(fl)))
        rf = pd.to_numeric(df.get(f"ref_floor_{q}"), errors="coerce") if f"ref_floor_{q}" in df else None
        if rf is not None and np.isfinite(rf).any():
            ax.axhline(float(rf.dropna().iloc[0]), ls="--", c="k", lw=0.8, label="reference's own q95")
        ss = pd.to_numeric(df.get(f"seed_scatter_{q}"), errors="coerce") if f"seed_scatter_{q}" in df else None
        if ss is not None and np.isfinite(ss).any():
            ax.axhline(float(ss.dropna().iloc[0]), ls=":", c="r", lw=1.0, label="run-to-run scatter (seed 1 vs 2)")
            ymax = max(ymax, float(ss.dropna().iloc[0]))
        ref_rows = df[is_ref & np.isfinite(df["cpu_s"])]
        if len(ref_rows):
            ax.axvline(float(ref_rows["cpu_s"].iloc[0]), c="grey", lw=0.8, ls="-.", label="reference's cost")
        bad = df[df["status"] == "failed"]
        top = max(ymax, 0.05) * 1.15
        for k, (_, r) in enumerate(bad.iterrows()):
            ax.plot([r["cpu_s"]], [top], "rx", ms=9)
            ax.annotate(f"{str(r['label']).split(' (')[0]} FAILED", (r["cpu_s"], top), color="r", fontsize=6,
                        xytext=(4, -10 - 8 * k), textcoords="offset points", ha="left")
        if len(bad):
            ax.plot([], [], "rx", label="stopped by the deck's checks (see CSV 'failure')")
        ax.set_xscale("log")
        ax.set_ylim(0, top * 1.1)
        ax.set_xlabel("CPU seconds (measured; window rows prorated)")
        ax.set_ylabel(f"KS distance of P({q}) to the reference")
        ax.set_title(f"P({q})")
    axes[0].legend(fontsize=6, loc="best")
    fig.suptitle(f"speed vs accuracy: {lever} -- reference: {ref_label}", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)


def markdown_table(out: Path) -> str:
    """One markdown table of every lever CSV under ``out`` (the README's measured table)."""
    lines = ["| lever | setting | CPU s | KS P(A) | KS P(delta) | KS P(alpha) | floor A/delta/alpha | inside floor | inside seed band | I | jammed | status |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def yn(r, col, lv):
        v = r.get(col)
        if lv == "ifc" or r.get("status") != "ok" or v is None or (isinstance(v, float) and not np.isfinite(v)):
            return ""
        return "yes" if v is True or str(v) == "True" else "no"

    def f(x, fmt="{:.3f}"):
        try:
            x = float(x)
        except (TypeError, ValueError):
            return ""
        return fmt.format(x) if np.isfinite(x) else ""
    for lv in LEVERS:
        path = out / f"{lv}.csv"
        if not path.exists() or lv in ("stability",):
            continue
        df = pd.read_csv(path)
        for _, r in df.iterrows():
            floors = "/".join(f(r.get(f"floor_{q}"), "{:.3f}") for q in QUANTITIES)
            lines.append(f"| {r['lever']} | {r['label']} | {f(r.get('cpu_s'), '{:.1f}')}"
                         f"{'*' if r.get('cost_kind') == 'prorated' else ''} | {f(r.get('ks_A'))} | "
                         f"{f(r.get('ks_delta'))} | {f(r.get('ks_alpha'))} | {floors} | "
                         f"{yn(r, 'inside_band', lv)} | {yn(r, 'inside_seed_band', lv)} | "
                         f"{f(r.get('inertial_number'), '{:.1e}')} | {f(r.get('jammed_fraction'), '{:.2f}')} | {r.get('status', '')}"
                         f"{(': ' + str(r['failure'])) if isinstance(r.get('failure'), str) and r.get('failure') else ''} |")
    return "\n".join(lines) + "\n\n(* prorated from the reference run's measured CPU by steps)\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--levers", default=",".join(LEVERS))
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "speed_accuracy")
    ap.add_argument("--work", type=Path, default=ROOT / "work" / "speed_accuracy")
    ap.add_argument("--reference", choices=("affordable", "paper"), default="affordable")
    ap.add_argument("--ref-n", type=int, default=400)
    ap.add_argument("--strain-transient", type=float, default=0.25)
    ap.add_argument("--strain-sample", type=float, default=0.1)
    ap.add_argument("--snapshots", type=int, default=20)
    ap.add_argument("--dt-values", default="0.01,0.02,0.05,0.1,0.2,0.3,0.4,0.5,0.6,0.7")
    ap.add_argument("--dt-values-fast", default="0.005,0.01,0.02,0.05",
                    help="dt/t_c of the timestep_x10 lever (at --engine-rate; affordable 0.005 t_c)")
    ap.add_argument("--particles", default="200,400,1000")
    ap.add_argument("--particles-fast", default="400,1000", help="particle counts of the particles_x3 lever")
    ap.add_argument("--particles-rate", type=float, default=3.0, help="rate factor of the particles_x3 lever")
    ap.add_argument("--rates", default="1,3,10,30")
    ap.add_argument("--seeds", default="1,2", help="seeds of the seed lever (1 = the reference)")
    ap.add_argument("--reference-seeds", default="1,2",
                    help="seeds pooled into the reference samples (the first is the lever base); '1' = one run")
    ap.add_argument("--compare-seed", type=int, default=None,
                    help="compare every run with the reference settings run at this seed (must exist; no new runs "
                         "for it), e.g. 2 = the jammed packing; write to a separate --out")
    ap.add_argument("--engine-rate", type=float, default=10.0,
                    help="rate factor of the engine lever (both engines at the same settings; x10 keeps it affordable)")
    ap.add_argument("--ifc-steps", default="5,2,1,0.5")
    ap.add_argument("--n-boot", type=int, default=200)
    ap.add_argument("--quick-n", type=int, default=400, help="quick preset: particles")
    ap.add_argument("--quick-dt", type=float, default=0.02, help="quick preset: dt / t_c")
    ap.add_argument("--quick-rate", type=float, default=3.0, help="quick preset: gdot / gdot_paper")
    ap.add_argument("--quick-strain-transient", type=float, default=0.25)
    ap.add_argument("--quick-strain-sample", type=float, default=0.1)
    ap.add_argument("--quick-snapshots", type=int, default=20)
    ap.add_argument("--fixture", default=None, help="with --levers quick: write the test fixture JSON here")
    ap.add_argument("--inputs-snapshot", type=Path, default=None,
                    help="run from this frozen copy of inputs/ (default: freeze the current inputs/ under --work)")
    ap.add_argument("--live-inputs", action="store_true", help="run the live inputs/ (no frozen copy)")
    ap.add_argument("--dry-run", action="store_true", help="print the runs (steps x particles) and stop")
    ap.add_argument("--np", type=int, default=1, help="MPI ranks per simulation (paper scale: 2)")
    ap.add_argument("--table", action="store_true", help="print the markdown table of the CSVs under --out and stop")
    a = ap.parse_args(argv)
    if a.table:
        text = markdown_table(a.out)
        print(text)
        fd, tmp = tempfile.mkstemp(prefix=".tmp_", dir=a.out)
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, a.out / "summary.md")
        return 0
    global NTASKS
    NTASKS = a.np
    a.dt_values = [float(x) for x in a.dt_values.split(",")]
    a.dt_values_fast = [float(x) for x in a.dt_values_fast.split(",")]
    a.particles = [int(x) for x in a.particles.split(",")]
    a.particles_fast = [int(x) for x in a.particles_fast.split(",")]
    a.rates = [float(x) for x in a.rates.split(",")]
    a.seeds = [int(x) for x in a.seeds.split(",")]
    a.reference_seeds = [int(x) for x in a.reference_seeds.split(",")]
    levers = [x.strip() for x in a.levers.split(",") if x.strip()]
    for lv in levers:
        if lv not in LEVERS:
            ap.error(f"unknown lever {lv!r}; known: {', '.join(LEVERS)}")
    if a.reference == "paper":
        ref = paper_reference()
        label = "paper scale (N=5000, dt=0.01 t_c, paper rate, strain 0.266+0.266)"
        if "particles" in levers:
            a.particles = sorted(set(a.particles) | {500, 1000, 2000, 5000})
    else:
        ref = Settings(n_particles=a.ref_n, strain_transient=a.strain_transient, strain_sample=a.strain_sample,
                       n_snapshots=a.snapshots)
        label = (f"affordable reference (NOT paper scale): LAMMPS 2D shear N={a.ref_n}, dt=0.01 t_c, paper rate, "
                 f"strain {a.strain_transient:g}+{a.strain_sample:g}, {a.snapshots} snapshots")
    a.out.mkdir(parents=True, exist_ok=True)
    if not a.live_inputs:
        snap = freeze_inputs(a.work, a.inputs_snapshot)
        print(f"[speed_accuracy] decks from the frozen copy {snap} (inputs hash {INPUTS_HASH})", flush=True)
    label += f"; decks {INPUTS_HASH}"
    ctx = Context(a.work, a.out, ref, label, a.n_boot, a.dry_run)
    ref_rec = ref_smp = None
    ref_q95 = {}
    if any(lv not in ("ifc", "stability") for lv in levers):
        ref_rec, ref_smp, ref_q95 = reference(ctx)
        if not a.dry_run:
            rec2_f = a.work / "runs" / f"{replace(ref, seed=2).key()}.record.json"
            if rec2_f.exists() and json.loads(rec2_f.read_text())["status"] == "ok":
                smp2 = ctx.samples(json.loads(rec2_f.read_text()))
                ctx.seed_scatter = {q: ks(ref_smp, smp2, q) for q in QUANTITIES}
                print(f"[speed_accuracy] run-to-run scatter (seed 1 vs 2): {ctx.seed_scatter}", flush=True)
            if len(a.reference_seeds) > 1:
                pooled = [ref_smp]
                for sd in a.reference_seeds[1:]:
                    rec_s = run_sim(replace(ref, seed=sd), a.work)
                    if rec_s["status"] != "ok":
                        raise SystemExit(f"speed_accuracy: reference seed {sd} failed: {rec_s.get('failure')}")
                    pooled.append(ctx.samples(rec_s))
                ref_smp = Samples(np.concatenate([p.snapshots for p in pooled]),
                                  {q: np.concatenate([p.counts[q] for p in pooled]) for q in QUANTITIES})
                ref_q95 = {q: ref_smp.boot_q95(q, ctx.n_boot, seed=0) for q in QUANTITIES}
                ctx.ref_label = ctx.ref_label.replace("affordable reference", "affordable reference, pooled seeds "
                                                      + "+".join(str(x) for x in a.reference_seeds))
                ctx.pooled = True
            if a.compare_seed:
                # compare every run with the same reference settings but another packing (e.g. the
                # jammed seed 2): lever settings stay those of the reference, only the target changes
                tgt = replace(ref, seed=a.compare_seed)
                rec_t = json.loads((a.work / "runs" / f"{tgt.key()}.record.json").read_text())
                ref_rec, ctx.ref = rec_t, tgt
                ref_smp = ctx.samples(rec_t)
                ref_q95 = {q: ref_smp.boot_q95(q, ctx.n_boot, seed=0) for q in QUANTITIES}
                ctx.ref_label = label.replace("affordable reference", f"comparison target seed {a.compare_seed} of the affordable reference")
                ctx.base = ref
            write_reference_json(ctx, ref_rec, ref_smp, ref_q95)
    for lv in levers:
        if lv == "ifc":
            rows = ifc_rows(ctx, tuple(float(x) for x in a.ifc_steps.split(",")),
                            ref_step=min(float(x) for x in a.ifc_steps.split(",")))
        elif lv == "quick":
            rows, fix = quick_rows(ctx, a, ref_rec, ref_smp, ref_q95)
            if a.fixture and fix:
                _atomic_json(Path(a.fixture), fix)
                print(f"[speed_accuracy] wrote {a.fixture}")
        elif lv == "stability":
            rows = stability_rows(ctx)
        elif lv == "window":
            rows = [] if a.dry_run else window_rows(ctx, ref_rec, ref_smp, ref_q95)
        else:
            rows = lever_runs(ctx, lv, a, ref_rec, ref_smp, ref_q95)
        if a.dry_run or not rows:
            continue
        df = pd.DataFrame(rows)
        write_csv(df, a.out / f"{lv}.csv")
        if lv == "stability":
            plot_stability(df, a.out / f"{lv}.png")
        else:
            plot_lever(df, lv, a.out / f"{lv}.png", ctx.ref_label if lv != "ifc" else "IFC finest grid")
        cols = [c for c in ("label", "status", "cpu_s", "ks_A", "ks_delta", "ks_alpha", "floor_A", "floor_delta",
                            "floor_alpha", "inside_band", "inside_seed_band", "inertial_number", "jammed_fraction",
                            "restitution", "failure") if c in df]
        with pd.option_context("display.width", 200, "display.max_columns", 20, "display.precision", 4):
            print(f"\n== {lv} ==\n{df[cols].to_string(index=False)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
