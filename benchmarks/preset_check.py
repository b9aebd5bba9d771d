"""Does the `quick` preset stay inside the noise band of the paper-scale run, scene by scene?

    .venv/bin/python benchmarks/preset_check.py [--paper results] [--quick results/quick]
        [--cases hopper60,shaken,shear] [--engines lammps] [--seed 1] [--paper-seed K] [--scatter-seed K]
        [--out results/speed_accuracy/presets]

Reads what the workflow itself produced for the two presets (run `make reproduce PRESET=quick` and the
paper-scale cases first, e.g. `.venv/bin/snakemake --cores 2 results/analysis/lammps/hopper60/seed1/summary.json`):
``<preset dir>/analysis/<engine>/<case>/seed<k>/{particles,contacts}.parquet`` and the CPU time of each
simulation from ``<preset dir>/benchmarks/simulate/<engine>/<case>/seed<k>.tsv``.

Per case and quantity (A, delta, alpha; stressed particles and contacts between them,
:func:`postproc.samples.load_samples`): KS(quick, paper), the two-sample block-bootstrap floor
sqrt(q95_quick^2 + q95_paper^2) (q95 = 95th percentile of the KS of a snapshot-resampled replicate to its
own run), whether KS <= floor, the medians, the contacts per grain and the fraction of rattlers (a dilute
scene is not the paper's), and the CPU cost of both runs.  Writes ``<out>.csv`` and ``<out>.png``
(one panel per quantity: KS against the cost ratio, floor as an error bar).  A missing analysis is an
error naming the file; nothing is written then.

``--fixture PATH`` also writes a test fixture (JSON, a few kB; temp file + rename, only after every
comparison succeeded): the command that made it, and per compared ``<engine>/<case>`` for ``paper`` and
``quick`` the results dir, CPU seconds, snapshot count, the run's deck variables (``<engine>_deck_vars``,
as in ``<dir>/sim/<engine>/<case>/seed<k>/meta.json``) and per quantity the quantiles at
p = 0.05 ... 0.95, the bootstrap q95 and n; under ``quick`` also KS to the paper run, floor and inside; and
per case ``analysis``, the analysis conventions both runs were analysed with (their summary.json
``alpha_max_deg`` and ``conventions``: config.yaml's main convention when made by the workflow; the two runs
must agree), so that a fresh run is analysed the same way.
``--scatter-seed K`` reads the paper preset's run of seed K as well: per quantity the seed scatter
KS(paper seed K, paper run) (the run-to-run spread that one run's bootstrap misses), the band
max(floor, seed scatter) and whether KS(quick, paper) <= band (CSV ``seed_scatter_<q>``, ``band_<q>``,
``inside_seed_band``; fixture ``quick.quantities.<q>.{seed_scatter, band, inside_band}`` and the seed K run's
results dir, CPU seconds, snapshots and deck variables under ``scatter``).
An existing fixture is merged by case key: the compared ``<engine>/<case>`` entries are replaced or added
and every other case is kept as it was (byte for byte).  The fixture's top-level ``command``,
``generated_utc``, ``rule`` and ``workflow_target`` describe the cases that carry no such keys of their own;
when a run replaces every such case (or the file is new) it writes the top-level keys, else each case it
writes carries its own four (:data:`PROVENANCE`, read with :func:`provenance`).
tests/test_quick_preset_hopper.py reads tests/fixtures/speed_accuracy/hopper_quick_vs_paper.json, made by

    python benchmarks/preset_check.py --paper results --quick results/quick \
        --cases hopper60,hopper45,hopper30,shaken --engines lammps --out results/speed_accuracy/presets_hoppers \
        --fixture tests/fixtures/speed_accuracy/hopper_quick_vs_paper.json
    python benchmarks/preset_check.py --paper results --quick results/quick --cases hopper60 --engines liggghts \
        --workflow-cores 1 --out results/speed_accuracy/presets_liggghts \
        --fixture tests/fixtures/speed_accuracy/hopper_quick_vs_paper.json

(the LAMMPS cases under the top-level keys, ``liggghts/hopper60`` with its own).
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
from pathlib import Path

import pandas as pd

from postproc import atomic, samples, scene
from postproc.samples import QUANTITIES

ROOT = Path(__file__).resolve().parent.parent
FIXTURE_P = (0.05, 0.25, 0.5, 0.75, 0.95)  # quantiles stored in a --fixture
FIXTURE_RULE = (
    "quick is inside for a quantity when KS(quick, paper) <= floor = sqrt(q95_quick^2 + q95_paper^2), "
    "q95 = 95th percentile of the KS of a snapshot-block bootstrap replicate to its own run "
    "({n_boot} replicates, seeds 0 paper / 1 quick); A over non-rattler particles, delta and alpha over every contact "
    "(postproc.samples.load_samples), fine-grid ECDFs of postproc.cdfs"
)


def _cpu_seconds(preset_dir: Path, engine: str, case: str, seed: int) -> float:
    f = preset_dir / "benchmarks" / "simulate" / engine / case / f"seed{seed}.tsv"
    if not f.exists():
        return float("nan")
    return float(pd.read_csv(f, sep="\t")["cpu_time"].iloc[0])


def _samples(preset_dir: Path, engine: str, case: str, seed: int) -> tuple[samples.Samples, dict]:
    adir = preset_dir / "analysis" / engine / case / f"seed{seed}"
    for name in ("particles.parquet", "contacts.parquet", "summary.json"):
        if not (adir / name).exists():
            raise SystemExit(
                f"preset_check: {adir / name} is missing: run the workflow for this preset and case "
                f"first (e.g. .venv/bin/snakemake --cores 2 {adir / 'summary.json'} with that preset)"
            )
    meta_f = preset_dir / "sim" / engine / case / f"seed{seed}" / "meta.json"
    deck = (json.loads(meta_f.read_text()).get("deck_meta") or {}) if meta_f.exists() else {}
    summ = json.loads((adir / "summary.json").read_text())
    return samples.load_samples(adir, scene.analysis_window(deck)), summ


ANALYSIS_KEYS = ("volume", "lever", "tensor", "sigma1", "min_contacts", "pile_phi", "sample", "above_mean_filter")


def analysis_of(summary: dict) -> dict:
    """The analysis conventions a run was analysed with, from its summary.json (a fixture's ``analysis``)."""
    return {"alpha_max": summary["alpha_max_deg"], **{k: summary["conventions"][k] for k in ANALYSIS_KEYS}}


def same_analysis(summary_paper: dict, summary_quick: dict, what: str) -> dict:
    """The analysis conventions of both runs (:func:`analysis_of`); an error naming both when they differ."""
    a, b = analysis_of(summary_paper), analysis_of(summary_quick)
    if a != b:
        raise SystemExit(
            f"preset_check: {what}: the paper and quick runs were analysed with different conventions "
            f"({a} against {b}): rerun both analyses with one config.yaml"
        )
    return a


def _deck_vars(preset_dir: Path, engine: str, case: str, seed: int) -> dict:
    f = preset_dir / "sim" / engine / case / f"seed{seed}" / "meta.json"
    if not f.exists():
        raise SystemExit(f"preset_check: {f} is missing: --fixture records the run's deck variables from it")
    return json.loads(f.read_text())["variables"]


def _compare(
    paper: Path,
    quick: Path,
    engine: str,
    case: str,
    seed: int = 1,
    n_boot: int = 200,
    paper_seed: int | None = None,
    scatter_seed: int | None = None,
) -> tuple[dict, dict]:
    """(CSV row, per-run statistics for a fixture) of one (engine, case); the paper run of seed ``paper_seed``
    (default ``seed``).  With ``scatter_seed`` K, the paper run of seed K gives the seed scatter
    KS(paper seed K, paper run) of each quantity and the band max(floor, seed scatter)."""
    pseed = seed if paper_seed is None else paper_seed
    sp, summ_p = _samples(paper, engine, case, pseed)
    sq, summ_q = _samples(quick, engine, case, seed)
    scatter = None
    if scatter_seed is not None:
        if scatter_seed == pseed:
            raise SystemExit(f"preset_check: --scatter-seed {scatter_seed} is the paper run's own seed")
        ss, summ_s = _samples(paper, engine, case, scatter_seed)
        same_analysis(summ_p, summ_s, f"{engine}/{case} paper seeds {pseed} and {scatter_seed}")
        scatter = {
            "seed": scatter_seed,
            "cpu_s": _cpu_seconds(paper, engine, case, scatter_seed),
            "snapshots": len(ss.snapshots),
        }
    cost_p, cost_q = _cpu_seconds(paper, engine, case, pseed), _cpu_seconds(quick, engine, case, seed)
    row = {
        "engine": engine,
        "case": case,
        "seed": seed,
        "paper_seed": pseed,
        "cpu_s_paper": cost_p,
        "cpu_s_quick": cost_q,
        "cost_ratio": cost_p / cost_q if cost_q > 0 else float("nan"),
        "snapshots_paper": len(sp.snapshots),
        "snapshots_quick": len(sq.snapshots),
    }
    for tag, s in (("paper", summ_p), ("quick", summ_q)):
        c = s["counts"]
        row[f"contacts_per_grain_{tag}"] = c["contacts"] / max(c["particles"], 1)
        row[f"rattler_fraction_{tag}"] = c["rattlers"] / max(c["particles"], 1)
    stats = {
        tag: {"cpu_s": cost, "snapshots": len(s.snapshots), "quantities": {}}
        for tag, cost, s in (("paper", cost_p, sp), ("quick", cost_q, sq))
    }
    stats["analysis"] = same_analysis(summ_p, summ_q, f"{engine}/{case}")
    inside = True
    for q in QUANTITIES:
        qp, qq = sp.boot_q95(q, n_boot, seed=0), sq.boot_q95(q, n_boot, seed=1)
        c = samples.compare(sq, sp, q, qq, qp)
        k, floor = c["ks"], c["floor"]
        row.update(
            {
                f"ks_{q}": k,
                f"floor_{q}": floor,
                f"inside_{q}": c["inside"],
                f"n_{q}_paper": sp.n(q),
                f"n_{q}_quick": sq.n(q),
                f"{q}50_paper": sp.quantile(q, 0.5),
                f"{q}50_quick": sq.quantile(q, 0.5),
            }
        )
        inside = inside and k <= floor
        for tag, s, q95 in (("paper", sp, qp), ("quick", sq, qq)):
            stats[tag]["quantities"][q] = {
                "n": s.n(q),
                "q95_boot_ks": q95,
                "quantiles": {f"{p:g}": s.quantile(q, p) for p in FIXTURE_P},
            }
        stats["quick"]["quantities"][q].update({"ks_to_reference": k, "floor": floor, "inside": c["inside"]})
        if scatter is not None:
            spread = samples.ks(ss, sp, q)
            band = max(floor, spread)
            row.update({f"seed_scatter_{q}": spread, f"band_{q}": band, f"inside_seed_band_{q}": bool(k <= band)})
            stats["quick"]["quantities"][q].update(
                {"seed_scatter": spread, "band": band, "inside_band": bool(k <= band)}
            )
    row["inside_band"] = bool(inside)
    if scatter is not None:
        row["inside_seed_band"] = all(row[f"inside_seed_band_{q}"] for q in QUANTITIES)
        stats["scatter"] = scatter
    return row, stats


def _rel(path) -> str:
    """``path`` relative to the repository when it lies inside it, else as given."""
    p = Path(path).resolve()
    return str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(path)


PATH_OPTIONS = ("--paper", "--quick", "--out", "--fixture")


def _command(argv: list[str]) -> str:
    """The invocation as given, with the path options made repository-relative."""
    out, expect_path = [], False
    for arg in argv:
        if expect_path:
            out.append(_rel(arg))
        elif arg.startswith("--") and "=" in arg and arg.split("=", 1)[0] in PATH_OPTIONS:
            key, val = arg.split("=", 1)
            out.append(f"{key}={_rel(val)}")
        else:
            out.append(arg)
        expect_path = arg in PATH_OPTIONS
    return " ".join(["python", "benchmarks/preset_check.py", *map(shlex.quote, out)])


def _workflow_target(a, pairs) -> str:
    """The commands that build both result dirs (for LAMMPS alone: Makefile `preset-check`)."""
    cases = sorted({c for _, c in pairs})
    engines = sorted({e for e, _ in pairs})
    scatter_seed = getattr(a, "scatter_seed", None)
    seeds = {"paper": [a.seed] + ([scatter_seed] if scatter_seed is not None else []), "quick": [a.seed]}
    snake = "; ".join(
        f".venv/bin/snakemake --cores {a.workflow_cores} --config preset={preset} --rerun-incomplete "
        + " ".join(f"{d}/analysis/{e}/{c}/seed{k}/summary.json" for k in seeds[preset] for e in engines for c in cases)
        for preset, d in (("paper", "results"), ("quick", "results/quick"))
    )
    if engines == ["lammps"]:
        text = f"make preset-check CHECK_CASES='{' '.join(cases)}'  (= {snake})"
    else:  # `make preset-check` builds and compares LAMMPS only
        text = snake
    if _rel(a.paper) != "results" or _rel(a.quick) != "results/quick":
        text += (
            f"; this fixture read --paper {_rel(a.paper)} --quick {_rel(a.quick)}: the workflow writes those "
            "runs to results/ and results/quick/ once config.yaml's paper/quick presets equal the recorded "
            "deck variables"
        )
    return text


PROVENANCE = ("command", "generated_utc", "rule", "workflow_target")  # per fixture, or per case (merge)


def provenance(fixture: dict, name: str) -> dict:
    """The command, date, rule and workflow target that made case ``name`` of a fixture: the case's own
    keys where a merge gave it them, else the fixture's top-level ones."""
    case = fixture["cases"][name]
    return {k: case.get(k, fixture.get(k)) for k in PROVENANCE}


def merge_fixture(old: dict | None, new: dict) -> dict:
    """``new`` (a fixture of the compared cases) merged into ``old`` by case key: every case of ``old`` that
    ``new`` does not compare is kept unchanged; the cases of ``new`` replace or join the others.  When
    ``new`` replaces every case of ``old`` that relies on the top-level provenance, ``new``'s provenance
    becomes the top level; otherwise the top level stays and each case of ``new`` carries its own."""
    if not old:
        return new
    prov = {k: new[k] for k in PROVENANCE}
    shared = [n for n, c in old["cases"].items() if not any(k in c for k in PROVENANCE)]
    top = set(shared) <= set(new["cases"])
    cases = dict(old["cases"])
    for name, entry in new["cases"].items():
        cases[name] = entry if top else {**prov, **entry}
    head = prov if top else {k: old[k] for k in PROVENANCE}
    return {**head, "cases": cases}


def _fixture(a, argv: list[str], pairs, stats: list[dict]) -> dict:
    cases = {}
    for (engine, case), st in zip(pairs, stats):
        entry = {}
        for tag, d in (("paper", a.paper), ("quick", a.quick)):
            if not math.isfinite(st[tag]["cpu_s"]):
                raise SystemExit(
                    f"preset_check: no CPU time for {tag} {engine}/{case}: "
                    f"{d}/benchmarks/simulate/{engine}/{case}/seed{a.seed}.tsv is missing"
                )
            entry[tag] = {
                "results_dir": _rel(d),
                **{k: st[tag][k] for k in ("cpu_s", "snapshots")},
                f"{engine}_deck_vars": _deck_vars(d, engine, case, a.seed),
                "quantities": st[tag]["quantities"],
            }
        if "scatter" in st:  # the second paper-scale seed behind each quantity's seed_scatter
            sc = st["scatter"]
            if not math.isfinite(sc["cpu_s"]):
                raise SystemExit(
                    f"preset_check: no CPU time for paper seed {sc['seed']} {engine}/{case}: "
                    f"{a.paper}/benchmarks/simulate/{engine}/{case}/seed{sc['seed']}.tsv is missing"
                )
            entry["scatter"] = {
                "results_dir": _rel(a.paper),
                **sc,
                f"{engine}_deck_vars": _deck_vars(a.paper, engine, case, sc["seed"]),
            }
        # a lever's case is keyed by its label too, so that two levers of one case stay side by side in a merge
        key = f"{engine}/{case}" + (f", {a.label}" if a.label else "")
        label = {"label": f"{engine} {case}, {a.label}"} if a.label else {}
        cases[key] = {**label, "analysis": st["analysis"], **entry}
    return {
        "command": _command(argv),
        "generated_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "rule": FIXTURE_RULE.format(n_boot=a.n_boot),
        "workflow_target": _workflow_target(a, pairs),
        "cases": cases,
    }


def plot(df: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ifc.figures import save_figure

    fig, axes = plt.subplots(1, len(QUANTITIES), figsize=(13, 4.2))
    for ax, q in zip(axes, QUANTITIES):
        for _, r in df.iterrows():
            ax.plot([r["cost_ratio"]], [r[f"ks_{q}"]], "o", c="C0")
            ax.plot([r["cost_ratio"]] * 2, [0, r[f"floor_{q}"]], "-", lw=6, alpha=0.25, c="grey")
            ax.annotate(
                f"{r['engine']} {r['case']}",
                (r["cost_ratio"], r[f"ks_{q}"]),
                fontsize=7,
                xytext=(4, 3),
                textcoords="offset points",
            )
        ax.plot([], [], "-", lw=6, alpha=0.25, c="grey", label="bootstrap floor (95 %, two-sample)")
        ax.plot([], [], "o", c="C0", label="KS(quick, paper scale)")
        ax.set_xscale("log")
        ax.set_xlabel("CPU cost of the paper-scale run / quick run (measured)")
        ax.set_ylabel(f"KS distance of P({q})")
        ax.set_title(f"P({q})")
        ax.set_ylim(bottom=0)
    axes[0].legend(fontsize=7)
    fig.suptitle("quick preset against the paper-scale run of the same case (the workflow's own outputs)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--paper", type=Path, default=ROOT / "results", help="results dir of the paper preset")
    ap.add_argument("--quick", type=Path, default=ROOT / "results" / "quick", help="results dir of the quick preset")
    ap.add_argument("--cases", default="hopper60", help="comma-separated cases (config.yaml cases)")
    ap.add_argument("--engines", default="lammps", help="comma-separated engines")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument(
        "--paper-seed",
        type=int,
        default=None,
        help="seed of the paper run (default --seed): the scatter between seeds, e.g. --quick results --seed 2 "
        "--paper-seed 1 compares two paper-scale seeds; not with --fixture",
    )
    ap.add_argument(
        "--scatter-seed",
        type=int,
        default=None,
        help="a second paper-scale seed: the seed scatter KS(paper seed K, paper run) per quantity and the band "
        "max(floor, seed scatter), recorded in the CSV and, under 'quick' and 'scatter', in a --fixture",
    )
    ap.add_argument(
        "--label",
        default=None,
        help="with --fixture: what the quick runs change (e.g. a lever's setting), stored per case as "
        "'<engine> <case>, LABEL' under the key '<engine>/<case>, LABEL'",
    )
    ap.add_argument("--n-boot", type=int, default=200)
    ap.add_argument(
        "--out",
        type=Path,
        default=ROOT / "results" / "speed_accuracy" / "presets",
        help="output stem: <out>.csv and <out>.png",
    )
    ap.add_argument(
        "--fixture",
        type=Path,
        default=None,
        help="also write a test fixture JSON here (e.g. tests/fixtures/speed_accuracy/hopper_quick_vs_paper.json); "
        "an existing one is merged by case key",
    )
    ap.add_argument(
        "--workflow-cores",
        type=int,
        default=2,
        help="snakemake --cores of the runs, as the fixture's workflow_target records it (1: one rank per job)",
    )
    a = ap.parse_args(argv)
    pairs = [
        (e.strip(), c.strip()) for e in a.engines.split(",") for c in a.cases.split(",") if e.strip() and c.strip()
    ]
    if a.fixture and a.paper_seed not in (None, a.seed):
        ap.error("--fixture records runs of one seed: leave --paper-seed out or equal to --seed")
    if a.scatter_seed is not None and a.scatter_seed == (a.seed if a.paper_seed is None else a.paper_seed):
        ap.error(f"--scatter-seed {a.scatter_seed} is the paper run's own seed: give another paper-scale seed")
    done = [
        _compare(a.paper, a.quick, e, c, a.seed, a.n_boot, a.paper_seed, a.scatter_seed) for e, c in pairs
    ]  # inputs checked first
    rows = [r for r, _ in done]
    fixture = None
    if a.fixture:  # every input it records is read before anything is written
        fixture = _fixture(a, sys.argv[1:] if argv is None else list(argv), pairs, [st for _, st in done])
    df = pd.DataFrame(rows)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    atomic.write_text(a.out.with_suffix(".csv"), df.to_csv(index=False))
    plot(df, a.out.with_suffix(".png"))
    cols = (
        ["engine", "case", "cpu_s_paper", "cpu_s_quick", "contacts_per_grain_paper", "contacts_per_grain_quick"]
        + [f"{p}_{q}" for q in QUANTITIES for p in ("ks", "floor")]
        + ["inside_band"]
        + ([f"seed_scatter_{q}" for q in QUANTITIES] + ["inside_seed_band"] if a.scatter_seed is not None else [])
    )
    with pd.option_context("display.width", 220, "display.max_columns", 30, "display.precision", 3):
        print(df[cols].to_string(index=False))
    if fixture is not None:
        f = Path(a.fixture)
        fixture = merge_fixture(json.loads(f.read_text()) if f.is_file() else None, fixture)
        atomic.write_text(f, json.dumps(fixture, indent=2, default=float) + "\n")
        print(f"[preset_check] wrote {_rel(a.fixture)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
