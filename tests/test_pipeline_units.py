"""postproc.pipeline piece by piece, in-process, against hand-worked expectations: the JSON encoder of
summary.json, the parquet schemas, the sample of a snapshot result, the documented summary.json keys
(postproc/README.md, "summary.json and the other outputs") and the stage timings.

Named inputs (each a one-line reason):
* ``CHAIN``: 7 equal disks on a line pushed apart by F = 10 (cases.straight_chain): the two end disks have
  one loaded contact each (rattlers at --min-contacts 2), the 5 inner ones form one chain of 5 members;
  6 contacts, of which the 4 between two inner disks are in the alpha/delta sample; beta counts every
  contact side on an inner disk: 4 x 2 + 2 end contacts x 1 = 10 per snapshot.
* a fake clock that advances by one tick per call: every stage of a snapshot (parse, compute, write) spans
  exactly one tick, so N snapshots give N ticks per stage.
"""

from __future__ import annotations

import json
import sys
import types
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest

sys.path.insert(0, str(Path(__file__).parent / "fixtures" / "postproc"))
import cases  # noqa: E402

from postproc import chains, pipeline  # noqa: E402
from postproc.pipeline import Options, analyse  # noqa: E402


def _chain_run(tmp_path, snapshots=2, **opt):
    p, a = cases.write_case(tmp_path / "chain", *cases.straight_chain(), snapshots=snapshots)
    return analyse([p], [a], tmp_path / "out", Options(layout="liggghts", n_boot=5, **opt)), (p, a)


# ---------------------------------------------------------------- summary.json encoding ----
def test_json_default_turns_numpy_scalars_and_arrays_into_json_values():
    """Reason: summary.json is JSON: numpy integers become ints, finite floats floats, non-finite
    floats null (JSON has no NaN), arrays lists; anything else is refused naming its type."""
    v = pipeline._json_default(np.int64(7))
    assert v == 7 and type(v) is int
    v = pipeline._json_default(np.float32(2.5))
    assert v == 2.5 and type(v) is float
    assert pipeline._json_default(np.float64("nan")) is None
    assert pipeline._json_default(np.float64("inf")) is None
    assert pipeline._json_default(np.array([1, 2, 3])) == [1, 2, 3]
    with pytest.raises(TypeError, match="complex"):
        pipeline._json_default(1j)
    # np.float64 is a Python float (json writes NaN itself); float32 goes through the encoder
    assert json.dumps({"a": np.int32(3), "b": np.float32("nan")}, default=pipeline._json_default) == (
        '{"a": 3, "b": null}'
    )


# ------------------------------------------------------------------------ parquet schema ----
def test_schema_is_non_nullable_with_pandas_metadata_and_no_index():
    """Reason: the tables store undefined values as NaN, never nulls, so every field is non-nullable; the
    pandas metadata (what Table.from_pandas attaches) names the columns and no index column."""
    sch = pipeline._schema({"snapshot": np.int64, "fn": np.float64, "n": np.int32, "in_chain": bool})
    assert sch.names == ["snapshot", "fn", "n", "in_chain"]
    assert sch.types == [pa.int64(), pa.float64(), pa.int32(), pa.bool_()]
    assert [f.nullable for f in sch] == [False] * 4
    meta = json.loads(sch.metadata[b"pandas"])
    assert meta["index_columns"] == []
    assert [c["name"] for c in meta["columns"]] == ["snapshot", "fn", "n", "in_chain"]
    assert [c["numpy_type"] for c in meta["columns"]] == ["int64", "float64", "int32", "bool"]


def test_particle_and_contact_schemas_follow_the_documented_columns():
    """Reason: README's particles.parquet / contacts.parquet columns, ids and snapshot int64, counts int32,
    flags bool, the rest float64, none nullable."""
    assert pipeline.PARTICLE_SCHEMA.names == pipeline.PARTICLE_COLUMNS
    assert pipeline.CONTACT_SCHEMA.names == pipeline.CONTACT_COLUMNS
    ptypes = dict(zip(pipeline.PARTICLE_SCHEMA.names, pipeline.PARTICLE_SCHEMA.types))
    assert ptypes["id"] == pa.int64() and ptypes["n_contacts"] == pa.int32() and ptypes["rattler"] == pa.bool_()
    assert ptypes["sigma1"] == pa.float64() and ptypes["chain_id"] == pa.int64()
    assert not any(f.nullable for f in pipeline.PARTICLE_SCHEMA)
    assert not any(f.nullable for f in pipeline.CONTACT_SCHEMA)


# ----------------------------------------------------------------- snapshot result sample ----
def _result(samples):
    none = np.zeros(0)
    ch = chains.Chains(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, bool))
    return pipeline.SnapshotResult({"id": none}, {"i": none}, samples, 0, 0, ch, none, none)


def test_sample_applies_each_parts_mask_and_absolute_value():
    """Reason: a part (values, mask, take_abs) contributes values[mask] (all values when mask is None),
    made absolute when take_abs; the parts are concatenated in order."""
    r = _result(
        {
            "A": [(np.array([-1.0, 2.0]), None, False)],
            "delta": [(np.array([1.0, 2.0, 3.0]), np.array([False, True, True]), False)],
            "alpha": [(np.array([-4.0, 5.0]), np.array([True, False]), False)],
            "beta": [
                (np.array([-10.0, 20.0, -30.0]), np.array([True, False, True]), True),
                (np.array([-5.0, 6.0]), None, True),
            ],
        }
    )
    np.testing.assert_array_equal(r.A, [-1.0, 2.0])
    np.testing.assert_array_equal(r.delta, [2.0, 3.0])
    np.testing.assert_array_equal(r.alpha, [-4.0])
    np.testing.assert_array_equal(r.beta, [10.0, 30.0, 5.0, 6.0])


# ------------------------------------------------------------------ summary.json keys ----
# the keys postproc/README.md documents ("summary.json and the other outputs"), written out here
TOP_KEYS = {
    "case",
    "layout",
    "dim",
    "alpha_max_deg",
    "conventions",
    "counts",
    "chain_length_distribution",
    "asymmetry",
    "quantities",
    "forces",
    "ifc",
    "per_snapshot",
    "seconds",
    "cpu_seconds",
}
CONVENTION_KEYS = {
    "volume",
    "lever",
    "tensor",
    "sigma1",
    "min_contacts",
    "pile_phi",
    "sample",
    "principal",
    "angles",
    "stress_sign",
    "above_mean_filter",
    "y_window",
}
COUNT_KEYS = {
    "snapshots",
    "contacts",
    "contacts_with_angles",
    "particles",
    "rattlers",
    "chains",
    "chain_members",
    "near_isotropic",
    "complex_pairs",
    "particles_outside_window",
    "contacts_outside_window",
    "fraction_in_chains",
    "fraction_near_isotropic",
    "fraction_complex_pairs",
    "isotropic_tol",
}
ASYMMETRY_KEYS = {
    "antisym_ratio_median",
    "antisym_ratio_p90",
    "antisym_ratio_max",
    "minor_axis_shift_from_symmetrising_median",
    "minor_axis_shift_from_symmetrising_max",
    "note",
}
FORCE_KEYS = {
    "n_loaded_contacts",
    "fn_median",
    "fn_median_ci95",
    "sliding_fraction",
    "sliding_fraction_ci95",
    "sliding_ratio",
    "mu",
    "note",
}
QUANTITY_KEYS = {"n", "ks_ifc_both", "ks_uniform_beta"}
A_KEYS = {
    "A50",
    "P_A_below_m1.01",
    "P_A_below_m1.01_ci95",
    "jump_at_m1",
    "jump_at_m1_ci95",
    "P_A_below_m3",
    "P_A_below_m3_ci95",
}
ALPHA_KEYS = {
    "alpha50_deg",
    "alpha50_ci95_deg",
    "alpha_peak_deg",
    "alpha_peak_ci95_deg",
    "alpha_peak_bin_deg",
    "atan_mu_deg",
    "mu",
    "by_fewest_contacts",
}
DELTA_KEYS = {"delta50_deg", "delta50_ci95_deg"}
PER_SNAPSHOT_KEYS = {"snapshot", "pairs_file", "atoms_file", "contacts", "particles", "rattlers", "chains"}
STAGES = {"parse", "compute", "write", "total"}


def test_summary_has_the_documented_keys_and_the_chains_counts(tmp_path):
    """Reason: summary.json is read by compare, the fidelity study and other tools by these names (README);
    the counts of CHAIN are known by hand (module docstring), twice for two snapshots."""
    s, (p, a) = _chain_run(tmp_path)
    text = (tmp_path / "out" / "summary.json").read_text()
    assert json.loads(text) == json.loads(json.dumps(s))
    assert text.splitlines()[1] == '  "case": "case",'  # indented by two spaces, one key a line
    assert set(s) == TOP_KEYS
    assert (s["case"], s["layout"], s["dim"], s["alpha_max_deg"]) == ("case", "liggghts", 2, 90.0)
    assert set(s["conventions"]) == CONVENTION_KEYS
    c = s["conventions"]
    assert (c["volume"], c["lever"], c["tensor"], c["sigma1"], c["sample"]) == (
        "disk",
        "auto",
        "symmetric",
        "in-plane",
        "stressed",
    )
    assert (c["min_contacts"], c["pile_phi"], c["above_mean_filter"], c["y_window"]) == (2, None, False, None)
    assert c["angles"] == "degrees" and c["stress_sign"] == "tension positive"
    assert "symmetric part" in c["principal"]
    assert set(s["counts"]) == COUNT_KEYS
    n = s["counts"]
    assert (n["snapshots"], n["contacts"], n["particles"], n["rattlers"]) == (2, 12, 14, 4)
    assert (n["chains"], n["chain_members"], n["contacts_with_angles"]) == (2, 10, 8)
    assert (n["near_isotropic"], n["complex_pairs"]) == (0, 0)
    assert (n["particles_outside_window"], n["contacts_outside_window"]) == (0, 0)
    assert n["fraction_in_chains"] == pytest.approx(10 / 14)
    assert n["fraction_near_isotropic"] == 0.0 and n["fraction_complex_pairs"] == 0.0
    assert n["isotropic_tol"] == pipeline.stress.ISOTROPIC_TOL
    assert s["chain_length_distribution"] == {"5": 2}
    assert set(s["asymmetry"]) == ASYMMETRY_KEYS
    assert set(s["forces"]) == FORCE_KEYS
    assert s["forces"]["sliding_ratio"] == 0.99 and s["forces"]["mu"] == 0.5
    assert s["forces"]["n_loaded_contacts"] == 8 and s["forces"]["fn_median"] == pytest.approx(10.0, rel=0.012)
    assert s["forces"]["sliding_fraction"] == 0.0
    q = s["quantities"]
    assert set(q) == {"A", "delta", "alpha", "beta"}
    assert set(q["A"]) == QUANTITY_KEYS | A_KEYS
    assert set(q["delta"]) == QUANTITY_KEYS | DELTA_KEYS
    assert set(q["alpha"]) == QUANTITY_KEYS | ALPHA_KEYS
    assert set(q["beta"]) == QUANTITY_KEYS
    assert (q["A"]["n"], q["delta"]["n"], q["alpha"]["n"], q["beta"]["n"]) == (10, 8, 8, 20)
    # every angle is 0: sup |1 - F(0)| = 1 against each uniform-beta baseline; A has none (null)
    assert q["A"]["ks_uniform_beta"] is None
    assert (q["delta"]["ks_uniform_beta"], q["alpha"]["ks_uniform_beta"], q["beta"]["ks_uniform_beta"]) == (1, 1, 1)
    assert set(q["alpha"]["by_fewest_contacts"]) == {"1", "2+", "3+"}
    for b in q["alpha"]["by_fewest_contacts"].values():
        assert set(b) == {"n", "alpha50_deg", "alpha_peak_deg"}
    assert q["alpha"]["by_fewest_contacts"]["2+"]["n"] == 8 and q["alpha"]["by_fewest_contacts"]["1"]["n"] == 0
    assert q["alpha"]["by_fewest_contacts"]["1"]["alpha50_deg"] is None
    assert q["alpha"]["by_fewest_contacts"]["2+"]["alpha50_deg"] == pytest.approx(0.0, abs=0.05)
    assert q["alpha"]["by_fewest_contacts"]["2+"]["alpha_peak_deg"] == 0.5
    assert q["alpha"]["by_fewest_contacts"]["1"]["alpha_peak_deg"] is None
    assert q["alpha"]["alpha_peak_bin_deg"] == 1.0 and q["alpha"]["alpha_peak_deg"] == 0.5
    assert q["delta"]["delta50_deg"] == pytest.approx(0.0, abs=0.05)
    # sigma1 = 0 > sigma2 on every chain disk: A = (0 - s2) / (0 + s2) = -1, all in the jump at -1
    assert q["A"]["A50"] == pytest.approx(-1.0, abs=0.01)
    assert (q["A"]["jump_at_m1"], q["A"]["P_A_below_m1.01"], q["A"]["P_A_below_m3"]) == (1.0, 0.0, 0.0)
    assert s["forces"]["sliding_fraction_ci95"] == [0.0, 0.0]
    assert s["forces"]["fn_median_ci95"] == pytest.approx([10.0, 10.0], rel=0.012)
    assert s["forces"]["note"] == (
        "contacts of the delta/alpha sample with f_n > 0; f_n in the dump's force unit; "
        "sliding: |f_t| >= sliding_ratio mu f_n"
    )
    assert s["asymmetry"]["note"] == (
        "shift = 1-|cos| between minor axes of the unsymmetrised tensor "
        "(general eigen-solution) and of its symmetric part"
    )
    assert s["ifc"] == "IFC curves unavailable (give --ifc CSV, or --ifc-model to run the ifc package)"
    assert [set(r) for r in s["per_snapshot"]] == [PER_SNAPSHOT_KEYS | {"chain_members"}] * 2
    assert [(r["snapshot"], r["contacts"], r["particles"], r["rattlers"]) for r in s["per_snapshot"]] == [
        (0, 6, 7, 2),
        (1, 6, 7, 2),
    ]
    assert [(r["chains"], r["chain_members"]) for r in s["per_snapshot"]] == [(1, 5), (1, 5)]
    assert [(r["pairs_file"], r["atoms_file"]) for r in s["per_snapshot"]] == [(p, a), (p, a)]
    assert set(s["seconds"]) == STAGES and set(s["cpu_seconds"]) == STAGES


class _Clock:
    """A clock that advances by one tick per call, from ``start``."""

    def __init__(self, start):
        self.t = start - 1

    def __call__(self):
        self.t += 1
        return float(self.t)


def test_stage_seconds_add_up_per_snapshot(tmp_path, monkeypatch):
    """Reason: with a clock of one tick per call each stage of each snapshot spans one tick, so 3 snapshots
    give 3 ticks per stage, wall and CPU alike; the total spans the whole run, more than the three stages
    (the start, and the end of the snapshot loop): 3 x 4 + 2 ticks."""
    monkeypatch.setattr(pipeline, "time", types.SimpleNamespace(perf_counter=_Clock(100), process_time=_Clock(1000)))
    s, _ = _chain_run(tmp_path, snapshots=3)
    for key in ("seconds", "cpu_seconds"):
        assert s[key] == {"parse": 3.0, "compute": 3.0, "write": 3.0, "total": 14.0}


