#!/usr/bin/env python3
"""Which schedule finishes a batch of simulations first on this machine: one-rank jobs side by side, or
multi-rank jobs one after the other?

    .venv/bin/python benchmarks/schedule_bench.py [--engines lammps liggghts] [--case hopper60]
        [--preset quick] [--steps-transient 20000] [--steps-sample 20000] [--dump-every 10000]
        [--repeats 2] [--out benchmarks/results/schedule.json]

A batch is two simulations of the same case (seeds 1 and 2) with the deck variables the workflow gives
that case in ``--preset`` (rules/scripts/workflow_lib.deck_vars), the transient and sample shortened to
the step counts given.  Schedule ``side_by_side``: both jobs start together with one MPI rank each (what
``resources.<engine>.tasks: 1`` and ``snakemake --cores 2`` do).  Schedule ``serial_2rank``: the jobs
run one after the other with two ranks each (``tasks: 2``).  The two schedules alternate in ABBA order
within each repeat, so a change of the machine's load hits both alike.  Per batch: wall seconds until
the last job ends, and CPU seconds (user + system of inputs/run.py and every rank, from os.wait4).

The result file holds the command, date, machine facts, every batch and per engine the medians and the
ratio ``serial_over_side_by_side`` = median wall(serial_2rank) / median wall(side_by_side): above 1 the
side-by-side schedule finishes a batch sooner.  Run outputs go to benchmarks/out/schedule/ (git-ignored).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import yaml
from machine import cpu_model

from rules.scripts import workflow_lib as wl
from rules.scripts.configcheck import resolve

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "out" / "schedule"
SCHEDULES = ("side_by_side", "serial_2rank")


def job_command(engine: str, scene: str, variables: dict, out: Path, ranks: int) -> list[str]:
    """inputs/run.py for one simulation as an argument list (the workflow's launcher, no shell)."""
    cmd = [sys.executable, str(ROOT / "inputs" / "run.py"), "--engine", engine, "--scene", scene]
    cmd += ["--out", str(out), "--np", str(ranks), "--quiet"]
    for name, value in variables.items():
        cmd += ["--var", name, wl.format_value(value)]
    return cmd


def run_batch(commands: list[list[str]], together: bool, log: Path) -> dict:
    """Run the commands (all at once if ``together``, else one after the other); wall and CPU seconds."""
    t0 = time.perf_counter()
    cpu = 0.0
    with log.open("w") as fh:
        if together:
            procs = [subprocess.Popen(c, stdout=fh, stderr=subprocess.STDOUT, cwd=ROOT) for c in commands]
        else:
            procs = []
        pending = list(commands) if not together else []
        while procs or pending:
            if not together and not procs:
                procs.append(subprocess.Popen(pending.pop(0), stdout=fh, stderr=subprocess.STDOUT, cwd=ROOT))
            pid, status, usage = os.wait4(-1, 0)
            proc = next(p for p in procs if p.pid == pid)
            procs.remove(proc)
            if os.waitstatus_to_exitcode(status) != 0:
                raise SystemExit(f"schedule_bench: a simulation failed (exit {status}); see {log}")
            cpu += usage.ru_utime + usage.ru_stime
    return {"wall_s": time.perf_counter() - t0, "cpu_s": cpu}


def machine() -> dict:
    return {"nproc": os.cpu_count(), "cpu_model": cpu_model(), "python": platform.python_version()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--engines", nargs="+", default=["lammps", "liggghts"], choices=["lammps", "liggghts"])
    ap.add_argument("--case", default="hopper60")
    ap.add_argument("--preset", default="quick")
    ap.add_argument("--steps-transient", type=int, default=20000)
    ap.add_argument("--steps-sample", type=int, default=20000)
    ap.add_argument("--dump-every", type=int, default=10000)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "schedule.json")
    a = ap.parse_args(argv)

    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    cfg["preset"] = a.preset
    C = resolve(cfg)
    scene = wl.scene_of(C, a.case)
    result = {
        "command": "python benchmarks/schedule_bench.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        "date_utc": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "machine": machine(),
        "load_average_start": list(os.getloadavg()),
        "batch": {
            "case": a.case,
            "preset": a.preset,
            "seeds": [1, 2],
            "steps_transient": a.steps_transient,
            "steps_sample": a.steps_sample,
            "dump_every": a.dump_every,
        },
        "engines": {},
    }
    for engine in a.engines:
        jobs = []
        for seed in (1, 2):
            v = wl.deck_vars(C, engine, a.case, seed)
            v.update(steps_transient=a.steps_transient, steps_sample=a.steps_sample, dump_every=a.dump_every)
            jobs.append(v)
        runs = {s: [] for s in SCHEDULES}
        for rep in range(a.repeats):
            order = SCHEDULES if rep % 2 == 0 else SCHEDULES[::-1]
            for sched in order:
                ranks = 1 if sched == "side_by_side" else 2
                base = OUT / engine / f"{sched}_{rep}"
                shutil.rmtree(base, ignore_errors=True)
                base.mkdir(parents=True)
                cmds = [job_command(engine, scene, v, base / f"seed{v['seed']}", ranks) for v in jobs]
                r = run_batch(cmds, together=sched == "side_by_side", log=base / "batch.log")
                r["repeat"] = rep
                runs[sched].append(r)
                print(
                    f"{engine} {sched:13s} repeat {rep}: wall {r['wall_s']:7.1f} s  CPU {r['cpu_s']:7.1f} s", flush=True
                )
        med = {s: {k: float(np.median([r[k] for r in runs[s]])) for k in ("wall_s", "cpu_s")} for s in SCHEDULES}
        result["engines"][engine] = {
            "runs": runs,
            "median": med,
            "serial_over_side_by_side": med["serial_2rank"]["wall_s"] / med["side_by_side"]["wall_s"],
        }
        print(
            f"{engine}: serial 2-rank / side-by-side wall = {result['engines'][engine]['serial_over_side_by_side']:.2f}"
        )
    result["load_average_end"] = list(os.getloadavg())
    a.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = a.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(result, indent=2) + "\n")
    os.replace(tmp, a.out)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
