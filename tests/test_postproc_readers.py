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


@pytest.fixture(params=["c", "pyarrow"], autouse=True)
def parser(request, monkeypatch):
    """Every reader test runs with both fast paths: the compiled parser (built by `make setup`)
    and pyarrow's CSV reader; both hand doubtful blocks to the same checking path."""
    if request.param == "c":
        assert readers._COMPILED is not None, (
            "postproc/_fastparse.so is not built (run `make setup`); the readers would fall back to pyarrow"
        )
    else:
        monkeypatch.setattr(readers, "_COMPILED", None)
    return request.param


def _case(tmp_path, snapshots=3, **kw):
    return cases.write_case(tmp_path / "d", *cases.straight_chain(6), snapshots=snapshots, **kw)


def test_liggghts_keyword_order_is_engine_order():
    """Reason: columns follow the engine's fixed order, not the order the keywords were typed."""
    a = readers.liggghts_pair_columns(["force", "id", "pos", "delta"])
    b = readers.liggghts_pair_columns(["pos", "id", "force", "delta"])
    assert a == b and len(a) == 13 and a[6:9] == ["id_i", "id_j", "periodic"]
    c = readers.liggghts_pair_columns(["contactPoint", "force_tangential", "id", "force_normal", "history"])
    assert c == [
        "id_i",
        "id_j",
        "periodic",
        "fnx",
        "fny",
        "fnz",
        "ftx",
        "fty",
        "ftz",
        "hist0",
        "hist1",
        "hist2",
        "cpx",
        "cpy",
        "cpz",
    ]
    assert len(readers.liggghts_pair_columns([])) == 6 + 6 + 3 + 3 + 3 + 3 + 1  # engine default set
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

    Path(p).write_text(
        format_snapshot(
            0,
            snap.box,
            ["xi", "yi", "zi", "xj", "yj", "zj"] + [f"v{k}" for k in range(6)] + cols[6:],
            data,
            kind="entries",
        )
    )
    (Path(p).parent / "meta.json").write_text(
        json.dumps({"pair_keywords": ["delta", "force", "id", "vel", "pos"], "dimension": 2})
    )
    s = analyse([p], [a], tmp_path / "o", Options(layout="liggghts", n_boot=10))
    assert s["counts"]["chains"] == 1


def _corrupt(path, line_no, new):
    lines = Path(path).read_text().splitlines(keepends=True)
    lines[line_no - 1] = new
    Path(path).write_text("".join(lines))


def _err(tmp_path, p, a, **kw):
    with pytest.raises(DumpFormatError) as ei:
        analyse([p], [a], tmp_path / "out", Options(n_boot=10, **kw))
    assert not (tmp_path / "out" / "summary.json").exists()  # nothing half-written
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
    del txt[15 + 9 + 2]  # drop particle 3 of snapshot 1 (15 lines per snapshot) ...
    txt[15 + 3] = "5\n"  # ... and fix its count so the file itself is consistent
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
    s = analyse(
        [str(FIX / "lammps_chain" / "pairs.dump")],
        [str(FIX / "lammps_chain" / "atoms.dump")],
        tmp_path / "o",
        Options(layout="lammps", n_boot=10),
    )
    assert s["counts"]["snapshots"] == 2 and s["counts"]["chains"] == 4  # 2 chains per snapshot


def _token_zoo(rng, n):
    """Numbers in every spelling a dump (or a hand-edited file) may carry: %.6g as the engines
    write, 17 significant digits, exponents near the double limits, more than 19 digits (the
    compiled parser's strtod path), signs, '-0', '.5', '5.', integers."""
    v = rng.standard_normal(n) * 10.0 ** rng.integers(-12, 12, n)
    spell = [
        lambda x: f"{x:.6g}",
        lambda x: f"{x:.17g}",
        lambda x: f"{x:.3e}",
        lambda x: f"{x:+.10f}",
        lambda x: f"{x * 1e290:.8e}",
        lambda x: f"{x * 1e-300:.8e}",
        lambda x: f"{x:.30f}",
        lambda x: f"{int(x * 1e6)}",
        lambda x: "-0",
        lambda x: ".5",
        lambda x: "5.",
        lambda x: "1E+05",
        lambda x: "123456789012345678901234567890",
        lambda x: "4.9406564584124654e-324",
    ]
    return [spell[k](x) for k, x in zip(rng.integers(0, len(spell), n), v)]