def test_a_statistics_of_no_grains_are_null_under_the_documented_keys():
    """Reason: with no grains nothing was measured: each of README's three A fractions is null and its
    interval [null, null], under the same keys as a measured sample."""
    out = pipeline._a_statistics(pipeline.cdfs.PooledCDF("A"), 5, 0)
    assert out == {
        "P_A_below_m1.01": None,
        "P_A_below_m1.01_ci95": [None, None],
        "jump_at_m1": None,
        "jump_at_m1_ci95": [None, None],
        "P_A_below_m3": None,
        "P_A_below_m3_ci95": [None, None],
    }


def test_nan_to_none_maps_only_non_finite_floats():
    """Reason: JSON has no NaN or infinity: a non-finite float becomes null; finite numbers, None and
    other values pass unchanged."""
    assert pipeline._nan_to_none(float("nan")) is None
    assert pipeline._nan_to_none(float("inf")) is None
    assert pipeline._nan_to_none(-float("inf")) is None
    assert pipeline._nan_to_none(np.float64("nan")) is None
    assert pipeline._nan_to_none(None) is None
    assert pipeline._nan_to_none(1.5) == 1.5
    assert pipeline._nan_to_none(0.0) == 0.0
    assert pipeline._nan_to_none(3) == 3
    assert pipeline._nan_to_none("x") == "x"


def test_a_statistics_intervals_are_reproducible_from_the_seed():
    """Reason: the block bootstrap is seeded (--seed): the same seed gives the same intervals, another
    seed other ones (10 blocks of distinct tensile fractions k/10, 200 replicates: the percentiles
    interpolate between distinct replicate fractions)."""
    pc = pipeline.cdfs.PooledCDF("A")
    for k in range(10):
        pc.add(np.r_[np.full(k, -2.0), np.full(10 - k, 0.5)])
    a, b, c = (pipeline._a_statistics(pc, 200, s) for s in (7, 7, 8))
    assert a["P_A_below_m1.01"] == pytest.approx(0.45)
    assert a == b
    assert a["P_A_below_m1.01_ci95"] != c["P_A_below_m1.01_ci95"]


# -------------------------------------------------------------------- option checks ----
FUNNEL = pipeline.scene.Funnel(outlet_y=0.0, psi_deg=60.0, opening=4.0, wall_top_y=50.0)
REFUSED = [
    ({"layout": "gromacs"}, "unknown layout 'gromacs'; choose one of ('liggghts', 'lammps', 'fcf')"),
    ({"dim": 1}, "--dim must be 2 or 3, got 1"),
    ({"dim": 4}, "--dim must be 2 or 3, got 4"),
    ({"mu": -0.1}, "--mu must be a finite friction coefficient >= 0, got -0.1"),
    ({"mu": float("inf")}, "--mu must be a finite friction coefficient >= 0, got inf"),
    ({"mu": "0.5"}, "--mu must be a finite friction coefficient >= 0, got '0.5'"),
    ({"tensor": "sym"}, "--tensor must be one of symmetric, unsymmetrised, got 'sym'"),
    ({"sigma1": "2d"}, "--sigma1 must be one of in-plane, 3d, got '2d'"),
    ({"min_contacts": 0}, "--min-contacts must be an integer in [1, 12], got 0"),
    ({"min_contacts": 13}, "--min-contacts must be an integer in [1, 12], got 13"),
    ({"min_contacts": True}, "--min-contacts must be an integer in [1, 12], got True"),
    ({"min_contacts": 2.0}, "--min-contacts must be an integer in [1, 12], got 2.0"),
    ({"sample": "all"}, "--sample must be one of stressed, chains, got 'all'"),
    ({"pile_phi": 0.0, "funnel": FUNNEL}, "--pile-phi must be an area fraction in (0, 1), got 0.0"),
    ({"pile_phi": 1.0, "funnel": FUNNEL}, "--pile-phi must be an area fraction in (0, 1), got 1.0"),
    ({"pile_phi": "0.5", "funnel": FUNNEL}, "--pile-phi must be an area fraction in (0, 1), got '0.5'"),
    ({"pile_phi": 0.5}, "--pile-phi needs the funnel geometry (--funnel OUTLET_Y PSI OPENING WALL_TOP_Y)"),
    ({"isotropic_tol": 1.0}, "--isotropic-tol must be in [0, 1), got 1.0"),
    ({"isotropic_tol": -0.01}, "--isotropic-tol must be in [0, 1), got -0.01"),
    ({"isotropic_tol": "0.1"}, "--isotropic-tol must be in [0, 1), got 0.1"),
    ({"alpha_max": 0.0}, "--alpha-max must be in (0, 180] degrees, got 0.0"),
    ({"alpha_max": 180.5}, "--alpha-max must be in (0, 180] degrees, got 180.5"),
    ({"alpha_max": "90"}, "--alpha-max must be in (0, 180] degrees, got 90"),
    ({"y_window": (2.0, 1.0)}, "--y-window needs two finite numbers LO < HI, got (2.0, 1.0)"),
    ({"y_window": (1.0, 1.0)}, "--y-window needs two finite numbers LO < HI, got (1.0, 1.0)"),
    ({"y_window": (float("nan"), 1.0)}, "--y-window needs two finite numbers LO < HI, got (nan, 1.0)"),
    ({"y_window": (0.0, float("inf"))}, "--y-window needs two finite numbers LO < HI, got (0.0, inf)"),
    ({"n_boot": 0}, "--n-boot must be an integer in [1, 1000000] (bootstrap replicas), got 0"),
    ({"n_boot": 1_000_001}, "--n-boot must be an integer in [1, 1000000] (bootstrap replicas), got 1000001"),
    ({"n_boot": True}, "--n-boot must be an integer in [1, 1000000] (bootstrap replicas), got True"),
    ({"n_boot": 5.0}, "--n-boot must be an integer in [1, 1000000] (bootstrap replicas), got 5.0"),
    ({"history_size": -1}, "--history-size must be an integer in [0, 64], got -1"),
    ({"history_size": 65}, "--history-size must be an integer in [0, 64], got 65"),
    ({"history_size": True}, "--history-size must be an integer in [0, 64], got True"),
    ({"history_size": 3.0}, "--history-size must be an integer in [0, 64], got 3.0"),
    ({"seed": -1}, "--seed must be an integer >= 0, got -1"),
    ({"seed": True}, "--seed must be an integer >= 0, got True"),
    ({"seed": 1.5}, "--seed must be an integer >= 0, got 1.5"),
    ({"parquet_compression": "gzip"}, "--parquet-compression must be none, lz4, snappy or zstd, got 'gzip'"),
]


@pytest.mark.parametrize("opt,message", REFUSED)
def test_options_out_of_range_are_refused_naming_the_option_its_range_and_the_value(opt, message):
    """Reason: a bad option stops the run before any work with a message that names the option, what it
    accepts and what was given (the whole message, as the user reads it)."""
    with pytest.raises(ValueError) as e:
        Options(**opt).resolved()
    assert str(e.value) == message


ACCEPTED = [
    {"mu": 0.0},
    {"mu": 1},
    {"min_contacts": 1},
    {"min_contacts": 12},
    {"pile_phi": 0.01, "funnel": FUNNEL},
    {"pile_phi": 0.99, "funnel": FUNNEL},
    {"isotropic_tol": 0.0},
    {"isotropic_tol": 0.99},
    {"alpha_max": 180.0},
    {"alpha_max": 0.01},
    {"alpha_max": 45},
    {"n_boot": 1},
    {"n_boot": 1_000_000},
    {"history_size": 0},
    {"history_size": 64},
    {"seed": 0},
    {"dim": 3},
    {"parquet_compression": "none"},
    {"parquet_compression": "lz4"},
    {"parquet_compression": "snappy"},
    {"parquet_compression": "zstd"},
    {"sample": "chains"},
    {"tensor": "unsymmetrised", "sigma1": "3d"},
]


@pytest.mark.parametrize("opt", ACCEPTED)
def test_options_at_the_ends_of_their_ranges_are_accepted(opt):
    """Reason: the ranges are closed where the messages say so ([1, 12], [0, 64], (0, 180], [0, 1), ...):
    each end value (and each named choice) passes unchanged."""
    o = Options(**opt).resolved()
    for k, v in opt.items():
        assert getattr(o, k) == v


def test_resolved_fills_the_auto_conventions_and_leaves_the_options_unchanged():
    """Reason: 'auto' means sphere volumes in 3D (or fcf) and disks in 2D; fcf means dim 3, the
    unsymmetrised tensor and the 3D sigma1 rule; a given convention is kept; the caller's Options stay
    as given (resolved works on a copy); the y window becomes two floats."""
    given = Options(layout="lammps", dim=3)
    o = given.resolved()
    assert (o.volume, o.tensor, o.sigma1, o.dim) == ("sphere", "symmetric", "in-plane", 3)
    assert (given.volume, given.tensor, given.sigma1) == ("auto", "auto", "auto")
    o = Options(layout="liggghts").resolved()
    assert (o.volume, o.tensor, o.sigma1, o.dim) == ("disk", "symmetric", "in-plane", 2)
    o = Options(layout="fcf", dim=2).resolved()
    assert (o.volume, o.tensor, o.sigma1, o.dim) == ("sphere", "unsymmetrised", "3d", 3)
    o = Options(layout="fcf", volume="disk", tensor="symmetric", sigma1="in-plane").resolved()
    assert (o.volume, o.tensor, o.sigma1) == ("disk", "symmetric", "in-plane")
    o = Options(y_window=("1", 2)).resolved()
    assert o.y_window == (1.0, 2.0) and all(type(v) is float for v in o.y_window)


# ------------------------------------------------------------------------- the driver ----
def test_no_parquet_publishes_only_the_table_and_the_summary(tmp_path):
    """Reason: --no-parquet writes cdfs.csv and summary.json only, and the scratch folder the outputs
    were built in is gone afterwards (the output folder's parent holds the output folder alone)."""
    _chain_run(tmp_path, write_parquet=False)
    assert sorted(e.name for e in (tmp_path / "out").iterdir()) == ["cdfs.csv", "summary.json"]
    assert sorted(e.name for e in tmp_path.iterdir()) == ["chain", "out"]


def test_outputs_hold_every_snapshots_rows(tmp_path):
    """Reason: two snapshots of CHAIN: 14 particle rows and 12 contact rows, tagged with their timestep
    (0 and 1); the ids are the dump's 1..7."""
    import pandas as pd

    _chain_run(tmp_path)
    part = pd.read_parquet(tmp_path / "out" / "particles.parquet")
    con = pd.read_parquet(tmp_path / "out" / "contacts.parquet")
    assert list(part.columns) == pipeline.PARTICLE_COLUMNS and list(con.columns) == pipeline.CONTACT_COLUMNS
    assert list(part.snapshot) == [0] * 7 + [1] * 7 and list(part.id) == list(range(1, 8)) * 2
    assert list(con.snapshot) == [0] * 6 + [1] * 6
    assert list(con.i) == [1, 2, 3, 4, 5, 6] * 2 and list(con.j) == [2, 3, 4, 5, 6, 7] * 2
    assert list(part.rattler) == [True, False, False, False, False, False, True] * 2
    assert list(part.chain_id >= 0) == [False, True, True, True, True, True, False] * 2
    np.testing.assert_allclose(part.x, np.tile(0.999 * np.arange(7), 2), atol=1e-9)  # disk k at x = 0.999 k
    assert (part.y == 0).all() and (part.z == 0).all() and (part.radius == 0.5).all()
    assert list(part.n_contacts) == [1, 2, 2, 2, 2, 2, 1] * 2
    # inner disks: sigma2 = -2 F / (pi R) = -40/pi, end disks half of it; sigma1 = 0; minor axis along the chain
    s2 = np.tile(-40 / np.pi * np.array([0.5, 1, 1, 1, 1, 1, 0.5]), 2)
    np.testing.assert_allclose(part.sigma2, s2, rtol=1e-12)
    np.testing.assert_allclose(part.minor_stress, s2, rtol=1e-12)
    np.testing.assert_allclose(part.sigma1, 0.0, atol=1e-9)
    np.testing.assert_allclose(part.A, -1.0, atol=1e-9)
    np.testing.assert_allclose(np.abs(part.minor_x), 1.0, atol=1e-9)
    np.testing.assert_allclose(part[["minor_y", "minor_z"]], 0.0, atol=1e-9)
    np.testing.assert_allclose(part.asym, 0.0, atol=1e-12)
    assert not part.near_isotropic.any()
    assert list(con.in_chain) == [False, True, True, True, True, False] * 2


def test_cdf_table_has_the_case_and_the_uniform_beta_baselines(tmp_path):
    """Reason: cdfs.csv tabulates every 10th fine edge (0.5 deg for the angles) of the four quantities of
    the case, plus the uniform-beta baselines P(delta) = delta/90, P(alpha) = (alpha/90)^2,
    P(|beta|) = |beta|/90 (README), with lo = hi = cdf."""
    import pandas as pd

    _chain_run(tmp_path, case="chainA")
    tab = pd.read_csv(tmp_path / "out" / "cdfs.csv")
    assert list(tab.columns) == ["case", "quantity", "x", "cdf", "lo", "hi"]
    assert sorted(set(tab.loc[tab.case == "chainA", "quantity"])) == ["A", "alpha", "beta", "delta"]
    base = tab[tab.case == "uniform_beta"]
    assert sorted(set(base.quantity)) == ["alpha", "beta", "delta"]
    x = np.arange(181) * 0.5
    for q, f in (("delta", x / 90), ("alpha", (x / 90) ** 2), ("beta", x / 90)):
        b = base[base.quantity == q]
        np.testing.assert_allclose(b.x, x, atol=1e-9)
        np.testing.assert_allclose(b.cdf, f, atol=1e-12)
        np.testing.assert_array_equal(b.lo, b.cdf)
        np.testing.assert_array_equal(b.hi, b.cdf)
    alpha = tab[(tab.case == "chainA") & (tab.quantity == "alpha")]
    np.testing.assert_allclose(alpha.x, x, atol=1e-9)
    assert (alpha.cdf == 1.0).all()  # every alpha is 0 deg: P(alpha <= 0) = 1


def _one_snapshot(tmp_path, name, snapshots=1, **kw):
    return cases.write_case(tmp_path / name, *cases.straight_chain(), snapshots=snapshots, **kw)


def test_pair_and_particle_files_of_different_lengths_are_refused(tmp_path):
    """Reason: each pair snapshot needs its particle snapshot: a pair file with two snapshots beside a
    particle file with one (and the reverse) stops, naming which side has no match."""
    p2, a2 = _one_snapshot(tmp_path, "two", snapshots=2)
    p1, a1 = _one_snapshot(tmp_path, "one")
    with pytest.raises(pipeline.DumpFormatError) as e:
        analyse([p2], [a1], tmp_path / "o", Options(layout="liggghts", n_boot=5))
    assert str(e.value).startswith(p2) and str(e.value).endswith(
        ": no matching particle snapshot (the pair and particle files hold different numbers of snapshots)"
    )
    with pytest.raises(pipeline.DumpFormatError) as e:
        analyse([p1], [a2], tmp_path / "o", Options(layout="liggghts", n_boot=5))
    assert str(e.value).startswith(a2) and str(e.value).endswith(
        ": no matching pair snapshot (the pair and particle files hold different numbers of snapshots)"
    )
    assert not (tmp_path / "o").exists()


