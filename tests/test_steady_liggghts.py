"""The steady-state test that ends the LIGGGHTS transient (inputs/common/steady.in, inputs/liggghts/steady_*.in).

Small engine runs (a few seconds each, one rank) of the tiny scenes of config.yaml's tiny preset:

* a run whose test passes stops early and samples from there with the right snapshots;
* steady.txt's block values, drifts and level decisions, re-derived here with numpy from discharge.txt,
  stress.txt and contacts.txt by the formula of steady.in, agree with the deck's;
* steady_check 0 runs exactly steps_transient, and a run whose test runs without passing writes the same
  dumps, time series and thermo output byte for byte;
* a cap shorter than four blocks ends at the cap with reached 0.

Expected block lengths are hand calculations: t_c = pi (2 k_n/m - gamma_n^2/4m^2)^(-1/2) = 2.235530e-3 at
k_n = 1e6, gamma_n = 317, dt = 0.01 t_c = 2.235530e-5; a block is round(length/dt) steps rounded up to a
whole number of time-series rows (series_every).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from engines import marks
from preset_support import tiny_scenes
from steady_support import check_postproc_finds_the_decks_verdict

from inputs.run import run_deck

pytestmark = marks("liggghts")

TC = math.pi / math.sqrt(2.0e6 - 317.0**2 / 4.0)
DT = 0.01 * TC

# config.yaml, presets.tiny.scenes (psi 60, the deck's default)
TINY_HOPPER, TINY_SHEAR = tiny_scenes("liggghts")
TINY_SHAKEN = dict(TINY_HOPPER, amplitude=2.0)
assert TINY_HOPPER["steps_fill"] == 4000  # the hand-worked steps below assume it
HOPPER_S0 = 4000  # the transient starts after the fill: steps_fill at kn_ref
SHEAR_S0 = 20000 + 1000 + 1  # compression + relaxation + the one step that zeroes the walls' spin

# (a) 0.05/dt = 2236.6 -> 2237 -> 3 rows of 1000 = 3000 steps per block; cap 60000 steps.  The first four
# blocks are level: no grain has left the funnel yet (fill 300, discharge 0 in each: 0 <= tol x 0)
EARLY_HOPPER = dict(
    TINY_HOPPER,
    series_every=1000,
    steady_block_time=0.05,
    steps_transient=60000,
    steps_sample=10000,
    dump_every=5000,
)
# 0.25/dt = 11183.0 -> 11183 -> 12 rows = 12000 steps; 5 blocks; a zero fill tolerance never passes
# (the funnel empties from the third block on)
NOPASS_HOPPER = dict(TINY_HOPPER, series_every=1000, steady_block_time=0.25, steps_transient=60000, steady_tol_fill=0.0)
OFF_HOPPER = dict(NOPASS_HOPPER, steady_check=0)
# gdot = 8.23e-4 (k_n/rho)^(1/2) = 8.23e-4 (1e6 pi/6)^(1/2) = 0.595524; 0.02/(gdot dt) = 1502.2 -> 1502
# -> 4 rows of 500 = 2000 steps per block; the loose tolerances pass within the 40000-step cap
EARLY_SHEAR = dict(
    TINY_SHEAR,
    series_every=500,
    steps_transient=40000,
    steady_tol_pressure=0.3,
    steady_tol_contacts=0.05,
    dump_every=1,
    steps_sample=2,
)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Each run once per module: (folder, meta.json, its DECK_META steady_state)."""
    base = tmp_path_factory.mktemp("steady_liggghts")
    cache: dict[str, tuple[Path, dict, dict]] = {}

    def get(name: str, scene: str, variables: dict):
        if name not in cache:
            out = base / name
            meta = run_deck("liggghts", scene, out, {k: str(v) for k, v in variables.items()}, ntasks=1, quiet=True)
            cache[name] = (out, meta, meta["deck_meta"]["steady_state"])
        return cache[name]

    return get


def snapshot_steps(out: Path, kind: str = "atoms") -> list[int]:
    return sorted(int(p.name.split(".")[1]) for p in out.glob(f"{kind}.*.dump"))


