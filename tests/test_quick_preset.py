"""Hold the `quick` preset honest: the sheared packing against its paper-scale reference.

tests/fixtures/speed_accuracy/quick_vs_reference.json stores the reference run's summary numbers
(quantiles of P(A), P(delta), P(alpha) and its bootstrap noise floor) and the validated quick
settings with their measured KS distances; it records the command that regenerated it
(``snakemake --cores 2 speed_accuracy_fixture`` = ``python benchmarks/speed_accuracy.py --levers quick
--fixture ...``).  The reference is the PAPER-SCALE shear run (N = 5000, dt = 0.01 t_c, the paper's rate,
strain 0.266 + 0.266, one packing: 2321 CPU s here); the label says so.

Band = max(bootstrap floor, seed scatter).  The decks start the Lees-Edwards shear with the affine profile
(inputs/lammps/in.shear; started from rest the shear stayed in a band at the periodic boundary and the packing
never jammed, README "Shear: the start of the flow").  Two packings were run at paper scale (seeds 1 and 2,
2863 and 2981 CPU s with 3-4 runs sharing the 2 cores): both jam (2D pressure 1580 and 3080 m g/d_p), and their
KS distances (seed scatter) are 0.030 / 0.016 / 0.015 in P(A) / P(delta) / P(alpha), ABOVE the bootstrap floors
of one run (0.012 / 0.010 / 0.005: the jammed runs are steady in time, so the floor is small), so the band is the
seed scatter.  Measured: the quick setting (N = 5000, paper rate, dt = 0.02 t_c, strain 0.266 + 0.1; 1000 CPU s,
2.9x cheaper) is inside the band for all three (KS 0.017 / 0.005 / 0.014), but outside one run's floor in P(A)
and P(alpha).  (With the former rest start: 818 CPU s, KS 0.014 / 0.012 / 0.012 against floors 0.036 / 0.019 /
0.027, seed scatter 0.006 / 0.008 / 0.008.)

LIGGGHTS: tests/fixtures/speed_accuracy/shear_quick_vs_paper.json (``liggghts/shear``) records the workflow's own
runs, made by ``python benchmarks/preset_check.py --paper results --quick results/quick --cases shear --engines
liggghts --scatter-seed 2 --workflow-cores 1 --fixture ...``: the paper preset's shear (seed 1; seed 2 gives the
seed scatter) against the quick preset's, whose transient the deck's steady-state test ends.  Both are analysed
with the workflow's main convention (authors_chains, the record's 'analysis'), A and angles over the grains
inside the rough walls.  Its numbers are in README "Speed against accuracy" (the generated table).

The tests, per engine: config.yaml's quick preset (shear scene) is exactly the checked setting, and that
setting's stored record is complete (monotone quantiles, finite floors, band = max(floor, seed scatter)) and
inside the band for every quantity (outside for a listed SHORTFALL) at less than 1/1.5 of the reference's CPU;
and a fresh quick run (shear, one rank; LAMMPS: 802 s in a clean-clone CI run; LIGGGHTS: 766 s on the loaded
machine, its quantiles those of the stored run to 1e-5) analysed with the record's conventions reproduces the
stored quick run's CDFs at its quantiles within the two-sample floor, and the reference's within the band
(a listed shortfall excepted).  A missing record fails.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from engines import marks
from preset_support import ENGINES, deck_vars, resolved_preset, run_and_analyse, settings_mismatch, stored_case

from benchmarks.preset_check import provenance

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = {
    "lammps": ROOT / "tests" / "fixtures" / "speed_accuracy" / "quick_vs_reference.json",
    "liggghts": ROOT / "tests" / "fixtures" / "speed_accuracy" / "shear_quick_vs_paper.json",
}
CASE = "shear"

QUANTITIES = ("A", "delta", "alpha")
INSIDE = QUANTITIES  # quantities the quick preset is claimed to reproduce at paper scale
# measured shortfalls (engine, quantity) whose stored quick run must be OUTSIDE its band (a strict expectation):
# the LIGGGHTS shear's P(alpha), KS 0.0131 against a band of 0.0113 (1.16x; the seed scatter, two paper seeds)
SHORTFALLS: set[tuple[str, str]] = {("liggghts", "alpha")}


def grid_cdf(values: np.ndarray, q: str):
    """The CDF of ``values`` as the fixture's quantiles were made: counts on postproc's fine grid
    (cdfs.FINE_EDGES: 0.005 in A, 0.05 deg in angles), exact at the edges, linear between them
    (postproc.samples.Samples.quantile inverts exactly this).  The raw ECDF would not do: in the jammed
    shear 6 % of the grains have A in the single bin (-1, -0.995], so the raw ECDF at the interpolated
    reference quantile x(0.1) is 0.126, not 0.1, for the reference run itself."""
    from postproc.cdfs import FINE_EDGES, fine_counts

    e = FINE_EDGES[q]
    c = fine_counts(values, q)
    F = np.cumsum(c)[:-1] / max(c.sum(), 1)
    return lambda x: float(np.interp(x, e, F))


def _from_preset_check(fixture: dict) -> dict | None:
    """A benchmarks/preset_check.py record of the workflow's own shear runs (``<engine>/shear`` of a fixture
    made with --scatter-seed) in the shape of a speed_accuracy record: its paper run as ``reference``, its
    quick run as ``quick``, plus its provenance, analysis conventions and second paper-scale seed."""
    name = next((n for n in fixture["cases"] if n.split("/", 1)[1] == CASE), None)
    if name is None:
        return None
    case = fixture["cases"][name]
    return {
        "format": "preset_check",
        "case": name,
        **provenance(fixture, name),
        "analysis": case["analysis"],
        "reference": case["paper"],
        "quick": {"status": "ok", **case["quick"]},
        "scatter": case["scatter"],
    }


def stored(engine: str) -> dict:
    """The engine's stored record (reference + quick run; a failure when it is missing): LAMMPS's
    from benchmarks/speed_accuracy.py (its own runs), LIGGGHTS's from benchmarks/preset_check.py (the
    workflow's paper and quick runs, :func:`_from_preset_check`)."""
    if engine == "lammps":
        return stored_case(FIXTURES[engine], engine, CASE, lambda d: d)
    return stored_case(FIXTURES[engine], engine, CASE, _from_preset_check)