def test_no_dumps_are_refused(tmp_path):
    """Reason: no dumps give nothing to analyse: the run stops (an empty file is refused by the reader)
    and publishes nothing."""
    with pytest.raises(pipeline.DumpFormatError) as e:
        analyse([], [], tmp_path / "o", Options(layout="lammps", n_boot=5))
    assert str(e.value) == "?: no snapshots found"
    assert not (tmp_path / "o").exists() and list(tmp_path.iterdir()) == []


def test_missing_input_file_is_refused_naming_it(tmp_path):
    """Reason: a missing dump is named before any work."""
    p, a = _one_snapshot(tmp_path, "c")
    with pytest.raises(FileNotFoundError) as e:
        analyse([p], [a + ".gone"], tmp_path / "o", Options(layout="liggghts", n_boot=5))
    assert str(e.value) == f"{a}.gone: no such file"


def test_unreadable_input_file_is_refused_naming_it(tmp_path, monkeypatch):
    """Reason: a dump this process may not read is named before any work (the permission is asked with
    os.access R_OK, faked here: the tests may run as root, who reads everything)."""
    p, a = _one_snapshot(tmp_path, "c")
    real = pipeline.os.access
    monkeypatch.setattr(pipeline.os, "access", lambda f, mode: False if str(f) == a else real(f, mode))
    with pytest.raises(ValueError) as e:
        analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=5))
    assert str(e.value) == f"{a}: cannot read the file (permission denied)"


@pytest.mark.parametrize(
    "meta,mu",
    [({"mu": 0.3}, 0.3), ({"variables": {"mu": "0.4"}}, 0.4), ({"mu": 0.2, "variables": {"mu": 0.9}}, 0.2)],
)
def test_friction_of_the_run_comes_from_its_meta(tmp_path, meta, mu):
    """Reason: the run's meta.json mu (or its deck variable mu) wins over --mu; atan(mu) is the alpha
    peak the paper compares with."""
    p, a = _one_snapshot(tmp_path, "c", meta=meta)
    s = analyse([p], [a], tmp_path / "o", Options(layout="liggghts", mu=0.7, n_boot=5))
    assert s["forces"]["mu"] == mu and s["quantities"]["alpha"]["mu"] == mu
    assert s["quantities"]["alpha"]["atan_mu_deg"] == pytest.approx(np.degrees(np.arctan(mu)))


def test_friction_in_meta_that_is_not_a_number_is_refused_naming_the_file(tmp_path):
    """Reason: a meta.json mu that is not a number is named with its file before any work."""
    p, a = _one_snapshot(tmp_path, "c", meta={"mu": "rough"})
    with pytest.raises(pipeline.DumpFormatError) as e:
        analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=5))
    assert str(e.value) == f"{tmp_path / 'c' / 'meta.json'}: mu = 'rough' is not a number"


# ------------------------------------------------------------------------ --out checks ----
def test_out_that_is_a_file_is_refused(tmp_path):
    """Reason: the outputs replace a folder; a file of that name is named and left alone."""
    out = tmp_path / "o"
    out.write_text("keep")
    with pytest.raises(ValueError) as e:
        pipeline.check_out_dir(out)
    assert str(e.value) == f"--out {out}: exists and is not a folder"


def test_out_holding_folders_is_refused_naming_the_first_three(tmp_path):
    """Reason: publishing replaces the whole folder, so one holding other folders is refused, naming the
    first three in sorted order; files, symlinks to folders and scratch folders do not count."""
    out = tmp_path / "o"
    for name in ("d", "b", "c", "a"):
        (out / name).mkdir(parents=True)
    (out / "x.txt").write_text("")
    (out / "zlink").symlink_to(tmp_path)
    (out / ".o.tmp-12345").mkdir()
    with pytest.raises(ValueError) as e:
        pipeline.check_out_dir(out)
    assert str(e.value) == (
        f"--out {out}: holds the folder(s) a, b, c; give the analysis a folder of its own "
        f"(its outputs are published by replacing the folder as a whole)"
    )
    for name in ("a", "b", "c", "d"):
        (out / name).rmdir()
    pipeline.check_out_dir(out)  # a file, a symlink and a scratch folder only


def test_out_below_a_file_or_an_unwritable_folder_is_refused_naming_that_place(tmp_path, monkeypatch):
    """Reason: the outputs are built beside --out, so the nearest existing ancestor must be a writable
    folder: below a file it is that file; an unwritable one (os.access faked: the tests may run as root)
    is named too; a writable one passes however deep the missing folders go."""
    f = tmp_path / "f"
    f.write_text("")
    with pytest.raises(ValueError) as e:
        pipeline.check_out_dir(f / "o")
    assert str(e.value) == f"--out {f / 'o'}: cannot write into {f} (permission denied or not a folder)"
    pipeline.check_out_dir(tmp_path / "x" / "y" / "o")
    asked = []

    def access(p, mode):
        asked.append((Path(p), mode))
        return False

    monkeypatch.setattr(pipeline.os, "access", access)
    with pytest.raises(ValueError) as e:
        pipeline.check_out_dir(tmp_path / "x" / "y" / "o")
    assert str(e.value) == (
        f"--out {tmp_path / 'x' / 'y' / 'o'}: cannot write into {tmp_path} (permission denied or not a folder)"
    )
    assert asked == [(tmp_path, pipeline.os.W_OK | pipeline.os.X_OK)]


# ---------------------------------------------------------------------------- IFC curves ----
def _tot():
    keys = ("snapshots", "contacts", "contacts_with_angles", "particles", "rattlers", "chains", "chain_members")
    keys += ("near_isotropic", "complex_pairs", "particles_outside_window", "contacts_outside_window")
    return dict.fromkeys(keys, 0)


def _summary(opts, ifc):
    pooled = {q: pipeline.cdfs.PooledCDF(q) for q in pipeline.cdfs.QUANTITIES}
    return pipeline._summarise(pooled, _tot(), [], [], [], [], opts.resolved(), {}, ifc=ifc)


def test_ifc_curves_come_from_the_table_the_model_or_a_note_saying_why_not(monkeypatch):
    """Reason: --ifc CSV loads that table; --ifc-model runs the model (load_ifc(None)); a model that cannot
    be imported, or neither option, leaves a note saying why the KS distances to IFC are absent."""
    calls = []

    def load(path):
        calls.append(path)
        return f"table of {path}"

    monkeypatch.setattr(pipeline.cdfs, "load_ifc", load)
    assert pipeline._ifc_curves(Options(ifc_csv="t.csv")) == ("table of t.csv", None)
    assert pipeline._ifc_curves(Options(use_ifc_model=True)) == ("table of None", None)
    assert calls == ["t.csv", None]
    assert pipeline._ifc_curves(Options()) == (
        None,
        "IFC curves unavailable (give --ifc CSV, or --ifc-model to run the ifc package)",
    )
    assert calls == ["t.csv", None]

    def broken(path):
        raise ImportError("No module named 'ifc'")

    monkeypatch.setattr(pipeline.cdfs, "load_ifc", broken)
    assert pipeline._ifc_curves(Options(use_ifc_model=True)) == (None, "IFC curves unavailable: No module named 'ifc'")


def test_summary_names_where_the_ifc_curves_came_from(monkeypatch):
    """Reason: summary.json 'ifc' gives the source of the curves or why they are absent (README); a model
    that returned no table says so; without curves every KS distance to IFC is null."""
    s = _summary(Options(), None)
    assert s["ifc"] == "IFC curves unavailable (give --ifc CSV, or --ifc-model to run the ifc package)"
    assert all(q["ks_ifc_both"] is None for q in s["quantities"].values())
    assert _summary(Options(use_ifc_model=True), (None, None))["ifc"] == (
        "IFC curves unavailable (the model returned no table)"
    )
    monkeypatch.setattr(pipeline.cdfs, "load_ifc", lambda path: None)
    assert _summary(Options(use_ifc_model=True), None)["ifc"] == "IFC curves unavailable (the model returned no table)"
    import pandas as pd

    table = pd.DataFrame(
        [("both", q, 0.0, 90.0, 1 / 90, 1.0) for q in ("delta", "alpha", "beta")],
        columns=["constraint", "quantity", "bin_lo", "bin_hi", "pdf", "cdf"],
    )
    assert _summary(Options(use_ifc_model=True), (table, None))["ifc"] == "from ifc.distributions()"
    assert _summary(Options(ifc_csv="t.csv"), (table, None))["ifc"] == "from t.csv"


def test_summary_keeps_the_ifc_curves_it_is_given():
    """Reason: analyse loads the IFC curves once, before any work, and hands them to the summary, which
    reports their note as given instead of loading them again."""
    assert _summary(Options(), (None, "curves from elsewhere"))["ifc"] == "curves from elsewhere"


def test_a_statistics_intervals_resample_each_fraction():
    """Reason: block k of 10 holds k grains at A = -4, 2 at A = -1 and 10 - k at A = 0.5: the jump at -1 is
    2/12 in every block, so its bootstrap interval has zero width at 1/6, while P(A <= -3) and
    P(A <= -1.01), both k/12, vary between the blocks: their intervals have width and hold the pooled
    45/120 = 0.375."""
    pc = pipeline.cdfs.PooledCDF("A")
    for k in range(10):
        pc.add(np.r_[np.full(k, -4.0), -1.0, -1.0, np.full(10 - k, 0.5)])
    a = pipeline._a_statistics(pc, 200, 3)
    assert a["jump_at_m1"] == pytest.approx(1 / 6)
    assert a["jump_at_m1_ci95"] == pytest.approx([1 / 6, 1 / 6])
    for key in ("P_A_below_m3", "P_A_below_m1.01"):
        lo, hi = a[key + "_ci95"]
        assert a[key] == pytest.approx(0.375)
        assert lo < 0.375 < hi and 0.0 <= lo and hi <= 0.75


# ------------------------------------------------------------------- summary figures ----
def test_summary_counts_fractions_chain_lengths_and_asymmetry_from_hand_totals():
    """Reason: the fractions are over all particles (in chains) and over the stressed ones, particles less
    rattlers (near-isotropic, complex pairs), each denominator at least 1; chain lengths [3, 5, 3] and [4]
    are counted by length; the asymmetry ratios [0.1, 0.3] + [0.2, 0.5, 0.4] have median 0.3, 90th
    percentile 0.4 + 0.6 x 0.1 = 0.46 (linear between the 4th and 5th of 5) and maximum 0.5; the axis
    shifts [0.01, 0.03] + [0.02] median 0.02 and maximum 0.03."""
    pooled = {q: pipeline.cdfs.PooledCDF(q) for q in pipeline.cdfs.QUANTITIES}
    tot = _tot() | {"particles": 10, "rattlers": 2, "near_isotropic": 2, "complex_pairs": 1, "chain_members": 5}
    sizes = [np.array([3, 5, 3]), np.array([4])]
    asym = [np.array([0.1, 0.3]), np.array([0.2, 0.5, 0.4])]
    shift = [np.array([0.01, 0.03]), np.array([0.02])]
    o = Options(isotropic_tol=0.02).resolved()
    s = pipeline._summarise(pooled, tot, sizes, asym, shift, [], o, {}, ifc=(None, "none"))
    n = s["counts"]
    assert n["fraction_in_chains"] == 0.5
    assert n["fraction_near_isotropic"] == 0.25 and n["fraction_complex_pairs"] == 0.125
    assert n["isotropic_tol"] == 0.02 and n["particles"] == 10 and n["chain_members"] == 5
    assert s["chain_length_distribution"] == {"3": 2, "4": 1, "5": 1}
    a = s["asymmetry"]
    assert a["antisym_ratio_median"] == pytest.approx(0.3)
    assert a["antisym_ratio_p90"] == pytest.approx(0.46)
    assert a["antisym_ratio_max"] == pytest.approx(0.5)
    assert a["minor_axis_shift_from_symmetrising_median"] == pytest.approx(0.02)
    assert a["minor_axis_shift_from_symmetrising_max"] == pytest.approx(0.03)
    assert "1-|cos|" in a["note"]


def test_summary_fractions_of_a_single_stressed_particle_and_of_none():
    """Reason: 4 particles of which 3 rattlers leave one stressed particle: 1 near-isotropic of 1 is 1.0
    (the denominator floor 1 does not halve it); with no particles at all every fraction is 0, never a
    division by zero, and the asymmetry figures are null."""
    pooled = {q: pipeline.cdfs.PooledCDF(q) for q in pipeline.cdfs.QUANTITIES}
    tot = _tot() | {"particles": 4, "rattlers": 3, "near_isotropic": 1, "complex_pairs": 1}
    s = pipeline._summarise(pooled, tot, [], [], [], [], Options().resolved(), {}, ifc=(None, "none"))
    assert s["counts"]["fraction_near_isotropic"] == 1.0 and s["counts"]["fraction_complex_pairs"] == 1.0
    tot = _tot() | {"particles": 1, "chain_members": 1}
    s = pipeline._summarise(pooled, tot, [], [], [], [], Options().resolved(), {}, ifc=(None, "none"))
    assert s["counts"]["fraction_in_chains"] == 1.0
    s = pipeline._summarise(pooled, _tot(), [], [], [], [], Options().resolved(), {}, ifc=(None, "none"))
    assert (s["counts"]["fraction_in_chains"], s["counts"]["fraction_near_isotropic"]) == (0.0, 0.0)
    assert s["counts"]["fraction_complex_pairs"] == 0.0 and s["chain_length_distribution"] == {}
    assert all(v is None for k, v in s["asymmetry"].items() if k != "note")
    assert s["forces"]["n_loaded_contacts"] == 0 and s["forces"]["fn_median"] is None
    assert s["forces"]["fn_median_ci95"] == [None, None] and s["forces"]["sliding_fraction"] is None


def test_summary_conventions_of_the_unsymmetrised_tensor_and_a_window():
    """Reason: the conventions block repeats the options as resolved: the unsymmetrised tensor's principal
    axes are its general eigen-solution (minor = most negative real eigenvalue), the window a [lo, hi]
    list, the dense-pile fraction and the sample as given."""
    o = Options(tensor="unsymmetrised", y_window=(1, 5), sample="chains", lever="split", min_contacts=3)
    c = _summary(o, (None, "none"))["conventions"]
    assert c["principal"] == (
        "general eigen-solution of the unsymmetrised tensor, minor = most negative real eigenvalue"
    )
    assert c["y_window"] == [1.0, 5.0] and c["sample"] == "chains" and c["lever"] == "split"
    assert c["min_contacts"] == 3 and c["tensor"] == "unsymmetrised"
    o = Options(pile_phi=0.6, funnel=FUNNEL, above_mean=True, volume="sphere")
    c = _summary(o, (None, "none"))["conventions"]
    assert c["pile_phi"] == 0.6 and c["above_mean_filter"] is True and c["volume"] == "sphere"
    assert c["principal"] == "eigen-solution of the symmetric part"