@pytest.mark.parametrize("sep,eol,final_newline", [(" ", "\n", True), (" ", "\r\n", False), ("\t", "\n", True)])
def test_compiled_parser_gives_the_same_bits_as_pyarrow(tmp_path, monkeypatch, parser, sep, eol, final_newline):
    """Reason: the compiled parser claims correctly rounded doubles, like pyarrow's; compare the
    bits on 3 snapshots x 400 rows x 7 columns of every spelling, with tabs / CRLF / no final newline,
    trailing blanks and a column left out."""
    if parser != "c":
        pytest.skip("compares the two parsers; runs once")
    rng = np.random.default_rng(7)
    ncol, rows = 7, 400
    blocks = []
    for t in range(3):
        toks = np.array(_token_zoo(rng, rows * ncol), dtype=object).reshape(rows, ncol)
        lines = [sep.join(r) + (" " if k % 5 == 0 else "") for k, r in enumerate(toks)]
        blocks.append(
            eol.join(
                [
                    "ITEM: TIMESTEP",
                    str(t),
                    "ITEM: NUMBER OF ATOMS",
                    str(rows),
                    "ITEM: BOX BOUNDS pp pp pp",
                    "0 1",
                    "0 1",
                    "0 1",
                    "ITEM: ATOMS " + " ".join(f"c{k}" for k in range(ncol)),
                ]
                + lines
            )
        )
    p = tmp_path / "zoo.dump"
    p.write_bytes((eol.join(blocks) + (eol if final_newline else "")).encode())
    use = ["c0", "c2", "c3", "c4", "c5", "c6"]
    got = {}
    for which in ("c", "pyarrow"):
        with monkeypatch.context() as m:
            if which == "c":  # the compiled fast path must take every block itself
                m.setattr(readers, "_parse_block", lambda *a, **k: pytest.fail("checking path used"))
                m.setattr(readers, "_parse_fast_pyarrow", lambda *a, **k: pytest.fail("pyarrow used"))
            else:  # pyarrow, or pandas' checking path for what it refuses
                m.setattr(readers, "_COMPILED", None)
            got[which] = [s.data for s in readers.iter_snapshots(p, use=use)]
    assert len(got["c"]) == len(got["pyarrow"]) == 3
    for a, b in zip(got["c"], got["pyarrow"]):
        assert a.shape == b.shape == (rows, len(use))
        assert np.array_equal(a.view(np.int64), b.view(np.int64))  # bit for bit, -0.0 included
    assert np.signbit(got["c"][0]).any() and (got["c"][0] == 0).any()


def test_compiled_parser_refuses_what_is_not_a_plain_number(tmp_path, parser):
    """Reason: inf, hex, '1e', '--1', '1.2.3', '1e5x' in a kept column must reach the checking path
    (and its error with the line), never be read as a number."""
    for bad in ("inf", "0x1p3", "1e", "--1", "1.2.3", "1e5x", "+", "."):
        p, a = _case(tmp_path / bad.replace(".", "d").replace("+", "p"))
        txt = Path(p).read_text().splitlines(keepends=True)
        toks = txt[11].split()
        toks[9] = bad
        txt[11] = " ".join(toks) + "\n"
        Path(p).write_text("".join(txt))
        with pytest.raises(DumpFormatError, match=r"snapshot 0 \(timestep 0\), line 12"):
            list(readers.iter_snapshots(p, names=readers.pair_columns("liggghts", cases.LIGGGHTS_KW)))


def test_more_rows_than_declared_is_named(tmp_path, parser):
    """Reason: the compiled path reads exactly the declared rows; an extra row must still be an
    error naming the snapshot, not the start of a bogus next snapshot."""
    p, a = _case(tmp_path)
    txt = Path(p).read_text().splitlines(keepends=True)
    txt.insert(9 + 5, txt[9 + 4])  # duplicate the last row of snapshot 0
    Path(p).write_text("".join(txt))
    with pytest.raises(DumpFormatError, match=r"snapshot 0 \(timestep 0\).*more data lines than declared"):
        list(readers.iter_snapshots(p))


def test_compiled_parser_agrees_with_float_on_random_spellings(parser):
    """Reason: seeded fuzz of the compiled grammar: 5000 random blocks of number-like tokens (0-22 integer
    and fraction digits, signs, exponents up to 330, blanks, tabs, CR, blank tail lines, 2 % garbage).
    Whatever it accepts must be bit-equal to Python's float(); whatever float() reads as finite it must accept."""
    if parser != "c":
        pytest.skip("tests the compiled parser itself; runs once")
    import ctypes
    import random

    lib = readers._COMPILED
    rng = random.Random(5)

    def token():
        if rng.random() < 0.02:
            return rng.choice(["nan", "inf", "1e", "--1", "1..2", "+", ".", "e5", "0x10", "1e+", "1.5e-3x"])
        t = rng.choice(["", "-", "+"]) + "".join(rng.choice("0123456789") for _ in range(rng.randint(0, 22)))
        if rng.random() < 0.7:
            t += "." + "".join(rng.choice("0123456789") for _ in range(rng.randint(0, 22)))
        if rng.random() < 0.4:
            t += rng.choice("eE") + rng.choice(["", "-", "+"]) + str(rng.randint(0, 330))
        return t

    accepted = 0
    for _ in range(5000):
        ncol, nrow = rng.randint(1, 4), rng.randint(1, 4)
        text = "\n".join(
            rng.choice([" ", "\t", "  "]).join(token() for _ in range(ncol)) + rng.choice(["", " ", "\r"])
            for _ in range(nrow)
        ) + rng.choice(["", "\n", "\n\n  "])
        buf = np.frombuffer(text.encode(), np.uint8).copy()
        rows = lib.fp_count_rows(buf.ctypes.data, len(buf))
        if rows == 0:
            continue
        out = np.empty((rows, ncol), order="F")
        got, bad, used = ctypes.c_int64(), ctypes.c_int64(), ctypes.c_int64()
        rc = lib.fp_parse_rows(
            buf.ctypes.data,
            len(buf),
            ncol,
            np.arange(ncol, dtype=np.int32).ctypes.data,
            rows,
            0,
            out.ctypes.data,
            ctypes.byref(got),
            ctypes.byref(bad),
            ctypes.byref(used),
        )
        try:
            ref = np.array([[float(t) for t in ln.split()] for ln in text.rstrip(" \t\r\n").split("\n")], dtype=float)
            ok = (
                ref.shape == (rows, ncol) and np.isfinite(ref).all() and not any(x in text for x in ("nan", "inf", "x"))
            )
        except ValueError:
            ok = False
        assert (rc == 0) == ok, (text, rc)
        if ok:
            assert np.array_equal(ref.view(np.int64), out.view(np.int64)), text
            accepted += 1
    assert accepted > 2000
