"""The LAMMPS decks end the transient by the steady-state test (inputs/common/steady.in), tiny scenes only.

The transient runs in blocks; after each block the deck records two values (hoppers: the mean funnel count of
the block's discharge.txt rows and the grains discharged in it; shear: the block means of (P_xx + P_yy)/2 and of
Z over its stress.txt rows) and ends at the first block end where both are level over four blocks, or at the
cap steps_transient.  Checked here against the deck's own series files and an independent least-squares fit:
a test that passes stops the transient early and the sample that follows is the run with that transient;
the block values, drifts and verdicts re-derived with numpy agree; steady_check 0 runs exactly
steps_transient; a cap shorter than four blocks never runs the test; a test that runs but does not pass
leaves every output as steady_check 0 does.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from engines import marks
from preset_support import tiny_scenes
from steady_support import check_postproc_finds_the_decks_verdict

from inputs.run import run_deck

pytestmark = marks("lammps")  # every test here starts LAMMPS

# paper contact model (inputs/common/physics.in defaults): t_c of two d_p grains, m_eff = 1/2
KN, GAMMA_N = 1.0e6, 317.0
TC = math.pi / math.sqrt(2.0 * KN - GAMMA_N**2 / 4.0)
RHO = 6.0 / math.pi
SERIES_EVERY = 1000

# config.yaml's tiny preset scenes (the LAMMPS preparation counts of its engine_vars)
TINY_HOPPER, TINY_SHEAR = tiny_scenes("lammps")
assert TINY_HOPPER["steps_grow"] == 8000  # the hand-worked steps below assume it
# hopper blocks of 0.05 sqrt(d_p/g): round(0.05 / (0.01 t_c)) = 2237 steps, rounded up to 3000 (3 rows)
SHORT_BLOCKS = dict(TINY_HOPPER, steady_block_time=0.05, steps_transient=40000)
# ... passed at the fourth block with a fill tolerance of 2 % (the funnel count falls by ~1 % per block)
PASSING = dict(SHORT_BLOCKS, steady_tol_fill=0.02, dump_every=5000, steps_sample=10000)
# a discharging hopper (dt 0.02 t_c: twice the physical time per step), 15 blocks of 0.1 sqrt(d_p/g), a fill
# tolerance no block meets: the test runs at every block from the fourth and never passes
NEVER = dict(TINY_HOPPER, dt_frac=0.02, steady_block_time=0.1, steps_transient=45000, steady_tol_fill=1e-9)
# shear blocks of strain 0.005: 0.005 / (gdot dt) = 376 steps, rounded up to 1000 (one stress.txt row)
SHEAR_BLOCKS = dict(TINY_SHEAR, steady_block_strain=0.005, steps_transient=12000)
# ... with a pressure tolerance no block meets
SHEAR_NEVER = dict(SHEAR_BLOCKS, steady_tol_pressure=0.001)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Lazily run each configuration once per module: runs('hopper', **vars) -> (out_dir, meta)."""
    base = tmp_path_factory.mktemp("steady_lammps")
    cache: dict[tuple, tuple[Path, dict]] = {}

    def get(scene: str, **variables):
        key = (scene, tuple(sorted(variables.items())))
        if key not in cache:
            out = base / f"{scene}_{len(cache)}"
            meta = run_deck("lammps", scene, out, {k: str(v) for k, v in variables.items()}, quiet=True)
            cache[key] = (out, meta)
        return cache[key]

    return get


def steady_state(meta: dict) -> dict:
    st = meta["deck_meta"]["steady_state"]
    assert isinstance(st, dict), f"DECK_META steady_state is not JSON: {st!r}"
    return st


def steady_rows(out: Path) -> np.ndarray:
    """steady.txt rows: step block value_a value_b drift_a drift_b level (shape (n, 7); (0, 7) without blocks)."""
    lines = [ln.split() for ln in (out / "steady.txt").read_text().splitlines() if ln and not ln.startswith("#")]
    return np.array(lines, dtype=float).reshape(-1, 7)