def test_window_counts_add_up_over_the_snapshots(tmp_path):
    """Reason: CHAIN stood upright (disk k at y = 0.999 k): the window 1.5 <= y <= 10 holds disks 2..6, so per
    snapshot 2 particles and 2 contacts (0-1, 1-2) lie outside; two snapshots give 4 and 4, and the tables
    keep 5 particle rows and 4 contact rows per snapshot."""
    import pandas as pd

    p, a = cases.write_case(tmp_path / "up", *cases.straight_chain(angle_deg=90.0), snapshots=2)
    s = analyse([p], [a], tmp_path / "out", Options(layout="liggghts", n_boot=5, y_window=(1.5, 10.0)))
    n = s["counts"]
    assert (n["particles_outside_window"], n["contacts_outside_window"]) == (4, 4)
    assert (n["particles"], n["contacts"]) == (10, 8)
    assert s["conventions"]["y_window"] == [1.5, 10.0]
    part = pd.read_parquet(tmp_path / "out" / "particles.parquet")
    assert list(part.id) == [3, 4, 5, 6, 7] * 2
    # statistics: stressed disks inside (2..5, disk 6 is an end), contacts between two of them (2-3, 3-4,
    # 4-5), beta sides on them (3 x 2 + the 5 side of 5-6): per snapshot 4, 3, 7
    q = s["quantities"]
    assert (q["A"]["n"], q["delta"]["n"], q["alpha"]["n"], q["beta"]["n"]) == (8, 6, 6, 14)
    assert s["counts"]["rattlers"] == 2


@pytest.mark.parametrize("compression,codec", [("zstd", "ZSTD"), ("lz4", "LZ4"), ("none", "UNCOMPRESSED")])
def test_parquet_writer_uses_the_codec_no_dictionary_and_snapshot_statistics(tmp_path, compression, codec):
    """Reason: --parquet-compression names the codec of every column chunk; no column is dictionary-encoded
    (plain pages only); min/max statistics are kept for the snapshot column alone (row-group pruning)."""
    import pyarrow.parquet as pq

    sch = pipeline._schema({"snapshot": np.int64, "fn": np.float64})
    t = pa.Table.from_arrays([pa.array([5, 5, 7]), pa.array([1.0, 1.0, 3.0])], schema=sch)
    w = pipeline.parquet_writer(tmp_path / "t.parquet", sch, compression)
    w.write_table(t)
    w.close()
    rg = pq.ParquetFile(tmp_path / "t.parquet").metadata.row_group(0)
    snap, fn = rg.column(0), rg.column(1)
    assert (snap.compression, fn.compression) == (codec, codec)
    assert not any("DICTIONARY" in e for e in snap.encodings + fn.encodings)
    assert snap.is_stats_set and (snap.statistics.min, snap.statistics.max) == (5, 7)
    assert not fn.is_stats_set


def test_to_table_gives_each_column_its_schema_type():
    """Reason: the tables take their types from the schema, not from the arrays: integer values of a float
    column are stored as float64, in the schema's column order."""
    sch = pipeline._schema({"snapshot": np.int64, "fn": np.float64})
    t = pipeline._to_table({"fn": [1, 2], "snapshot": np.array([3, 3], np.int64)}, sch)
    assert t.schema == sch and t.column_names == ["snapshot", "fn"]
    assert t.column("fn").to_pylist() == [1.0, 2.0] and t.column("fn").type == pa.float64()


# ------------------------------------------------------------------- contact checks ----
def _snap(rows=3, first_line=10):
    box = pipeline.geometry.Box(np.array([0.0, 0.0, -0.5]), np.array([10.0, 10.0, 0.5]))
    return pipeline.Snapshot("p.dump", 0, 100, box, ["id_i"], np.zeros((rows, 1)), first_line)


def test_repeated_contact_is_refused_naming_both_rows():
    """Reason: a contact listed twice (here 3-5 at row 1 and as 5-3 at row 2, lines 11 and 12) would count
    its force twice: the second row is named with the line of the first."""
    ii, jj = np.array([0, 2, 4]), np.array([1, 4, 2])
    ids = np.array([1, 2, 3, 4, 5])
    with pytest.raises(pipeline.DumpFormatError) as e:
        pipeline._check_unique_pairs(_snap(), ii, jj, ids[ii], ids[jj], 5)
    msg = str(e.value)
    assert msg.startswith(_snap().where(2)) and "line 12" in msg
    assert msg.endswith(": contact 5-3 appears again (first at line 11); each contact is one row per snapshot")
    pipeline._check_unique_pairs(_snap(), np.array([0, 1]), np.array([1, 2]), ids[:2], ids[1:3], 5)
    pipeline._check_unique_pairs(_snap(1), np.array([0]), np.array([1]), ids[:1], ids[1:2], 5)


def test_unique_pairs_are_told_apart_by_both_indices():
    """Reason: contacts 0-3 and 1-2 (of 4 particles) are different pairs; a key that mixed up the two
    indices (min * n + max must not collide) would refuse them.  Contacts 0-1 and 1-0 are one pair."""
    ids = np.array([1, 2, 3, 4])
    pipeline._check_unique_pairs(_snap(2), np.array([0, 1]), np.array([3, 2]), ids[[0, 1]], ids[[3, 2]], 4)
    pipeline._check_unique_pairs(_snap(2), np.array([0, 2]), np.array([2, 1]), ids[[0, 2]], ids[[2, 1]], 4)
    with pytest.raises(pipeline.DumpFormatError, match="contact 2-1 appears again"):
        pipeline._check_unique_pairs(_snap(2), np.array([0, 1]), np.array([1, 0]), ids[[0, 1]], ids[[1, 0]], 4)


def test_contact_reach_allows_one_percent_and_names_the_distance():
    """Reason: centres at most (R_i + R_j)(1 + 1 %) apart touch (dump rounding); 1.0101 apart for radii
    0.5 + 0.5 is past it: the message gives both figures and the tolerance."""
    radius = np.array([0.5, 0.5, 0.5])
    ii, jj = np.array([0, 1]), np.array([1, 2])
    ids = np.array([7, 8, 9])
    pipeline._check_reach(_snap(2), np.array([1.0, 1.0099]), radius, ii, jj, ids[ii], ids[jj])
    pipeline._check_reach(_snap(2), np.array([1.01, 0.2]), radius, ii, jj, ids[ii], ids[jj])
    with pytest.raises(pipeline.DumpFormatError) as e:
        pipeline._check_reach(_snap(2), np.array([1.0, 1.0101]), radius, ii, jj, ids[ii], ids[jj])
    assert str(e.value) == (
        f"{_snap().where(1)}: contact 8-9 joins centres 1.0101 apart, more than R_i + R_j = 1 (+1%): "
        "the grains do not touch (wrong branch vector, box or particle file)"
    )


# ------------------------------------------------------------------------- particles ----
BOX10 = pipeline.geometry.Box(np.array([0.0, 0.0, -0.5]), np.array([10.0, 10.0, 0.5]))


def _atoms_snap(columns, rows, order="F"):
    data = np.array(rows, dtype=float, order=order).reshape(len(rows), len(columns))
    return pipeline.Snapshot("a.dump", 0, 100, BOX10, list(columns), data, 10)


def test_particle_positions_from_plain_unwrapped_or_scaled_columns():
    """Reason: x y z are taken as they are, xu yu zu too (unwrapped), xs ys zs scaled by the box
    (lo + s L: 0.25 of [0, 10] is 2.5, 0.5 of [-0.5, 0.5] is 0); a 2D dump without z has z = 0; a
    diameter column gives half of it as the radius."""
    a = pipeline.atoms_from_snapshot(_atoms_snap(["id", "x", "y", "z", "radius"], [[1, 1, 2, 0.1, 0.5]]))
    np.testing.assert_array_equal(a.pos, [[1.0, 2.0, 0.1]])
    a = pipeline.atoms_from_snapshot(_atoms_snap(["id", "radius", "xu", "yu", "zu"], [[1, 0.5, 11, -2, 0.3]]))
    np.testing.assert_array_equal(a.pos, [[11.0, -2.0, 0.3]])
    a = pipeline.atoms_from_snapshot(_atoms_snap(["id", "xs", "ys", "zs", "radius"], [[1, 0.25, 0.75, 0.5, 0.5]]))
    np.testing.assert_allclose(a.pos, [[2.5, 7.5, 0.0]])
    a = pipeline.atoms_from_snapshot(_atoms_snap(["id", "x", "y", "diameter"], [[4, 1, 2, 0.8], [6, 3, 4, 1.2]]))
    np.testing.assert_array_equal(a.pos, [[1.0, 2.0, 0.0], [3.0, 4.0, 0.0]])
    np.testing.assert_array_equal(a.radius, [0.4, 0.6])
    np.testing.assert_array_equal(a.ids, [4, 6])
    assert a.ids.dtype == np.int64 and not a.pos.flags.writeable


def test_particle_positions_are_a_view_of_adjacent_columns_else_a_copy():
    """Reason: x y z adjacent in a column-major float64 block are taken uncopied (a view of the parser's
    block); in another order or a row-major block they are copied into a column-major array; the values
    are the same either way."""
    expected = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]
    for s in (
        _atoms_snap(["id", "x", "y", "z", "radius"], [[1, 1, 2, 3, 0.5], [2, 4, 5, 6, 0.5]]),
        _atoms_snap(["x", "y", "z", "id", "radius"], [[1, 2, 3, 1, 0.5], [4, 5, 6, 2, 0.5]]),  # x first
    ):
        a = pipeline.atoms_from_snapshot(s)
        assert np.shares_memory(a.pos, s.data)
        np.testing.assert_array_equal(a.pos, expected)
    for s in (
        _atoms_snap(["id", "x", "y", "z", "radius"], [[1, 1, 2, 3, 0.5], [2, 4, 5, 6, 0.5]], order="C"),
        _atoms_snap(["id", "radius", "x", "z", "y"], [[1, 0.5, 1, 3, 2], [2, 0.5, 4, 6, 5]]),
    ):
        a = pipeline.atoms_from_snapshot(s)
        assert not np.shares_memory(a.pos, s.data) and a.pos.flags.f_contiguous
        np.testing.assert_array_equal(a.pos, expected)


@pytest.mark.parametrize(
    "columns,rows,message",
    [
        (["x", "y", "radius"], [[1, 2, 0.5]], "a.dump, snapshot 0 (timestep 100): particle dump has no 'id' column"),
        (["id", "y", "radius"], [[1, 2, 0.5]], "a.dump, snapshot 0 (timestep 100): particle dump has no 'x' column"),
        (["id", "x", "radius"], [[1, 2, 0.5]], "a.dump, snapshot 0 (timestep 100): particle dump has no 'y' column"),
        (["id", "x", "y"], [[1, 2, 3]], "a.dump, snapshot 0 (timestep 100): particle dump has no 'radius' column"),
        (
            ["id", "x", "y", "radius"],
            [[1, 0, 0, 0.5], [2.5, 1, 0, 0.5]],
            "a.dump, snapshot 0 (timestep 100), line 11: non-integer particle id 2.5",
        ),
        (
            ["id", "x", "y", "radius"],
            [[1, 0, 0, 0.5], [2, 1, 0, 0.0]],
            "a.dump, snapshot 0 (timestep 100), line 11: particle id 2 has radius 0.0",
        ),
        (
            ["id", "x", "y", "radius"],
            [[1, 0, 0, float("nan")]],
            "a.dump, snapshot 0 (timestep 100), line 10: particle id 1 has radius nan",
        ),
        (
            ["id", "x", "y", "radius"],
            [[7, 0, 0, 0.5], [3, 1, 0, 0.5], [7, 2, 0, 0.5]],
            "a.dump, snapshot 0 (timestep 100), line 12: duplicate particle id 7",
        ),
    ],
)
def test_bad_particle_dumps_are_refused_naming_the_file_snapshot_line_and_value(columns, rows, message):
    """Reason: each fault of a particle dump is named with its file, snapshot and (for a row) its line
    (first_line 10 is row 0), and the offending column or value."""
    with pytest.raises(pipeline.DumpFormatError) as e:
        pipeline.atoms_from_snapshot(_atoms_snap(columns, rows))
    assert str(e.value) == message


def test_particle_dump_whose_rows_do_not_match_its_header_is_refused():
    """Reason: a column block wider than the header's names cannot be read by name."""
    s = pipeline.Snapshot("a.dump", 0, 100, BOX10, ["id", "x", "y"], np.zeros((2, 4)), 10)
    with pytest.raises(pipeline.DumpFormatError) as e:
        pipeline.atoms_from_snapshot(s)
    assert str(e.value) == "a.dump, snapshot 0 (timestep 100): 4 columns but header names 3"


@pytest.mark.parametrize(
    "ids,dense",
    [
        ([5, 3, 9], True),
        ([0, 3, 5], True),
        ([1, 1020], True),
        ([1, 1021], False),
        ([-1, 4, 2], False),
        ([10**9, 5, 7], False),
    ],
)
def test_particle_lookup_finds_each_id_and_marks_the_absent(ids, dense):
    """Reason: index_of maps ids to rows and every absent id (negative, too large, between) to -1, on the
    table lookup used for dense ids (max <= 10 n + 1000: 1020 for 2 particles; the table's length max + 1 is the
    first id past it) and on the sorted search used otherwise."""
    rows = [[i, k, 0, 0.5] for k, i in enumerate(ids)]
    a = pipeline.atoms_from_snapshot(_atoms_snap(["id", "x", "y", "radius"], rows))
    assert (a._lookup is not None, a._order is not None) == (dense, not dense)
    absent = [x for x in (0, 4, 6, 2000, -5, 10**10, max(ids) + 1) if x not in ids]
    query = list(reversed(ids)) + absent
    expected = list(reversed(range(len(ids)))) + [-1] * len(absent)
    np.testing.assert_array_equal(a.index_of(np.array(query)), expected)
    np.testing.assert_array_equal(a.index_of(np.array(list(reversed(ids)))), list(reversed(range(len(ids)))))
    assert len(a.index_of(np.zeros(0, np.int64))) == 0
    np.testing.assert_array_equal(a.index_of(np.array([max(ids) + 1])), [-1])  # the table lookup's own path
    np.testing.assert_array_equal(a.index_of([float(ids[0])]), [0])  # ids given as whole floats


# -------------------------------------------------------------------------- contacts ----
# two disks, ids 1 and 2, radii 0.6 and 0.4, centres 0.9 apart along x (overlap 0.1); particle 3 far away
TWO = [[1, 1.0, 1.0, 0.6], [2, 1.9, 1.0, 0.4], [3, 8.0, 8.0, 0.5]]


def _contacts(columns, rows, lever="auto", layout="liggghts", atoms=TWO, dim=2):
    at = pipeline.atoms_from_snapshot(_atoms_snap(["id", "x", "y", "radius"], atoms))
    snap = pipeline.Snapshot(
        "p.dump", 0, 100, BOX10, list(columns), np.array(rows, float).reshape(-1, len(columns)), 10
    )
    opts = Options(layout=layout, lever=lever, dim=dim).resolved()
    return pipeline.contacts_from_snapshot(snap, at, opts, list(columns)), at


