"""Hold the `quick` preset's HOPPER honest against the paper-scale hopper run.

tests/fixtures/speed_accuracy/hopper_quick_vs_paper.json stores, for the LAMMPS hopper30/45/60 and shaken
cases and the LIGGGHTS hopper60, the paper-scale run's and the quick run's summary numbers (quantiles of P(A),
P(delta), P(alpha) at p = 0.05 ... 0.95, their block-bootstrap q95, n, CPU seconds, deck variables) and per
quantity the quick run's KS distance to the paper run with its two-sample floor sqrt(q95_quick^2 + q95_paper^2).
It records the commands that made it from the workflow's own outputs: the top-level 'command' for the LAMMPS
cases (``python benchmarks/preset_check.py --paper results --quick results/quick --cases
hopper60,hopper45,hopper30,shaken --engines lammps ... --fixture ...``), and ``liggghts/hopper60`` its own
(``... --cases hopper60 --engines liggghts --workflow-cores 1 ...``, merged into the file by case key); each
'workflow_target' names the make/snakemake commands that build both result dirs.  The references are the
PAPER-SCALE runs (N = 5000, paper geometry, dt = 0.01 t_c, 4e5 + 4e5 steps, 21 snapshots, funnel-only
analysis); the quick setting keeps N = 5000 and the paper's geometry, with dt = 0.02 t_c and 1.2e5 + 2e5
steps (21 snapshots; psi 30: 1.2e5 + 4e5 steps, dump_every 20000, 21 snapshots).  A case made now records
the analysis conventions of both runs ('analysis', from their summary.json: for LIGGGHTS hopper60 the
workflow's main convention authors_chains, unsymmetrised tensor, sigma1 from the 3x3 eigenvalues, chain
members); the LAMMPS cases carry none: they were analysed with postproc's default conventions (symmetric
tensor, in-plane sigma1, >= 2 loaded contacts, every stressed grain) before analysis conventions were options.
A fresh run is analysed with its record's conventions (preset_support.analysis_options).

Measured (KS in P(A) / P(delta) / P(alpha) against the floors), LAMMPS: psi 60 0.018 / 0.010 / 0.015 against
0.019 / 0.016 / 0.017; psi 45 and the shaken hopper inside with margin; psi 30 0.013 / 0.005 / 0.008 against
0.014 / 0.013 / 0.014 (with the psi 60 sample length it was 0.018 / 0.009 / 0.016, A and alpha outside), at
1.6-2.3x less CPU.  LIGGGHTS psi 60 (one rank each, --cores 1): 344 against 654 CPU s (1.9x less), 0.0059 /
0.0054 / 0.0073 against 0.0051 / 0.018 / 0.017: P(A) 1.16x outside, a listed shortfall (85 % of its stressed
grains lie within 0.005 of A = -1, one fine-grid step, so its floor is about a quarter of the LAMMPS one);
its fresh quick run (the validate test below, engine and analysis on one rank) took 643 s of wall time on the
shared, loaded 2-core machine and reproduced the stored quick run's quantiles exactly (|F - p| < 1e-4).  A
second paper-scale seed (benchmarks/results/liggghts_hopper60_seed_scatter.json, preset_check --paper-seed)
puts the quick run inside for all three (P(A) 0.0029 against 0.0052): the P(A) shortfall is against seed 1.

The tests: every hopper case of config.yaml's quick preset has a stored LAMMPS check, and every engine a stored
hopper60; per stored case, the quick preset (hopper scene + case overrides, as the workflow resolves it) is
exactly the checked setting and that setting's record is complete, names its engine and workflow targets,
is cheaper than its paper run and inside the floor for every quantity except the listed SHORTFALLS (which
must be outside); and, per engine, a fresh quick run (hopper60, 5-6 min of CPU in either engine) reproduces
the stored quick run's CDFs at its own quantiles within the two-sample floor, and the paper run's within the
floor (a 5-point check, weaker than the KS).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from engines import marks
from preset_support import ENGINES, deck_vars, resolved_preset, run_and_analyse, settings_mismatch, stored_case

from benchmarks.preset_check import provenance

ROOT = Path(__file__).resolve().parent.parent
FIXTURE = ROOT / "tests" / "fixtures" / "speed_accuracy" / "hopper_quick_vs_paper.json"

QUANTITIES = ("A", "delta", "alpha")
FRESH_CASE = "hopper60"  # the case a fresh run re-checks (~5 min of CPU)
CASES = sorted(json.loads(FIXTURE.read_text())["cases"])  # every checked hopper case (<engine>/<case>)
CHECKED_KEYS = ("n_particles", "wall_length", "opening", "steps_transient", "steps_sample", "dump_every")
SCENE_KEYS = {"shaken": ("amplitude", "period_tc")}  # further keys checked per scene
# measured shortfalls of the quick preset (README "Speed against accuracy"): (<engine>/<case>, quantity) pairs
# whose stored quick run must be OUTSIDE the floor (a strict expectation, like a strict xfail).  LAMMPS: none since
# psi 30 samples 4e5 steps (with 2e5 it was 1.3x / 1.1x outside in P(A) / P(alpha)).  LIGGGHTS psi 60: P(A) is
# 1.16x outside (KS 0.0059 against a floor of 0.0051; 85 % of its stressed grains lie within 0.005 of A = -1,
# one step of the fine grid, so its floor is about a quarter of the LAMMPS one)
SHORTFALLS: set[tuple[str, str]] = {("liggghts/hopper60", "A")}


@pytest.fixture(scope="module")
def fix():
    return json.loads(FIXTURE.read_text())


def check_record(fix: dict, name: str) -> None:
    """The stored case is complete and inside the floor: the fixture names its command and workflow target;
    the reference is paper scale (N >= 5000, dt = 0.01 t_c); every quantity of both runs has 5 monotone
    quantiles, a finite q95 and n > 100; floor = sqrt(q95_quick^2 + q95_paper^2); KS(quick, paper) <= floor
    (outside for a listed shortfall); and the quick run costs less than 1/1.5 of the paper run's CPU."""
    case = fix["cases"][name]
    engine, case_name = name.split("/", 1)
    prov = provenance(fix, name)  # the case's own command etc. where a merge gave it them, else the top level
    assert "preset_check.py" in prov["command"] and "--fixture" in prov["command"], prov
    assert engine in prov["command"].split("--engines ", 1)[1].split()[0].split(","), prov
    for d in ("results", "results/quick"):  # the workflow target builds this case's analyses of both presets
        assert f"{d}/analysis/{engine}/{case_name}/seed1/summary.json" in prov["workflow_target"], prov
    assert prov["rule"] and prov["generated_utc"]
    paper = deck_vars(case["paper"], engine)
    assert float(paper["n_particles"]) >= 5000
    assert np.isclose(float(paper["dt_frac"]), 0.01)
    assert case["paper"]["cpu_s"] / case["quick"]["cpu_s"] > 1.5
    for part in ("paper", "quick"):
        assert case[part]["snapshots"] >= 2 and case[part]["cpu_s"] > 0
        for q in QUANTITIES:
            d = case[part]["quantities"][q]
            vals = [d["quantiles"][k] for k in sorted(d["quantiles"], key=float)]
            assert len(vals) == 5 and np.all(np.diff(vals) >= 0), (part, q, vals)
            assert 0 < d["q95_boot_ks"] < 0.5 and d["n"] > 100, (part, q, d)
    for q in QUANTITIES:
        d = case["quick"]["quantities"][q]
        floor = np.hypot(d["q95_boot_ks"], case["paper"]["quantities"][q]["q95_boot_ks"])
        assert np.isclose(d["floor"], floor, rtol=1e-9)
        inside = d["ks_to_reference"] <= d["floor"]
        assert d["inside"] == inside
        assert inside != ((name, q) in SHORTFALLS), (name, q, d)


