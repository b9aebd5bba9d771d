"""benchmarks/preset_check.py --fixture merges into an existing fixture by case key.

A run that compares some cases must not drop the others (the LAMMPS cases of
tests/fixtures/speed_accuracy/hopper_quick_vs_paper.json stay as they were when a LIGGGHTS case is added),
and every case keeps the command that made it.  The expected files are written out by hand here.
"""

from __future__ import annotations

import json

import pytest

from benchmarks import preset_check

PROV_A = {"command": "cmd A", "generated_utc": "2026-01-01T00:00:00Z", "rule": "rule", "workflow_target": "wt A"}
PROV_B = {"command": "cmd B", "generated_utc": "2026-02-02T00:00:00Z", "rule": "rule", "workflow_target": "wt B"}


def _case(x: float) -> dict:
    return {"paper": {"cpu_s": 2 * x, "q": [0.1, x]}, "quick": {"cpu_s": x, "q": [0.2, 1e-17 + x]}}


def _dump(d: dict) -> str:
    return json.dumps(d, indent=2, default=float) + "\n"


OLD = {**PROV_A, "cases": {"lammps/hopper60": _case(1.0), "lammps/shaken": _case(0.3333333333333333)}}


def test_new_case_joins_and_the_others_stay_byte_identical():
    """Reason: adding liggghts/hopper60 keeps both LAMMPS cases and the top-level provenance exactly; the new
    case carries its own command (the top-level one names only the LAMMPS run)."""
    merged = preset_check.merge_fixture(OLD, {**PROV_B, "cases": {"liggghts/hopper60": _case(5.0)}})
    assert list(merged["cases"]) == ["lammps/hopper60", "lammps/shaken", "liggghts/hopper60"]
    assert merged["cases"]["liggghts/hopper60"] == {**PROV_B, **_case(5.0)}
    text = _dump(merged)
    rest = json.loads(text)
    del rest["cases"]["liggghts/hopper60"]
    assert _dump(rest) == _dump(OLD)  # the file less the new case is the old file, byte for byte
    assert preset_check.provenance(rest, "lammps/shaken") == PROV_A
    assert preset_check.provenance(json.loads(text), "liggghts/hopper60") == PROV_B
    assert preset_check.provenance(json.loads(text), "lammps/hopper60") == PROV_A


def test_replacing_every_top_level_case_takes_the_top_level():
    """Reason: a rerun of all LAMMPS cases writes the top-level provenance as a fresh fixture would, and a
    case with its own provenance (here the LIGGGHTS one) keeps it."""
    with_lig = preset_check.merge_fixture(OLD, {**PROV_B, "cases": {"liggghts/hopper60": _case(5.0)}})
    prov_c = {**PROV_A, "command": "cmd C", "workflow_target": "wt C"}
    new = {**prov_c, "cases": {"lammps/hopper60": _case(7.0), "lammps/shaken": _case(8.0)}}
    merged = preset_check.merge_fixture(with_lig, new)
    assert {k: merged[k] for k in preset_check.PROVENANCE} == prov_c
    assert merged["cases"]["lammps/hopper60"] == _case(7.0)  # no per-case keys: the top level is its own
    assert merged["cases"]["liggghts/hopper60"] == {**PROV_B, **_case(5.0)}
    assert preset_check.provenance(merged, "lammps/shaken")["command"] == "cmd C"
    assert preset_check.provenance(merged, "liggghts/hopper60")["command"] == "cmd B"


def test_partial_rerun_of_a_top_level_case_gets_its_own_provenance():
    """Reason: rerunning one of two LAMMPS cases must not relabel the other with the new command."""
    merged = preset_check.merge_fixture(OLD, {**PROV_B, "cases": {"lammps/shaken": _case(9.0)}})
    assert {k: merged[k] for k in preset_check.PROVENANCE} == PROV_A
    assert merged["cases"]["lammps/hopper60"] == _case(1.0)
    assert merged["cases"]["lammps/shaken"] == {**PROV_B, **_case(9.0)}