def test_contact_levers_of_each_convention_by_hand():
    """Reason: for the two disks (R 0.6 and 0.4, 0.9 apart, n = +x): 'radius' levers R_i n = 0.6 and
    -R_j n = -0.4; 'split' divides the branch by the radii: 0.6/1.0 x 0.9 = 0.54 and -0.36; 'overlap'
    moves the contact to the middle of the overlap 0.1: 0.6 - 0.05 = 0.55 and -(0.4 - 0.05) = -0.35;
    'contact' takes the dumped point (1.5, 1.2): (0.5, 0.2) from i and (-0.4, 0.2) from j."""
    cols = ["id_i", "id_j", "fx", "fy", "fz", "cpx", "cpy", "cpz"]
    row = [1, 2, -3.0, 0.5, 0.2, 1.5, 1.2, 0.0]
    expected = {
        "radius": ([0.6, 0, 0], [-0.4, 0, 0]),
        "split": ([0.54, 0, 0], [-0.36, 0, 0]),
        "overlap": ([0.55, 0, 0], [-0.35, 0, 0]),
        "contact": ([0.5, 0.2, 0], [-0.4, 0.2, 0]),
    }
    for lever, (li, lj) in expected.items():
        con, _ = _contacts(cols, [row], lever=lever)
        got_i, got_j = con.levers()
        np.testing.assert_allclose(got_i, [li], atol=1e-12, err_msg=lever)
        np.testing.assert_allclose(got_j, [lj], atol=1e-12, err_msg=lever)
        np.testing.assert_allclose(con.branch, [[0.9, 0, 0]], atol=1e-12)
        np.testing.assert_allclose(con.normal, [[1.0, 0, 0]], atol=1e-12)
        np.testing.assert_allclose(con.force, [[-3.0, 0.5, 0.0]])  # 2D: no z force
        assert (con.i.tolist(), con.j.tolist()) == ([0], [1])
    con, _ = _contacts(cols, [row])  # auto with a contact point: the dumped point
    np.testing.assert_allclose(con.levers()[0], [[0.5, 0.2, 0]], atol=1e-12)
    con, _ = _contacts(cols[:5], [row[:5]])  # auto without one: R n
    assert con.lever_i is None and con.lever_radius is not None
    np.testing.assert_allclose(con.levers()[1], [[-0.4, 0, 0]], atol=1e-12)


