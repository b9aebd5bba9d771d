"""Hold the `quick` preset's HOPPER honest against the paper-scale hopper run.

tests/fixtures/speed_accuracy/hopper_quick_vs_paper.json stores, for the LAMMPS hopper30/45/60 and shaken
cases, the paper-scale run's and the quick run's summary numbers (quantiles of P(A), P(delta), P(alpha) at
p = 0.05 ... 0.95, their block-bootstrap q95, n, CPU seconds, deck variables) and per quantity the quick run's
KS distance to the paper run with its two-sample floor sqrt(q95_quick^2 + q95_paper^2).  It records the
command that made it from the workflow's own outputs (``python benchmarks/preset_check.py --paper results
--quick results/quick --cases hopper60,hopper45,hopper30,shaken --engines lammps ... --fixture ...``; its
'workflow_target' names the make/snakemake commands that build both result dirs).  The references are the
PAPER-SCALE runs (N = 5000, paper geometry, dt = 0.01 t_c, 4e5 + 4e5 steps, 21 snapshots, funnel-only
analysis); the quick setting keeps N = 5000 and the paper's geometry, with dt = 0.02 t_c and 1.2e5 + 2e5
steps (21 snapshots; psi 30: 1.2e5 + 4e5 steps, dump_every 20000, 21 snapshots).

Measured (KS in P(A) / P(delta) / P(alpha) against the floors): psi 60 0.018 / 0.010 / 0.015 against
0.019 / 0.016 / 0.017; psi 45 and the shaken hopper inside with margin; psi 30 0.013 / 0.005 / 0.008 against
0.014 / 0.013 / 0.014 (with the psi 60 sample length it was 0.018 / 0.009 / 0.016, A and alpha outside), at
1.6-2.3x less CPU.

The tests: the fixture is complete and covers every hopper scene; each stored quick run is cheaper than its
paper run and lies inside the floor for every quantity; config.yaml's quick preset (hopper scene + case overrides, LAMMPS) is exactly the checked
setting; and a fresh quick run (LAMMPS hopper60, ~5 min of CPU) reproduces the stored quick run's CDFs at
its own quantiles within the two-sample floor, and the paper run's within the floor.
"""
from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
FIXTURE = ROOT / "tests" / "fixtures" / "speed_accuracy" / "hopper_quick_vs_paper.json"
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "inputs"))
sys.path.insert(0, str(ROOT / "benchmarks"))
from preset_support import resolved_preset, run_and_analyse, settings_mismatch  # noqa: E402

QUANTITIES = ("A", "delta", "alpha")
CASE = "lammps/hopper60"            # the case a fresh run re-checks (~5 min of CPU)
CASES = sorted(json.loads(FIXTURE.read_text())["cases"])   # every checked hopper case (lammps/<case>)
CHECKED_KEYS = ("n_particles", "wall_length", "opening", "steps_transient", "steps_sample", "dump_every")
SCENE_KEYS = {"shaken": ("amplitude", "period_tc")}      # further keys checked per scene
# measured shortfalls of the quick preset (README "Speed against accuracy"), each a strict xfail; none since
# psi 30 samples 4e5 steps (with 2e5 it was 1.3x / 1.1x outside in P(A) / P(alpha))
SHORTFALLS: set[tuple[str, str]] = set()
INSIDE_CASES = [pytest.param(n, q, marks=pytest.mark.xfail(strict=True, reason="measured shortfall, see README"))
                if (n, q) in SHORTFALLS else (n, q) for n in CASES for q in QUANTITIES]


@pytest.fixture(scope="module")
def fix():
    return json.loads(FIXTURE.read_text())


@pytest.fixture(scope="module")
def case(fix):
    return fix["cases"][CASE]


def test_fixture_covers_every_hopper_scene(fix):
    """The stored check covers the three hopper angles and the shaken hopper of the quick preset."""
    assert set(CASES) >= {"lammps/hopper60", "lammps/hopper45", "lammps/hopper30", "lammps/shaken"}, CASES


@pytest.mark.parametrize("name", CASES)
def test_fixture_records_how_it_was_made(fix, name):
    """The fixture names its command and workflow target, its reference is paper scale (N >= 5000,
    dt = 0.01 t_c), and every quantity has monotone quantiles and a finite floor."""
    case = fix["cases"][name]
    assert "preset_check.py" in fix["command"] and "--fixture" in fix["command"]
    assert "preset-check" in fix["workflow_target"] and fix["rule"] and fix["generated_utc"]
    paper = case["paper"]["lammps_deck_vars"]
    assert float(paper["n_particles"]) >= 5000
    assert np.isclose(float(paper["dt_frac"]), 0.01)
    for part in ("paper", "quick"):
        assert case[part]["snapshots"] >= 2 and case[part]["cpu_s"] > 0
        for q in QUANTITIES:
            d = case[part]["quantities"][q]
            qs = d["quantiles"]
            vals = [qs[k] for k in sorted(qs, key=float)]
            assert len(vals) == 5 and np.all(np.diff(vals) >= 0), (part, q, vals)
            assert 0 < d["q95_boot_ks"] < 0.5 and d["n"] > 100, (part, q, d)


