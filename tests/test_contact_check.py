"""The independent contact check (postproc.contact_check) on hand-made snapshots with hand-computed overlaps:
an orthogonal periodic box, a Lees-Edwards (tilted) box, and pair dumps corrupted three ways."""

import json
import math

import numpy as np
import pytest

from postproc import contact_check as cc
from postproc import readers
from postproc.dumpwrite import format_snapshot
from postproc.geometry import Box

ATOM_COLS = ["id", "type", "x", "y", "z", "radius"]
PAIR_COLS = readers.LAMMPS_PAIR_COLUMNS


def _write(tmp_path, box, grains, pairs, step=100):
    """grains: rows (id, x, y, radius); pairs: rows (id_i, id_j, dx, dy) of the LAMMPS layout (fn = 1 along x)."""
    atoms = np.array([[g[0], 1, g[1], g[2], 0.0, g[3]] for g in grains], float)
    rows = np.array([[p[0], p[1], p[2], p[3], 0, 1, 0, 0, 0, 0, 0] for p in pairs], float).reshape(-1, 11)
    (tmp_path / f"atoms.{step}.dump").write_text(format_snapshot(step, box, ATOM_COLS, atoms))
    (tmp_path / f"pairs.{step}.dump").write_text(format_snapshot(step, box, PAIR_COLS, rows, kind="entries"))
    (tmp_path / "meta.json").write_text(
        json.dumps({"engine": "lammps", "scene": "test", "deck_meta": {"dimension": 2, "pair_columns": PAIR_COLS}})
    )
    return tmp_path


def _check(path, step=100):
    atoms = next(readers.iter_snapshots(path / f"atoms.{step}.dump"))
    pairs = next(readers.iter_snapshots(path / f"pairs.{step}.dump", names=PAIR_COLS))
    return cc.check_snapshot(atoms, pairs, 2)


# box 10 x 10, periodic in x and y.  By hand (radii 0.5):
#   1 (0.3, 5) - 2 (9.8, 5): across x, d = 0.5, overlap 0.5, x_1 - x_2 = (0.5, 0)
#   3 (5, 5)   - 4 (5.99, 5): d = 0.99, overlap 0.01, x_3 - x_4 = (-0.99, 0)
#   5 (2, 2)   - 6 (3.0001, 2): d = 1.0001, no contact
BOX = Box(np.array([0.0, 0.0, -0.5]), np.array([10.0, 10.0, 0.5]))
GRAINS = [
    (1, 0.3, 5.0, 0.5),
    (2, 9.8, 5.0, 0.5),
    (3, 5.0, 5.0, 0.5),
    (4, 5.99, 5.0, 0.5),
    (5, 2.0, 2.0, 0.5),
    (6, 3.0001, 2.0, 0.5),
]
PAIRS = [(1, 2, 0.5, 0.0), (4, 3, 0.99, 0.0)]


def test_overlaps_of_an_orthogonal_periodic_box_by_hand():
    """Reason: exactly the two hand-computed contacts (one across the x boundary), with their overlaps and branches."""
    pos = np.array([[g[1], g[2], 0.0] for g in GRAINS])
    found = cc.find_overlaps(pos, np.full(6, 0.5), BOX, 2)
    got = {(int(i) + 1, int(j) + 1): (o, b[:2]) for i, j, o, b in zip(found.i, found.j, found.overlap, found.branch)}
    assert set(got) == {(1, 2), (3, 4)}
    assert got[(1, 2)][0] == pytest.approx(0.5, abs=1e-12) and got[(1, 2)][1] == pytest.approx([0.5, 0.0], abs=1e-12)
    assert got[(3, 4)][0] == pytest.approx(0.01, abs=1e-12) and got[(3, 4)][1] == pytest.approx([-0.99, 0.0], abs=1e-12)


def test_lees_edwards_images_are_shifted_by_the_tilt():
    """Reason: box 10 x 10 with tilt xy = 3: grain 2 at (2.2, 0.1) has its y-image at (5.2, 10.1), 0.3606 from
    grain 1 at (5, 9.8): overlap 1 - sqrt(0.13); without the tilt the two are 2.8 apart in x."""
    tilted = Box(np.array([0.0, 0.0, -0.5]), np.array([10.0, 10.0, 0.5]), xy=3.0)
    pos = np.array([[5.0, 9.8, 0.0], [2.2, 0.1, 0.0]])
    found = cc.find_overlaps(pos, np.array([0.5, 0.5]), tilted, 2)
    assert len(found.i) == 1
    assert found.overlap[0] == pytest.approx(1.0 - math.sqrt(0.13), abs=1e-12)
    assert found.branch[0, :2] == pytest.approx([-0.2, -0.3], abs=1e-12)
    assert len(cc.find_overlaps(pos, np.array([0.5, 0.5]), BOX, 2).i) == 0


