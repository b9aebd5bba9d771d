"""Readers: layouts, streaming, and bad input that must name file, snapshot and line."""
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / "fixtures" / "postproc"))
import cases  # noqa: E402

from postproc import readers  # noqa: E402
from postproc.pipeline import Options, analyse  # noqa: E402
from postproc.readers import DumpFormatError  # noqa: E402

FIX = Path(__file__).parent / "fixtures" / "postproc"


def _case(tmp_path, snapshots=3, **kw):
    return cases.write_case(tmp_path / "d", *cases.straight_chain(6), snapshots=snapshots, **kw)


def test_liggghts_keyword_order_is_engine_order():
    """Reason: columns follow the engine's fixed order, not the order the keywords were typed."""
    a = readers.liggghts_pair_columns(["force", "id", "pos", "delta"])
    b = readers.liggghts_pair_columns(["pos", "id", "force", "delta"])
    assert a == b and len(a) == 13 and a[6:9] == ["id_i", "id_j", "periodic"]
    c = readers.liggghts_pair_columns(["contactPoint", "force_tangential", "id", "force_normal", "history"])
    assert c == ["id_i", "id_j", "periodic", "fnx", "fny", "fnz", "ftx", "fty", "ftz",
                 "hist0", "hist1", "hist2", "cpx", "cpy", "cpz"]
    assert len(readers.liggghts_pair_columns([])) == 6 + 6 + 3 + 3 + 3 + 3 + 1   # engine default set
    with pytest.raises(ValueError, match="unknown compute pair/gran/local keyword"):
        readers.liggghts_pair_columns(["pos", "forces"])


def test_streams_many_snapshots_with_line_numbers(tmp_path):
    """Reason: multi-snapshot files are split correctly and first_line is exact."""
    p, a = _case(tmp_path, snapshots=4)
    snaps = list(readers.iter_snapshots(p))
    assert [s.timestep for s in snaps] == [0, 1, 2, 3]
    lines = Path(p).read_text().splitlines()
    for s in snaps:
        assert lines[s.first_line - 2].startswith("ITEM: ENTRIES")
        assert s.data.shape == (5, 13)
    assert snaps[2].first_line == 2 * (9 + 5) + 10


def test_meta_json_sets_layout(tmp_path):
    """Reason: declared keywords in meta.json drive the column mapping (here with a shuffled
    keyword list and an extra 'vel' block that would break a fixed 13-column reader)."""
    pos, R, pairs, f = cases.straight_chain(6)
    p, a = cases.write_case(tmp_path / "d", pos, R, pairs, f)
    snap = next(readers.iter_snapshots(p))
    cols = readers.liggghts_pair_columns(cases.LIGGGHTS_KW)
    vel = np.zeros((len(snap.data), 6))
    data = np.c_[snap.data[:, :6], vel, snap.data[:, 6:]]
    from postproc.dumpwrite import format_snapshot
    Path(p).write_text(format_snapshot(0, snap.box, ["xi", "yi", "zi", "xj", "yj", "zj"] + [f"v{k}" for k in range(6)]
                                       + cols[6:], data, kind="entries"))
    (Path(p).parent / "meta.json").write_text(json.dumps({"pair_keywords": ["delta", "force", "id", "vel", "pos"],
                                                          "dimension": 2}))
    s = analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=10))
    assert s["counts"]["chains"] == 1


def _corrupt(path, line_no, new):
    lines = Path(path).read_text().splitlines(keepends=True)
    lines[line_no - 1] = new
    Path(path).write_text("".join(lines))


def _err(tmp_path, p, a, **kw):
    with pytest.raises(DumpFormatError) as ei:
        analyse([p], [a], tmp_path / "out", Options(n_boot=10, **kw))
    assert not (tmp_path / "out" / "summary.json").exists()     # nothing half-written
    assert not list((tmp_path / "out").glob("*.parquet"))
    return str(ei.value)


def test_truncated_snapshot(tmp_path):
    """Reason: a file cut inside a snapshot must be reported, not silently shortened."""
    p, a = _case(tmp_path)
    lines = Path(p).read_text().splitlines(keepends=True)
    Path(p).write_text("".join(lines[:-2]))
    msg = _err(tmp_path, p, a)
    assert p in msg and "snapshot 2 (timestep 2)" in msg and "truncated" in msg and "line" in msg


def test_wrong_column_count(tmp_path):
    """Reason: a row with a missing column is named by its line."""
    p, a = _case(tmp_path)
    _corrupt(p, 9 + 5 + 9 + 3, "1 2 3\n")
    msg = _err(tmp_path, p, a)
    assert re.search(r"snapshot 1 \(timestep 1\), line 26: expected 13 columns, found 3", msg), msg


def test_nan_value(tmp_path):
    """Reason: NaN in a force column is bad input."""
    p, a = _case(tmp_path)
    txt = Path(p).read_text().splitlines(keepends=True)
    toks = txt[11].split()
    toks[9] = "nan"
    txt[11] = " ".join(toks) + "\n"
    Path(p).write_text("".join(txt))
    msg = _err(tmp_path, p, a)
    assert "snapshot 0 (timestep 0), line 12" in msg and "non-finite" in msg


def test_missing_particle_id(tmp_path):
    """Reason: a contact naming a particle absent from the particle file is an error."""
    p, a = _case(tmp_path)
    txt = Path(a).read_text().splitlines(keepends=True)
    del txt[15 + 9 + 2]          # drop particle 3 of snapshot 1 (15 lines per snapshot) ...
    txt[15 + 3] = "5\n"          # ... and fix its count so the file itself is consistent
    Path(a).write_text("".join(txt))
    msg = _err(tmp_path, p, a)
    assert "is missing from the particle file" in msg and "snapshot 1" in msg and p in msg


def test_zero_radius(tmp_path):
    """Reason: zero radius would give an infinite stress."""
    p, a = _case(tmp_path)
    txt = Path(a).read_text().splitlines(keepends=True)
    toks = txt[10].split()
    toks[-1] = "0"
    txt[10] = " ".join(toks) + "\n"
    Path(a).write_text("".join(txt))
    msg = _err(tmp_path, p, a)
    assert a in msg and "line 11" in msg and "radius 0" in msg


def test_unknown_layout_and_mismatched_declaration(tmp_path):
    """Reason: an unknown layout, or keywords that do not match the column count, fail early."""
    p, a = _case(tmp_path)
    with pytest.raises(ValueError, match="unknown layout"):
        analyse([p], [a], tmp_path / "o", Options(layout="yade"))
    msg = _err(tmp_path, p, a, pair_keywords=["pos", "id", "force"])
    assert "expected 12 columns, found 13" in msg and "line 10" in msg


def test_checked_in_fixture_reads(tmp_path):
    """Reason: the checked-in LAMMPS-layout fixture (made by make_fixtures.py) stays readable."""
    s = analyse([str(FIX / "lammps_chain" / "pairs.dump")], [str(FIX / "lammps_chain" / "atoms.dump")],
                tmp_path / "o", Options(layout="lammps", n_boot=10))
    assert s["counts"]["snapshots"] == 2 and s["counts"]["chains"] == 4   # 2 chains per snapshot