def snapshot_steps(out: Path, kind: str = "atoms") -> list[int]:
    return sorted(int(p.name.split(".")[1]) for p in out.glob(f"{kind}.*.dump"))


def thermo_rows(out: Path) -> list[str]:
    """Every thermo row of the log (between a 'Step' header and its 'Loop time' line)."""
    rows, inside = [], False
    for line in (out / "log.engine").read_text().splitlines():
        words = line.split()
        if words[:1] == ["Step"]:
            inside = True
        elif line.startswith("Loop time"):
            inside = False
        elif inside and words and words[0].isdigit():
            rows.append(" ".join(words))
    return rows


def outputs(out: Path) -> dict[str, bytes]:
    """The simulation outputs by name: snapshots and time series (not the logs, meta or steady.txt)."""
    names = [p for p in out.iterdir() if p.suffix == ".dump" or p.name in ("discharge.txt", "stress.txt")]
    return {p.name: p.read_bytes() for p in sorted(names)}


def lsq_drift(window: np.ndarray) -> float:
    """|change of the least-squares line across four blocks| / |mean|, fitted with numpy (not the deck's closed
    form); a window of zeros is level (0)."""
    slope = np.polyfit(np.arange(1.0, 5.0), window, 1)[0]
    change, mean = abs(3.0 * slope), abs(window.mean())
    return 0.0 if change < 1e-12 * max(1.0, mean) else change / mean


def check_test_decisions(rows: np.ndarray, values: np.ndarray, tolerances) -> None:
    """drift_a, drift_b and level of every steady.txt row from ``values`` (n, 2) by the rule of steady.in."""
    for k in range(len(rows)):
        if k < 3:
            assert tuple(rows[k, 4:6]) == (-1.0, -1.0) and rows[k, 6] == 0, f"block {k + 1}: tested before four"
            continue
        drifts = [lsq_drift(values[k - 3 : k + 1, j]) for j in (0, 1)]
        np.testing.assert_allclose(rows[k, 4:6], drifts, rtol=1e-6, atol=1e-9, err_msg=f"block {k + 1}")
        level = all(d <= tol for d, tol in zip(rows[k, 4:6], tolerances))
        assert rows[k, 6] == int(level), f"block {k + 1}: level {rows[k, 6]} against drifts {rows[k, 4:6]}"


def hopper_block_values(out: Path, rows: np.ndarray, s0: int = 0) -> np.ndarray:
    """(fill, discharge) of every block from discharge.txt alone: the mean n_in_hopper of the rows with step in
    (block start, block end], and n_out at the block end minus n_out at its start."""
    series = np.loadtxt(out / "discharge.txt", comments="#")
    step, n_out, n_in = series[:, 0], series[:, 2], series[:, 4]
    ends = rows[:, 0]
    starts = np.concatenate([[s0], ends[:-1]])
    fill = np.array([n_in[(step > a) & (step <= b)].mean() for a, b in zip(starts, ends)])
    at = {s: n for s, n in zip(step, n_out)}
    discharge = np.array([at[b] - at[a] for a, b in zip(starts, ends)])
    return np.column_stack([fill, discharge])


def hopper_block_steps(dt_frac: float, block_time: float) -> int:
    raw = math.floor(block_time / (dt_frac * TC) + 0.5)
    return math.ceil(raw / SERIES_EVERY) * SERIES_EVERY