def test_matching_dump_passes(tmp_path):
    """Reason: a pair dump with exactly the overlapping pairs (one written j-i) and their branch vectors is ok."""
    res = _check(_write(tmp_path, BOX, GRAINS, PAIRS))
    assert res.ok, res.problem()
    assert (res.n_dumped, res.n_found, res.n_marginal) == (2, 2, 0)
    assert res.max_branch_error < 1e-9


def test_a_missing_contact_fails_naming_the_pair(tmp_path):
    """Reason: the dump lacks the overlapping pair 3-4 (overlap 0.01): the check fails and names 3-4."""
    res = _check(_write(tmp_path, BOX, GRAINS, PAIRS[:1]))
    assert not res.ok and res.missing == [(3, 4, pytest.approx(0.01, abs=1e-9))]
    assert "3-4" in res.problem() and "not in the pair dump" in res.problem()


def test_a_contact_that_does_not_touch_fails_naming_the_pair(tmp_path):
    """Reason: the dump holds 5-6, 1.0001 apart with radii 0.5: R_i + R_j - d = -1e-4, named."""
    res = _check(_write(tmp_path, BOX, GRAINS, PAIRS + [(5, 6, -1.0001, 0.0)]))
    assert not res.ok and res.not_touching == [(5, 6, pytest.approx(-1e-4, abs=1e-9))]
    assert "5-6" in res.problem() and "do not touch" in res.problem()


def test_a_wrong_branch_vector_and_a_duplicate_fail(tmp_path):
    """Reason: 1-2 dumped with dx = -9.5 (the far image, not the touching one) and 3-4 twice: both named."""
    res = _check(_write(tmp_path, BOX, GRAINS, [(1, 2, -9.5, 0.0), (4, 3, 0.99, 0.0), (3, 4, -0.99, 0.0)]))
    assert not res.ok
    assert res.branch_mismatch and res.branch_mismatch[0][:2] == (1, 2)
    assert res.branch_mismatch[0][2] == pytest.approx(10.0, abs=1e-9)
    assert res.duplicates == [(4, 3)]


def test_check_run_reports_and_the_cli_fails(tmp_path, capsys):
    """Reason: check_run over a run folder gives ok False with the pair named, and the command exits 1."""
    _write(tmp_path, BOX, GRAINS, PAIRS[:1])
    result = cc.check_run(tmp_path)
    assert result["ok"] is False and "3-4" in result["problem"]
    assert cc.main([str(tmp_path), "--out", str(tmp_path / "c.json")]) == 1
    assert json.loads((tmp_path / "c.json").read_text())["pairs_found"] == 2
    assert "3-4" in capsys.readouterr().err


def test_marginal_pair_within_the_print_rounding_is_accepted(tmp_path):
    """Reason: a pair 1e-12 inside contact is below the 10-digit rounding (~1.4e-8 here): dumped or not, it passes."""
    grains = GRAINS[:4] + [(5, 2.0, 2.0, 0.5), (6, 3.0 - 1e-12, 2.0, 0.5)]
    res = _check(_write(tmp_path, BOX, grains, PAIRS))
    assert res.ok, res.problem()
    assert res.n_marginal == 1 and res.rounding == pytest.approx(1e-9 * math.sqrt(2) * (9.8 + 10.0))


def test_liggghts_box_edges_come_from_deck_meta():
    """Reason: a header of 6 digits (43.9808) is replaced by DECK_META's 43.9807621135; a disagreeing one is refused."""
    header = Box(np.array([-20.5, 0.0, -0.6]), np.array([20.5, 43.9808, 0.6]), periodic=np.array([False, True, False]))
    deck = {"box_lx": 41, "box_ly": 43.9807621135, "box_xlo": -20.5, "box_ylo": 0}
    assert cc.box_of(header, deck).hi[1] == pytest.approx(43.9807621135, abs=1e-12)
    with pytest.raises(ValueError, match="does not match"):
        cc.box_of(header, dict(deck, box_ly=44.5))
