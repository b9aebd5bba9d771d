"""Snakemake script of rule ``fidelity``: statements.csv, values.csv and statements.md.

Reads every analysis the study lists (``snakemake.input.summaries`` / ``cdfs``, in the order of
``workflow_lib.fidelity_analyses``), the run folders and the IFC model's outputs; writes each
output under a temporary name in its folder and renames it, so a failed job leaves no
complete-looking file.  The statements and their criteria live in ``postproc/fidelity.py``.
"""

import datetime as _dt
import json
import os
import platform
import re
import sys
from pathlib import Path

from postproc import fidelity
from rules.scripts.workflow_lib import read_benchmark

_ANALYSIS = re.compile(r"/fidelity/analysis/([^/]+)/([^/]+)/([^/]+)/seed(\d+)/summary\.json$")
_SIM = re.compile(r"/sim/([^/]+)/([^/]+)/seed(\d+)/?$")


def _atomic(path, text):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def _finite(obj):
    """``obj`` with every non-finite float replaced by None (valid JSON)."""
    if isinstance(obj, float):
        return obj if obj == obj and abs(obj) != float("inf") else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def machine() -> dict:
    """Facts of the machine the study ran on (for the record)."""
    cpu = (
        next(
            (
                ln.split(":", 1)[1].strip()
                for ln in Path("/proc/cpuinfo").read_text().splitlines()
                if ln.startswith("model name")
            ),
            "unknown",
        )
        if Path("/proc/cpuinfo").exists()
        else "unknown"
    )
    return {
        "cpus": os.cpu_count(),
        "cpu_model": cpu,
        "python": platform.python_version(),
        "system": platform.platform(),
    }


def run_costs(sims: dict, results: Path) -> list[dict]:
    """Engine seconds (meta.json) and CPU seconds of the workflow's benchmark file of every run."""
    rows = []
    for (engine, case, seed), sim in sorted(sims.items()):
        meta = json.loads((sim / "meta.json").read_text()) if (sim / "meta.json").exists() else {}
        bench = results / "benchmarks" / "simulate" / engine / case / f"seed{seed}.tsv"
        cost = read_benchmark(bench) if bench.exists() else None
        cpu = cost["cpu_s"] if cost else None
        rows.append(
            {
                "engine": engine,
                "case": case,
                "seed": seed,
                "ranks": meta.get("ntasks"),
                "engine_seconds": meta.get("seconds"),
                "cpu_seconds": cpu,
            }
        )
    return rows


def main(sm) -> int:
    analyses = []
    for summary, table in zip(sm.input.summaries, sm.input.cdfs):
        m = _ANALYSIS.search(str(summary))
        if m is None:
            raise ValueError(f"{summary}: not a fidelity analysis path")
        analyses.append((m.group(1), m.group(2), m.group(3), int(m.group(4)), summary, table))
    sims = {}
    for sim in sm.input.sims:
        m = _SIM.search(str(sim))
        if m is not None:
            sims[(m.group(1), m.group(2), int(m.group(3)))] = Path(sim)
    study = fidelity.load_study(sm.params.study, analyses, sims, sm.input.ifc_summary, sm.input.ifc_distributions)
    statements, values = fidelity.evaluate(study)
    shear = fidelity.shear_states(study)
    _atomic(sm.output.statements, statements.to_csv(index=False))
    _atomic(sm.output.values, values.to_csv(index=False))
    _atomic(sm.output.section, fidelity.markdown(statements, shear, study.main))
    results = Path(sm.params.study["results_dir"])
    record = {
        "command": f"snakemake --cores N fidelity --config preset={sm.params.preset}",
        "generated_utc": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "machine": machine(),
        "preset": sm.params.preset,
        "main_convention": study.main,
        "conventions": sm.params.study["conventions"],
        "levers": sm.params.study["levers"],
        "runs": run_costs(sims, results),
        "shear_states": shear.to_dict(orient="records"),
    }
    _atomic(sm.output.record, json.dumps(_finite(record), indent=1, default=str, allow_nan=False))
    for _, r in statements.iterrows():
        print(f"{r['key']}: {r['verdict']} {r['reproduced_under']}")
    return 0


if __name__ == "__main__" and "snakemake" in globals():
    with open(snakemake.log[0], "w") as log:  # noqa: F821
        sys.stdout = log
        sys.exit(main(snakemake))  # noqa: F821