def steady_rows(out: Path) -> np.ndarray:
    """steady.txt: (n, 7) step block value_a value_b drift_a drift_b level."""
    lines = [ln for ln in (out / "steady.txt").read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    return np.array([ln.split() for ln in lines], dtype=float).reshape(-1, 7)


def thermo_lines(log: Path) -> list[str]:
    """Every thermo header and row of an engine log."""
    out, on = [], False
    for line in log.read_text(errors="replace").splitlines():
        if line.lstrip().startswith("Step "):
            on = True
            out.append(line)
        elif on and re.match(r"^\s*-?\d", line):
            out.append(line)
        else:
            on = False
    return out


def block_ends(s0: int, nblock: int, cap_end: int, last: int) -> np.ndarray:
    """Block ends from s0 every nblock steps, the last block cut at cap_end, up to ``last``."""
    ends = np.minimum(s0 + nblock * np.arange(1, -(-(cap_end - s0) // nblock) + 1), cap_end)
    return ends[ends <= last]


def block_means(steps: np.ndarray, values: np.ndarray, s0: int, ends: np.ndarray) -> np.ndarray:
    """Mean of ``values`` over the rows with step in (block start, block end] of each block."""
    starts = np.r_[s0, ends[:-1]]
    inside = (steps[None, :] > starts[:, None]) & (steps[None, :] <= ends[:, None])
    return (inside * values[None, :]).sum(1) / inside.sum(1)


def drift_and_level(values: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """steady.in's test per block: |drift|/|mean| over the last four blocks (-1 before four) and level."""
    ratio = np.full(len(values), -1.0)
    level = np.zeros(len(values), bool)
    if len(values) >= 4:
        y = np.lib.stride_tricks.sliding_window_view(values, 4)
        drift = 3.0 * (-3.0 * y[:, 0] - y[:, 1] + y[:, 2] + 3.0 * y[:, 3]) / 10.0
        mean = y.mean(1)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio[3:] = np.where(mean != 0, np.abs(drift) / np.abs(mean), 0.0)
        level[3:] = np.abs(drift) <= tol * np.abs(mean)
    return ratio, level


def check_rows_against_series(rows, ends, a, b, tols):
    """steady.txt rows against the block values a, b re-derived here, their drifts and level decisions."""
    np.testing.assert_array_equal(rows[:, 0], ends)
    np.testing.assert_array_equal(rows[:, 1], np.arange(1, len(ends) + 1))
    np.testing.assert_allclose(rows[:, 2], a, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(rows[:, 3], b, rtol=1e-12, atol=1e-12)
    ra, la = drift_and_level(a, tols[0])
    rb, lb = drift_and_level(b, tols[1])
    np.testing.assert_allclose(rows[:, 4], ra, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(rows[:, 5], rb, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(rows[:, 6], (la & lb).astype(float))


def hopper_blocks(out: Path, st: dict, s0: int, nblock: int, cap_end: int):
    """Block ends and the two block values of a hopper, from discharge.txt alone."""
    ser = np.loadtxt(out / "discharge.txt", comments="#", ndmin=2)
    steps, n_out, n_in = ser[:, 0].astype(int), ser[:, 2], ser[:, 4]
    ends = block_ends(s0, nblock, cap_end, st["step"])
    fill = block_means(steps, n_in, s0, ends)
    cum = np.r_[0.0, n_out[np.searchsorted(steps, ends)]]  # n_discharged is 0 at the start of the transient
    assert np.array_equal(steps[np.searchsorted(steps, ends)], ends)  # a discharge.txt row at every block end
    return ends, fill, np.diff(cum)


# --------------------------------------------------------------------------------------------
# (a) the test passes before the cap: the transient stops early, the sample starts there
# --------------------------------------------------------------------------------------------
def test_hopper_stops_when_level_and_samples_from_the_next_dump_step(runs):
    out, meta, st = runs("early_hopper", "hopper", EARLY_HOPPER)
    cap_end = HOPPER_S0 + EARLY_HOPPER["steps_transient"]
    assert meta["deck_meta"]["shm_t0_step"] == HOPPER_S0
    assert st["test"] == "four-block drift" and st["check"] == 1 and st["reached"] == 1
    assert st["block_steps"] == 3000 and st["cap_steps"] == 60000
    assert st["quantities"] == ["fill", "discharge"] and st["tolerances"] == [0.01, 0.05]
    assert 4 <= st["blocks"] and st["step"] == HOPPER_S0 + 3000 * st["blocks"] < cap_end
    assert st["transient_steps"] == st["step"] - HOPPER_S0
    # the end rounded up to the next multiple of dump_every, by more transient steps
    end = -(-st["step"] // 5000) * 5000
    assert st["sample_start"] == end and st["rounding_steps"] == end - st["step"] > 0
    assert meta["deck_meta"]["dump_first_step"] == end
    for kind in ("atoms", "pairs", "walls"):
        assert snapshot_steps(out, kind) == [end, end + 5000, end + 10000]  # steps_sample/dump_every + 1
    ser = np.loadtxt(out / "discharge.txt", comments="#", ndmin=2)
    np.testing.assert_array_equal(ser[:, 0], np.arange(HOPPER_S0 + 1000, end + 10000 + 1, 1000))
    rows = steady_rows(out)
    assert len(rows) == st["blocks"] and rows[-1, 6] == 1 and not rows[:-1, 6].any()
    np.testing.assert_allclose(rows[-1, 4:6], st["drift"], rtol=1e-12)


def test_shear_stops_when_level_and_z_counts_the_dumped_contacts(runs):
    out, meta, st = runs("early_shear", "shear", EARLY_SHEAR)
    cap_end = SHEAR_S0 + EARLY_SHEAR["steps_transient"]
    assert st["reached"] == 1 and st["block_steps"] == 2000
    assert st["quantities"] == ["pressure", "contacts"] and st["tolerances"] == [0.3, 0.05]
    assert 4 <= st["blocks"] and st["step"] == SHEAR_S0 + 2000 * st["blocks"] < cap_end
    assert st["sample_start"] == st["step"] and st["rounding_steps"] == 0  # dump_every 1
    assert snapshot_steps(out) == [st["step"] + k for k in range(3)]
    # Z of the last block end against the pairs dumped at that step: Z = 2 N_c / N
    z_rows = np.loadtxt(out / "contacts.txt", comments="#", ndmin=2)
    assert z_rows[-1, 0] == st["step"]
    n_pairs = len(np.loadtxt(out / f"pairs.{st['step']}.dump", skiprows=9, ndmin=2))
    assert z_rows[-1, 1] == pytest.approx(2.0 * n_pairs / 300, rel=1e-14)


# --------------------------------------------------------------------------------------------
# (b) steady.txt re-derived from the time series
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["early_hopper", "nopass_hopper"])
def test_hopper_block_values_drifts_and_levels_rederived(runs, name):
    variables = {"early_hopper": EARLY_HOPPER, "nopass_hopper": NOPASS_HOPPER}[name]
    out, _, st = runs(name, "hopper", variables)
    ends, fill, discharge = hopper_blocks(
        out, st, HOPPER_S0, st["block_steps"], HOPPER_S0 + variables["steps_transient"]
    )
    assert len(ends) == st["blocks"] >= 4
    tols = (variables.get("steady_tol_fill", 0.01), 0.05)
    check_rows_against_series(steady_rows(out), ends, fill, discharge, tols)
    if name == "nopass_hopper":  # the funnel empties: the re-derived values move
        assert fill[0] == 300 and fill[-1] < 299 and discharge.sum() > 0


def test_shear_block_values_drifts_and_levels_rederived(runs):
    out, _, st = runs("early_shear", "shear", EARLY_SHEAR)
    ser = np.loadtxt(out / "stress.txt", comments="#", ndmin=2)
    z_rows = np.loadtxt(out / "contacts.txt", comments="#", ndmin=2)
    ends = block_ends(SHEAR_S0, 2000, SHEAR_S0 + EARLY_SHEAR["steps_transient"], st["step"])
    steps = ser[:, 0].astype(int)
    pressure = block_means(steps, 0.5 * (ser[:, 3] + ser[:, 4]), SHEAR_S0, ends)
    # contacts.txt: one row per stress.txt row of the blocks
    np.testing.assert_array_equal(z_rows[:, 0], steps[steps <= st["step"]])
    contacts = block_means(z_rows[:, 0].astype(int), z_rows[:, 1], SHEAR_S0, ends)
    assert len(ends) == st["blocks"] and pressure[-1] > 0 and contacts[-1] > 1
    check_rows_against_series(steady_rows(out), ends, pressure, contacts, (0.3, 0.05))


# --------------------------------------------------------------------------------------------
# (c) steady_check 0: exactly steps_transient; a test that never passes changes no output
# --------------------------------------------------------------------------------------------
def test_steady_check_0_runs_exactly_steps_transient(runs):
    out, meta, st = runs("off_hopper", "hopper", OFF_HOPPER)
    end = HOPPER_S0 + 60000
    assert st["test"] == "four-block drift" and st["check"] == 0 and st["reached"] == 0 and st["blocks"] == 0
    assert st["step"] == st["sample_start"] == end and st["transient_steps"] == 60000
    assert meta["deck_meta"]["dump_first_step"] == end
    assert snapshot_steps(out) == [end, end + 1000, end + 2000]
    assert steady_rows(out).size == 0
    assert not (out / "contacts.txt").exists()


def test_a_test_that_does_not_pass_leaves_every_output_as_steady_check_0(runs):
    on, _, st = runs("nopass_hopper", "hopper", NOPASS_HOPPER)
    off, _, _ = runs("off_hopper", "hopper", OFF_HOPPER)
    assert st["reached"] == 0 and st["blocks"] == 5 and st["step"] == HOPPER_S0 + 60000
    files = sorted(p.name for p in off.glob("*.dump")) + sorted(p.name for p in off.glob("wallmesh.*.stl"))
    assert len(files) == 4 * 3 and files == sorted(p.name for p in on.glob("*.dump")) + sorted(
        p.name for p in on.glob("wallmesh.*.stl")
    )
    for name in [*files, "discharge.txt"]:
        assert (on / name).read_bytes() == (off / name).read_bytes(), name
    assert thermo_lines(on / "log.engine") == thermo_lines(off / "log.engine")


# --------------------------------------------------------------------------------------------
# (d) a cap shorter than four blocks: the test does not run, the transient ends at the cap
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "scene,variables,s0,block_steps",
    [
        # 1.0/dt = 44732.6 -> 44733 -> 23 rows of 2000 = 46000 steps; 4000 < 4 blocks
        ("hopper", TINY_HOPPER, HOPPER_S0, 46000),
        # one shaking period 640 t_c = 64000 steps (32 rows); 4000 < 4 blocks
        ("shaken", TINY_SHAKEN, HOPPER_S0, 64000),
        # 0.02/(gdot dt) = 1502.2 -> 1502 -> 1 row of 2000 = 2000 steps; 2000 < 4 blocks
        ("shear", TINY_SHEAR, SHEAR_S0, 2000),
    ],
)
def test_a_cap_shorter_than_four_blocks_ends_at_the_cap(runs, scene, variables, s0, block_steps):
    out, meta, st = runs(f"tiny_{scene}", scene, variables)
    end = s0 + variables["steps_transient"]
    assert st["check"] == 1 and st["reached"] == 0 and st["blocks"] == 0
    assert st["block_steps"] == block_steps
    assert st["step"] == st["sample_start"] == end and st["transient_steps"] == variables["steps_transient"]
    assert st["drift"] == [-1, -1] and st["rounding_steps"] == 0
    assert meta["deck_meta"]["dump_first_step"] == -(-end // 1000) * 1000
    assert steady_rows(out).size == 0
    assert "test not run" in (out / "steady.txt").read_text()
    assert isinstance(st, dict)  # the DECK_META line is JSON (inputs/run.py keeps it as text otherwise)


@pytest.mark.parametrize(
    "name, scene, variables",
    [
        ("early_hopper", "hopper", EARLY_HOPPER),
        ("nopass_hopper", "hopper", NOPASS_HOPPER),
        ("early_shear", "shear", EARLY_SHEAR),
    ],
)
def test_postproc_steady_finds_the_decks_verdict(runs, name, scene, variables):
    """Reason: postproc.steady (the report's "Steady state" table) applies the test again to discharge.txt, or
    to stress.txt with contacts.txt; where the deck's test passed, the first level window it finds ends at the
    deck's step, and where the deck found none within the transient, neither does it before the transient's end."""
    out, _, deck = runs(name, scene, variables)
    check_postproc_finds_the_decks_verdict(out, deck)