def check_band(fix: dict, engine: str) -> None:
    """Per quantity: a recorded seed scatter, band = max(floor, seed scatter), and KS(quick, reference) <= band
    for the quantities claimed (outside for a listed shortfall)."""
    for q in QUANTITIES:
        d = fix["quick"]["quantities"][q]
        assert d["seed_scatter"] is not None and d["seed_scatter"] > 0, d
        assert 0 < d["floor"] < 0.5
        assert d["band"] == pytest.approx(max(d["floor"], d["seed_scatter"]))
        if q in INSIDE:
            assert (d["ks_to_reference"] <= d["band"]) != ((engine, q) in SHORTFALLS), (engine, q, d)


def check_record(fix: dict) -> None:
    """The stored record is complete and its quick run is inside the band: it names its command and its
    (paper-scale) reference; every quantity has monotone quantiles and finite floors; band = max(floor,
    seed scatter) with a recorded seed scatter; KS(quick, reference) <= band; and the quick run costs less
    than 1/1.5 of the reference's CPU."""
    assert "speed_accuracy.py" in fix["command"] and "--levers" in fix["command"]
    assert "speed_accuracy_fixture" in fix["workflow_target"]
    label = fix["reference"]["label"]
    assert "paper scale" in label and fix["reference"]["settings"]["n_particles"] >= 5000, label
    assert fix["quick"]["status"] == "ok"
    assert fix["quick"]["cpu_s"] * 1.5 < fix["reference"]["cpu_s"]
    for part in ("reference", "quick"):
        for q in QUANTITIES:
            qs = fix[part]["quantities"][q]["quantiles"]
            vals = [qs[k] for k in sorted(qs, key=float)]
            assert np.all(np.diff(vals) >= 0), (part, q, vals)
            assert 0 < fix[part]["quantities"][q]["q95_boot_ks"] < 0.5
    check_band(fix, "lammps")


def check_preset_record(fix: dict, engine: str) -> None:
    """A preset_check record (:func:`_from_preset_check`) is complete and its quick run inside the band: it
    names its command (with a second paper seed) and workflow target; the reference is the paper preset's run
    (N >= 5000, dt = 0.01 t_c) and the second seed differs from it in the seed alone; both runs have 5 monotone
    quantiles, finite q95 and n > 100 per quantity; floor = sqrt(q95_quick^2 + q95_paper^2); inside flags agree
    with the numbers; band as :func:`check_band`; and the quick run costs less than 1/1.5 of the paper run."""
    cmd = fix["command"]
    assert "preset_check.py" in cmd and "--fixture" in cmd and "--scatter-seed" in cmd, cmd
    assert engine in cmd.split("--engines ", 1)[1].split()[0].split(","), cmd
    assert f"results/analysis/{engine}/{CASE}/seed{fix['scatter']['seed']}/summary.json" in fix["workflow_target"]
    paper, other = deck_vars(fix["reference"], engine), fix["scatter"][f"{engine}_deck_vars"]
    assert float(paper["n_particles"]) >= 5000 and np.isclose(float(paper["dt_frac"]), 0.01), paper
    assert {k: v for k, v in paper.items() if k != "seed"} == {k: v for k, v in other.items() if k != "seed"}
    assert paper["seed"] != other["seed"]
    assert fix["quick"]["cpu_s"] * 1.5 < fix["reference"]["cpu_s"]
    for part in ("reference", "quick"):
        for q in QUANTITIES:
            d = fix[part]["quantities"][q]
            vals = [d["quantiles"][k] for k in sorted(d["quantiles"], key=float)]
            assert len(vals) == 5 and np.all(np.diff(vals) >= 0), (part, q, vals)
            assert 0 < d["q95_boot_ks"] < 0.5 and d["n"] > 100, (part, q, d)
    for q in QUANTITIES:
        d = fix["quick"]["quantities"][q]
        floor = np.hypot(d["q95_boot_ks"], fix["reference"]["quantities"][q]["q95_boot_ks"])
        assert np.isclose(d["floor"], floor, rtol=1e-9)
        assert d["inside"] == (d["ks_to_reference"] <= d["floor"])
        assert d["inside_band"] == (d["ks_to_reference"] <= d["band"])
    check_band(fix, engine)


