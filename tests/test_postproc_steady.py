"""postproc/steady.py: the decks' four-block drift test, with expected values worked by hand."""

import json

import numpy as np
import pytest

from postproc import steady


def test_drift_of_a_straight_line_is_three_slopes():
    """Reason: the LSQ line through four equally spaced points of y = 10 + k has slope 1, so its change across
    the window is 3; the window's mean is 11.5: 3(-30 - 11 + 12 + 39)/10 = 3, 3 / 11.5."""
    d = steady.window_drift([10.0, 11.0, 12.0, 13.0, 14.0])
    assert np.isnan(d[:3]).all()
    assert d[3] == pytest.approx(3.0 / 11.5, rel=1e-15)
    assert d[4] == pytest.approx(3.0 / 12.5, rel=1e-15)


def test_drift_ignores_noise_without_trend():
    """Reason: a window symmetric about its middle (5, 7, 7, 5) has no linear trend: -15 - 7 + 7 + 15 = 0."""
    assert steady.window_drift([5.0, 7.0, 7.0, 5.0])[3] == 0.0


def test_a_window_without_change_is_level_even_at_zero():
    """Reason: a hopper that discharges nothing has discharge 0 in every block: no drift, so level (the decks
    divide by |mean| + 1e-300: 0 / 1e-300 = 0); a nonzero drift over a zero mean is not."""
    assert steady.window_drift([0.0, 0.0, 0.0, 0.0])[3] == 0.0
    assert steady.window_drift([-1.0, 0.0, 0.0, 1.0])[3] == np.inf


def test_level_needs_every_quantity_and_a_full_window():
    """Reason: fill ramps 0..40 then stays at 40: the window ending at block 6 is (30, 40, 40, 40), drift
    3(-90 - 40 + 40 + 120)/10 = 9 over a mean 37.5 = 0.24 > 0.1; the one ending at block 7 is flat.  A second
    quantity drifting at block 7 (0.1 x 3 = 0.3 over ~100, |drift|/mean 0.0029 < 0.01) keeps it level; a
    tolerance below 0.0029 does not."""
    fill = np.array([0, 10, 20, 30, 40, 40, 40, 40, 40], float)
    other = 100.0 + 0.1 * np.arange(9)
    lv = steady.level_blocks({"fill": fill, "discharge": other}, {"fill": 0.1, "discharge": 0.01})
    assert lv.tolist() == [False] * 7 + [True, True]
    lv = steady.level_blocks({"fill": fill, "discharge": other}, {"fill": 0.1, "discharge": 0.002})
    assert not lv.any()


def test_hopper_blocks_by_hand():
    """Reason: rows every 10 steps, block 40 steps from step 0.  Block 0 holds steps 10..40, block 1 50..80;
    fill = their mean funnel counts, discharge = cumulative count at 40 minus at 0 (3 - 0) and at 80 minus 40
    (11 - 3).  Step 90 starts a block that is not complete: left out."""
    step = np.arange(0, 100, 10)
    count = np.array([0, 1, 1, 2, 3, 5, 7, 9, 11, 12])
    fill = np.array([9, 8, 7, 6, 5, 4, 3, 2, 1, 0])
    b = steady.hopper_blocks(step, count, fill, start=0, block_steps=40)
    assert b["fill"].tolist() == [(8 + 7 + 6 + 5) / 4, (4 + 3 + 2 + 1) / 4]
    assert b["discharge"].tolist() == [3.0, 8.0]
    assert b["end"].tolist() == [40, 80]


def test_shear_blocks_by_hand():
    """Reason: pressure rows 1..8 at steps 5..40 in blocks of 20 from step 0: means 2.5 and 6.5."""
    step = np.arange(5, 45, 5)
    p = np.arange(1.0, 9.0)
    b = steady.shear_blocks(step, p, 2 * p, start=0, block_steps=20)
    assert b["pressure"].tolist() == [2.5, 6.5] and b["contacts"].tolist() == [5.0, 13.0]


def test_a_block_without_rows_is_refused():
    """Reason: rows every 100 steps cannot fill blocks of 50 steps: the block values would be undefined."""
    with pytest.raises(ValueError, match="holds no series row"):
        steady.hopper_blocks(np.arange(0, 1000, 100), np.arange(10), np.ones(10), start=0, block_steps=50)