# ---------------------------------------------------------------- (a) a test that passes stops early
def test_passed_test_stops_the_transient_and_the_sample_is_the_run_with_that_transient(runs):
    """Reason: the fill drift falls below 2 % at a block end long before the 40000-step cap; the transient ends
    there, runs on to the next multiple of dump_every, and the sample from there has steps_sample/dump_every + 1
    snapshots, every byte as the run whose transient is exactly that long (steady_check 0)."""
    out, meta = runs("hopper", **PASSING)
    st = steady_state(meta)
    n_block = hopper_block_steps(0.01, PASSING["steady_block_time"])
    assert n_block == 3000 and st["block_steps"] == n_block
    assert st["reached"] == 1 and st["cap_steps"] == PASSING["steps_transient"]
    assert 4 * n_block <= st["step"] < PASSING["steps_transient"] and st["step"] % n_block == 0
    assert st["transient_steps"] == st["step"] and st["blocks"] == st["step"] // n_block
    rows = steady_rows(out)
    assert len(rows) == st["blocks"] and rows[-1, 0] == st["step"]
    assert rows[-1, 6] == 1 and not rows[:-1, 6].any()
    every = PASSING["dump_every"]
    start = math.ceil(st["step"] / every) * every
    assert st["sample_start"] == start and st["rounding_steps"] == start - st["step"]
    assert st["rounding_steps"] > 0, "pick a dump_every that makes the transient round up"
    expected = list(range(start, start + PASSING["steps_sample"] + 1, every))
    assert len(expected) == PASSING["steps_sample"] // every + 1
    for kind in ("atoms", "pairs", "walls"):
        assert snapshot_steps(out, kind) == expected
    ref, ref_meta = runs("hopper", **dict(PASSING, steady_check=0, steps_transient=start))
    assert steady_state(ref_meta)["reached"] == 0
    assert outputs(out) == outputs(ref)


def test_passed_test_at_a_snapshot_step_writes_the_first_snapshot_there(runs):
    """Reason: when the passing block ends on a multiple of dump_every the sample starts at that very step; its
    snapshot (written when the sample's first run sets up, from the state the transient left) is the one the
    run whose transient ends there writes inside its run."""
    variables = dict(PASSING, dump_every=3000, steps_sample=6000)
    out, meta = runs("hopper", **variables)
    st = steady_state(meta)
    assert st["reached"] == 1 and st["rounding_steps"] == 0 and st["sample_start"] == st["step"]
    assert snapshot_steps(out) == [st["step"], st["step"] + 3000, st["step"] + 6000]
    ref, _ = runs("hopper", **dict(variables, steady_check=0, steps_transient=st["step"]))
    assert outputs(out) == outputs(ref)


def test_passed_shear_test_keeps_the_ramp(runs):
    """Reason: a shear whose test passes samples from the block end on with fix deform's ramp unchanged: the
    strain after sample_start + steps_sample steps is gdot dt times that (no flip below strain 1/2)."""
    variables = dict(SHEAR_BLOCKS, steady_tol_pressure=0.5, steady_tol_contacts=0.5)
    out, meta = runs("shear", **variables)
    st = steady_state(meta)
    assert st["reached"] == 1 and st["step"] < variables["steps_transient"] and st["rounding_steps"] == 0
    end = st["sample_start"] + variables["steps_sample"]
    assert snapshot_steps(out) == list(range(st["sample_start"], end + 1, variables["dump_every"]))
    gdot = variables["gdot_hat"] * math.sqrt(KN / RHO)
    strain = gdot * 0.01 * TC * end
    assert strain < 0.5
    assert float(meta["deck_meta"]["strain_final"]) == pytest.approx(strain, rel=1e-5)
    series = np.loadtxt(out / "stress.txt", comments="#")
    assert series[-1, 0] == end