def test_no_old_fixture_is_the_new_one():
    new = {**PROV_B, "cases": {"liggghts/hopper60": _case(5.0)}}
    assert preset_check.merge_fixture(None, new) is new


@pytest.mark.parametrize(
    ("engines", "make"), [("lammps", True), ("liggghts", False), ("lammps,liggghts", False)], ids=str
)
def test_workflow_target_names_make_only_for_lammps(engines, make):
    """Reason: `make preset-check` builds and compares LAMMPS only (Makefile); a LIGGGHTS record names the
    snakemake commands it was built with, at the recorded --cores."""
    a = preset_check.argparse.Namespace(
        seed=1, workflow_cores=1, paper=preset_check.ROOT / "results", quick=preset_check.ROOT / "results" / "quick"
    )
    pairs = [(e, "hopper60") for e in engines.split(",")]
    text = preset_check._workflow_target(a, pairs)
    assert text.startswith("make preset-check") == make
    for e in engines.split(","):
        assert f"results/analysis/{e}/hopper60/seed1/summary.json" in text
        assert f"results/quick/analysis/{e}/hopper60/seed1/summary.json" in text
    assert text.count("snakemake --cores 1 ") == 2


def test_main_merges_into_the_file_it_is_given(tmp_path, monkeypatch):
    """Reason: the command itself (not only merge_fixture) keeps the stored cases: main() with --fixture on an
    existing file leaves its text less the new case unchanged (comparisons and the figure stubbed)."""
    stats = {
        tag: {"cpu_s": cpu, "snapshots": 21, "quantities": {"A": {"n": 200}}}
        for tag, cpu in (("paper", 700.0), ("quick", 350.0))
    }
    stats["analysis"] = {"tensor": "symmetric"}
    row = {"engine": "liggghts", "case": "hopper60", "cpu_s_paper": 700.0, "cpu_s_quick": 350.0}
    row |= {"contacts_per_grain_paper": 1.0, "contacts_per_grain_quick": 1.0, "inside_band": True}
    row |= {f"{p}_{q}": 0.01 for q in ("A", "delta", "alpha") for p in ("ks", "floor")}
    monkeypatch.setattr(preset_check, "_compare", lambda *a, **k: (row, stats))
    monkeypatch.setattr(
        preset_check, "_deck_vars", lambda d, e, c, s: {"dt_frac": "0.02" if "quick" in str(d) else "0.01"}
    )
    monkeypatch.setattr(preset_check, "plot", lambda df, path: None)
    fixture = tmp_path / "fixture.json"
    fixture.write_text(_dump(OLD))
    argv = ["--engines", "liggghts", "--cases", "hopper60", "--workflow-cores", "1"]
    argv += ["--paper", str(tmp_path / "paper"), "--quick", str(tmp_path / "quick")]
    argv += ["--out", str(tmp_path / "out"), "--fixture", str(fixture)]
    assert preset_check.main(argv) == 0
    merged = json.loads(fixture.read_text())
    new = merged["cases"].pop("liggghts/hopper60")
    assert _dump(merged) == _dump(OLD)
    assert "--engines liggghts" in new["command"] and "--fixture" in new["command"]
    assert new["paper"]["liggghts_deck_vars"] == {"dt_frac": "0.01"} and new["quick"]["cpu_s"] == 350.0
    assert new["analysis"] == {"tensor": "symmetric"}


def _summary(**conv) -> dict:
    base = {"volume": "disk", "lever": "overlap", "tensor": "unsymmetrised", "sigma1": "3d", "min_contacts": 1}
    base |= {"pile_phi": None, "sample": "chains", "above_mean_filter": False, "angles": "degrees"}
    counts = {"particles": 100, "contacts": 50, "rattlers": 10}
    return {"alpha_max_deg": 90.0, "conventions": {**base, **conv}, "counts": counts}