def test_overlap_lever_takes_the_dumped_overlap_when_there_is_one():
    """Reason: a dumped 'delta' column (0.3 here) is the overlap the lever uses: 0.6 - 0.15 = 0.45 and
    -(0.4 - 0.15) = -0.25, whatever the centre distance says."""
    con, _ = _contacts(["id_i", "id_j", "fx", "fy", "fz", "delta"], [[1, 2, -3.0, 0, 0, 0.3]], lever="overlap")
    np.testing.assert_allclose(con.levers()[0], [[0.45, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(con.levers()[1], [[-0.25, 0, 0]], atol=1e-12)


def test_contact_forces_from_total_or_normal_plus_tangential_columns():
    """Reason: the force on i is (fx, fy, fz) when dumped, else f_n + f_t (f_n alone without f_t); LAMMPS'
    (dx, dy, dz) = x_i - x_j gives the branch x_j - x_i; 3D keeps the z parts."""
    cols = ["id_i", "id_j", "fnx", "fny", "fnz", "ftx", "fty", "ftz"]
    con, _ = _contacts(cols, [[1, 2, -3.0, 0, 0.1, 0, 0.5, 0.2]], dim=3)
    np.testing.assert_allclose(con.force, [[-3.0, 0.5, 0.3]])
    con, _ = _contacts(cols[:5], [[1, 2, -3.0, 0.2, 0.1]], dim=3)
    np.testing.assert_allclose(con.force, [[-3.0, 0.2, 0.1]])
    con, _ = _contacts(cols[:5], [[1, 2, -3.0, 0.2, 0.1]])
    np.testing.assert_allclose(con.force, [[-3.0, 0.2, 0.0]])
    lmp = ["id_i", "id_j", "dx", "dy", "dz", "fnx", "fny", "fnz", "ftx", "fty", "ftz"]
    con, _ = _contacts(lmp, [[1, 2, -0.9, 0, 0.05, -3.0, 0, 0, 0, 0.5, 0]], layout="lammps", lever="radius")
    np.testing.assert_allclose(con.branch, [[0.9, 0, 0]], atol=1e-12)  # 2D: no z part
    np.testing.assert_allclose(con.force, [[-3.0, 0.5, 0.0]])


def test_contact_branch_from_dumped_positions():
    """Reason: with the pair file's own positions (LIGGGHTS 'pos') the branch is x_j - x_i of those
    (here 0.8 along y), not of the particle file."""
    cols = ["xi", "yi", "zi", "xj", "yj", "zj", "id_i", "id_j", "fx", "fy", "fz"]
    con, _ = _contacts(cols, [[1.0, 1.0, 0, 1.0, 1.8, 0, 1, 2, 0, -3.0, 0]], lever="radius")
    np.testing.assert_allclose(con.branch, [[0, 0.8, 0]], atol=1e-12)
    np.testing.assert_allclose(con.normal, [[0, 1.0, 0]], atol=1e-12)


@pytest.mark.parametrize(
    "columns,row,message",
    [
        (
            ["id_i", "fx", "fy", "fz"],
            [1, 0, 0, 0],
            "p.dump, snapshot 0 (timestep 100): pair layout has no 'id_j' column (LIGGGHTS needs the 'id' keyword)",
        ),
        (
            ["id_j", "fx", "fy", "fz"],
            [1, 0, 0, 0],
            "p.dump, snapshot 0 (timestep 100): pair layout has no 'id_i' column (LIGGGHTS needs the 'id' keyword)",
        ),
        (
            ["id_i", "id_j", "fx", "fy", "fz"],
            [1.5, 2, 0, 0, 0],
            "p.dump, snapshot 0 (timestep 100), line 10: non-integer particle id 1.5 in column id_i",
        ),
        (
            ["id_i", "id_j", "fx", "fy", "fz"],
            [1, 2.25, 0, 0, 0],
            "p.dump, snapshot 0 (timestep 100), line 10: non-integer particle id 2.25 in column id_j",
        ),
        (
            ["id_i", "id_j", "fx", "fy", "fz"],
            [9, 2, 0, 0, 0],
            "p.dump, snapshot 0 (timestep 100), line 10: particle id 9 is missing from the particle file "
            "a.dump, snapshot 0 (timestep 100)",
        ),
        (
            ["id_i", "id_j", "fx", "fy", "fz"],
            [1, 9, 0, 0, 0],
            "p.dump, snapshot 0 (timestep 100), line 10: particle id 9 is missing from the particle file "
            "a.dump, snapshot 0 (timestep 100)",
        ),
        (
            ["id_i", "id_j", "fx", "fy", "fz"],
            [2, 2, 0, 0, 0],
            "p.dump, snapshot 0 (timestep 100), line 10: contact of particle 2 with itself",
        ),
        (
            ["id_i", "id_j", "delta"],
            [1, 2, 0.1],
            "p.dump, snapshot 0 (timestep 100): pair layout carries no force columns",
        ),
        (
            ["id_i", "id_j", "fx", "fy", "fz"],
            [1, 3, 0, 0, 0],
            "p.dump, snapshot 0 (timestep 100), line 10: contact 1-3 joins centres 4.24264 apart, more than "
            "R_i + R_j = 1.1 (+1%): the grains do not touch (wrong branch vector, box or particle file)",
        ),
    ],
)
def test_bad_pair_dumps_are_refused_naming_the_file_line_and_value(columns, row, message):
    """Reason: each fault of a pair row is named with its file, snapshot and line, and the offending
    column, id or distance (centres of 1 and 3 are (7, 7) apart, their minimum image in the periodic
    10 x 10 box (-3, -3): sqrt(18) = 4.24264)."""
    with pytest.raises(pipeline.DumpFormatError) as e:
        _contacts(columns, [row])
    assert str(e.value) == message


def test_contact_lever_without_contact_points_and_unknown_levers_are_refused():
    """Reason: --lever contact needs the dumped contact point; a lever name outside the conventions is
    refused naming it."""
    with pytest.raises(pipeline.DumpFormatError) as e:
        _contacts(["id_i", "id_j", "fx", "fy", "fz"], [[1, 2, -3.0, 0, 0]], lever="contact")
    assert str(e.value) == "p.dump, snapshot 0 (timestep 100): --lever contact needs the contactPoint keyword"
    with pytest.raises(ValueError) as e:
        _contacts(["id_i", "id_j", "fx", "fy", "fz"], [[1, 2, -3.0, 0, 0]], lever="middle")
    assert str(e.value) == "unknown lever convention 'middle'"


def test_pair_columns_outside_the_declared_layout_are_refused():
    """Reason: a pair dump whose columns are not those of the declared layout is read wrongly column by
    column: it is refused, naming both lists."""
    at = pipeline.atoms_from_snapshot(_atoms_snap(["id", "x", "y", "radius"], TWO))
    snap = pipeline.Snapshot("p.dump", 0, 100, BOX10, ["id_i", "id_j", "fx"], np.zeros((1, 3)), 10)
    with pytest.raises(pipeline.DumpFormatError) as e:
        pipeline.contacts_from_snapshot(snap, at, Options(layout="lammps").resolved(), ["id_i", "id_j", "fy"])
    assert str(e.value) == (
        "p.dump, snapshot 0 (timestep 100): pair dump columns ['id_i', 'id_j', 'fx'] do not follow the "
        "declared layout (lammps): ['id_i', 'id_j', 'fy']"
    )
    snap = pipeline.Snapshot("p.dump", 0, 100, BOX10, ["id_i", "id_j"], np.zeros((1, 3)), 10)
    with pytest.raises(pipeline.DumpFormatError, match="do not follow the declared layout"):
        pipeline.contacts_from_snapshot(snap, at, Options(layout="lammps").resolved(), ["id_i", "id_j"])


def _blocks(quantity, values):
    pc = pipeline.cdfs.PooledCDF(quantity)
    for v in values:
        pc.add(np.full(5, float(v)))
    return pc


def test_summary_intervals_resample_the_blocks_from_the_seed():
    """Reason: block k of 10 holds 5 angles at 10 + 4k deg (5 forces at 10^(k/10)): the block medians and
    peaks differ, so each bootstrap interval (alpha50, alpha peak, delta50, fn median) has width, holds
    the pooled figure (the peak of the tied pooled bins is the first, 9.5) and lies within the block
    extremes (the bins 9..47 deg, forces 1..10^0.9); the same seed gives
    the same intervals, another seed other ones."""
    angles = 10 + 4 * np.arange(10)

    def run(seed):
        pooled = {q: _blocks(q, angles) for q in ("delta", "alpha", "beta")}
        pooled["A"] = _blocks("A", np.linspace(-2, 1, 10))
        fn = _blocks("log10_fn", np.arange(10) / 10)
        o = Options(n_boot=200, seed=seed).resolved()
        return pipeline._summarise(pooled, _tot(), [], [], [], [], o, {}, fn, None, None, ifc=(None, "none"))

    a, b, c = run(4), run(4), run(5)
    assert a == b
    qa, qc = a["quantities"], c["quantities"]
    for q, key, lo_ok, hi_ok in (
        ("alpha", "alpha50", 10, 46),
        ("alpha", "alpha_peak", 9, 47),
        ("delta", "delta50", 10, 46),
    ):
        lo, hi = qa[q][key + "_ci95_deg"]
        mid = qa[q][key + "_deg"]
        assert lo_ok <= lo <= mid <= hi <= hi_ok and lo < hi, (q, key, lo, mid, hi)
        if key != "alpha_peak":  # bin centres: two seeds may well pick the same two
            assert qc[q][key + "_ci95_deg"] != [lo, hi]
    lo, hi = a["forces"]["fn_median_ci95"]
    assert 1.0 <= lo < a["forces"]["fn_median"] < hi <= 10**0.9
    assert c["forces"]["fn_median_ci95"] != [lo, hi]
    assert a["forces"]["n_loaded_contacts"] == 50


def test_dense_pile_lowers_the_window_to_the_pile_surface(tmp_path):
    """Reason: a straight funnel (psi 90, opening 10) in a box 8 wide: funnel width min(10, 8) = 8, bins of
    5 d_p (area 40).  40 grains (R 0.5, area pi/4 each) below y = 5 fill 31.4 / 40 = 0.785 >= 0.7, the 16
    above 0.314: the pile ends at y = 5, so the 40 below count and the 16 above (with their one contact)
    lie outside; with the window 1 <= y the 8 grains of the lowest row leave too.  (Measured over the
    box's height, 100, the width would be 10 and the lowest bin 0.628: no pile at all.)"""
    box = pipeline.geometry.Box(np.array([-4.0, -20.0, -0.5]), np.array([4.0, 80.0, 0.5]))
    xs = np.arange(8) - 3.5
    rows = [(x, y) for y in (0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5) for x in xs]
    pos = np.array([[x, y, 0.0] for x, y in rows])
    pair = [[40, 41]]  # (-3.5, 5.5) - (-2.5, 5.5), touching
    p, a = cases.write_case(tmp_path / "pile", pos, 0.5, pair, [[-1.0, 0, 0]], box=box)
    funnel = pipeline.scene.Funnel(outlet_y=0.0, psi_deg=90.0, opening=10.0, wall_top_y=100.0)
    s = analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=5, pile_phi=0.7, funnel=funnel))
    n = s["counts"]
    assert (n["particles"], n["particles_outside_window"], n["rattlers"]) == (40, 16, 40)
    assert (n["contacts"], n["contacts_outside_window"]) == (0, 1)
    o = Options(layout="liggghts", n_boot=5, pile_phi=0.7, funnel=funnel, y_window=(1.0, 100.0))
    n = analyse([p], [a], tmp_path / "o2", o)["counts"]
    assert (n["particles"], n["particles_outside_window"]) == (32, 24)


FCF_COLUMNS = ["xi", "yi", "zi", "xj", "yj", "zj", "id_i", "id_j", "periodic", "fx", "fy", "fz", "delta"]


def test_fcf_branch_keeps_the_tools_one_axis_periodic_fix_up():
    """Reason: --layout fcf reproduces the Force Chain Finder: a pair farther apart than R_i + R_j is moved
    by one box length (10) along its axis of largest separation only.  Across the x edge, 0.3 and 9.5 give
    the branch -0.8 along x and overlap levers (R - delta/2) n = 0.4 along -x and +x; across a corner,
    (0.3, 0.3) and (9.8, 9.7) are moved along x only: branch (-0.5, 9.4), while the touching check takes
    the minimum image (-0.5, -0.6), |.| = 0.78 < 1.01, and passes."""
    atoms = [[1, 0.3, 1.0, 0.5], [2, 9.5, 1.0, 0.5]]
    row = [0.3, 1.0, 0, 9.5, 1.0, 0, 1, 2, 1, -2.0, 0, 0, 0.2]
    con, _ = _contacts(FCF_COLUMNS, [row], layout="fcf", atoms=atoms)
    np.testing.assert_allclose(con.branch, [[-0.8, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(con.levers()[0], [[-0.4, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(con.levers()[1], [[0.4, 0, 0]], atol=1e-12)
    atoms = [[1, 0.3, 0.3, 0.5], [2, 9.8, 9.7, 0.5]]
    row = [0.3, 0.3, 0, 9.8, 9.7, 0, 1, 2, 1, -2.0, 0, 0, 0.2]
    con, _ = _contacts(FCF_COLUMNS, [row], layout="fcf", atoms=atoms)
    np.testing.assert_allclose(con.branch, [[-0.5, 9.4, 0]], atol=1e-12)
    row = [0.3, 0.3, 0, 9.3, 9.2, 0, 1, 2, 1, -2.0, 0, 0, 0.2]  # minimum image (-1, -1.1): apart
    with pytest.raises(pipeline.DumpFormatError, match="contact 1-2 joins centres 1.48661 apart"):
        _contacts(FCF_COLUMNS, [row], layout="fcf", atoms=[[1, 0.3, 0.3, 0.5], [2, 9.3, 9.2, 0.5]])


def test_fcf_dumps_ignore_the_declared_counts_and_the_timesteps(tmp_path):
    """Reason: the Force Chain Finder's convention: a block runs to the next ITEM: TIMESTEP whatever its
    NUMBER OF ENTRIES/ATOMS says, and the pair and particle snapshots are paired in order, not by
    timestep; both dumps here declare 5 rows for 2 and 1 and carry timesteps 7 and 9.  The same files
    read as LAMMPS stop at the counts."""
    from postproc.dumpwrite import ATOM_COLUMNS, atoms_array, format_snapshot

    box = pipeline.geometry.Box(np.array([0.0, 0.0, 0.0]), np.array([10.0, 10.0, 10.0]))
    pos = np.array([[1.0, 1.0, 1.0], [1.9, 1.0, 1.0]])
    atoms = format_snapshot(9, box, ATOM_COLUMNS, atoms_array([1, 2], pos, [0.5, 0.5]))
    row = np.r_[pos[0], pos[1], 1, 2, 0, -3.0, 0, 0, 0.1][None, :]
    pairs = format_snapshot(7, box, FCF_COLUMNS, row, kind="entries")
    (tmp_path / "atoms.dump").write_text(atoms.replace("ATOMS\n2\n", "ATOMS\n5\n"))
    (tmp_path / "pairs.dump").write_text(pairs.replace("ENTRIES\n1\n", "ENTRIES\n5\n"))
    p, a = [str(tmp_path / "pairs.dump")], [str(tmp_path / "atoms.dump")]
    s = analyse(p, a, tmp_path / "o", Options(layout="fcf", n_boot=5))
    assert (s["counts"]["snapshots"], s["counts"]["contacts"], s["counts"]["particles"]) == (1, 1, 2)
    assert s["dim"] == 3 and s["per_snapshot"][0]["snapshot"] == 7
    with pytest.raises(pipeline.DumpFormatError, match="header declares 5 rows"):
        analyse(p, a, tmp_path / "o2", Options(layout="lammps", pair_columns=FCF_COLUMNS, n_boot=5))


def test_pair_file_positions_are_not_the_branch_outside_fcf(tmp_path):
    """Reason: outside --layout fcf the branch vectors come from the particle file (its positions have the
    full precision; the pair file's are not read).  Three disks along x pushed apart by 10: a pair file
    whose own positions lie along y instead must still give f_n = 10 on both contacts (along y it would
    be 0)."""
    from postproc.dumpwrite import ATOM_COLUMNS, atoms_array, format_snapshot
    from postproc.readers import liggghts_pair_columns

    kw = ["pos", "id", "force", "delta"]
    pos = np.array([[0.0, 0.0, 0.0], [0.999, 0.0, 0.0], [1.998, 0.0, 0.0]])
    turned = pos[:, [1, 0, 2]]
    rows = [np.r_[turned[i], turned[i + 1], i + 1, i + 2, 0, -10.0, 0, 0, 0.001] for i in (0, 1)]  # periodic 0
    box = pipeline.geometry.Box(np.array([-50.0, -50.0, -0.5]), np.array([50.0, 50.0, 0.5]))
    (tmp_path / "atoms.dump").write_text(format_snapshot(0, box, ATOM_COLUMNS, atoms_array([1, 2, 3], pos, [0.5] * 3)))
    pairs = format_snapshot(0, box, liggghts_pair_columns(kw), np.array(rows), kind="entries")
    (tmp_path / "pairs.dump").write_text(pairs)
    (tmp_path / "meta.json").write_text(json.dumps({"pair_keywords": kw, "dimension": 2}))
    analyse([str(tmp_path / "pairs.dump")], [str(tmp_path / "atoms.dump")], tmp_path / "o", Options(n_boot=5))
    import pandas as pd

    con = pd.read_parquet(tmp_path / "o" / "contacts.parquet")
    np.testing.assert_allclose(con.fn, [10.0, 10.0])


def _edit_first_row(path, column, value):
    """Replace field ``column`` of the first data row of a one-snapshot dump."""
    lines = Path(path).read_text().splitlines()
    k = next(n for n, line in enumerate(lines) if line.startswith("ITEM: ATOMS") or line.startswith("ITEM: ENTRIES"))
    fields = lines[k + 1].split()
    fields[column] = value
    lines[k + 1] = " ".join(fields)
    Path(path).write_text("\n".join(lines) + "\n")


def test_columns_the_analysis_does_not_use_are_not_read(tmp_path):
    """Reason: only the columns the analysis uses are parsed (ATOM_USED, PAIR_USED): text in the particle
    file's 'type' column, NaN in its 'vx' and text in the pair file's 'periodic' flag pass unread, and the
    result is CHAIN's."""
    p, a = cases.write_case(tmp_path / "c", *cases.straight_chain())
    _edit_first_row(a, 1, "grain")  # type
    _edit_first_row(a, 8, "nan")  # vx
    _edit_first_row(p, 8, "yes")  # periodic (pos 6, id_i, id_j, periodic)
    s = analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=5))
    assert (s["counts"]["particles"], s["counts"]["contacts"], s["counts"]["chain_members"]) == (7, 6, 5)


def test_particle_file_whose_count_disagrees_with_its_rows_is_refused(tmp_path):
    """Reason: outside fcf the NUMBER OF ATOMS is the truncation check of the particle file too: 7 rows
    declared as 8 stop the run naming the particle file."""
    p, a = cases.write_case(tmp_path / "c", *cases.straight_chain())
    Path(a).write_text(Path(a).read_text().replace("ITEM: NUMBER OF ATOMS\n7\n", "ITEM: NUMBER OF ATOMS\n8\n"))
    with pytest.raises(pipeline.DumpFormatError) as e:
        analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=5))
    assert str(e.value).startswith(a) and "header declares 8 rows" in str(e.value)


def _spinning_grain():
    """A grain at the origin pushed by four neighbours at +-x, +-y with normal part 2 and tangential part 1,
    all turning it the same way: sigma ~ [[-2, -1], [1, -2]], eigenvalues -2 +- i (a complex pair), its
    symmetric part -2 I (isotropic).  The neighbours have one contact each (rattlers)."""
    normals = np.array([[1, 0], [-1, 0], [0, 1], [0, -1]], float)
    tangents = np.c_[-normals[:, 1], normals[:, 0]]
    pos = np.vstack([[0, 0], 0.999 * normals])
    force = np.c_[-2.0 * normals + tangents, np.zeros(4)]
    return pos, 0.5, np.c_[np.zeros(4, int), np.arange(1, 5)], force


@pytest.mark.parametrize("tensor,complex_pairs,near_isotropic", [("unsymmetrised", 2, 0), ("symmetric", 0, 2)])
def test_complex_and_isotropic_counts_add_up_over_the_snapshots(tmp_path, tensor, complex_pairs, near_isotropic):
    """Reason: the spinning grain is one complex pair per snapshot under the unsymmetrised tensor and one
    near-isotropic grain under the symmetric one: two snapshots give 2, of 10 particles less 8 rattlers,
    a fraction of 1."""
    p, a = cases.write_case(tmp_path / "c", *_spinning_grain(), snapshots=2)
    s = analyse([p], [a], tmp_path / "o", Options(layout="liggghts", tensor=tensor, n_boot=5))
    n = s["counts"]
    assert (n["particles"], n["rattlers"]) == (10, 8)
    assert (n["complex_pairs"], n["near_isotropic"]) == (complex_pairs, near_isotropic)
    assert (n["fraction_complex_pairs"], n["fraction_near_isotropic"]) == (complex_pairs / 2, near_isotropic / 2)


def test_analysis_publishes_into_new_folders_and_clears_stale_scratch(tmp_path):
    """Reason: --out may lie below folders that do not exist yet; a scratch folder left by a dead process
    for this output (.o.tmp-<pid>) is removed, one of another output is not, and one of this process's
    own pid is replaced; none is left afterwards; the parquet codec is the one asked for."""
    import pyarrow.parquet as pq

    p, a = _one_snapshot(tmp_path, "c")
    out = tmp_path / "x" / "y" / "o"
    out.parent.mkdir(parents=True)
    dead = 2**22 + 12345  # above the kernel's pid range: no such process
    (out.parent / f".o.tmp-{dead}").mkdir()
    (out.parent / f".other.tmp-{dead}").mkdir()
    mine = out.parent / f".o.tmp-{pipeline.os.getpid()}"
    mine.mkdir()
    (mine / "leftover").write_text("")
    analyse([p], [a], out, Options(layout="liggghts", n_boot=5, parquet_compression="zstd"))
    assert sorted(e.name for e in out.parent.iterdir()) == [f".other.tmp-{dead}", "o"]
    assert sorted(e.name for e in out.iterdir()) == [
        "cdfs.csv",
        "contacts.parquet",
        "particles.parquet",
        "summary.json",
    ]
    assert pq.ParquetFile(out / "particles.parquet").metadata.row_group(0).column(0).compression == "ZSTD"
    assert pq.ParquetFile(out / "contacts.parquet").metadata.row_group(0).column(0).compression == "ZSTD"
    out2 = tmp_path / "new" / "deeper" / "o"
    analyse([p], [a], out2, Options(layout="liggghts", n_boot=5))
    assert (out2 / "summary.json").is_file()


def test_a_bad_later_snapshot_leaves_no_outputs_and_no_scratch(tmp_path):
    """Reason: the outputs are published only when every snapshot was analysed: a second snapshot naming a
    particle that is not there stops the run, and neither the output folder nor its scratch folder is
    left (the parquet writers opened for the first snapshot are closed)."""
    p, a = _one_snapshot(tmp_path, "c", snapshots=2)
    text = Path(p).read_text()
    head, sep, second = text.partition("ITEM: TIMESTEP\n1\n")
    Path(p).write_text(head + sep + second.replace(" 1 2 0 ", " 1 99 0 ", 1))
    with pytest.raises(pipeline.DumpFormatError, match="particle id 99 is missing"):
        analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=5))
    assert sorted(e.name for e in tmp_path.iterdir()) == ["c"]


def test_layout_from_meta_fills_only_what_the_options_leave_open(tmp_path):
    """Reason: meta.json next to the first pair file gives the pair keywords / columns when the options
    name none (a given list wins), and the run's mu; the caller's Options are not changed; without pair
    files, or with empty lists, nothing is filled."""
    (tmp_path / "meta.json").write_text(
        json.dumps({"pair_keywords": ["id", "force"], "pair_columns": ["id_i", "id_j"], "variables": {"mu": 0.25}})
    )
    pairs = [str(tmp_path / "pairs.dump")]
    given = Options(mu=0.9)
    o = pipeline._layout_from_meta(pairs, given)
    assert (o.pair_keywords, o.pair_columns, o.mu) == (["id", "force"], ["id_i", "id_j"], 0.25)
    assert (given.pair_keywords, given.pair_columns, given.mu) == (None, None, 0.9)
    o = pipeline._layout_from_meta(pairs, Options(pair_keywords=["pos"], pair_columns=["dx"]))
    assert (o.pair_keywords, o.pair_columns) == (["pos"], ["dx"])
    assert pipeline._layout_from_meta([], given) == given
    (tmp_path / "meta.json").write_text(json.dumps({"pair_keywords": [], "pair_columns": [], "variables": None}))
    o = pipeline._layout_from_meta(pairs, given)
    assert (o.pair_keywords, o.pair_columns, o.mu) == (None, None, 0.9)


def test_contacts_need_levers_or_radii_and_get_their_unit_normal():
    """Reason: the branch (3, 4, 0) has the unit normal (0.6, 0.8, 0) when none is given; a contact set needs
    both lever arrays or the radii that form R n levers, else it is refused."""
    i, j, f = np.array([0]), np.array([1]), np.zeros((1, 3))
    b = np.array([[3.0, 4.0, 0.0]])
    con = pipeline.Contacts(i, j, f, b, b / 2, -b / 2)
    np.testing.assert_allclose(con.normal, [[0.6, 0.8, 0.0]])
    assert con.levers()[0] is con.lever_i
    con = pipeline.Contacts(i, j, f, b, None, None, lever_radius=np.array([1.0, 2.0]))
    np.testing.assert_allclose(con.levers()[0], [[0.6, 0.8, 0.0]])
    np.testing.assert_allclose(con.levers()[1], [[-1.2, -1.6, 0.0]])
    for li, lj in ((None, None), (b, None), (None, b)):
        with pytest.raises(ValueError) as e:
            pipeline.Contacts(i, j, f, b, li, lj)
        assert str(e.value) == "Contacts: lever arms or lever_radius must be given"


@pytest.mark.parametrize("dim,ft", [(3, np.hypot(0.5, 0.3)), (2, 0.5)])
def test_normal_and_tangential_force_of_each_contact(tmp_path, dim, ft):
    """Reason: CHAIN with the force on i (-10, 0.5, 0.3) on every contact (n = +x): f_n = -f.n = 10 and
    f_t = |f - (f.n) n| = |(0, 0.5, 0.3)| = 0.583 in 3D; in 2D the z part is dropped: 0.5."""
    pos, R, pairs, _ = cases.straight_chain()
    p, a = cases.write_case(tmp_path / "c", pos, R, pairs, np.tile([-10.0, 0.5, 0.3], (6, 1)))
    analyse([p], [a], tmp_path / "o", Options(layout="liggghts", dim=dim, n_boot=5))
    import pandas as pd

    con = pd.read_parquet(tmp_path / "o" / "contacts.parquet")
    np.testing.assert_allclose(con.fn, 10.0, rtol=1e-9)
    np.testing.assert_allclose(con.ft, ft, rtol=1e-9)


def test_window_edges_belong_to_the_window(tmp_path):
    """Reason: the window is closed, lo <= y <= hi: CHAIN upright with the window from disk 1 (y = 0.999) to
    disk 4 (y = 3.996) keeps disks 1..4 (ids 2..5) and the 3 contacts between them."""
    import pandas as pd

    p, a = cases.write_case(tmp_path / "up", *cases.straight_chain(angle_deg=90.0))
    s = analyse([p], [a], tmp_path / "out", Options(layout="liggghts", n_boot=5, y_window=(0.999, 3.996)))
    assert (s["counts"]["particles"], s["counts"]["contacts"]) == (4, 3)
    assert list(pd.read_parquet(tmp_path / "out" / "particles.parquet").id) == [2, 3, 4, 5]


@pytest.mark.parametrize("dim", [2, 3])
def test_angles_of_a_contact_need_the_axes_of_its_particles(tmp_path, dim):
    """Reason: the end disks of CHAIN are rattlers (one contact): they carry no principal axes for the
    statistics, so the end contacts (rows 0 and 5) have no delta or alpha, and no beta on the rattler's
    side (i of row 0, j of row 5), while the inner side keeps its beta (0 deg: the axis lies along the
    chain); every inner contact has all four angles."""
    import pandas as pd

    p, a = cases.write_case(tmp_path / "c", *cases.straight_chain())
    analyse([p], [a], tmp_path / "o", Options(layout="liggghts", dim=dim, n_boot=5))
    con = pd.read_parquet(tmp_path / "o" / "contacts.parquet")
    end = np.array([True, False, False, False, False, True])
    for col in ("delta", "alpha"):
        np.testing.assert_array_equal(con[col].isna().to_numpy(), end, err_msg=col)
    np.testing.assert_array_equal(con.beta_i.isna().to_numpy(), [True] + [False] * 5)
    np.testing.assert_array_equal(con.beta_j.isna().to_numpy(), [False] * 5 + [True])
    np.testing.assert_allclose(con.beta_i[1:], 0.0, atol=1e-6)
    np.testing.assert_allclose(con.alpha[~end], 0.0, atol=1e-6)


def test_chains_are_numbered_by_their_smallest_particle_id(tmp_path):
    """Reason: chain ids follow the smallest particle id of each chain, not the row order: two chains of 5
    disks, the first rows with ids 101..105, the later rows with ids 1..5; the inner disks 2..4 form
    chain 0 and 102..104 chain 1."""
    import pandas as pd

    pos, R, pairs, f = cases.straight_chain(5)
    pos2 = np.vstack([pos, pos + [0.0, 10.0, 0.0]])
    pairs2 = np.vstack([pairs, pairs + 5])
    ids = np.r_[np.arange(101, 106), np.arange(1, 6)]
    p, a = cases.write_case(tmp_path / "c", pos2, R, pairs2, np.vstack([f, f]), ids=ids)
    analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=5))
    part = pd.read_parquet(tmp_path / "o" / "particles.parquet").set_index("id")
    assert part.loc[[2, 3, 4], "chain_id"].tolist() == [0, 0, 0]
    assert part.loc[[102, 103, 104], "chain_id"].tolist() == [1, 1, 1]
    assert part.loc[[1, 5, 101, 105], "chain_id"].tolist() == [-1] * 4