@pytest.mark.parametrize("name,q", INSIDE_CASES)
def test_stored_quick_run_is_inside_the_floor(fix, name, q):
    """The checked quick run: KS to the paper run <= floor = sqrt(q95_quick^2 + q95_paper^2), and it
    costs less than 1/1.5 of the paper run's CPU."""
    case = fix["cases"][name]
    d = case["quick"]["quantities"][q]
    floor = np.hypot(d["q95_boot_ks"], case["paper"]["quantities"][q]["q95_boot_ks"])
    assert np.isclose(d["floor"], floor, rtol=1e-9)
    assert case["paper"]["cpu_s"] / case["quick"]["cpu_s"] > 1.5
    assert d["inside"] and d["ks_to_reference"] <= d["floor"], (q, d)


@pytest.mark.parametrize("name", CASES)
def test_config_quick_preset_is_the_validated_one(fix, name):
    """config.yaml presets.quick (the case's scene with its overrides, and physics.dt_frac) equals the
    settings the fixture validated; otherwise regenerate the fixture (its 'command', after building both
    runs with its 'workflow_target') after changing the preset."""
    case = fix["cases"][name]
    quick = resolved_preset("quick")
    c = quick["cases"][name.split("/", 1)[1]]
    scene = {**quick["scenes"][c["scene"]], **(c.get("vars") or {})}
    keys = CHECKED_KEYS + ("psi",) + SCENE_KEYS.get(c["scene"], ())
    missing = [k for k in keys if k not in scene]
    assert not missing, f"config.yaml scenes.{c['scene']} lacks {missing}: the deck default would differ from the validated run"
    got = {"dt_frac": float(quick["physics"]["dt_frac"]), **{k: float(scene[k]) for k in keys}}
    bad = settings_mismatch(got, case["quick"]["lammps_deck_vars"])
    assert not bad, (f"config.yaml quick preset differs from the validated settings in {FIXTURE.name} "
                     f"(key: (config, validated)) {bad}; regenerate it with `{fix['command']}` after changing it")


@pytest.mark.validate
@pytest.mark.skipif(shutil.which("lmp", path=str(Path(sys.executable).parent)) is None and shutil.which("lmp") is None,
                    reason="LAMMPS (lmp) not installed")
def test_fresh_quick_run_reproduces_reference_cdfs(case, tmp_path):
    """Run the validated quick setting now (LAMMPS hopper60) and compare its ECDFs (the samples
    preset_check compares: speed_accuracy.load_samples) at the paper run's stored quantiles:
    |F_fresh(x_p) - p| <= floor (a KS-type bound at 5 points; a run inside the floor satisfies it);
    and at the stored quick run's quantiles within the two-sample floor sqrt(2) q95_quick."""
    import speed_accuracy as sa
    from postproc import cdfs
    smp = sa.load_samples(run_and_analyse("hopper", case["quick"]["lammps_deck_vars"], tmp_path))
    # (non-rattler A, every contact's delta and alpha)
    assert len(smp.snapshots) == case["quick"]["snapshots"]
    report, bad = [], []
    for q in QUANTITIES:
        assert smp.n(q) > 100, q
        F_at = lambda x: float(np.interp(x, cdfs.FINE_EDGES[q], smp.cdf(q)))  # noqa: E731  (inverse of Samples.quantile)
        d = case["quick"]["quantities"][q]
        floor, floor_self = d["floor"], np.sqrt(2.0) * d["q95_boot_ks"]
        for (p, xp), (p2, xq) in zip(case["paper"]["quantities"][q]["quantiles"].items(), d["quantiles"].items()):
            assert p == p2
            Fp, Fq = F_at(xp), F_at(xq)
            report.append((q, float(p), xp, Fp, floor, xq, Fq, floor_self))
            if abs(Fp - float(p)) > floor:      # the accuracy claim: the paper run's CDF within the floor
                bad.append(("paper", q, p, xp, Fp, floor))
            if abs(Fq - float(p)) > floor_self:  # reproducibility of the preset itself (two-sample floor)
                bad.append(("quick", q, p, xq, Fq, floor_self))
    print("\nquantity  p     x_paper    F_fresh  floor    x_quick    F_fresh  sqrt2*q95")
    for q, p, xp, Fp, fl, xq, Fq, fs in report:
        print(f"{q:8s} {p:.2f}  {xp:9.4f}  {Fp:.4f}   {fl:.4f}  {xq:9.4f}  {Fq:.4f}   {fs:.4f}")
    assert not bad, bad