# ---------------------------------------------------------------- (b) block values, drifts and verdicts
@pytest.mark.parametrize("case", ["passing", "never"])
def test_hopper_block_values_drifts_and_verdicts_rederived(runs, case):
    """Reason: every steady.txt row re-derived from discharge.txt with numpy (block values exactly: the deck
    counts the same integer rows) and, from those values, the drifts by a least-squares fit and the verdicts by
    the tolerances; the discharging run has blocks that discharge, so both quantities are exercised."""
    variables = PASSING if case == "passing" else NEVER
    out, meta = runs("hopper", **variables)
    st = steady_state(meta)
    rows = steady_rows(out)
    assert len(rows) == st["blocks"] >= 4
    n_block = hopper_block_steps(variables.get("dt_frac", 0.01), variables["steady_block_time"])
    assert st["block_steps"] == n_block
    np.testing.assert_array_equal(rows[:, 0], n_block * np.arange(1, len(rows) + 1))
    np.testing.assert_array_equal(rows[:, 1], np.arange(1, len(rows) + 1))
    values = hopper_block_values(out, rows)
    np.testing.assert_allclose(rows[:, 2:4], values, rtol=1e-9, atol=0)
    tolerances = (variables["steady_tol_fill"], 0.05)
    assert st["tolerances"] == list(tolerances)
    check_test_decisions(rows, values, tolerances)
    np.testing.assert_allclose(st["drift"], rows[-1, 4:6], rtol=1e-9)
    if case == "never":
        assert values[:, 1].sum() >= 10, "too few grains discharged to exercise the discharge value"
        assert st["reached"] == 0 and st["step"] == variables["steps_transient"] and not rows[:, 6].any()


def test_shear_block_values_drifts_and_verdicts_rederived(runs):
    """Reason: every steady.txt row of the shear re-derived from stress.txt (pressure = mean (P_xx + P_yy)/2,
    contacts = mean Z_mean of the block's rows; the file holds 6 digits), then its drifts and verdicts."""
    variables = SHEAR_NEVER
    out, meta = runs("shear", **variables)
    st = steady_state(meta)
    assert st["reached"] == 0 and st["step"] == variables["steps_transient"]
    gdot = variables["gdot_hat"] * math.sqrt(KN / RHO)
    n_block = math.ceil(variables["steady_block_strain"] / (gdot * 0.01 * TC) / SERIES_EVERY) * SERIES_EVERY
    assert n_block == 1000 and st["block_steps"] == n_block
    rows = steady_rows(out)
    assert len(rows) == st["blocks"] == variables["steps_transient"] // n_block
    series = np.loadtxt(out / "stress.txt", comments="#")
    step, pressure, z = series[:, 0], 0.5 * (series[:, 6] + series[:, 7]), series[:, 9]
    starts = np.concatenate([[0], rows[:-1, 0]])
    masks = [(step > a) & (step <= b) for a, b in zip(starts, rows[:, 0])]
    values = np.array([[pressure[m].mean(), z[m].mean()] for m in masks])
    np.testing.assert_allclose(rows[:, 2:4], values, rtol=2e-5)
    check_test_decisions(rows, rows[:, 2:4], (0.001, 0.02))
    for k in range(3, len(rows)):  # the same drifts from the file's 6-digit values
        drifts = [lsq_drift(values[k - 3 : k + 1, j]) for j in (0, 1)]
        np.testing.assert_allclose(rows[k, 4:6], drifts, rtol=1e-3, atol=1e-4)


# ---------------------------------------------------------------- (c) steady_check 0, (d) a short cap
@pytest.mark.parametrize("scene", ["hopper", "shear"])
def test_steady_check_0_runs_exactly_steps_transient(runs, scene):
    """Reason: with the test off the transient is steps_transient steps (DECK_META), the first snapshot is at
    steps_transient and the series ends steps_sample later."""
    variables = dict(NEVER if scene == "hopper" else SHEAR_BLOCKS, steady_check=0)
    out, meta = runs(scene, **variables)
    st = steady_state(meta)
    cap = variables["steps_transient"]
    assert (st["check"], st["reached"], st["step"], st["transient_steps"], st["blocks"]) == (0, 0, cap, cap, 0)
    assert st["sample_start"] == cap and st["rounding_steps"] == 0
    assert snapshot_steps(out)[0] == cap and snapshot_steps(out)[-1] == cap + variables["steps_sample"]
    series = np.loadtxt(out / ("discharge.txt" if scene == "hopper" else "stress.txt"), comments="#")
    assert series[-1, 0] == cap + variables["steps_sample"]
    assert steady_rows(out).size == 0 and "steady_check 0" in (out / "steady.txt").read_text()


