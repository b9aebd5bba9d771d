"""When does each finished run become steady by the decks' test (inputs/common/steady.in)?

    python benchmarks/steady_onsets.py RUN_DIR... --out benchmarks/results/steady_onsets.json

Each RUN_DIR is a simulation folder of inputs/run.py (meta.json + discharge.txt or stress.txt).  Runs whose
deck recorded the test (``deck_meta.steady_state``) are read with its parameters (postproc.steady.series_onset);
older runs, made with a fixed transient, with the defaults of steady.in and the transient's known start (LAMMPS:
step 0 of the discharge or of the shear; LIGGGHTS: the end of the fill, ``shm_t0_step``).  Written per run:
the block length, the step where the test first passes over the whole run, where the sample started, and the
share of the sample that lies before the test passed (0: the whole sample is level by the test).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import math
import sys
from pathlib import Path

import numpy as np

from inputs.physics import contact_physics, index_defaults
from postproc import steady

try:
    from benchmarks.machine import cpu_model
except ImportError:  # run as a script from benchmarks/
    from machine import cpu_model

STEADY_IN = Path(__file__).resolve().parent.parent / "inputs" / "common" / "steady.in"


def portable(path) -> str:
    """A run folder as its path within a results folder (``results/.../seed1``), not this machine's."""
    parts = Path(path).parts
    last = max((i for i, part in enumerate(parts) if part == "results"), default=None)
    return str(Path(*parts[last:])) if last is not None else Path(path).name


def _rows_every(step: np.ndarray) -> int:
    return int(np.median(np.diff(step)))


def _round_up(n: float, unit: int) -> int:
    return int(math.ceil(round(n) / unit) * unit)


def legacy_parameters(sim: Path, meta: dict, cols: dict, kind: str) -> tuple[int, int, int, list[float]]:
    """(start, block_steps, sample_start, tolerances) of a run made before the decks ran the test."""
    d = index_defaults(str(STEADY_IN))
    var = {k: float(v) for k, v in meta["variables"].items() if _is_number(v)}
    deck = meta.get("deck_meta") or {}
    phys = contact_physics(**{k: var[k] for k in ("kn_hat", "gn_hat", "mu", "dt_frac") if k in var})
    dt_ = float(deck.get("dt", phys.dt))
    every = _rows_every(cols["step"])
    start = int(deck.get("shm_t0_step", 0)) if meta["engine"] == "liggghts" else 0
    transient = int(var["steps_transient"])
    if kind == "shear":
        gdot = float(deck.get("gdot", phys.shear_rate(var.get("gdot_hat", 8.23e-6))))
        block = _round_up(d["steady_block_strain"] / (gdot * dt_), every)
        tol = [d["steady_tol_pressure"], d["steady_tol_contacts"]]
    else:
        amplitude = var.get("amplitude", float(deck.get("amplitude", 0.0) or 0.0))
        if meta["scene"] == "shaken" or amplitude > 0:
            period = var.get("period_tc", 640.0) * phys.tc
            block = _round_up(d["steady_periods"] * period / dt_, every)
        else:
            block = _round_up(d["steady_block_time"] / dt_, every)
        tol = [d["steady_tol_fill"], d["steady_tol_discharge"]]
    return start, block, start + transient, tol


def _is_number(v) -> bool:
    try:
        float(v)
        return True
    except (TypeError, ValueError):
        return False


def run_record(sim: Path) -> dict:
    meta = json.loads((sim / "meta.json").read_text())
    rec = steady.series_onset(sim)
    source = "deck record"
    if rec is None:
        kind = "shear" if meta["scene"] == "shear" else "hopper"
        cols = steady.read_series(sim / steady.SERIES[kind][0], kind)
        start, block, sample_start, tol = legacy_parameters(sim, meta, cols, kind)
        rec = steady.onset(cols, kind, start, block, tol, sample_start)
        source = "steady.in defaults (fixed-transient run)"
    dt_ = float((meta.get("deck_meta") or {}).get("dt", "nan"))
    return {
        "run": portable(sim),
        "engine": meta["engine"],
        "scene": meta["scene"],
        "parameters_from": source,
        "dt": dt_,
        **rec,
        "transient_steps": rec["sample_start_step"] - rec["start_step"],
        "onset_after_start_steps": None if rec["onset_step"] is None else rec["onset_step"] - rec["start_step"],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--label", action="append", default=[], help="LABEL=RUN_DIR: the name a run gets in the file")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    labels = {portable(run): label for label, run in (s.split("=", 1) for s in args.label)}
    rows = []
    for sim in args.runs:
        try:
            r = run_record(sim)
        except (OSError, ValueError, KeyError) as exc:
            print(f"steady_onsets.py: {sim}: {exc}", file=sys.stderr)
            return 1
        r["label"] = labels.get(portable(sim), f"{r['engine']}/{sim.parent.name}")
        rows.append(r)
        on = r["onset_after_start_steps"]
        print(
            f"{r['label']:34s} block {r['block_steps']:>7d}  transient {r['transient_steps']:>8d}  "
            f"level after {'never' if on is None else on:>8}  sample before onset {r['sample_before_onset']:.2f}"
        )
    words = [
        "=".join((w.split("=", 1)[0], portable(w.split("=", 1)[1]))) if "=" in w else portable(w) if "/" in w else w
        for w in (sys.argv[1:] if argv is None else argv)
    ]
    out = {
        "command": "python benchmarks/steady_onsets.py " + " ".join(words),
        "paths": "run folders from their results/ component on (the paper-scale runs: a paper preset's results/)",
        "date": dt.date.today().isoformat(),
        "machine": cpu_model(),
        "test": "four-block drift, inputs/common/steady.in",
        "runs": rows,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".tmp")
    tmp.write_text(json.dumps(out, indent=2) + "\n")
    tmp.replace(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