@pytest.mark.parametrize(
    "header, count, fill",
    [
        ("# step time n_out flux n_in ke_per_particle overlap_est", 2, 4),  # LAMMPS hopper
        ("# step time n_discharged rate n_in_hopper ke_per_particle vmax", 2, 4),  # LIGGGHTS hopper
    ],
)
def test_read_series_by_header_names(tmp_path, header, count, fill):
    """Reason: both engines' discharge.txt headers name the columns the test reads; a repeated row at a run
    boundary is read once."""
    rows = np.array([[0, 0.0, 0, 0, 50, 1, 1], [10, 0.1, 2, 1, 49, 1, 1], [10, 0.1, 2, 1, 49, 1, 1]])
    f = tmp_path / "discharge.txt"
    f.write_text("# a title line\n" + header + "\n" + "\n".join(" ".join(map(str, r)) for r in rows) + "\n")
    s = steady.read_series(f, "hopper")
    assert s["step"].tolist() == [0, 10] and s["count"].tolist() == [0, 2] and s["fill"].tolist() == [50, 49]


def test_read_series_names_a_missing_column(tmp_path):
    f = tmp_path / "stress.txt"
    f.write_text("# step time strain pxx pyy pxy\n1 0 0 1 1 0\n")
    with pytest.raises(ValueError, match=r"stress.txt: no column Z_mean or Z or z_mean"):
        steady.read_series(f, "shear")


def _deck(**fields):
    """A deck's steady_state record of a transient that ran to its cap without passing."""
    return {"reached": 0, **fields}


def _sim(tmp_path, n_in, deck):
    step = np.arange(0, 10 * len(n_in), 10)
    count = np.cumsum(np.full(len(n_in), 5))
    rows = "\n".join(f"{s} {s * 0.01} {c} 0 {f} 0 0" for s, c, f in zip(step, count, n_in))
    (tmp_path / "discharge.txt").write_text("# step time n_out flux n_in ke_per_particle overlap_est\n" + rows + "\n")
    (tmp_path / "meta.json").write_text(json.dumps({"deck_meta": {"steady_state": deck}}))
    return tmp_path


def test_series_onset_inside_the_sample(tmp_path):
    """Reason: the funnel count rises by 10 per row for 80 steps, then stays at 900; blocks of 20 steps from step
    0 (block j: the rows at steps 20j + 10 and 20j + 20), the discharge 10 per block throughout.  Block values:
    fill 15, 35, 55, 75, then 900 -- the window of blocks 4..7 (end 160) is the first flat one; 11 complete blocks
    up to step 220.  The deck stopped at its cap, step 100: the sample runs 100 -> 230, and 60 of its 130 steps
    lie before the onset."""
    n_in = [min(10 * k, 80) + 820 * (k >= 9) for k in range(24)]  # 0,10,..,80 then 900
    deck = _deck(
        step=100, transient_steps=100, block_steps=20, quantities=["fill", "discharge"], tolerances=[0.01, 0.05]
    )
    rec = steady.series_onset(_sim(tmp_path, n_in, deck))
    assert rec["kind"] == "hopper" and rec["start_step"] == 0 and rec["blocks"] == 11
    assert rec["onset_step"] == 160
    assert rec["sample_before_onset"] == pytest.approx(60 / 130)


def test_series_onset_none_without_a_deck_record(tmp_path):
    (tmp_path / "meta.json").write_text(json.dumps({"deck_meta": {}}))
    assert steady.series_onset(tmp_path) is None


def test_discharge_counts_from_zero_before_the_first_row():
    """Reason: a LIGGGHTS series writes its first row after the first chunk (step 20 here, block start 10):
    the count is defined as 0 at the transient's start, so block 0 (10, 30] discharged 4 - 0 = 4."""
    b = steady.hopper_blocks(np.array([20, 30, 40, 50]), np.array([1, 4, 6, 9]), np.ones(4), start=10, block_steps=20)
    assert b["discharge"].tolist() == [4.0, 5.0]


def test_a_shear_without_contact_numbers_says_so(tmp_path):
    """Reason: the LIGGGHTS shear writes Z (contacts.txt) only while its test runs; with no Z column in
    stress.txt and no contacts.txt the test cannot be applied again, and the record says why, not 'never'."""
    (tmp_path / "stress.txt").write_text("# step time strain pxx pyy pxy\n100 0 0 1 1 0\n200 0 0 1 1 0\n")
    deck = _deck(
        step=200, transient_steps=200, block_steps=1000, quantities=["pressure", "contacts"], tolerances=[0.2, 0.02]
    )
    (tmp_path / "meta.json").write_text(json.dumps({"deck_meta": {"steady_state": deck}}))
    rec = steady.series_onset(tmp_path)
    assert rec["onset_step"] is None and rec["sample_before_onset"] is None and "contact-number" in rec["missing"]