@pytest.mark.parametrize("scene", ["hopper", "shear"])
def test_cap_shorter_than_four_blocks_never_runs_the_test(runs, scene):
    """Reason: the tiny preset's transients (4000 steps against hopper blocks of round(1/dt) -> 45000 steps; 2000
    against shear blocks of strain 0.02 -> 2000 steps) are shorter than four blocks: reached 0 at the cap, no
    block, the dumps of the run with steady_check 0."""
    variables = TINY_HOPPER if scene == "hopper" else TINY_SHEAR
    out, meta = runs(scene, **variables)
    st = steady_state(meta)
    cap = variables["steps_transient"]
    n_block = 45000 if scene == "hopper" else 2000
    assert st["block_steps"] == n_block and cap < 4 * n_block
    assert (st["check"], st["reached"], st["step"], st["blocks"], st["drift"]) == (1, 0, cap, 0, [-1, -1])
    assert steady_rows(out).size == 0 and "shorter than four blocks" in (out / "steady.txt").read_text()
    off, _ = runs(scene, **dict(variables, steady_check=0))
    assert outputs(out) == outputs(off) and thermo_rows(out) == thermo_rows(off)


# ---------------------------------------------------------------- a test that does not pass changes nothing
def test_hopper_test_not_passed_leaves_every_output_as_steady_check_0(runs):
    """Reason: the blocks run as the segments of the single run they replace (block ends on near-wall redraws
    here), so a test that runs at 12 block ends and never passes leaves the dumps, discharge.txt and every
    thermo row as the run with steady_check 0."""
    out, meta = runs("hopper", **NEVER)
    assert steady_state(meta)["blocks"] == 15
    off, _ = runs("hopper", **dict(NEVER, steady_check=0))
    assert outputs(out) == outputs(off)
    assert thermo_rows(out) == thermo_rows(off)


def test_shear_test_not_passed_leaves_the_dumps_and_stress_txt_as_steady_check_0(runs):
    """Reason: the shear's blocks are runs of one ramp (run start/stop): dumps and stress.txt are those of the
    single run with steady_check 0; the thermo gains only the lines LAMMPS prints where a block ends."""
    out, meta = runs("shear", **SHEAR_NEVER)
    off, _ = runs("shear", **dict(SHEAR_BLOCKS, steady_check=0))
    assert outputs(out) == outputs(off)
    new, old = thermo_rows(out), thermo_rows(off)
    assert set(old) <= set(new)
    extra = {int(r.split()[0]) for r in set(new) - set(old)}
    assert extra and all(s % steady_state(meta)["block_steps"] == 0 for s in extra)


def test_deck_meta_steady_state_is_json_in_meta_json(runs):
    """Reason: the DECK_META line is valid JSON and lands in meta.json's deck_meta, with the names of both
    quantities of each scene."""
    for scene, variables, names in (("hopper", PASSING, ["fill", "discharge"]), ("shear", SHEAR_NEVER, None)):
        out, _ = runs(scene, **variables)
        st = json.loads((out / "meta.json").read_text())["deck_meta"]["steady_state"]
        assert st["test"] == "four-block drift"
        assert st["quantities"] == (names or ["pressure", "contacts"])


@pytest.mark.parametrize("name", ["PASSING", "NEVER", "SHEAR_BLOCKS"])
def test_postproc_steady_finds_the_decks_verdict(runs, name):
    """Reason: postproc.steady (the report's "Steady state" table) applies the test again to the series files
    over the whole run; where the deck's test passed, the first level window it finds ends at the deck's step,
    and where the deck never found one within the transient, neither does it before the transient's end."""
    scene = "shear" if name.startswith("SHEAR") else "hopper"
    out, meta = runs(scene, **globals()[name])
    check_postproc_finds_the_decks_verdict(out, meta["deck_meta"]["steady_state"])