def test_contact_point_levers_drop_z_in_2d_and_keep_it_in_3d():
    """Reason: a contact point dumped at z = 0.3 gives levers (0.5, 0.2, 0.3) and (-0.4, 0.2, 0.3) in 3D;
    in 2D the z parts are dropped."""
    cols = ["id_i", "id_j", "fx", "fy", "fz", "cpx", "cpy", "cpz"]
    row = [1, 2, -3.0, 0.5, 0.0, 1.5, 1.2, 0.3]
    con, _ = _contacts(cols, [row], lever="contact", dim=3)
    np.testing.assert_allclose(np.vstack(con.levers()), [[0.5, 0.2, 0.3], [-0.4, 0.2, 0.3]], atol=1e-12)
    con, _ = _contacts(cols, [row], lever="contact", dim=2)
    np.testing.assert_allclose(np.vstack(con.levers()), [[0.5, 0.2, 0.0], [-0.4, 0.2, 0.0]], atol=1e-12)


def test_branch_takes_the_pair_snapshots_own_box():
    """Reason: the minimum image uses the pair snapshot's box: 0.3 and 9.5 are 0.8 apart across the x edge
    of its 10-wide periodic box, though 9.2 apart in the particle snapshot's 100-wide one."""
    wide = pipeline.geometry.Box(np.array([0.0, 0.0, -0.5]), np.array([100.0, 100.0, 0.5]))
    rows = np.array([[1, 0.3, 1.0, 0.5], [2, 9.5, 1.0, 0.5]], float, order="F")
    at = pipeline.atoms_from_snapshot(pipeline.Snapshot("a.dump", 0, 100, wide, ["id", "x", "y", "radius"], rows, 10))
    cols = ["id_i", "id_j", "fx", "fy", "fz"]
    snap = pipeline.Snapshot("p.dump", 0, 100, BOX10, cols, np.array([[1, 2, 3.0, 0, 0]]), 10)
    con = pipeline.contacts_from_snapshot(snap, at, Options(layout="liggghts").resolved(), cols)
    np.testing.assert_allclose(con.branch, [[-0.8, 0, 0]], atol=1e-12)


def _fcf_chain(tmp_path, n=5):
    """CHAIN of n spheres (R 0.5, 0.999 apart along x) as Force Chain Finder dumps."""
    from postproc.dumpwrite import ATOM_COLUMNS, atoms_array, format_snapshot

    box = pipeline.geometry.Box(np.array([-50.0, -50.0, -50.0]), np.array([50.0, 50.0, 50.0]))
    pos, R, pairs, f = cases.straight_chain(n)
    rows = np.array([np.r_[pos[i], pos[j], i + 1, j + 1, 0, f[k], 0.001] for k, (i, j) in enumerate(pairs)])
    (tmp_path / "pairs.dump").write_text(format_snapshot(0, box, FCF_COLUMNS, rows, kind="entries"))
    ids = np.arange(1, n + 1)
    (tmp_path / "atoms.dump").write_text(format_snapshot(0, box, ATOM_COLUMNS, atoms_array(ids, pos, [R] * n)))
    return [str(tmp_path / "pairs.dump")], [str(tmp_path / "atoms.dump")]


def test_fcf_statistics_leave_out_the_rattlers_sides(tmp_path):
    """Reason: under --layout fcf every particle with a compressive minor stress has axes (the tool's
    rule), the end spheres of a 5-sphere chain too, but the statistics count only the 3 non-rattlers:
    A over 3 particles, beta over the 4 contacts' sides on them (2 + 2 + 2 = 6), delta and alpha over
    the 2 contacts between two of them."""
    p, a = _fcf_chain(tmp_path)
    s = analyse(p, a, tmp_path / "o", Options(layout="fcf", n_boot=5))
    q = s["quantities"]
    assert (q["A"]["n"], q["beta"]["n"], q["delta"]["n"], q["alpha"]["n"]) == (3, 6, 2, 2)
    assert (s["counts"]["rattlers"], s["counts"]["particles"]) == (2, 5)


def test_particle_table_columns_of_an_inclined_chain(tmp_path):
    """Reason: CHAIN at 30 deg: disk k at (0.999 k cos 30, 0.999 k sin 30, 0), its minor axis along
    (cos 30, sin 30, 0) up to sign; each column holds its own component."""
    import pandas as pd

    p, a = cases.write_case(tmp_path / "c", *cases.straight_chain(angle_deg=30.0))
    analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=5))
    part = pd.read_parquet(tmp_path / "o" / "particles.parquet")
    k = 0.999 * np.arange(7)
    c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
    np.testing.assert_allclose(part.x, k * c, atol=1e-8)
    np.testing.assert_allclose(part.y, k * s, atol=1e-8)
    np.testing.assert_allclose(part.z, 0.0, atol=1e-12)
    sign = np.sign(part.minor_x)
    np.testing.assert_allclose(sign * part.minor_x, c, atol=1e-9)
    np.testing.assert_allclose(sign * part.minor_y, s, atol=1e-9)
    np.testing.assert_allclose(part.minor_z, 0.0, atol=1e-12)


def test_axis_shift_from_symmetrising_is_the_same_under_either_tensor(tmp_path):
    """Reason: the shift 1 - |cos| between the minor axes of the unsymmetrised tensor and of its symmetric
    part is one number per stressed particle, whichever tensor the analysis reports; CHAIN in 3D with a
    tangential part on every force (1 in 10 inside, 3 in 10 on the end contacts) has a non-zero shift,
    largest on a rattler end disk, which is not a stressed particle: median and maximum agree."""
    pos, R, pairs, _ = cases.straight_chain()
    f = np.tile([-10.0, 1.0, 0.0], (6, 1))
    f[[0, 5], 1] = 3.0
    p, a = cases.write_case(tmp_path / "c", pos, R, pairs, f)
    out = {}
    for tensor in ("symmetric", "unsymmetrised"):
        s = analyse([p], [a], tmp_path / tensor, Options(layout="liggghts", dim=3, tensor=tensor, n_boot=5))
        out[tensor] = s["asymmetry"]
    key = "minor_axis_shift_from_symmetrising_"
    assert out["symmetric"][key + "max"] > 1e-4
    for stat in ("median", "max"):
        assert out["symmetric"][key + stat] == pytest.approx(out["unsymmetrised"][key + stat], rel=1e-9)
    # |sigma - sigma^T| / (2 |sigma|) (Frobenius) of the stressed disks: sigma ~ (-20, 0; 4, 0) on disks 1 and 5
    # (forces 3 and 1 in 10), (-20, 0; 2, 0) on disks 2..4; the end disks' (-10, 0; 3, 0) do not count
    inner, outer = np.sqrt(8) / (2 * np.sqrt(404)), np.sqrt(32) / (2 * np.sqrt(416))
    for tensor in ("symmetric", "unsymmetrised"):
        r = out[tensor]
        assert r["antisym_ratio_median"] == pytest.approx(inner, rel=1e-9)
        assert r["antisym_ratio_p90"] == pytest.approx(outer, rel=1e-9)
        assert r["antisym_ratio_max"] == pytest.approx(outer, rel=1e-9)


def test_axis_shift_counts_only_the_windows_stressed_particles(tmp_path):
    """Reason: as above, CHAIN upright (disk k at y = 0.999 k) with tangential parts 1 in 10 (3 in 10 on the
    end contacts): the window -1 <= y <= 2.5 holds disks 0..2, of which 1 and 2 are stressed; the shifts
    are theirs under either tensor (disk 0, a rattler with the largest shift, is left out of both)."""
    pos, R, pairs, _ = cases.straight_chain(angle_deg=90.0)
    f = np.tile([1.0, -10.0, 0.0], (6, 1))
    f[[0, 5], 0] = 3.0
    p, a = cases.write_case(tmp_path / "c", pos, R, pairs, f)
    out = {}
    for tensor in ("symmetric", "unsymmetrised"):
        o = Options(layout="liggghts", dim=3, tensor=tensor, n_boot=5, y_window=(-1.0, 2.5))
        out[tensor] = analyse([p], [a], tmp_path / tensor, o)["asymmetry"]
    key = "minor_axis_shift_from_symmetrising_"
    assert out["symmetric"][key + "max"] > 1e-4
    for stat in ("median", "max"):
        assert out["symmetric"][key + stat] == pytest.approx(out["unsymmetrised"][key + stat], rel=1e-9)


def test_fcf_axis_shift_includes_every_particle_with_a_minor_axis(tmp_path):
    """Reason: under --layout fcf (the tool's rule) the shift is taken over every particle with a
    compressive minor stress, the rattler end spheres too: with tangential parts 3 in 10 on the end
    contacts and 1 in 10 inside, its maximum is an end sphere's, larger than the largest over the stressed
    spheres of the same chain analysed as LIGGGHTS (there the ratio is at most (3 + 1)/20 = 0.2)."""
    from postproc.dumpwrite import ATOM_COLUMNS, atoms_array, format_snapshot

    box = pipeline.geometry.Box(np.array([-50.0, -50.0, -50.0]), np.array([50.0, 50.0, 50.0]))
    pos, R, pairs, _ = cases.straight_chain(5)
    f = np.tile([-10.0, 1.0, 0.0], (4, 1))
    f[[0, 3], 1] = 3.0
    rows = np.array([np.r_[pos[i], pos[j], i + 1, j + 1, 0, f[k], 0.001] for k, (i, j) in enumerate(pairs)])
    (tmp_path / "pairs.dump").write_text(format_snapshot(0, box, FCF_COLUMNS, rows, kind="entries"))
    (tmp_path / "atoms.dump").write_text(format_snapshot(0, box, ATOM_COLUMNS, atoms_array(range(1, 6), pos, [R] * 5)))
    fcf = analyse([str(tmp_path / "pairs.dump")], [str(tmp_path / "atoms.dump")], tmp_path / "o", Options(layout="fcf"))
    p, a = cases.write_case(tmp_path / "lig", pos, R, pairs, f)
    lig = analyse([p], [a], tmp_path / "o2", Options(layout="liggghts", dim=3, tensor="unsymmetrised", n_boot=5))
    key = "minor_axis_shift_from_symmetrising_max"
    assert fcf["asymmetry"][key] > 1.5 * lig["asymmetry"][key] > 0


@pytest.mark.parametrize("window,inside", [((-5.0, 5.0), 1), ((0.5, 5.0), 0)])
def test_complex_and_isotropic_counts_keep_to_the_window(tmp_path, window, inside):
    """Reason: the spinning grain (at y = 0) is counted as a complex pair (unsymmetrised) or near-isotropic
    (symmetric) only when the window holds it: -5 <= y <= 5 does, 0.5 <= y <= 5 does not (its neighbour
    at y = 0.999 is inside but a rattler)."""
    p, a = cases.write_case(tmp_path / "c", *_spinning_grain())
    for tensor, key in (("unsymmetrised", "complex_pairs"), ("symmetric", "near_isotropic")):
        o = Options(layout="liggghts", tensor=tensor, n_boot=5, y_window=window)
        n = analyse([p], [a], tmp_path / tensor, o)["counts"]
        assert n[key] == inside and n["rattlers"] == (4 if inside else 1)


def test_cdf_bands_are_reproducible_from_the_seed(tmp_path):
    """Reason: the bands of cdfs.csv resample whole snapshots with the --seed'ed bootstrap: four snapshots
    of three-neighbour clusters (cases.ifc_cluster) of different shapes give the centre grain different
    contact angles beta, so the band has width; the same seed writes the same table, another seed another
    band."""
    import pandas as pd

    d = tmp_path / "c"
    for k, (t2, t3) in enumerate(((100.0, 230.0), (135.0, 250.0), (170.0, 300.0), (110.0, 200.0))):
        pos, R, pairs, f, _ = cases.ifc_cluster(t2, t3)
        p, a = cases.write_case(d, pos, R, pairs, f, timestep=k, append=k > 0)
    tabs = []
    for name, seed in (("a", 3), ("b", 3), ("c", 4)):
        analyse([p], [a], tmp_path / name, Options(layout="liggghts", n_boot=50, seed=seed, write_parquet=False))
        tabs.append(pd.read_csv(tmp_path / name / "cdfs.csv"))
    pd.testing.assert_frame_equal(tabs[0], tabs[1])
    beta = [t[(t.case != "uniform_beta") & (t.quantity == "beta")] for t in tabs]
    assert (beta[0].hi - beta[0].lo).max() > 0.2
    assert not np.array_equal(beta[0][["lo", "hi"]].to_numpy(), beta[2][["lo", "hi"]].to_numpy())


def test_sliding_counts_a_contact_exactly_at_the_cap(tmp_path):
    """Reason: a contact slides when |f_t| >= 0.99 mu f_n, the cap itself included: with mu 0.5 and f_n 10
    the cap is 4.95; CHAIN's four sample contacts (1-2 .. 4-5) carry f_t = 4.95, 4.94, 4.95, 4.95: 3 of 4
    slide."""
    pos, R, pairs, _ = cases.straight_chain()
    f = np.tile([-10.0, 4.95, 0.0], (6, 1))
    f[2, 1] = 4.94
    p, a = cases.write_case(tmp_path / "c", pos, R, pairs, f)
    s = analyse([p], [a], tmp_path / "o", Options(layout="liggghts", mu=0.5, n_boot=5))
    assert s["forces"]["n_loaded_contacts"] == 4
    assert s["forces"]["sliding_fraction"] == 0.75