@pytest.mark.parametrize("engine", ENGINES)
def test_config_quick_preset_is_the_validated_one(engine):
    """Reason: config.yaml presets.quick (shear scene and physics.dt_frac), as the workflow resolves it,
    equals the settings of the stored quick run, and that run is a complete record inside the band
    (check_record); otherwise regenerate the fixture (its 'workflow_target') after changing the preset."""
    fix = stored(engine)
    if fix.get("format") == "preset_check":
        check_preset_record(fix, engine)
    else:
        check_record(fix)
    quick = resolved_preset("quick")
    v = deck_vars(fix["quick"], engine)
    got = {
        "dt_frac": float(quick["physics"]["dt_frac"]),
        **{
            k: float(quick["scenes"]["shear"][k])
            for k in (
                "n_particles",
                "gdot_hat",
                "steps_compress",
                "steps_relax",
                "steps_transient",
                "steps_sample",
                "dump_every",
            )
            if k in quick["scenes"]["shear"]
        },
    }
    missing = [k for k in ("steps_relax",) if k not in got]
    assert not missing, (
        f"config.yaml scenes.shear lacks {missing}: the deck default would differ from the validated run"
    )
    bad = settings_mismatch(got, v)
    assert not bad, (
        f"config.yaml quick preset differs from the validated settings in {FIXTURES[engine].name} "
        f"(key: (config, validated)) {bad}; run `{fix['workflow_target']}` after changing it"
    )


@pytest.mark.validate
@pytest.mark.xdist_group("shear_and_cluster")  # make validate: ~800 s shear + ~150 s cluster on one worker
@pytest.mark.parametrize("engine", [pytest.param(e, marks=marks(e)) for e in ENGINES])
def test_fresh_quick_run_reproduces_reference_cdfs(engine, tmp_path):
    """Reason: the validated quick setting run now (shear, one rank) has ECDFs at the reference's stored
    quantiles within the stored band (|F_quick(x_p) - p| <= band, a KS-type bound at 5 points; not for a listed
    shortfall, outside by its record), and at the stored quick run's quantiles within the two-sample floor
    sqrt(2) q95."""
    fix = stored(engine)
    # analysed with the record's conventions (a preset_check record's 'analysis'; none: postproc's defaults)
    an = run_and_analyse("shear", deck_vars(fix["quick"], engine), tmp_path, engine, fix.get("analysis"))
    import pandas as pd

    P = pd.read_parquet(an / "particles.parquet", columns=["A", "rattler"])
    C = pd.read_parquet(an / "contacts.parquet", columns=["delta", "alpha"])
    values = {
        "A": P.loc[~P["rattler"].astype(bool), "A"].to_numpy(),
        "delta": C["delta"].to_numpy(),
        "alpha": C["alpha"].to_numpy(),
    }
    report = []
    for q in QUANTITIES:
        x = values[q][np.isfinite(values[q])]
        assert len(x) > 100, q
        F_at = grid_cdf(x, q)
        band = fix["quick"]["quantities"][q]["band"]
        floor_self = fix["quick"]["quantities"][q]["q95_boot_ks"]
        for p, xp in fix["reference"]["quantities"][q]["quantiles"].items():
            F = F_at(xp)
            report.append((q, float(p), xp, F))
            if q in INSIDE and (engine, q) not in SHORTFALLS:  # the accuracy claim: the reference's CDF in the band
                assert abs(F - float(p)) <= band, (q, p, xp, F, band)
        # reproducibility of the preset itself: the fresh run at the stored quick quantiles
        for p, xq in fix["quick"]["quantities"][q]["quantiles"].items():
            F = F_at(xq)
            assert abs(F - float(p)) <= np.sqrt(2.0) * floor_self, (q, p, xq, F, floor_self)  # two-sample floor
    print(f"\n{engine}: quantity  p     x_ref      F_quick(x_ref)")
    for q, p, xp, F in report:
        print(f"{q:8s} {p:.2f}  {xp:9.4f}  {F:.4f}")
