#!/usr/bin/env python3
"""Write the README tables from the committed result files, so prose and numbers cannot drift.

    .venv/bin/python benchmarks/readme_tables.py           # rewrite the generated blocks of README.md
    .venv/bin/python benchmarks/readme_tables.py --check   # exit 1 if README.md is not up to date

A generated block sits between ``<!-- generated:NAME -->`` and ``<!-- /generated:NAME -->``; the
text between the markers is replaced by the table NAME made from:

* ``fidelity``: ``benchmarks/results/fidelity_paper/statements.csv`` and ``run.json`` (a copy of
  ``results/fidelity/`` from ``make reproduce``, the paper preset), and the verdicts that
  ``benchmarks/results/fidelity_quick/`` (``snakemake --cores 2 fidelity --config preset=quick``) gives otherwise;
* ``quick_cost``: the cost of every run of that study (``run.json``);
* ``main_convention``: ``benchmarks/results/quick_vs_paper_main.json`` and ``quick_levers_main.json``
  (``benchmarks/preset_check.py --fixture`` on the workflow's quick and paper runs): every case of both engines
  under the main analysis convention, and the levers tried on the cases outside;
* ``fill``: the hopper fill lever's flow state (``flow_lammps_<run>.json``, written by
  ``rules/scripts/pictures.py profile SIM --json``) and alpha50;
* ``quick_vs_paper``: ``tests/fixtures/speed_accuracy/*.json`` (``make preset-check`` and
  ``snakemake speed_accuracy_fixture``);
* ``stiffness``: ``benchmarks/results/stiffness.csv`` and ``.json`` (``benchmarks/stiffness.py``);
* ``schedule``: ``benchmarks/results/schedule.json`` (``benchmarks/schedule_bench.py``): one-rank
  simulations side by side against two-rank ones in turn;
* ``reproduce``: ``benchmarks/results/reproduce_paper.json`` (``benchmarks/reproduce_record.py``): the paper
  preset's end-to-end run, segment by segment, and the simulations it has finished;
* ``steady``: ``benchmarks/results/steady_onsets.json`` (``benchmarks/steady_onsets.py``): when each run
  became level by the decks' steady-state test (in inputs/README.md).

The generated blocks live in README.md, benchmarks/README.md and inputs/README.md (:data:`DOCS`).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = (README, ROOT / "benchmarks" / "README.md", ROOT / "inputs" / "README.md")  # the files with generated blocks
FIDELITY = ROOT / "benchmarks" / "results" / "fidelity_quick"  # the quick study: its runs' costs, the fill lever
FIDELITY_PAPER = ROOT / "benchmarks" / "results" / "fidelity_paper"  # the paper preset's verdicts
FIXTURES = ROOT / "tests" / "fixtures" / "speed_accuracy"
_BLOCK = re.compile(r"(<!-- generated:(\w+) -->\n)(.*?)(<!-- /generated:\2 -->)", re.DOTALL)


def _fmt(v, digits=3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    return f"{v:.{digits}g}"


def _cell(v) -> str:
    return "" if v is None or (isinstance(v, float) and not math.isfinite(v)) else str(v).replace("|", "/")


def fidelity_table() -> str:
    """The paper preset's verdicts (``fidelity_paper``), then the statements whose verdict the quick preset's
    copy (``fidelity_quick``) gives otherwise."""
    st = pd.read_csv(FIDELITY_PAPER / "statements.csv")
    record = json.loads((FIDELITY_PAPER / "run.json").read_text())
    lines = [
        f"Preset `{record['preset']}`, main convention `{record['main_convention']}`; "
        f"{record['generated_utc'][:10]}, {record['machine']['cpus']} cores ({record['machine']['cpu_model']}). "
        f"Criteria: `{FIDELITY_PAPER.relative_to(ROOT)}/statements.csv`.",
        "",
        "| statement | main convention | verdict | reproduced under |",
        "|---|---|---|---|",
    ]
    for _, r in st.iterrows():
        under = _cell(r.get("reproduced_under"))
        if len(under) > 90:
            under = under[:87] + "..."
        if _cell(r.get("under_brief")):
            under += f" ({_cell(r.get('under_brief'))})"
        lines.append(f"| `{r['key']}` | {_cell(r.get('default_brief'))} | {r['verdict']} | {under} |")
    quick = pd.read_csv(FIDELITY / "statements.csv").set_index("key")["verdict"]
    differ = [
        f"`{r['key']}` ({quick[r['key']]})"
        for _, r in st.iterrows()
        if quick.get(r["key"], r["verdict"]) != r["verdict"]
    ]
    lines += [
        "",
        f"The quick preset (`{FIDELITY.relative_to(ROOT)}/`) gives the same verdicts"
        + (f" except {', '.join(differ)}." if differ else "."),
    ]
    return "\n".join(lines) + "\n"


def quick_cost_table() -> str:
    """Per engine: the runs of the quick study, their MPI ranks, summed CPU s and the cheapest and dearest run
    (every run's figures: ``run.json``)."""
    record = json.loads((FIDELITY / "run.json").read_text())
    runs = pd.DataFrame(record["runs"])
    lines = [
        "| engine | runs | MPI ranks | CPU s, all runs | cheapest run, CPU s | dearest run, CPU s |",
        "|---|---|---|---|---|---|",
    ]
    for engine, g in runs.groupby("engine", sort=True):
        lo, hi = g.loc[g.cpu_seconds.idxmin()], g.loc[g.cpu_seconds.idxmax()]
        ranks = "/".join(str(r) for r in sorted(g.ranks.unique()))
        lines.append(
            f"| {engine} | {len(g)} | {ranks} | {_fmt(g.cpu_seconds.sum(), 4)} | {lo.case} {_fmt(lo.cpu_seconds, 4)} "
            f"| {hi.case} {_fmt(hi.cpu_seconds, 4)} |"
        )
    cpus = record["machine"]["cpus"]
    main_cases = runs[~runs.case.isin(record["levers"])]
    lines.append("")
    lines.append(
        f"The simulations alone need at least CPU s / {cpus} of wall time on this {cpus}-core machine: the "
        f"{len(main_cases)} main-case runs {_fmt(main_cases.cpu_seconds.sum(), 4)} CPU s, "
        f"≥ {main_cases.cpu_seconds.sum() / cpus / 60:.0f} min; all {len(runs)} runs with the levers "
        f"{_fmt(runs.cpu_seconds.sum(), 4)} CPU s, ≥ {runs.cpu_seconds.sum() / cpus / 60:.0f} min."
    )
    return "\n".join(lines) + "\n"


_ENGINE_NAMES = {"lammps": "LAMMPS", "liggghts": "LIGGGHTS"}


def _quick_row(label: str, paper_cpu, quick: dict, band_key: str) -> str:
    """One row of the quick-against-paper table: costs, KS of P(A) / P(delta) / P(alpha) and the band
    (``band_key``: 'floor' where a case has one paper-scale seed, 'band' = max(floor, seed scatter))."""
    qs = ("A", "delta", "alpha")
    ks = " / ".join(_fmt(quick["quantities"][k]["ks_to_reference"], 2) for k in qs)
    band = " / ".join(_fmt(quick["quantities"][k][band_key], 2) for k in qs)
    return f"| {label} | {_fmt(paper_cpu, 4)} | {_fmt(quick['cpu_s'], 4)} | {ks} | {band} |"


def _case_label(name: str) -> str:
    engine, case = name.split("/")
    return case if engine == "lammps" else f"{case} ({_ENGINE_NAMES.get(engine, engine)})"


def quick_vs_paper_table() -> str:
    """The stored quick-preset checks: the hoppers (one paper seed: the floor), the LAMMPS shear
    (speed_accuracy's record) and the LIGGGHTS shear (preset_check --scatter-seed: the band)."""
    hop = json.loads((FIXTURES / "hopper_quick_vs_paper.json").read_text())
    shear = json.loads((FIXTURES / "quick_vs_reference.json").read_text())
    lig_shear = json.loads((FIXTURES / "shear_quick_vs_paper.json").read_text())
    lines = [
        "| case (LAMMPS unless named) | paper CPU s | quick CPU s | KS P(A) / P(δ) / P(α) | band A / δ / α |",
        "|---|---|---|---|---|",
    ]
    lines += [_quick_row(_case_label(n), c["paper"]["cpu_s"], c["quick"], "floor") for n, c in hop["cases"].items()]
    lines.append(_quick_row("shear", shear["reference"].get("cpu_s"), shear["quick"], "band"))
    lines += [
        _quick_row(_case_label(n), c["paper"]["cpu_s"], c["quick"], "band") for n, c in lig_shear["cases"].items()
    ]
    return "\n".join(lines) + "\n"


MAIN_CHECK = ROOT / "benchmarks" / "results" / "quick_vs_paper_main.json"
MAIN_LEVERS = ROOT / "benchmarks" / "results" / "quick_levers_main.json"


def _outside(quick: dict, band_key: str) -> str:
    """The quantities whose KS exceeds the band, with KS / band (e.g. 'α 2.83×'); 'none' when all are inside."""
    names = {"A": "A", "delta": "δ", "alpha": "α"}
    out = []
    for q, name in names.items():
        d = quick["quantities"][q]
        band = d.get(band_key, d["floor"])
        if d["ks_to_reference"] > band:
            out.append(f"{name} {d['ks_to_reference'] / band:.2f}×")
    return ", ".join(out) or "none"


def main_convention_table() -> str:
    """Every case of both engines under the workflow's main analysis convention: the workflow's quick runs
    against its paper-scale runs (``quick_vs_paper_main.json``, benchmarks/preset_check.py), then the levers
    tried on the cases outside (``quick_levers_main.json``); the band is max(floor, seed scatter) where a
    second paper-scale seed was run, else the floor."""
    lines = [
        "| case | paper CPU s | quick CPU s | KS P(A) / P(δ) / P(α) | band A / δ / α | outside (KS / band) |",
        "|---|---|---|---|---|---|",
    ]
    for path in (MAIN_CHECK, MAIN_LEVERS):
        record = json.loads(path.read_text())
        for name, c in record["cases"].items():
            q = c["quick"]
            key = "band" if "scatter" in c else "floor"
            label = c.get("label", name.replace("/", " "))
            row = _quick_row(label, c["paper"]["cpu_s"], q, key)
            lines.append(f"{row} {_outside(q, key)} |")
    return "\n".join(lines) + "\n"


def fill_table() -> str:
    """The hopper fill lever: the flow state of the LAMMPS hopper psi = 60 with 5000 and 8000 grains
    (``flow_lammps_<run>.json``, postproc.flow.HopperFlow over the sampled window) and its alpha50
    under the main convention (values.csv)."""
    record = json.loads((FIDELITY / "run.json").read_text())
    values = pd.read_csv(FIDELITY / "values.csv")
    lines = [
        "| run | grains | pile surface h [d_p] (wall tops 77.9) | grains in the funnel | drift over the sample "
        "| α50, main convention |",
        "|---|---|---|---|---|---|",
    ]
    for run, grains in (("hopper60", 5000), ("hopper60_full", 8000)):
        flow = json.loads((FIDELITY / f"flow_lammps_{run}.json").read_text())
        a50 = values[
            (values.statement == "alpha50_range")
            & (values.convention == record["main_convention"])
            & (values.engine == "lammps")
            & (values.run == run)
        ]["value"]
        lines.append(
            f"| {run} | {grains} | {_fmt(flow['pile_surface_h_mean'], 3)} | {_fmt(flow['n_funnel_mean'], 4)} | "
            f"{flow['steadiness']['drift']:.1%} | {_fmt(a50.iloc[0] if len(a50) else None, 3)}° |"
        )
    return "\n".join(lines) + "\n"


def stiffness_table() -> str:
    """The stiffness lever (``benchmarks/results/stiffness.csv`` and ``.json``, benchmarks/stiffness.py): per scene,
    engine and k_n the CPU s, the stiffness number, the largest overlap and the KS distances against the floors."""
    df = pd.read_csv(ROOT / "benchmarks" / "results" / "stiffness.csv")
    record = json.loads((ROOT / "benchmarks" / "results" / "stiffness.json").read_text())
    m = record["machine"]
    lines = [
        f"Preset `{record['preset']}`, reference: {record['reference']}; {record['generated_utc'][:10]}, "
        f"{m['nproc']} cores ({m['cpu_model']}), 1 rank per run.",
        "",
        "| scene | engine | k_n | CPU s | κ | max overlap [d_p] | KS P(A) / P(δ) / P(α) | floor A / δ / α | inside |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in df.iterrows():
        ks = " / ".join(_fmt(r[f"ks_{q}"], 2) for q in ("A", "delta", "alpha"))
        floor = " / ".join(_fmt(r[f"floor_{q}"], 2) for q in ("A", "delta", "alpha"))
        inside = "reference" if r["reference"] == "yes" else r["inside"]
        if r["reference"] == "yes":
            ks = floor = "–"
        lines.append(
            f"| {r['scene']} | {r['engine']} | {r['kn_hat']:.0e} | {_fmt(r['cpu_s'], 4)} | {_fmt(r['kappa'], 3)} | "
            f"{_fmt(r['overlap_max'], 2)} | {ks} | {floor} | {inside} |"
        )
    return "\n".join(lines) + "\n"


def schedule_table() -> str:
    """Median wall and CPU seconds of a batch of two simulations under each schedule, per engine."""
    rec = json.loads((ROOT / "benchmarks" / "results" / "schedule.json").read_text())
    b = rec["batch"]
    lines = [
        f"`{rec['command']}`; {rec['date_utc'][:10]}, {rec['machine']['nproc']} cores ({rec['machine']['cpu_model']}), "
        f"load average {rec['load_average_start'][0]:.1f} at the start. A batch: two `{b['preset']}` {b['case']} runs "
        f"(seeds 1, 2) of {b['steps_transient']} + {b['steps_sample']} steps after the fill; medians of "
        f"{len(next(iter(rec['engines'].values()))['runs']['side_by_side'])} batches per schedule, ABBA order.",
        "",
        "| engine | side by side, 1 rank each: wall s / CPU s | in turn, 2 ranks each: wall s / CPU s | wall ratio |",
        "|---|---|---|---|",
    ]
    for engine, e in rec["engines"].items():
        m = e["median"]
        lines.append(
            f"| {engine} | {_fmt(m['side_by_side']['wall_s'], 4)} / {_fmt(m['side_by_side']['cpu_s'], 4)} | "
            f"{_fmt(m['serial_2rank']['wall_s'], 4)} / {_fmt(m['serial_2rank']['cpu_s'], 4)} | "
            f"{e['serial_over_side_by_side']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def steady_table() -> str:
    """Per run: block length, the transient it ran, when the steady-state test first passes over the whole run
    (steps from the transient's start) and the share of the sample before that."""
    rec = json.loads((ROOT / "benchmarks" / "results" / "steady_onsets.json").read_text())
    lines = [
        f"`python benchmarks/steady_onsets.py RUN_DIR...`; {rec['date']}, {rec['machine']}; test: {rec['test']}; "
        "parameters: " + ", ".join(sorted({r["parameters_from"] for r in rec["runs"]})) + ".",
        "",
        "| run | block steps | transient steps | level after (steps) | sample before level |",
        "|---|---|---|---|---|",
    ]
    for r in rec["runs"]:
        on = r["onset_after_start_steps"]
        lines.append(
            f"| {r['label']} | {r['block_steps']} | {r['transient_steps']} | {'never' if on is None else on} | "
            f"{100 * r['sample_before_onset']:.0f} % |"
        )
    return "\n".join(lines) + "\n"


def reproduce_table() -> str:
    """The paper preset's end-to-end run so far (``benchmarks/results/reproduce_paper.json``,
    benchmarks/reproduce_record.py): its segments, and every simulation finished with its CPU seconds."""
    rec = json.loads((ROOT / "benchmarks" / "results" / "reproduce_paper.json").read_text())
    segs = rec["segments"]
    lines = [
        f"`{rec['run_command']}`, recorded by `{rec['command']}`; {rec['generated_utc'][:10]}, "
        f"{rec['machine']['cpus']} cores ({rec['machine']['cpu_model']}). "
        f"{rec['simulations_finished']} of {rec['simulations_total']} simulations finished, "
        f"{_fmt(rec['cpu_s_finished_simulations'], 5)} CPU s; report {'written' if rec['report_written'] else 'not yet written'}; "
        f"{len(segs)} segment(s), {_fmt(rec['wall_s_total'], 5)} s wall"
        + (" (a lower bound: a segment was interrupted)" if any(g["wall_is_lower_bound"] for g in segs) else "")
        + ".",
        "",
        "| segment start (UTC) | cores | wall s | exit status of snakemake |",
        "|---|---|---|---|",
    ]
    for g in segs:
        ex = "no end line (running, or killed)" if g["interrupted"] else str(g["exit"])
        lines.append(f"| {g['start_utc']} | {g['cores']} | {_fmt(g['wall_s'], 5)} | {ex} |")
    lines += ["", "| simulation | kind | CPU s | wall s |", "|---|---|---|---|"]
    for r in rec["simulations"]:
        if r["finished"]:
            lines.append(
                f"| {r['engine']} {r['case']} seed {r['seed']} | {r['kind']} | {_fmt(r['cpu_s'], 5)} | "
                f"{_fmt(r['wall_s'], 5)} |"
            )
    return "\n".join(lines) + "\n"


TABLES = {
    "reproduce": reproduce_table,
    "steady": steady_table,
    "stiffness": stiffness_table,
    "fidelity": fidelity_table,
    "quick_cost": quick_cost_table,
    "quick_vs_paper": quick_vs_paper_table,
    "main_convention": main_convention_table,
    "fill": fill_table,
    "schedule": schedule_table,
}


def render(text: str) -> str:
    def one(m):
        name = m.group(2)
        if name not in TABLES:
            raise SystemExit(f"readme_tables: README.md has an unknown generated block {name!r}")
        return m.group(1) + TABLES[name]() + m.group(4)

    return _BLOCK.sub(one, text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="only check that the generated blocks are up to date")
    args = ap.parse_args(argv)
    stale = []
    for doc in DOCS:
        text = doc.read_text()
        new = render(text)
        if new == text:
            continue
        if args.check:
            stale.append(doc.relative_to(ROOT))
        else:
            doc.write_text(new)
    if stale:
        print(
            f"readme_tables: {', '.join(map(str, stale))} not up to date with the result files; "
            "run benchmarks/readme_tables.py",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
