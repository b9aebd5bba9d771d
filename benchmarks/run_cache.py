"""The run cache of benchmarks/speed_accuracy.py: every simulation through ``inputs/run.py``
(``run_deck``) and every analysis through ``postproc.pipeline.analyse``, each kept under the
cache's ``work`` folder and reused by the next sweep.

A shear run is keyed by its engine, deck variables and the hash of the inputs it ran from
(:meth:`RunCache.key`); its record ``<work>/runs/<key>.record.json`` holds the status, the CPU
and wall seconds and, for a failed run, which detector fired (:func:`failure_kind`).  The decks
are FROZEN into ``<work>/inputs/<hash>/inputs`` at the start of a sweep (:func:`freeze_inputs`:
they are edited while sweeps run, and an engine reads its main input lazily).  Also here: the
two-body collision runs of the stability lever, and the sampled window's 2D pressure of a
sheared run (jammed fraction, inertial number).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import resource
import shutil
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from inputs import deckvars
from inputs.run import DeckError, run_deck
from inputs.shear import ShearRun
from postproc import atomic, samples, scene

ROOT = Path(__file__).resolve().parent.parent
JAMMED_PRESSURE = 100.0  # [m g / d_p]: I < 1e-3 at the paper rate needs P > 41; flowing phases sit at P ~ 0.1-20


def write_json(path: Path, obj) -> None:
    """``obj`` as indented JSON at ``path``, written whole (:func:`postproc.atomic.write_text`)."""
    atomic.write_text(path, json.dumps(obj, indent=2, default=float) + "\n")


def tree_hash(folder: Path) -> str:
    h = hashlib.sha1()
    for f in sorted(p for p in folder.rglob("*") if p.is_file() and "__pycache__" not in p.parts):
        h.update(str(f.relative_to(folder)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:10]


def freeze_inputs(work: Path, snapshot: Path | None = None) -> Path:
    """Copy inputs/ (decks, includes, launcher, geometry script) to work/inputs/<hash>/inputs and
    return it, for every simulation to run from.  ``snapshot``: reuse an existing frozen copy
    (its inputs/ folder)."""
    if snapshot is None:
        dest = work / "inputs" / tree_hash(ROOT / "inputs") / "inputs"
        if not dest.exists():
            tmp = dest.with_name(f"inputs.tmp-{os.getpid()}")
            shutil.copytree(ROOT / "inputs", tmp, ignore=shutil.ignore_patterns("__pycache__"))
            os.replace(tmp, dest)
        snapshot = dest
    return Path(snapshot).resolve()


def children_cpu() -> float:
    """User + system CPU seconds of every finished child process so far."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def failure_kind(message: str) -> str:
    """Which detector caught a failed run (for the CSV 'failure' column)."""
    m = message.split("; outputs kept in")[0].split(" outputs kept in")[0]
    if "Unmatched" in m or ("engine error" in m and "DECK_FAILED" not in m and "deck reported" not in m):
        return "engine ERROR: " + m.split("engine error:")[-1].strip()[:80] if "engine error" in m else "engine ERROR"
    if "timestep" in m and "dt_max_frac" in m:
        return "static guard: dt above the deck's limit"
    if "overlap" in m and "DECK_FAILED" in m or "deck reported: overlap" in m:
        return "deck check: overlap above overlap_max"
    if "unstable run halted" in m:
        return _halt_kind(m)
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


def _halt_kind(m: str) -> str:
    """The limits a LAMMPS ``fix halt`` message says were exceeded."""
    hit = []
    ke = re.search(r"KE/particle=([-+0-9.eE]+) > ke_max=([-+0-9.eE]+)", m)
    ov = re.search(r"overlap \|f_n\|/k_n=([-+0-9.eE]+) > overlap_max=([-+0-9.eE]+)", m)
    if ke and float(ke.group(1)) > float(ke.group(2)):
        hit.append(f"KE/particle {float(ke.group(1)):.3g} > {float(ke.group(2)):g}")
    if ov and float(ov.group(1)) > float(ov.group(2)):
        hit.append(f"overlap {float(ov.group(1)):.3g} d_p > {float(ov.group(2)):g}")
    at = re.search(r"halted at step (\d+)", m)
    return (
        "deck guard (fix halt) at step "
        + (at.group(1) if at else "?")
        + ": "
        + ("; ".join(hit) if hit else "lost atoms")
    )