def test_every_quick_hopper_case_has_a_stored_check(fix):
    """Reason: each hopper/shaken case of config.yaml's quick preset, as the workflow resolves it, has a stored
    LAMMPS check in the fixture (a new case without one would go unchecked)."""
    quick = resolved_preset("quick")
    wanted = {f"lammps/{n}" for n, c in quick["cases"].items() if c["scene"] in ("hopper", "shaken")}
    assert wanted and wanted <= set(CASES), sorted(wanted - set(CASES))


@pytest.mark.parametrize("engine", ENGINES)
def test_every_engine_has_a_stored_fresh_case(fix, engine):
    """Reason: the fresh quick run of each engine is checked against a stored paper-scale reference, not
    skipped (a fixture regenerated without the LIGGGHTS case would silently drop its check)."""
    assert f"{engine}/{FRESH_CASE}" in CASES, CASES


@pytest.mark.parametrize("name", CASES)
def test_config_quick_preset_is_the_validated_one(fix, name):
    """Reason: config.yaml presets.quick (the case's scene with its overrides, and physics.dt_frac) equals the
    settings of the stored quick run, and that run is a complete record inside the floor (check_record);
    otherwise regenerate the fixture (its 'command', after building both runs with its 'workflow_target')."""
    check_record(fix, name)
    engine, case_name = name.split("/", 1)
    case = fix["cases"][name]
    quick = resolved_preset("quick")
    c = quick["cases"][case_name]
    scene = {**quick["scenes"][c["scene"]], **(c.get("vars") or {})}
    keys = CHECKED_KEYS + ("psi",) + SCENE_KEYS.get(c["scene"], ())
    missing = [k for k in keys if k not in scene]
    assert not missing, (
        f"config.yaml scenes.{c['scene']} lacks {missing}: the deck default would differ from the validated run"
    )
    got = {"dt_frac": float(quick["physics"]["dt_frac"]), **{k: float(scene[k]) for k in keys}}
    bad = settings_mismatch(got, deck_vars(case["quick"], engine))
    assert not bad, (
        f"config.yaml quick preset differs from the validated settings in {FIXTURE.name} "
        f"(key: (config, validated)) {bad}; regenerate it with `{fix['command']}` after changing it"
    )