def test_analysis_is_recorded_and_must_agree():
    """Reason: a record compares like with like: the conventions come from both summaries (the descriptive
    keys such as 'angles' left out) and a quick run analysed otherwise than its paper run is refused."""
    got = preset_check.same_analysis(_summary(), _summary(angles="radians"), "liggghts/hopper60")
    assert got == {
        "alpha_max": 90.0,
        "volume": "disk",
        "lever": "overlap",
        "tensor": "unsymmetrised",
        "sigma1": "3d",
        "min_contacts": 1,
        "pile_phi": None,
        "sample": "chains",
        "above_mean_filter": False,
    }
    with pytest.raises(SystemExit, match="liggghts/hopper60.*different conventions"):
        preset_check.same_analysis(_summary(), _summary(tensor="symmetric"), "liggghts/hopper60")


def test_a_record_analysis_gives_the_postproc_options():
    """Reason: the fresh run is analysed with the stored record's conventions (names of postproc Options);
    a record without them keeps postproc's defaults."""
    from preset_support import analysis_options

    from postproc.pipeline import Options

    opts = analysis_options(preset_check.analysis_of(_summary(min_contacts=3)))
    o = Options(**opts)
    assert (o.tensor, o.sigma1, o.lever, o.min_contacts, o.sample, o.alpha_max) == (
        "unsymmetrised",
        "3d",
        "overlap",
        3,
        "chains",
        90.0,
    )
    assert analysis_options(None) == {}
    with pytest.raises(ValueError, match="pile-phi"):
        analysis_options(preset_check.analysis_of(_summary(pile_phi=0.7)))


def test_paper_seed_is_refused_with_a_fixture(tmp_path, monkeypatch):
    """Reason: a fixture records one seed's runs (deck variables, CPU seconds); a cross-seed comparison is a
    scatter measurement and must not be stored as the preset's check."""
    monkeypatch.setattr(preset_check, "_compare", lambda *a, **k: pytest.fail("compared before refusing"))
    with pytest.raises(SystemExit) as exc:
        preset_check.main(["--seed", "1", "--paper-seed", "2", "--fixture", str(tmp_path / "f.json")])
    assert exc.value.code == 2 and not (tmp_path / "f.json").exists()