@dataclass
class RunCache:
    """Runs and analyses under ``work``, from the decks in ``inputs`` (hash ``inputs_hash``; "live"
    for the repository's own inputs/), ``ntasks`` MPI ranks per simulation; ``dry``: print the
    runs instead of making them."""

    work: Path
    inputs: Path = ROOT / "inputs"
    inputs_hash: str = "live"
    ntasks: int = 1
    dry: bool = False
    _samples: dict = field(default_factory=dict)

    def engine_vars(self, st: ShearRun) -> dict:
        return st.engine_vars(self.inputs)

    def key(self, st: ShearRun) -> str:
        blob = json.dumps(
            {"engine": st.engine, "scene": "shear", "vars": self.engine_vars(st), "inputs": self.inputs_hash},
            sort_keys=True,
        )
        return f"{st.engine}-shear-N{st.n_particles}-{hashlib.sha1(blob.encode()).hexdigest()[:10]}"

    def record(self, st: ShearRun) -> dict | None:
        """The stored record of a run, None when it has not been made."""
        f = self.work / "runs" / f"{self.key(st)}.record.json"
        return json.loads(f.read_text()) if f.exists() else None

    def run(self, st: ShearRun, dry: bool | None = None) -> dict:
        """Run (or reuse) one simulation; returns its record (status, cpu_s, wall_s, dir, failure)."""
        dry = self.dry if dry is None else dry
        key = self.key(st)
        rec_path = self.work / "runs" / f"{key}.record.json"
        if rec_path.exists():
            return json.loads(rec_path.read_text())
        out = self.work / "runs" / key
        rec = {
            "key": key,
            "settings": asdict(st),
            "vars": self.engine_vars(st),
            "steps_total": st.steps_total(),
            "dir": str(out),
        }
        if dry:
            print(f"[dry] {key}: {st.steps_total()} steps x {st.n_particles} particles")
            return {**rec, "status": "dry"}
        print(
            f"[speed_accuracy] run {key}: N={st.n_particles} dt={st.dt_frac} t_c rate x{st.rate_factor} "
            f"{st.steps_total()} steps",
            flush=True,
        )
        rec.update(inputs=str(self.inputs), ntasks=self.ntasks, inputs_hash=self.inputs_hash)
        c0, t0 = children_cpu(), time.time()
        try:
            meta = run_deck(
                st.engine, "shear", out, rec["vars"], ntasks=self.ntasks, quiet=True, inputs_dir=self.inputs
            )
            rec.update(status="ok", deck_meta=meta.get("deck_meta", {}))
        except DeckError as exc:
            msg = str(exc)
            rec.update(status="failed", failure=msg[:600], failure_kind=failure_kind(msg))
            failed = out.with_name(out.name + ".failed")
            log = failed / "log.engine"
            if log.exists():
                rec["log_tail"] = log.read_text(errors="replace").splitlines()[-6:]
            shutil.rmtree(failed, ignore_errors=True)
        rec["cpu_s"] = children_cpu() - c0
        rec["wall_s"] = time.time() - t0
        print(
            f"[speed_accuracy]   -> {rec['status']} cpu {rec['cpu_s']:.1f} s wall {rec['wall_s']:.1f} s"
            + (f" ({rec['failure_kind']})" if rec["status"] == "failed" else ""),
            flush=True,
        )
        write_json(rec_path, rec)
        return rec

    def analyse(self, rec: dict) -> Path:
        """postproc analysis of one run (cached); returns the analysis folder."""
        from postproc.pipeline import Options, analyse

        adir = self.work / "analysis" / rec["key"]
        if (adir / "summary.json").exists():
            return adir
        d = Path(rec["dir"])
        dm = json.loads((d / "meta.json").read_text()).get("deck_meta", {})
        layout = "lammps" if dm.get("pair_columns") else "liggghts"
        opts = Options(
            layout=layout,
            dim=2,
            case=rec["key"],
            n_boot=20,
            mu=0.5,
            pair_keywords=dm.get("pair_keywords"),
            pair_columns=dm.get("pair_columns"),
        )
        c0 = time.process_time()
        analyse(
            [str(p) for p in scene.run_dumps(d, "pairs")],
            [str(p) for p in scene.run_dumps(d, "atoms")],
            str(adir),
            opts,
        )
        write_json(adir / "cpu.json", {"analysis_cpu_s": time.process_time() - c0})
        return adir

    def samples(self, rec: dict) -> samples.Samples:
        """The run's samples (analysed first if need be) inside the workflow's analysis window."""
        k = rec["key"]
        if k not in self._samples:
            adir = self.analyse(rec)
            self._samples[k] = samples.load_samples(adir, scene.analysis_window(rec.get("deck_meta") or {}))
        return self._samples[k]

    def analysis_cpu(self, rec: dict) -> float:
        f = self.work / "analysis" / rec["key"] / "cpu.json"
        return json.loads(f.read_text())["analysis_cpu_s"] if f.exists() else float("nan")

    def collision(self, engine: str, dt_frac: float) -> dict:
        """Two-body head-on collision at dt_frac (guard off): restitution and contact duration from
        collision.txt; the damped spring of one contact is stable only for dt < ~2/omega_0."""
        out = self.work / "collision" / f"{engine}-dt{dt_frac:g}"
        rec_f = out.with_name(out.name + ".record.json")
        if rec_f.exists():
            return json.loads(rec_f.read_text())
        declared = deckvars.declared(self.inputs / engine / "in.collision", self.inputs)
        v = {"dt_frac": dt_frac, "allow_large_timestep": "true", "dt_max_frac": 10.0}
        v = {k: x for k, x in v.items() if k in declared}
        rec = {"engine": engine, "dt_frac": dt_frac, "vars": v}
        c0 = children_cpu()
        try:
            run_deck(engine, "collision", out, v, ntasks=1, quiet=True, inputs_dir=self.inputs)
            arr = np.loadtxt(out / "collision.txt", comments="#", ndmin=2)
            vrel = arr[:, 4] - arr[:, 5]  # v1 - v2 (> 0 approaching)
            touching = np.abs(arr[:, 6]) > 0
            rec["status"] = "ok"
            rec["restitution"] = float(-vrel[-1] / vrel[0]) if vrel[0] != 0 else float("nan")
            rec["steps_in_contact"] = int(touching.sum())
            rec["contact_time_tc"] = float(touching.sum() * dt_frac)
        except (DeckError, OSError, ValueError) as exc:
            rec.update(status="failed", failure=str(exc)[:400], failure_kind=failure_kind(str(exc)))
            shutil.rmtree(out.with_name(out.name + ".failed"), ignore_errors=True)
        rec["cpu_s"] = children_cpu() - c0
        shutil.rmtree(out, ignore_errors=True)
        write_json(rec_f, rec)
        return rec