@pytest.mark.validate
@pytest.mark.xdist_group("hoppers")  # make validate: the two ~400-650 s hoppers on the other worker
@pytest.mark.parametrize("engine", [pytest.param(e, marks=marks(e)) for e in ENGINES])
def test_fresh_quick_run_reproduces_reference_cdfs(fix, engine, tmp_path):
    """Reason: the validated quick setting of hopper60 run now has ECDFs (the samples preset_check compares:
    postproc.samples.load_samples) at the paper run's stored quantiles within the floor (|F_fresh(x_p) - p| <=
    floor, a KS-type bound at 5 points), and at the stored quick run's quantiles within sqrt(2) q95_quick."""
    from postproc import cdfs, samples

    name = f"{engine}/{FRESH_CASE}"
    case = stored_case(FIXTURE, engine, name, lambda d: d["cases"].get(name))
    # analysed with the record's conventions (its 'analysis'; none: postproc's defaults)
    an = run_and_analyse("hopper", deck_vars(case["quick"], engine), tmp_path, engine, case.get("analysis"))
    smp = samples.load_samples(an)  # (non-rattler A, every contact's delta and alpha)
    assert len(smp.snapshots) == case["quick"]["snapshots"]
    report, bad = [], []
    for q in QUANTITIES:
        assert smp.n(q) > 100, q
        F_at = lambda x: float(np.interp(x, cdfs.FINE_EDGES[q], smp.cdf(q)))  # noqa: B023  (inverse of Samples.quantile, used in this pass)
        d = case["quick"]["quantities"][q]
        floor, floor_self = d["floor"], np.sqrt(2.0) * d["q95_boot_ks"]
        for (p, xp), (p2, xq) in zip(case["paper"]["quantities"][q]["quantiles"].items(), d["quantiles"].items()):
            assert p == p2
            Fp, Fq = F_at(xp), F_at(xq)
            report.append((q, float(p), xp, Fp, floor, xq, Fq, floor_self))
            if abs(Fp - float(p)) > floor:  # the accuracy claim: the paper run's CDF within the floor
                bad.append(("paper", q, p, xp, Fp, floor))
            if abs(Fq - float(p)) > floor_self:  # reproducibility of the preset itself (two-sample floor)
                bad.append(("quick", q, p, xq, Fq, floor_self))
    print(f"\n{name}: quantity  p     x_paper    F_fresh  floor    x_quick    F_fresh  sqrt2*q95")
    for q, p, xp, Fp, fl, xq, Fq, fs in report:
        print(f"{q:8s} {p:.2f}  {xp:9.4f}  {Fp:.4f}   {fl:.4f}  {xq:9.4f}  {Fq:.4f}   {fs:.4f}")
    assert not bad, bad
