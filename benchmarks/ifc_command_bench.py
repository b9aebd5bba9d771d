"""Side-by-side CPU time of the whole `python -m ifc` command: an older tree against this one.

    .venv/bin/python benchmarks/ifc_command_bench.py --old OLD_ROOT [--old-commit REV]
        [--step 0.5] [--repeats 5] [--callgrind-step 2 [1 ...]] [--no-callgrind]
        [--out benchmarks/results/ifc_command.json]

With --repeats 0 the timing series are skipped and those already in --out are kept (to add
instruction counts at another step to an existing result).

OLD_ROOT is a work tree holding the older `ifc` package (with --old-commit REV and no such
directory, it is made by `git worktree add OLD_ROOT REV`).  Each run is a fresh child process,
`nice -n 19 python -m ifc --step STEP --out TMP` in that tree, with the environment as given
(figures included).  Old and new runs alternate in ABBA order (old, new, new, old, old, ...), so
a drift of the machine's load hits both alike.  The time of a run is the child's CPU time,
user + sys from os.wait4.  A second series runs both with OPENBLAS_NUM_THREADS=1 (a single BLAS
thread), which shows how much of the difference is BLAS threads spinning on a loaded machine.
Every old/new pair of outputs is compared: distributions.csv byte for byte and summary.json
without its 'seconds' entries.

Instruction counts come from `valgrind --tool=callgrind` on the same command at
--callgrind-step (coarser: valgrind is ~50x slower), one run per version, with
OPENBLAS_NUM_THREADS=1 so that no spinning thread makes the count depend on timing.  Counts
are repeatable whatever the load of the machine.

The result is a small JSON file (medians, every sample, ratios, instruction counts, machine
facts) to be committed as evidence.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from machine import cpu_model

ROOT = Path(__file__).resolve().parents[1]


def _strip_seconds(d):
    if isinstance(d, dict):
        return {k: _strip_seconds(v) for k, v in d.items() if k != "seconds"}
    return d


def same_outputs(a: Path, b: Path) -> bool:
    """distributions.csv identical bytes and summary.json identical apart from 'seconds'."""
    if (a / "distributions.csv").read_bytes() != (b / "distributions.csv").read_bytes():
        return False
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((b / "summary.json").read_text())
    return _strip_seconds(sa) == _strip_seconds(sb)


def run_command(tree: Path, step: float, out: Path, env: dict) -> float:
    """Run `nice -n 19 python -m ifc --step STEP --out OUT` in ``tree``; child CPU seconds."""
    cmd = ["nice", "-n", "19", sys.executable, "-m", "ifc", "--step", str(step), "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=tree, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode()
    proc.stderr.close()
    if proc.returncode != 0:
        raise RuntimeError(f"{cmd} in {tree} failed: {err}")
    return usage.ru_utime + usage.ru_stime


def abba_series(trees: dict, step: float, repeats: int, env: dict, work: Path) -> dict:
    """CPU seconds of `repeats` runs per version in ABBA order; outputs compared pairwise."""
    cpu = {name: [] for name in trees}
    identical = []
    for i in range(repeats):
        order = ("old", "new") if i % 2 == 0 else ("new", "old")
        outs = {}
        for name in order:
            out = work / f"{name}_{i}"
            cpu[name].append(run_command(trees[name], step, out, env))
            outs[name] = out
            print(f"  run {i} {name}: {cpu[name][-1]:.2f} s", flush=True)
        identical.append(same_outputs(outs["old"], outs["new"]))
        for out in outs.values():
            shutil.rmtree(out)
    med = {name: statistics.median(v) for name, v in cpu.items()}
    return {
        "cpu_s": cpu,
        "median_cpu_s": med,
        "old_over_new": med["old"] / med["new"],
        "outputs_identical": all(identical),
    }


def callgrind_instructions(tree: Path, step: float, env: dict, work: Path) -> int:
    """Total instructions (Ir) of `python -m ifc --step STEP` under callgrind."""
    cg = work / f"callgrind.{tree.name}.out"
    cmd = [
        "nice",
        "-n",
        "19",
        "valgrind",
        "--tool=callgrind",
        f"--callgrind-out-file={cg}",
        sys.executable,
        "-m",
        "ifc",
        "--step",
        str(step),
        "--out",
        str(work / f"cg_{tree.name}"),
    ]
    subprocess.run(cmd, cwd=tree, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    text = cg.read_text(errors="replace")
    m = re.search(r"^(?:summary|totals):\s+(\d+)", text, re.M)
    if not m:
        raise RuntimeError(f"no instruction total in {cg}")
    return int(m.group(1))


def machine_facts() -> dict:
    model = cpu_model()
    import numpy  # noqa: PLC0415

    return {
        "nproc": os.cpu_count(),
        "cpu_model": model,
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "platform": platform.platform(),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--old", required=True, type=Path, help="work tree of the older version")
    p.add_argument("--old-commit", help="make --old with `git worktree add` from this commit")
    p.add_argument("--step", type=float, default=0.5)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument(
        "--single-blas-repeats", type=int, default=5, help="repeats of the OPENBLAS_NUM_THREADS=1 series (0: skip)"
    )
    p.add_argument("--callgrind-step", type=float, nargs="+", default=[2.0])
    p.add_argument("--no-callgrind", action="store_true")
    p.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "ifc_command.json")
    a = p.parse_args(argv)
    old = a.old.resolve()
    if not old.exists():
        if not a.old_commit:
            p.error(f"{old} does not exist; pass --old-commit to create it")
        subprocess.run(["git", "worktree", "add", str(old), a.old_commit], cwd=ROOT, check=True)
    old_rev = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=old, text=True, capture_output=True
    ).stdout.strip()
    new_rev = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, text=True, capture_output=True
    ).stdout.strip()
    dirty = bool(
        subprocess.run(
            ["git", "status", "--porcelain", "--", "ifc/*.py"], cwd=ROOT, text=True, capture_output=True
        ).stdout.strip()
    )
    trees = {"old": old, "new": ROOT}
    previous = json.loads(a.out.read_text()) if a.repeats == 0 and a.out.exists() else {}
    result = {
        "command": f"nice -n 19 python -m ifc --step {a.step} --out DIR",
        "benchmark": "benchmarks/ifc_command_bench.py " + " ".join(argv or sys.argv[1:]),
        "date": datetime.datetime.now().isoformat(timespec="seconds"),
        "old_tree": old_rev,
        "new_tree": new_rev + (" (ifc modified)" if dirty else ""),
        "machine": machine_facts(),
        "load_average_start": list(os.getloadavg()),
        "timing": "child CPU seconds (user + sys, os.wait4), median of the repeats, ABBA order",
    }
    if previous:
        result = dict(previous, callgrind_update={k: result[k] for k in ("benchmark", "date", "new_tree")})
    with tempfile.TemporaryDirectory(prefix="ifc_cmd_bench_") as tmp:
        work = Path(tmp)
        env = dict(os.environ)
        if a.repeats:
            print(f"ABBA series, step {a.step}, {a.repeats} repeats, environment as given", flush=True)
            result["default_env"] = abba_series(trees, a.step, a.repeats, env, work)
        if a.repeats and a.single_blas_repeats:
            print("ABBA series with OPENBLAS_NUM_THREADS=1", flush=True)
            env1 = dict(env, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
            result["single_blas_thread"] = abba_series(trees, a.step, a.single_blas_repeats, env1, work)
        if not a.no_callgrind and shutil.which("valgrind"):
            env1 = dict(env, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
            result_new_tree = new_rev + (" (ifc modified)" if dirty else "")
            runs = result.get("callgrind", [])
            runs = runs if isinstance(runs, list) else [runs]
            for cg_step in a.callgrind_step:
                print(f"callgrind, step {cg_step}", flush=True)
                ir = {name: callgrind_instructions(tree, cg_step, env1, work) for name, tree in trees.items()}
                runs = [r for r in runs if r["step"] != cg_step] + [
                    {
                        "step": cg_step,
                        "instructions": ir,
                        "old_over_new": ir["old"] / ir["new"],
                        "env": "OPENBLAS_NUM_THREADS=1",
                        "new_tree": result_new_tree,
                        "date": datetime.datetime.now().isoformat(timespec="seconds"),
                    }
                ]
            result["callgrind"] = sorted(runs, key=lambda r: -r["step"])
    (result["callgrind_update"] if previous else result)["load_average_end"] = list(os.getloadavg())
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({k: result[k] for k in result if k in ("default_env", "callgrind")}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