def sampled_pressures(rec: dict) -> np.ndarray:
    """2D pressure rows (force per length, compression positive) of a run's stress.txt inside the
    sampled window: LAMMPS (P_xx + P_yy)/2 with the kinetic part for steps after steps_transient,
    LIGGGHTS (pxx + pyy)/2 for strains after strain_transient."""
    f = Path(rec["dir"]) / "stress.txt"
    if not f.exists():
        return np.zeros(0)
    rows = [ln.split() for ln in f.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    arr = np.array([[float(x) for x in r] for r in rows if len(r) >= 6]) if rows else np.zeros((0, 6))
    if not len(arr):
        return np.zeros(0)
    st = ShearRun(**rec["settings"])
    if st.engine == "lammps":  # step strain phi Pc_xx Pc_yy Pc_xy P_xx P_yy ...
        sel = arr[arr[:, 0] > st.steps()["steps_transient"]]
        return 0.5 * (sel[:, 6] + sel[:, 7])
    sel = arr[arr[:, 2] > st.strain_transient * 0.999]  # step time strain pxx pyy pxy ...
    return 0.5 * (sel[:, 3] + sel[:, 4])


def mean_pressure(rec: dict) -> float:
    """Mean of :func:`sampled_pressures` (NaN without rows)."""
    p = sampled_pressures(rec)
    return float(np.mean(p)) if len(p) else float("nan")


def jammed_fraction(rec: dict) -> float:
    """Fraction of the sampled window with 2D pressure above JAMMED_PRESSURE (the packing carries a
    jammed network); the shear scene at N ~ 400 alternates between jammed and flowing phases."""
    p = sampled_pressures(rec)
    return float(np.mean(p > JAMMED_PRESSURE)) if len(p) else float("nan")