def test_loaded_contacts_are_those_with_a_compressive_normal_force(tmp_path):
    """Reason: the force statistics take the sample contacts with f_n > 0: of CHAIN's four (1-2 .. 4-5),
    2-3 pushes with f_n = 10, 1-2 with 0.5, 3-4 carries only a tangential force (f_n = 0) and 4-5
    f_n = 10: three are loaded."""
    pos, R, pairs, _ = cases.straight_chain()
    f = np.tile([-10.0, 0.0, 0.0], (6, 1))
    f[1] = [-0.5, 0.0, 0.0]
    f[3] = [0.0, 2.0, 0.0]
    p, a = cases.write_case(tmp_path / "c", pos, R, pairs, f)
    s = analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=5))
    assert s["quantities"]["alpha"]["n"] == 4
    assert s["forces"]["n_loaded_contacts"] == 3
    assert s["forces"]["sliding_fraction"] == 0.0  # 3-4 (|f_t| 2 >= 0.99 mu 0) is not a loaded contact


@pytest.mark.parametrize("reverse", [False, True])
def test_beta_sample_holds_the_absolute_angles_on_either_side(tmp_path, reverse):
    """Reason: P(|beta|): the centre grain of a three-neighbour cluster (100, 230 deg) is the only stressed
    one; its three beta values (contact normal against its minor axis, computed here with numpy's
    eigen-solution of sigma ~ sum F n n) enter as |beta| whether the grain is the i or the j of its
    contacts: cdfs.csv's beta row is the ECDF of those three magnitudes."""
    import pandas as pd

    pos, R, pairs, f, (f2, f3) = cases.ifc_cluster(100.0, 230.0)
    if reverse:
        pairs, f = pairs[:, ::-1], -f
    p, a = cases.write_case(tmp_path / "c", pos, R, pairs, f)
    analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=5))
    th = np.radians([0.0, 100.0, 230.0])
    n = np.c_[np.cos(th), np.sin(th)]
    w, v = np.linalg.eigh(-np.einsum("k,ki,kj->ij", np.array([1.0, f2, f3]), n, n))
    axis = v[:, 0]  # most negative eigenvalue: the minor (most compressive) axis
    beta = np.degrees(np.arccos(np.clip(np.abs(n @ axis), 0, 1)))  # |angle| folded into [0, 90]
    tab = pd.read_csv(tmp_path / "o" / "cdfs.csv")
    row = tab[(tab.case != "uniform_beta") & (tab.quantity == "beta")]
    x = row.x.to_numpy()
    away = np.abs(x[:, None] - beta[None, :]).min(axis=1) > 1e-6  # off the ties (beta = 0 and 50 here)
    expected = (beta[None, :] <= x[:, None]).mean(axis=1)
    np.testing.assert_allclose(row.cdf.to_numpy()[away], expected[away], atol=1e-12)
    assert row.cdf.iloc[0] == 0.0 and away.sum() >= 170


@pytest.mark.parametrize("sample,n_a,n_delta,n_beta", [("chains", 5, 4, 8), ("stressed", 7, 5, 14)])
def test_chain_sample_keeps_the_chain_members_and_their_contacts(tmp_path, sample, n_a, n_delta, n_beta):
    """Reason: CHAIN (5 members) beside a 4-disk chain whose two inner disks are stressed but only a pair
    (no chain: chains have >= 3 members).  --sample chains: A over the 5 members, delta over the 4
    contacts between them, beta over their 8 sides; --sample stressed adds the pair: A over 7, delta over
    5 (the pair's contact), beta over 10 + 2 + 1 + 1 = 14 (the pair's contact and one side of each of its
    end contacts)."""
    pos, R, pairs, f = cases.straight_chain(7)
    pos4, _, pairs4, f4 = cases.straight_chain(4)
    p, a = cases.write_case(
        tmp_path / "c", np.vstack([pos, pos4 + [0.0, 10.0, 0.0]]), R, np.vstack([pairs, pairs4 + 7]), np.vstack([f, f4])
    )
    s = analyse([p], [a], tmp_path / "o", Options(layout="liggghts", sample=sample, n_boot=5))
    q = s["quantities"]
    assert (q["A"]["n"], q["delta"]["n"], q["alpha"]["n"], q["beta"]["n"]) == (n_a, n_delta, n_delta, n_beta)
    assert (s["counts"]["chains"], s["counts"]["chain_members"]) == (1, 5)


def test_alpha_split_counts_a_contact_between_two_three_contact_grains_as_3_plus(tmp_path):
    """Reason: grains A (0, 0) and B (0.999, 0) touch each other and one neighbour above and one below
    each: 3 loaded contacts apiece, so their contact (the only one between two stressed grains) has
    fewest = 3 and belongs to '2+' and to '3+', not to '1'."""
    d = 0.999
    pos = np.array([[0, 0, 0], [d, 0, 0], [0, d, 0], [0, -d, 0], [d, d, 0], [d, -d, 0]], float)
    pairs = np.array([[0, 1], [0, 2], [0, 3], [1, 4], [1, 5]])
    u = pos[pairs[:, 1]] - pos[pairs[:, 0]]
    f = -10.0 * u / np.linalg.norm(u, axis=1)[:, None]
    p, a = cases.write_case(tmp_path / "c", pos, 0.5, pairs, f)
    s = analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=5))
    split = s["quantities"]["alpha"]["by_fewest_contacts"]
    assert (split["1"]["n"], split["2+"]["n"], split["3+"]["n"]) == (0, 1, 1)


def test_sliding_interval_is_resampled_from_the_seed():
    """Reason: per-snapshot sliding counts 0..9 of 10 loaded contacts: the pooled fraction is 45/100 and its
    block-bootstrap interval varies with --seed: the same seed gives the same interval, seeds 0 and 4
    different ones."""
    pooled = {q: pipeline.cdfs.PooledCDF(q) for q in pipeline.cdfs.QUANTITIES}
    sliding = (list(range(10)), [10] * 10)

    def run(seed):
        o = Options(n_boot=200, seed=seed).resolved()
        return pipeline._summarise(pooled, _tot(), [], [], [], [], o, {}, None, sliding, None, ifc=(None, "none"))

    a, b, c = run(4), run(4), run(0)
    assert a["forces"]["sliding_fraction"] == 0.45
    lo, hi = a["forces"]["sliding_fraction_ci95"]
    assert 0.0 <= lo < 0.45 < hi <= 0.9
    assert b["forces"]["sliding_fraction_ci95"] == [lo, hi]
    assert c["forces"]["sliding_fraction_ci95"] != [lo, hi]


def test_force_median_interval_is_null_when_no_replicate_has_a_loaded_contact():
    """Reason: two snapshots, one with loaded contacts and one without: a bootstrap replicate that draws the
    empty snapshot twice has no median, and with one such replicate (n_boot 1, a seed that draws it) the
    interval is [null, null] while the pooled median is that of the first snapshot (10^0.5)."""
    seed = next(s for s in range(200) if pipeline.stats.block_weights(2, 1, s)[0, 0] == 0)
    fn = pipeline.cdfs.PooledCDF("log10_fn")
    fn.add(np.full(4, 0.5))
    fn.add(np.zeros(0))
    pooled = {q: pipeline.cdfs.PooledCDF(q) for q in pipeline.cdfs.QUANTITIES}
    o = Options(n_boot=1, seed=seed).resolved()
    s = pipeline._summarise(pooled, _tot(), [], [], [], [], o, {}, fn, None, None, ifc=(None, "none"))
    assert s["forces"]["fn_median"] == pytest.approx(10**0.5, rel=0.012)
    assert s["forces"]["fn_median_ci95"] == [None, None]


def _write_pairs(tmp_path, columns, rows, meta):
    """CHAIN's particle file with a pair file of the given columns and rows, and meta.json."""
    from postproc.dumpwrite import ATOM_COLUMNS, atoms_array, format_snapshot

    pos, R, _, _ = cases.straight_chain()
    box = pipeline.geometry.Box(np.array([-50.0, -50.0, -0.5]), np.array([50.0, 50.0, 0.5]))
    (tmp_path / "atoms.dump").write_text(format_snapshot(0, box, ATOM_COLUMNS, atoms_array(range(1, 8), pos, [R] * 7)))
    (tmp_path / "pairs.dump").write_text(format_snapshot(0, box, columns, np.array(rows, float), kind="entries"))
    (tmp_path / "meta.json").write_text(json.dumps(meta))
    return [str(tmp_path / "pairs.dump")], [str(tmp_path / "atoms.dump")]


def test_lammps_pair_columns_in_the_order_meta_declares(tmp_path):
    """Reason: a LAMMPS pair dump is read by the column order of its meta.json (here forces before the
    separation): CHAIN's contacts then carry f_n = 10 each."""
    import pandas as pd

    cols = ["id_i", "id_j", "fnx", "fny", "fnz", "ftx", "fty", "ftz", "dx", "dy", "dz"]
    rows = [[k, k + 1, -10.0, 0, 0, 0, 0, 0, -0.999, 0, 0] for k in range(1, 7)]
    p, a = _write_pairs(tmp_path, cols, rows, {"pair_columns": cols, "dimension": 2})
    s = analyse(p, a, tmp_path / "o", Options(layout="lammps", n_boot=5))
    assert s["counts"]["contacts"] == 6
    np.testing.assert_allclose(pd.read_parquet(tmp_path / "o" / "contacts.parquet").fn, 10.0)


def test_liggghts_history_columns_follow_the_history_size(tmp_path):
    """Reason: LIGGGHTS' 'history' keyword dumps --history-size values per contact: with 2 the pair rows
    hold id_i id_j periodic fx fy fz hist0 hist1 (8 columns) and are read as CHAIN's contacts."""
    import pandas as pd

    kw = ["id", "force", "history"]
    cols = ["id_i", "id_j", "periodic", "fx", "fy", "fz", "hist0", "hist1"]
    rows = [[k, k + 1, 0, -10.0, 0, 0, 0.1, 0.2] for k in range(1, 7)]
    p, a = _write_pairs(tmp_path, cols, rows, {"pair_keywords": kw, "dimension": 2})
    s = analyse(p, a, tmp_path / "o", Options(layout="liggghts", history_size=2, n_boot=5))
    assert s["counts"]["contacts"] == 6
    np.testing.assert_allclose(pd.read_parquet(tmp_path / "o" / "contacts.parquet").fn, 10.0)


def test_repeated_contact_in_a_pair_snapshot_is_refused_naming_its_rows():
    """Reason: through contacts_from_snapshot, 1-2 at line 10 and 2-1 at line 11 are one contact twice."""
    with pytest.raises(pipeline.DumpFormatError) as e:
        _contacts(["id_i", "id_j", "fx", "fy", "fz"], [[1, 2, -3.0, 0, 0], [2, 1, 3.0, 0, 0]])
    assert str(e.value) == (
        "p.dump, snapshot 0 (timestep 100), line 11: contact 2-1 appears again (first at line 10); "
        "each contact is one row per snapshot"
    )


def test_pair_layout_without_z_columns_has_no_z_force():
    """Reason: a 2D pair layout may leave out the z columns (fz): the z parts are 0."""
    con, _ = _contacts(["id_i", "id_j", "fx", "fy"], [[1, 2, -3.0, 0.5]], dim=3)
    np.testing.assert_allclose(con.force, [[-3.0, 0.5, 0.0]])


def test_lammps_branch_is_the_dumped_separation(tmp_path):
    """Reason: LAMMPS dumps the separation (dx, dy, dz) = x_i - x_j, which gives the branch even where the
    particle file says otherwise: particle positions stacked along y, separations and forces along x:
    f_n = 10 on every contact (along y it would be 0)."""
    import pandas as pd

    from postproc.dumpwrite import ATOM_COLUMNS, atoms_array, format_snapshot

    cols = ["id_i", "id_j", "dx", "dy", "dz", "fnx", "fny", "fnz", "ftx", "fty", "ftz"]
    rows = [[k, k + 1, -0.999, 0, 0, -10.0, 0, 0, 0, 0, 0] for k in range(1, 7)]
    p, a = _write_pairs(tmp_path, cols, rows, {"pair_columns": cols, "dimension": 2})
    pos = cases.straight_chain(angle_deg=90.0)[0]
    box = pipeline.geometry.Box(np.array([-50.0, -50.0, -0.5]), np.array([50.0, 50.0, 0.5]))
    Path(a[0]).write_text(format_snapshot(0, box, ATOM_COLUMNS, atoms_array(range(1, 8), pos, [0.5] * 7)))
    analyse(p, a, tmp_path / "o", Options(layout="lammps", n_boot=5))
    np.testing.assert_allclose(pd.read_parquet(tmp_path / "o" / "contacts.parquet").fn, 10.0)


def test_branch_from_particle_positions_without_the_compiled_loop(monkeypatch):
    """Reason: without the compiled kernels the branch x_j - x_i is formed in numpy from the particle
    file: 0.9 along x for the two disks, as with the kernels."""
    monkeypatch.setattr(pipeline.kernels, "available", lambda: False)
    atoms = [[1, 1.0, 3.0, 0.6], [2, 1.9, 3.0, 0.4]]  # rows (x, y) unlike each other
    con, _ = _contacts(["id_i", "id_j", "fx", "fy", "fz"], [[1, 2, -3.0, 0, 0]], lever="split", atoms=atoms)
    np.testing.assert_allclose(con.branch, [[0.9, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(con.levers()[0], [[0.54, 0, 0]], atol=1e-12)


def test_lammps_separation_keeps_its_z_part_in_3d():
    """Reason: in 3D the dumped (dx, dy, dz) = (-0.9, 0, 0.05) gives the branch (0.9, 0, -0.05)."""
    lmp = ["id_i", "id_j", "dx", "dy", "dz", "fnx", "fny", "fnz", "ftx", "fty", "ftz"]
    con, _ = _contacts(lmp, [[1, 2, -0.9, 0, 0.05, -3.0, 0, 0, 0, 0, 0]], layout="lammps", lever="radius", dim=3)
    np.testing.assert_allclose(con.branch, [[0.9, 0, -0.05]], atol=1e-12)


def test_coincident_centres_are_refused_naming_the_line():
    """Reason: two particles at one place have no contact normal: the pair row is named by its line."""
    atoms = [[1, 1.0, 1.0, 0.5], [2, 1.0, 1.0, 0.5]]
    with pytest.raises(pipeline.DumpFormatError) as e:
        _contacts(["id_i", "id_j", "fx", "fy", "fz"], [[1, 2, -3.0, 0, 0]], atoms=atoms)
    assert str(e.value) == "p.dump, snapshot 0 (timestep 100), line 10: coincident centres for contact 1-2"


def test_fcf_touching_check_takes_the_z_separation():
    """Reason: under fcf the touching check uses the full 3D minimum image: spheres 2 apart along z
    (R 0.5 each) do not touch and are refused, though the tool's fix-up moves one of them."""
    atoms = [[1, 1.0, 1.0, 0.5], [2, 1.0, 1.0, 0.5]]
    at = pipeline.atoms_from_snapshot(_atoms_snap(["id", "x", "y", "radius"], atoms))
    at.pos.flags.writeable = True
    at.pos[1, 2] = 2.0
    row = np.array([[1.0, 1.0, 0.0, 1.0, 1.0, 2.0, 1, 2, 0, -2.0, 0, 0, 0.0]])
    box = pipeline.geometry.Box(np.array([0.0, 0.0, -5.0]), np.array([10.0, 10.0, 5.0]))
    snap = pipeline.Snapshot("p.dump", 0, 100, box, FCF_COLUMNS, row, 10)
    with pytest.raises(pipeline.DumpFormatError, match="contact 1-2 joins centres 2 apart"):
        pipeline.contacts_from_snapshot(snap, at, Options(layout="fcf").resolved(), FCF_COLUMNS)