def _one_bin_run(share_high: float, n_snap: int = 4, per_snap: int = 400):
    """A run whose snapshots are all alike: per quantity a fraction ``share_high`` of the values in a high fine
    bin and the rest in a low one, so its bootstrap floor is 0 and KS between two such runs is the difference of
    their shares (the ECDF steps once at each bin)."""
    import numpy as np

    from postproc import cdfs
    from postproc.samples import Samples

    counts = {}
    for q, edges in cdfs.FINE_EDGES.items():
        row = np.zeros(len(edges) + 1)
        row[len(edges) // 4] = per_snap * (1 - share_high)
        row[3 * len(edges) // 4] = per_snap * share_high
        counts[q] = np.tile(row, (n_snap, 1))
    return Samples(np.arange(n_snap) * 1000, counts)


def test_scatter_seed_gives_the_band_of_two_paper_seeds(tmp_path, monkeypatch):
    """Reason: with --scatter-seed the band is max(floor, KS(paper seed 2, paper seed 1)), worked by hand: the
    paper seed 1 has no value high, seed 2 half of them and the quick run a quarter, every run with identical
    snapshots (floors 0); so KS(quick, paper) = 0.25 is outside the floor 0 and inside the band 0.5, and the
    fixture names seed 2's run."""
    runs = {("paper", 1): _one_bin_run(0.0), ("paper", 2): _one_bin_run(0.5), ("quick", 1): _one_bin_run(0.25)}
    monkeypatch.setattr(preset_check, "_samples", lambda d, e, c, s: (runs[(d.name, s)], _summary()))
    monkeypatch.setattr(preset_check, "_cpu_seconds", lambda d, e, c, s: {"paper": 900.0 + s, "quick": 300.0}[d.name])
    monkeypatch.setattr(preset_check, "_deck_vars", lambda d, e, c, s: {"seed": str(s), "where": d.name})
    monkeypatch.setattr(preset_check, "plot", lambda df, path: None)
    fixture = tmp_path / "f.json"
    argv = ["--engines", "liggghts", "--cases", "shear", "--scatter-seed", "2", "--n-boot", "20"]
    argv += ["--paper", str(tmp_path / "paper"), "--quick", str(tmp_path / "quick")]
    argv += ["--out", str(tmp_path / "out"), "--fixture", str(fixture)]
    assert preset_check.main(argv) == 0
    written = json.loads(fixture.read_text())
    case = written["cases"]["liggghts/shear"]
    for q in ("A", "delta", "alpha"):
        d = case["quick"]["quantities"][q]
        assert d["ks_to_reference"] == pytest.approx(0.25) and d["floor"] == pytest.approx(0.0)
        assert d["seed_scatter"] == pytest.approx(0.5) and d["band"] == pytest.approx(0.5)
        assert (d["inside"], d["inside_band"]) == (False, True)
    assert case["scatter"]["seed"] == 2 and case["scatter"]["cpu_s"] == 902.0 and case["scatter"]["snapshots"] == 4
    assert case["scatter"]["liggghts_deck_vars"] == {"seed": "2", "where": "paper"}
    target = preset_check.provenance(written, "liggghts/shear")["workflow_target"]
    assert "results/analysis/liggghts/shear/seed2/summary.json" in target
    assert "results/quick/analysis/liggghts/shear/seed2" not in target  # the quick run is seed 1 only
    import pandas as pd

    row = pd.read_csv(tmp_path / "out.csv").iloc[0]
    assert row["band_A"] == pytest.approx(0.5) and not row["inside_band"] and row["inside_seed_band"]


def test_scatter_seed_equal_to_the_paper_seed_is_refused(monkeypatch):
    """Reason: the scatter of a run against itself is 0 and would shrink the band to the floor unnoticed."""
    monkeypatch.setattr(preset_check, "_compare", lambda *a, **k: pytest.fail("compared before refusing"))
    with pytest.raises(SystemExit) as exc:
        preset_check.main(["--seed", "1", "--scatter-seed", "1"])
    assert exc.value.code == 2


def test_two_levers_of_one_case_stay_side_by_side(tmp_path, monkeypatch):
    """Reason: a lever's record is keyed by its --label, so a second lever of the same case joins the file
    instead of replacing the first (the case key alone would merge them into one)."""
    runs = {("paper", 1): _one_bin_run(0.0), ("quick", 1): _one_bin_run(0.25)}
    monkeypatch.setattr(
        preset_check, "_samples", lambda d, e, c, s: (runs[("paper" if d.name == "paper" else "quick", s)], _summary())
    )
    monkeypatch.setattr(preset_check, "_cpu_seconds", lambda d, e, c, s: 900.0 if d.name == "paper" else 300.0)
    monkeypatch.setattr(preset_check, "_deck_vars", lambda d, e, c, s: {"where": d.name})
    monkeypatch.setattr(preset_check, "plot", lambda df, path: None)
    fixture = tmp_path / "levers.json"
    for lever, label in (("lever_a", "dt 0.01"), ("lever_b", "transient 2e5")):
        argv = ["--engines", "lammps", "--cases", "shaken", "--label", label, "--n-boot", "20"]
        argv += ["--paper", str(tmp_path / "paper"), "--quick", str(tmp_path / lever)]
        argv += ["--out", str(tmp_path / lever), "--fixture", str(fixture)]
        assert preset_check.main(argv) == 0
    cases = json.loads(fixture.read_text())["cases"]
    assert list(cases) == ["lammps/shaken, dt 0.01", "lammps/shaken, transient 2e5"]
    assert cases["lammps/shaken, transient 2e5"]["label"] == "lammps shaken, transient 2e5"
    assert cases["lammps/shaken, transient 2e5"]["quick"]["lammps_deck_vars"] == {"where": "lever_b"}
