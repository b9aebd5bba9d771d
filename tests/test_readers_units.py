"""postproc.readers piece by piece, on dumps written out by hand: the exact values, columns, boxes and line
numbers read back, the exact error messages (file, snapshot, timestep, line and what is wrong), and the
parse path each kind of block takes (the module docstring's routing)."""

import ctypes
import json
import os

import numpy as np
import pytest

from postproc import readers
from postproc.geometry import Box
from postproc.readers import DumpFormatError


@pytest.fixture(params=["c", "pyarrow"])
def parser(request, monkeypatch):
    """Both fast paths: the compiled parser (built by `make setup`) and pyarrow's CSV reader."""
    if request.param == "c":
        assert readers._COMPILED is not None, "postproc/_fastparse.so is not built (run `make setup`)"
    else:
        monkeypatch.setattr(readers, "_COMPILED", None)
    return request.param


def header(timestep, count, cols="id x y", box=("0 10", "0 10", "-0.5 0.5"), flags="pp pp pp", item="ATOMS"):
    """The nine header lines of one snapshot, newline-terminated."""
    return (
        f"ITEM: TIMESTEP\n{timestep}\nITEM: NUMBER OF {item}\n{count}\nITEM: BOX BOUNDS {flags}\n"
        + "".join(b + "\n" for b in box)
        + f"ITEM: {item} {cols}\n"
    )


# three snapshots of 2, 3 and 1 rows of 'id x y' (timesteps 0, 100, 200): lines 1-11, 12-23, 24-33
ROWS = [
    ["1 0.5 1.25", "2 1.5 -2.75"],
    ["3 2.5 3.125", "4 -3.5 4.0625", "5 4.5 5.5"],
    ["6 9.75 -0.5"],
]
VALUES = [
    [[1, 0.5, 1.25], [2, 1.5, -2.75]],
    [[3, 2.5, 3.125], [4, -3.5, 4.0625], [5, 4.5, 5.5]],
    [[6, 9.75, -0.5]],
]


def three(rows=ROWS, counts=None, between="", eol="\n"):
    counts = counts or [len(r) for r in rows]
    return between.join(header(100 * k, counts[k]) + "".join(x + eol for x in r) for k, r in enumerate(rows))


def write(tmp_path, text, name="d.dump"):
    p = tmp_path / name
    p.write_bytes(text.encode() if isinstance(text, str) else text)
    return str(p)


def err(path, **kw) -> str:
    with pytest.raises(DumpFormatError) as ei:
        list(readers.iter_snapshots(path, **kw))
    return str(ei.value)


class Spy:
    """Count the calls of the parse paths (wrapping the real functions)."""

    NAMES = ("_parse_counted", "_parse_fast", "_parse_fast_compiled", "_parse_fast_pyarrow", "_parse_block")

    def __init__(self, monkeypatch):
        self.calls = {n: 0 for n in self.NAMES}
        for n in self.NAMES:
            real = getattr(readers, n)

            def wrapped(*a, _real=real, _n=n, **k):
                self.calls[_n] += 1
                return _real(*a, **k)

            monkeypatch.setattr(readers, n, wrapped)


# ----------------------------------------------------------------------------- small helpers
def test_where_names_file_snapshot_timestep_and_line():
    """Reason: every reader error starts with this location; its pieces appear only when known."""
    assert readers._where("f.dump") == "f.dump"
    assert readers._where("f.dump", 2) == "f.dump, snapshot 2"
    assert readers._where("f.dump", 0) == "f.dump, snapshot 0"
    assert readers._where("f.dump", 2, 7) == "f.dump, snapshot 2 (timestep 7)"
    assert readers._where("f.dump", 2, 0, 12) == "f.dump, snapshot 2 (timestep 0), line 12"
    assert readers._where("f.dump", None, 7, 12) == "f.dump, line 12"  # a timestep only with its snapshot
    assert readers._where("f.dump", line=3) == "f.dump, line 3"


def test_snapshot_where_and_col():
    """Reason: Snapshot.where(row) names the file line of a data row (first_line + row); col picks by name."""
    data = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    s = readers.Snapshot("f.dump", 1, 5, Box(np.zeros(3), np.ones(3)), ["a", "b"], data, 10)
    assert s.where() == "f.dump, snapshot 1 (timestep 5)"
    assert s.where(3) == "f.dump, snapshot 1 (timestep 5), line 13"
    assert s.where(np.int64(0)) == "f.dump, snapshot 1 (timestep 5), line 10"
    assert s.col("b").tolist() == [2.0, 4.0, 6.0] and s.col("a").tolist() == [1.0, 3.0, 5.0]


def test_first_token_and_header_integer():
    """Reason: a header integer is the first token, as digits or an integral float below 2**63."""
    assert readers._first_token(b"  12  x ") == b"12"
    assert readers._first_token(b"   ") == b"" and readers._first_token(b"") == b""
    h = readers._header_integer
    assert h(b"12") == 12 and h(b"12 extra") == 12 and h(b" -3") == -3 and h(b"0") == 0
    assert h(b"1e5") == 100000 and h(b"2.0") == 2 and h(b"4.0e18") == 4 * 10**18
    for bad in (b"2.5", b"nan", b"inf", b"-inf", b"ten", b"", b"  ", b"1e19", b"9.223372036854775808e18", b"1e400"):
        assert h(bad) is None, bad


def test_line_cursor_counts_lines_and_skips_blanks():
    """Reason: the cursor's byte offset and 1-based line number drive every line number in the errors."""
    cur = readers._Lines(b"\nabc\n\n  \nb c\nlast")
    assert (cur.pos, cur.line_no) == (0, 1)
    assert cur.readline() == b"" and (cur.pos, cur.line_no) == (1, 2)  # an empty first line
    assert cur.readline() == b"abc" and (cur.pos, cur.line_no) == (5, 3)
    assert cur.skip_blank() is True and (cur.pos, cur.line_no) == (9, 5)
    assert cur.readline() == b"b c" and (cur.pos, cur.line_no) == (13, 6)
    assert cur.skip_blank() is True and (cur.pos, cur.line_no) == (13, 6)
    assert cur.readline() == b"last" and cur.line_no == 7  # no final newline
    assert cur.readline() is None and cur.line_no == 7
    assert cur.skip_blank() is False and cur.line_no == 7
    cur = readers._Lines(b"\nx")
    assert cur.skip_blank() is True and (cur.pos, cur.line_no) == (1, 2)
    cur = readers._Lines(b"x\n\n \n")
    assert cur.readline() == b"x" and (cur.pos, cur.line_no) == (2, 2)
    assert cur.skip_blank() is False and (cur.pos, cur.line_no) == (5, 4)
    assert cur.readline() is None and cur.skip_blank() is False and cur.line_no == 4


def test_slots_map_kept_columns_to_output_columns():
    """Reason: the compiled parser writes field k to output column slot[k], or skips it (-1)."""
    s = readers._slots(5, [0, 2, 4])
    assert s.dtype == np.int32 and s.tolist() == [0, -1, 1, -1, 2]
    assert readers._slots(3, []).tolist() == [-1, -1, -1]


# ----------------------------------------------------------------------------- layouts and meta.json
def test_pair_columns_of_every_layout():
    """Reason: the column names of each layout, written out from the module docstring's definitions."""
    lammps = ["id_i", "id_j", "dx", "dy", "dz", "fnx", "fny", "fnz", "ftx", "fty", "ftz"]
    assert readers.pair_columns("lammps") == lammps
    assert readers.pair_columns("lammps", columns=["id_j", "fx", "id_i"]) == ["id_j", "fx", "id_i"]
    fcf = ["xi", "yi", "zi", "xj", "yj", "zj", "id_i", "id_j", "periodic", "fx", "fy", "fz", "delta"]
    assert readers.pair_columns("fcf") == fcf
    assert readers.pair_columns("fcf", keywords=["id"], history_size=7) == fcf  # fcf has fixed keywords
    default = [
        "xi",
        "yi",
        "zi",
        "xj",
        "yj",
        "zj",
        "vxi",
        "vyi",
        "vzi",
        "vxj",
        "vyj",
        "vzj",
        "id_i",
        "id_j",
        "periodic",
    ] + ["fx", "fy", "fz", "tqx", "tqy", "tqz", "hist0", "hist1", "hist2", "area"]
    assert readers.pair_columns("liggghts") == default
    assert readers.liggghts_pair_columns(None) == default and readers.liggghts_pair_columns([]) == default
    assert readers.pair_columns("liggghts", ["history"]) == ["hist0", "hist1", "hist2"]  # 3 by default
    assert readers.liggghts_pair_columns(["history"]) == ["hist0", "hist1", "hist2"]
    assert readers.pair_columns("liggghts", ["history", "id"], history_size=2) == [
        "id_i",
        "id_j",
        "periodic",
        "hist0",
        "hist1",
    ]
    assert readers.liggghts_pair_columns(["delta", "history", "id"], history_size=5) == (
        ["id_i", "id_j", "periodic"] + [f"hist{m}" for m in range(5)] + ["delta"]
    )


def test_pair_columns_errors_name_what_is_wrong():
    """Reason: a wrong layout, keyword or LAMMPS column list is refused with the offending names."""
    with pytest.raises(ValueError) as ei:
        readers.pair_columns("yade")
    assert str(ei.value) == "unknown layout 'yade'; choose one of ('liggghts', 'lammps', 'fcf')"
    with pytest.raises(ValueError, match="unknown layout 'LAMMPS'"):
        readers.pair_columns("LAMMPS")
    with pytest.raises(ValueError) as ei:
        readers.pair_columns("lammps", columns=["id_i", "fx"])
    assert str(ei.value) == "lammps pair_columns lacks ['id_j']"
    with pytest.raises(ValueError) as ei:
        readers.pair_columns("lammps", columns=["fx"])
    assert str(ei.value) == "lammps pair_columns lacks ['id_i', 'id_j']"
    with pytest.raises(ValueError) as ei:
        readers.pair_columns("liggghts", ["pos", "forces"])
    known = (
        "['contactArea', 'contactPoint', 'delta', 'force', 'force_normal', 'force_tangential', 'heatFlux', "
        "'history', 'id', 'ms_id', 'pos', 'torque', 'torque_normal', 'torque_tangential', 'vel']"
    )
    assert str(ei.value) == f"unknown compute pair/gran/local keyword(s) ['forces']; known: {known}"


def test_read_meta(tmp_path, monkeypatch):
    """Reason: meta.json beside the dump; the deck's facts nested under deck_meta fill missing keys only;
    a list delivered as a JSON string is decoded; bad JSON names the file (and the key)."""
    d = tmp_path / "run"
    d.mkdir()
    dump = d / "pairs.dump"
    assert readers.read_meta(dump) == {}
    (d / "meta.json").write_text('{"mu": 0.5, "pair_columns": ["id_i", "id_j"]}')
    assert readers.read_meta(dump) == {"mu": 0.5, "pair_columns": ["id_i", "id_j"]}
    monkeypatch.chdir(d)
    assert readers.read_meta("pairs.dump")["mu"] == 0.5  # a relative dump path
    (d / "meta.json").write_text(
        '{"mu": 0.5, "deck_meta": {"mu": 0.9, "dimension": 2, "pair_keywords": "[\\"pos\\", \\"id\\"]"}}'
    )
    m = readers.read_meta(dump)
    assert m["mu"] == 0.5 and m["dimension"] == 2 and m["pair_keywords"] == ["pos", "id"]
    assert m["deck_meta"]["mu"] == 0.9
    (d / "meta.json").write_text('{"pair_columns": "[\\"id_i\\", \\"id_j\\"]"}')
    assert readers.read_meta(dump) == {"pair_columns": ["id_i", "id_j"]}
    (d / "meta.json").write_text('{"deck_meta": null, "dimension": 3}')
    assert readers.read_meta(dump) == {"deck_meta": None, "dimension": 3}
    meta = str((d / "meta.json").resolve())
    for key in ("pair_keywords", "pair_columns"):
        (d / "meta.json").write_text(json.dumps({key: "[pos"}))
        with pytest.raises(DumpFormatError) as ei:
            readers.read_meta(dump)
        assert str(ei.value).startswith(f"{meta}: key '{key}' is not a JSON list (")
    (d / "meta.json").write_text("{mu: 0.5")
    with pytest.raises(DumpFormatError) as ei:
        readers.read_meta(dump)
    assert str(ei.value).startswith(f"{meta}: invalid JSON (")


def test_compiled_parser_declarations_and_switch(monkeypatch):
    """Reason: the ctypes prototypes must match _fastparse.c (fp_count_rows(const char *, int64_t) -> int64_t;
    fp_parse_rows(const char *, int64_t, int32_t, const int32_t *, int64_t, int32_t, double *, int64_t *,
    int64_t *, int64_t *) -> int); POSTPROC_PARSER=pyarrow skips the library, =c requires it."""
    p, i64, i32 = ctypes.c_void_p, ctypes.c_int64, ctypes.c_int32

    class Fn:
        argtypes = restype = "unset"

    class Lib:
        fp_count_rows, fp_parse_rows = Fn(), Fn()

    lib = Lib()
    readers._declare(lib)
    assert lib.fp_count_rows.argtypes == [p, i64] and lib.fp_count_rows.restype is i64
    assert lib.fp_parse_rows.argtypes == [p, i64, i32, p, i64, i32, p, p, p, p]
    assert lib.fp_parse_rows.restype is ctypes.c_int
    monkeypatch.setenv("POSTPROC_PARSER", "pyarrow")
    assert readers._load_compiled() is None
    monkeypatch.setenv("POSTPROC_PARSER", "c")
    lib = readers._load_compiled()
    assert lib is not None and lib.fp_count_rows.restype is i64
    assert lib.fp_parse_rows.argtypes == [p, i64, i32, p, i64, i32, p, p, p, p]
    buf = b"1 2\n3 4\n\n"
    assert lib.fp_count_rows(buf, len(buf)) == 2
    monkeypatch.setenv("POSTPROC_PARSER", "fortran")
    with pytest.raises(ValueError, match="POSTPROC_PARSER='fortran'"):
        readers._load_compiled()


def test_parse_threads_switch(monkeypatch):
    """Reason: pyarrow's thread pool only with more than one usable CPU; POSTPROC_PARSE_THREADS overrides."""
    monkeypatch.setenv("POSTPROC_PARSE_THREADS", "0")
    assert readers._parse_threads() is False
    monkeypatch.setenv("POSTPROC_PARSE_THREADS", "1")
    assert readers._parse_threads() is True
    monkeypatch.delenv("POSTPROC_PARSE_THREADS")
    for cpus, want in ((1, False), (2, True), (3, True)):
        monkeypatch.setattr(os, "sched_getaffinity", lambda _pid, _n=cpus: set(range(_n)), raising=False)
        assert readers._parse_threads() is want

    def no_affinity(_pid):
        raise OSError("not here")

    monkeypatch.setattr(os, "sched_getaffinity", no_affinity, raising=False)
    for cpus, want in ((None, False), (1, False), (2, True), (3, True)):
        monkeypatch.setattr(os, "cpu_count", lambda _n=cpus: _n)
        assert readers._parse_threads() is want


# ----------------------------------------------------------------------------- headers
def test_header_fields_and_boxes(tmp_path, parser):
    """Reason: timestep, columns, box bounds, periodicity and tilt read from the header (triclinic bounding
    box converted: lo_x = xlo_bound - min(0, xy, xz, xy + xz), hi_x = xhi_bound - max(...))."""
    text = header(7, 1, cols="id x y", flags="pp ff pp") + "1 2 3\n"
    text += header(8, 1, cols="id x y", box=("0 10 1", "0 10 0", "0 1 0"), flags="xy xz yz pp pp ff") + "1 2 3\n"
    text += header(9, 1, cols="id x y", box=("0 10 -2", "1 10 0.5", "0 1 -1"), flags="xy xz yz pp pp pp") + "1 2 3\n"
    s = list(readers.iter_snapshots(write(tmp_path, text)))
    assert [x.timestep for x in s] == [7, 8, 9] and [x.index for x in s] == [0, 1, 2]
    assert s[0].columns == ["id", "x", "y"]
    b = s[0].box
    assert b.lo.tolist() == [0, 0, -0.5] and b.hi.tolist() == [10, 10, 0.5] and b.periodic.tolist() == [1, 0, 1]
    assert (b.xy, b.xz, b.yz) == (0, 0, 0)
    b = s[1].box
    assert b.lo.tolist() == [0, 0, 0] and b.hi.tolist() == [9, 10, 1] and (b.xy, b.xz, b.yz) == (1, 0, 0)
    assert b.periodic.tolist() == [1, 1, 0]
    b = s[2].box  # xy = -2, xz = 0.5, yz = -1: lo_x = 0 + 2, hi_x = 10 - 0.5, lo_y = 1 + 1, hi_y = 10
    assert b.lo.tolist() == [2, 2, 0] and b.hi.tolist() == [9.5, 10, 1] and (b.xy, b.xz, b.yz) == (-2, 0.5, -1)


def test_orthogonal_box_line_reads_two_numbers(tmp_path, parser):
    """Reason: an orthogonal BOX BOUNDS line holds lo hi; a third token is not read (a triclinic one needs
    three, and fewer is an error naming the line)."""
    text = header(0, 1, box=("0 10 junk", "0 10 nan", "0 0.5")) + "1 2 3\n"
    (s,) = readers.iter_snapshots(write(tmp_path, text))
    assert s.box.lo.tolist() == [0, 0, 0] and s.box.hi.tolist() == [10, 10, 0.5]
    p = write(tmp_path, header(0, 1, box=("0 10 1", "0 10", "0 1 0"), flags="xy xz yz pp pp pp") + "1 2 3\n", "t")
    assert err(p) == f"{p}, snapshot 0 (timestep 0), line 7: bad box bounds line b'0 10'"


def _edit(text, line_no, new):
    lines = text.split("\n")
    lines[line_no - 1] = new
    return "\n".join(lines)


LONG = "Z" * 70
FOUND = repr(b"Z" * 60)  # the messages quote at most 60 bytes of the line


@pytest.mark.parametrize(
    "line,new,message",
    [
        (1, "ITEM: TIME", "snapshot 0, line 1: expected 'ITEM: TIMESTEP', found b'ITEM: TIME'"),
        (1, LONG, f"snapshot 0, line 1: expected 'ITEM: TIMESTEP', found {FOUND}"),
        (13, "inf", "snapshot 1, line 13: bad timestep"),
        (13, "", "snapshot 1, line 13: bad timestep"),
        (14, LONG, f"snapshot 1 (timestep 100), line 14: expected 'ITEM: NUMBER OF ...', found {FOUND}"),
        (15, "2.5", "snapshot 1 (timestep 100), line 15: bad count (a row count must be an integer >= 0)"),
        (15, "-1", "snapshot 1 (timestep 100), line 15: bad count (a row count must be an integer >= 0)"),
        (16, LONG, f"snapshot 1 (timestep 100), line 16: expected 'ITEM: BOX BOUNDS', found {FOUND}"),
        (17, "0", "snapshot 1 (timestep 100), line 17: bad box bounds line b'0'"),
        (18, "0 " + LONG, f"snapshot 1 (timestep 100), line 18: bad box bounds line {repr(b'0 ' + b'Z' * 58)}"),
        (19, "x 1", "snapshot 1 (timestep 100), line 19: bad box bounds line b'x 1'"),
        (
            17,
            "50 -50",
            "snapshot 1 (timestep 100), line 17: inverted box along x: lo 50, hi -50 (a box edge must have hi > lo)",
        ),
        (
            18,
            "3 3",
            "snapshot 1 (timestep 100), line 18: zero-width box along y: lo 3, hi 3 (a box edge must have hi > lo)",
        ),
        (
            19,
            "0.5 -0.25",
            "snapshot 1 (timestep 100), line 19: inverted box along z: lo 0.5, hi -0.25 (a box edge must have hi > lo)",
        ),
        (17, "-50 nan", "snapshot 1 (timestep 100), line 17: non-finite x box bounds [-50.0, nan]"),
        (19, "-inf 1", "snapshot 1 (timestep 100), line 19: non-finite z box bounds [-inf, 1.0]"),
        (
            20,
            "ITEM: COLUMNS id x y",
            "snapshot 1 (timestep 100), line 20: expected 'ITEM: ATOMS' or "
            "'ITEM: ENTRIES', found b'ITEM: COLUMNS id x y'",
        ),
        (20, LONG, f"snapshot 1 (timestep 100), line 20: expected 'ITEM: ATOMS' or 'ITEM: ENTRIES', found {FOUND}"),
    ],
)
def test_bad_header_line_is_named(tmp_path, parser, line, new, message):
    """Reason: each malformed header line of the second snapshot is refused naming file, snapshot,
    timestep (once read) and line, and quoting what was found."""
    p = write(tmp_path, _edit(three(), line, new))
    assert err(p) == f"{p}, {message}"


def test_tilted_box_with_non_finite_tilt_is_refused(tmp_path, parser):
    """Reason: the tilt factor is a box bound too; a NaN tilt would shift every wrapped image."""
    p = write(tmp_path, header(3, 1, box=("0 10 nan", "0 10 0", "0 1 0"), flags="xy xz yz pp pp pp") + "1 2 3\n")
    assert err(p) == f"{p}, snapshot 0 (timestep 3), line 6: non-finite x box bounds [0.0, 10.0, nan]"


@pytest.mark.parametrize(
    "cut,message",
    [
        (1, "snapshot 0, line 1: bad timestep"),  # the file ends after 'ITEM: TIMESTEP'
        (2, "snapshot 0 (timestep 0), line 2: expected 'ITEM: NUMBER OF ...', found b''"),
        (4, "snapshot 0 (timestep 0), line 4: expected 'ITEM: BOX BOUNDS', found b''"),
        (5, "snapshot 0 (timestep 0), line 6: bad box bounds line b''"),
        (8, "snapshot 0 (timestep 0), line 8: expected 'ITEM: ATOMS' or 'ITEM: ENTRIES', found b''"),
    ],
)
def test_header_cut_short_is_named(tmp_path, parser, cut, message):
    """Reason: a file that ends inside a header is refused naming the line where the next item was due."""
    lines = header(0, 1).split("\n")[:cut]
    p = write(tmp_path, "\n".join(lines) + "\n")
    assert err(p) == f"{p}, {message}"


# ----------------------------------------------------------------------------- data blocks
def _check_three(snaps, path, first_lines=(10, 21, 33)):
    assert [s.index for s in snaps] == [0, 1, 2]
    assert [s.timestep for s in snaps] == [0, 100, 200]
    assert [s.first_line for s in snaps] == list(first_lines)
    for s, v in zip(snaps, VALUES):
        assert s.path == path and s.columns == ["id", "x", "y"]
        assert s.data.dtype == np.float64 and s.data.tolist() == v
        assert s.box.hi.tolist() == [10, 10, 0.5]


@pytest.mark.parametrize("trust", [True, False])
def test_snapshots_values_and_first_lines(tmp_path, parser, trust):
    """Reason: three snapshots of 2, 3 and 1 rows read back value for value, each with its 1-based first data
    line (header 9 lines: 10, 10 + 2 + 9 = 21, 21 + 3 + 9 = 33), with the count trusted or not."""
    p = write(tmp_path, three())
    _check_three(list(readers.iter_snapshots(p, trust_count=trust)), p)
    assert [s.timestep for s in readers.open_dumps([p, p], trust_count=trust)] == [0, 100, 200] * 2


def test_blank_lines_between_and_after_snapshots(tmp_path, parser):
    """Reason: blank lines (and blanks) between snapshots and at the end shift the later line numbers."""
    p = write(tmp_path, three(between="\n  \n") + "\n\n")
    _check_three(list(readers.iter_snapshots(p)), p, first_lines=(10, 23, 37))
    p = write(tmp_path, three(between="\n  \n") + "\n\n", "f.dump")
    _check_three(list(readers.iter_snapshots(p, trust_count=False)), p, first_lines=(10, 23, 37))


def test_crlf_tabs_and_trailing_blanks(tmp_path, parser):
    """Reason: CRLF line ends, tabs and runs of blanks between fields, trailing blanks and no final newline
    all read the same values (through the fast paths or the checking path)."""
    for sep, eol, tail in (
        (" ", "\r\n", ""),
        ("\t", "\n", "\n"),
        ("  ", "\n", "\n"),
        (" ", " \n", ""),
        (" ", "\n", ""),
    ):
        rows = [[r.replace(" ", sep) for r in snap] for snap in ROWS]
        text = three(rows=rows, eol=eol)
        text = text[: -len(eol)] + tail if tail == "" else text
        p = write(tmp_path, text, f"d{len(sep)}{len(eol)}{len(tail)}{sep == chr(9)}.dump")
        _check_three(list(readers.iter_snapshots(p)), p)
        _check_three(list(readers.iter_snapshots(p, trust_count=False)), p)


def test_empty_and_blank_files(tmp_path, parser):
    """Reason: an empty file is an error naming it; a file of blank lines holds no snapshot."""
    p = write(tmp_path, "")
    assert err(p) == f"{p}: empty file"
    assert list(readers.iter_snapshots(write(tmp_path, "\n", "one.dump"))) == []
    assert list(readers.iter_snapshots(write(tmp_path, " \n\n", "two.dump"))) == []


def test_snapshot_of_zero_rows(tmp_path, parser):
    """Reason: a snapshot with no rows (count 0) between two others yields an empty (0, k) block and the
    next snapshot starts where it should."""
    rows = [ROWS[0], [], ROWS[2]]
    for trust in (True, False):
        p = write(tmp_path, three(rows=rows), f"z{trust}.dump")
        s = list(readers.iter_snapshots(p, trust_count=trust))
        assert [x.timestep for x in s] == [0, 100, 200] and [x.index for x in s] == [0, 1, 2]
        assert [x.first_line for x in s] == [10, 21, 30]
        assert s[1].data.shape == (0, 3) and s[1].columns == ["id", "x", "y"]
        assert s[0].data.tolist() == VALUES[0] and s[2].data.tolist() == VALUES[2]
    p = write(tmp_path, header(5, 0) + "\n\n" + header(6, 1) + "1 2 3\n", "blank.dump")
    s = list(readers.iter_snapshots(p))
    assert [x.first_line for x in s] == [10, 21] and s[1].data.tolist() == [[1, 2, 3]]
    p = write(tmp_path, header(5, 0), "last.dump")
    (s,) = readers.iter_snapshots(p)
    assert s.data.shape == (0, 3)


def test_names_n_columns_and_use(tmp_path, parser):
    """Reason: names replace the header's; n_columns without names uses the header's names only when their
    number matches (else c0, c1, ...); use parses a subset in file order plus the last column."""
    text = header(0, 2, cols="c_1[1] c_1[2] c_1[3] c_1[4]") + "1 2 3 4\n5 6 7 8\n"
    text += header(1, 1, cols="c_1[1] c_1[2] c_1[3] c_1[4]") + "9 10 11 12\n"
    p = write(tmp_path, text)
    s = list(readers.iter_snapshots(p, names=["a", "b", "c", "d"]))
    assert s[0].columns == ["a", "b", "c", "d"] and s[1].data.tolist() == [[9, 10, 11, 12]]
    s = list(readers.iter_snapshots(p, names=("a", "b", "c", "d"), n_columns=4, use=["c", "a"]))
    assert s[0].columns == ["a", "c", "d"] and s[0].data.tolist() == [[1, 3, 4], [5, 7, 8]]
    assert s[1].columns == ["a", "c", "d"] and s[1].data.tolist() == [[9, 11, 12]]
    (s0, _) = readers.iter_snapshots(p, names=["a", "b", "c", "d"], use=["d"])
    assert s0.columns == ["d"] and s0.data.tolist() == [[4], [8]]
    (s0, _) = readers.iter_snapshots(p, names=["a", "b", "c", "d"], use=["b"])
    assert s0.columns == ["b", "d"] and s0.data.tolist() == [[2, 4], [6, 8]]
    (s0, _) = readers.iter_snapshots(p, names=["a", "b", "c", "d"], use=[])
    assert s0.columns == ["d"]
    (s0, _) = readers.iter_snapshots(p, n_columns=4)
    assert s0.columns == ["c_1[1]", "c_1[2]", "c_1[3]", "c_1[4]"]
    (s0, _) = readers.open_dumps([p], n_columns=4, names=list("abcd"), use=["a"])
    assert s0.columns == ["a", "d"] and s0.data.tolist() == [[1, 4], [5, 8]]
    q = write(tmp_path, header(0, 2, cols="id x") + "1 2 3\n4 5 6\n", "short.dump")
    (s0,) = readers.iter_snapshots(q, n_columns=3)
    assert s0.columns == ["c0", "c1", "c2"] and s0.data.tolist() == [[1, 2, 3], [4, 5, 6]]
    (s0,) = readers.open_dumps([q], n_columns=3, use=["c1"])
    assert s0.columns == ["c1", "c2"]
    with pytest.raises(ValueError) as ei:
        list(readers.iter_snapshots(p, names=["a", "b"], n_columns=3))
    assert str(ei.value) == f"{p}: 2 names for 3 columns"


@pytest.mark.parametrize("trust", [True, False])
def test_fast_paths_give_column_major_blocks(tmp_path, parser, trust):
    """Reason: the fast paths return column-major blocks (each column contiguous, as the module says)."""
    p = write(tmp_path, three())
    s = list(readers.iter_snapshots(p, trust_count=trust))
    assert s[1].data.shape == (3, 3) and s[1].data.flags.f_contiguous


# ----------------------------------------------------------------------------- counts
def test_count_beyond_the_file_is_refused_before_reading(tmp_path, parser):
    """Reason: each row holds ncol fields of at least one character plus a separator, so the rest of the file
    (B bytes, + 1 for a missing final newline) holds at most (B + 1) // (2 ncol) rows; more is refused."""
    p = write(tmp_path, header(4, 3, cols="a b c") + "1 2 3\n")  # 6 bytes: at most 7 // 6 = 1 row
    assert err(p) == (
        f"{p}, snapshot 0 (timestep 4), line 4: header declares 3 rows of 3 columns, but the rest of the "
        "file (6 bytes) holds at most 1 (truncated file or corrupt count)"
    )
    p = write(tmp_path, header(4, 3, cols="a") + "1\n2\n", "one.dump")  # 4 bytes: at most 5 // 2 = 2
    assert err(p).endswith(
        "header declares 3 rows of 1 columns, but the rest of the file (4 bytes) holds at most 2 "
        "(truncated file or corrupt count)"
    )
    p = write(tmp_path, header(4, 1, cols="a"), "none.dump")  # 0 bytes: at most 1 // 2 = 0
    assert err(p).endswith(
        "header declares 1 rows of 1 columns, but the rest of the file (0 bytes) holds at most 0 "
        "(truncated file or corrupt count)"
    )
    for text, rows in (("1\n2\n", [[1], [2]]), ("1\n2", [[1], [2]]), ("1 2\n3 4", [[1, 2], [3, 4]])):
        cols = "a" if len(rows[0]) == 1 else "a b"
        (s,) = readers.iter_snapshots(write(tmp_path, header(4, 2, cols=cols) + text, "ok.dump"))
        assert s.data.tolist() == rows


def test_untrusted_count_is_ignored_even_when_huge(tmp_path, parser):
    """Reason: with trust_count=False (Force Chain Finder files) the count is not read at all, so a corrupt
    10^12 neither is refused nor sizes any allocation."""
    text = header(0, 10**12, cols="a b") + "1 2\n3 4\n" + header(1, 0, cols="a b") + "5 6\n"
    s = list(readers.iter_snapshots(write(tmp_path, text), trust_count=False))
    assert [x.data.tolist() for x in s] == [[[1, 2], [3, 4]], [[5, 6]]] and [x.first_line for x in s] == [10, 21]
    s = list(readers.open_dumps([write(tmp_path, text, "b.dump")], trust_count=False))
    assert len(s) == 2


@pytest.mark.parametrize("which", [0, 1, 2])
def test_truncated_or_overlong_snapshot_is_named(tmp_path, parser, which):
    """Reason: a row count that differs from the rows present is refused, naming the snapshot and the line
    after its last data row (first + rows), in the first, a middle or the last snapshot."""
    counts = [2, 3, 1]
    firsts = [10, 21, 33]
    counts[which] += 1
    p = write(tmp_path, three(counts=counts[:]))
    n = len(ROWS[which])
    if which < 2:  # a larger count that the rest of the file could still hold
        assert err(p) == (
            f"{p}, snapshot {which} (timestep {100 * which}), line {firsts[which] + n}: truncated snapshot: "
            f"header declares {n + 1} rows, found {n}"
        )
        assert err(p, names=["a", "b", "c"]) == err(p)
    counts[which] -= 2
    p = write(tmp_path, three(counts=counts), "less.dump")
    assert err(p) == (
        f"{p}, snapshot {which} (timestep {100 * which}), line {firsts[which] + n}: more data lines than declared: "
        f"header declares {n - 1} rows, found {n}"
    )
    assert len(list(readers.iter_snapshots(p, trust_count=False))) == 3
    with pytest.raises(DumpFormatError, match="more data lines than declared"):
        list(readers.open_dumps([p]))


# ----------------------------------------------------------------------------- bad values
@pytest.mark.parametrize("sep", [" ", "\t"])
@pytest.mark.parametrize(
    "row,message",
    [
        ("3 2.5", "expected 3 columns, found 2"),
        ("3 2.5 1 7", "expected 3 columns, found 4"),
        ("3 2.5 abc", "non-numeric value 'abc'"),
        ("3 x\xe9 1", "non-numeric value 'x\xe9'"),
        ("3 nan 1", "non-finite value 'nan'"),
        ("3 1 -inf", "non-finite value '-inf'"),
        ("3 1e999 1", "non-finite value '1e999'"),
    ],
)
def test_bad_data_row_is_named(tmp_path, parser, sep, row, message):
    """Reason: a bad field in the second snapshot's first row (line 21) is named with its line and what is
    wrong, whatever the separator, with the count trusted or not."""
    rows = [ROWS[0], [row.replace(" ", sep)] + ROWS[1][1:], ROWS[2]]
    p = write(tmp_path, three(rows=rows))
    want = f"{p}, snapshot 1 (timestep 100), line 21: {message}"
    assert err(p) == want
    assert err(p, trust_count=False) == want
    assert err(p, use=["x"]) == want


def test_blank_line_inside_a_block_is_named(tmp_path, parser):
    """Reason: an empty line among the rows is a row of no fields, named by its line."""
    rows = [ROWS[0], [ROWS[1][0], "", ROWS[1][1]], ROWS[2]]
    p = write(tmp_path, three(rows=rows, counts=[2, 3, 1]))
    assert err(p) == f"{p}, snapshot 1 (timestep 100), line 22: expected 3 columns, found 0"
    assert err(p, trust_count=False) == f"{p}, snapshot 1 (timestep 100), line 22: expected 3 columns, found 0"


# ----------------------------------------------------------------------------- routing
def test_routing_compiled(tmp_path, monkeypatch):
    """Reason: with the compiled parser a counted well-formed block is read by _parse_counted alone, an
    untrusted one by the compiled fast path, and a block it doubts goes straight to the checking path."""
    if readers._COMPILED is None:
        pytest.fail("postproc/_fastparse.so is not built (run `make setup`)")
    p = write(tmp_path, three(between="\n \n") + "\n")
    spy = Spy(monkeypatch)
    _check_three(list(readers.iter_snapshots(p)), p, first_lines=(10, 23, 37))
    assert spy.calls == {n: (3 if n == "_parse_counted" else 0) for n in Spy.NAMES}
    spy = Spy(monkeypatch)
    _check_three(list(readers.iter_snapshots(p, trust_count=False)), p, first_lines=(10, 23, 37))
    assert spy.calls == {
        "_parse_counted": 0,
        "_parse_fast": 3,
        "_parse_fast_compiled": 3,
        "_parse_fast_pyarrow": 0,
        "_parse_block": 0,
    }
    for k, counts in enumerate(([1, 3, 1], [2, 2, 1])):  # one row more than declared, in snapshot 0 or 1
        q = write(tmp_path, three(counts=counts), f"more{k}.dump")
        spy = Spy(monkeypatch)
        with pytest.raises(DumpFormatError, match=f"snapshot {k} .*more data lines than declared"):
            list(readers.iter_snapshots(q))
        assert spy.calls["_parse_fast"] == 0 and spy.calls["_parse_block"] == 0 and spy.calls["_parse_counted"] == 1 + k


def test_routing_pyarrow(tmp_path, monkeypatch):
    """Reason: without the compiled parser pyarrow reads every well-formed single-space block (with blank lines
    after it too), and only what it refuses (tabs) reaches the checking path."""
    monkeypatch.setattr(readers, "_COMPILED", None)
    p = write(tmp_path, three(between="\n \n") + "\n")
    for trust in (True, False):
        spy = Spy(monkeypatch)
        _check_three(list(readers.iter_snapshots(p, trust_count=trust)), p, first_lines=(10, 23, 37))
        assert spy.calls == {
            "_parse_counted": 0,
            "_parse_fast": 3,
            "_parse_fast_compiled": 0,
            "_parse_fast_pyarrow": 3,
            "_parse_block": 0,
        }
    for eol in (" \n", " \r\n", "\r\n"):  # a trailing blank on every row (the engines write one), CRLF
        q = write(tmp_path, three(between="\n", eol=eol), f"eol{len(eol)}.dump")
        spy = Spy(monkeypatch)
        _check_three(list(readers.iter_snapshots(q)), q, first_lines=(10, 22, 35))
        assert spy.calls["_parse_fast_pyarrow"] == 3 and spy.calls["_parse_block"] == 0, eol
    q = write(tmp_path, three(rows=[[r.replace(" ", "\t") for r in s] for s in ROWS]), "tabs.dump")
    spy = Spy(monkeypatch)
    _check_three(list(readers.iter_snapshots(q)), q)
    assert spy.calls["_parse_fast_pyarrow"] == 3 and spy.calls["_parse_block"] == 3


# ----------------------------------------------------------------------------- the fast paths, called directly
class Mapped:
    """A file of ``prefix + block`` memory-mapped as the readers map a dump (mmap and pyarrow's map)."""

    def __init__(self, tmp_path, block: bytes, prefix: bytes = b"HEADER\n"):
        self.path = tmp_path / "block.bin"
        self.path.write_bytes(prefix + block)
        self.pos, self.end = len(prefix), len(prefix) + len(block)

    def __enter__(self):
        import mmap

        import pyarrow as pa

        self.fh = open(self.path, "rb")
        self.mm = mmap.mmap(self.fh.fileno(), 0, access=mmap.ACCESS_READ)
        self.amap = pa.memory_map(str(self.path))
        return self

    def __exit__(self, *exc):
        self.amap.close()
        self.mm.close()
        self.fh.close()


@pytest.mark.parametrize(
    "block,keep,rows,newlines",
    [
        (b"1 2 3\n4 5 6\n", [0, 1, 2], [[1, 2, 3], [4, 5, 6]], 2),
        (b"1 2 3\n4 5 6", [0, 2], [[1, 3], [4, 6]], 1),  # no final newline
        (b"1 2 3 \n4 5 6 \n\n  \n", [1, 2], [[2, 3], [5, 6]], 4),  # trailing blanks, blank lines after
        (b"7 8 9\n", [2], [[9]], 1),
    ],
)
def test_fast_paths_directly(tmp_path, block, keep, rows, newlines):
    """Reason: each fast path returns the kept columns (column-major), the row count and the newlines of the
    block (rows - 1 + those after the last row), which place the next snapshot's line numbers."""
    with Mapped(tmp_path, block) as m:
        data, n_rows, n_nl = readers._parse_fast_pyarrow(m.mm, m.amap, m.pos, m.end, 3, keep)
        assert data.tolist() == rows and n_rows == len(rows) and n_nl == newlines
        assert data.flags.f_contiguous and data.dtype == np.float64
        data, n_rows, n_nl = readers._parse_fast_compiled(m.mm, m.pos, m.end, 3, keep)
        assert data.tolist() == rows and n_rows == len(rows) and n_nl == newlines and data.flags.f_contiguous
        data, stop = readers._parse_counted(m.mm, m.pos, 3, keep, len(rows))
        assert data.tolist() == rows and data.flags.f_contiguous
        assert stop == m.end  # the rows reach the end of the file: the whole rest is consumed


@pytest.mark.parametrize(
    "block",
    [
        b"",
        b"\n\n  \n",
        b"1 2 3\n4 5\n",
        b"1 2 3\n4 5 6 7\n",
        b"1 2 x\n",
        b"1 nan 3\n",
        b"1 inf 3\n",
        b"1 2 3\n\n4 5 6\n",
    ],
)
def test_fast_paths_refuse_what_is_not_plainly_well_formed(tmp_path, block):
    """Reason: no block, blank lines only, a short or long row, a non-number, a NaN or infinity, a blank line
    inside: the fast paths answer None (the checking path then names the line)."""
    with Mapped(tmp_path, block) as m:
        assert readers._parse_fast_pyarrow(m.mm, m.amap, m.pos, m.end, 3, [0, 1, 2]) is None
        assert readers._parse_fast_compiled(m.mm, m.pos, m.end, 3, [0, 1, 2]) is None
        if block.strip():
            assert readers._parse_counted(m.mm, m.pos, 3, [0, 1, 2], block.strip().count(b"\n") + 1) is None


@pytest.mark.parametrize(
    "after,stop",
    [(b"", 8), (b"\n\nITEM: TIMESTEP\n5\n", 8), (b"ITEM: TIMESTEP\n", 8), (b" \t\r\nITEM: TIMESTEP", 8)],
)
def test_counted_rows_end_at_blanks_then_next_snapshot(tmp_path, after, stop):
    """Reason: the counted compiled parse reads exactly the declared rows and returns the offset past the
    last row's newline (here 7 + 8), provided only blanks follow up to ITEM: TIMESTEP at a line start."""
    with Mapped(tmp_path, b"1 2\n3 4\n" + after) as m:
        data, got = readers._parse_counted(m.mm, m.pos, 2, [0, 1], 2)
        assert data.tolist() == [[1, 2], [3, 4]] and got == m.pos + stop
        assert readers._parse_counted(m.mm, m.pos, 2, [1], 1) is None  # a data row follows the first
    for after in (b"  ITEM: TIMESTEP\n", b"5 6\n", b"\nITEM: TIMESTE", b"\nITEM: ATOMS\n"):
        with Mapped(tmp_path, b"1 2\n3 4\n" + after) as m:
            assert readers._parse_counted(m.mm, m.pos, 2, [0, 1], 2) is None, after


def test_pyarrow_block_of_several_chunks(tmp_path):
    """Reason: pyarrow splits a block of more than 4 MiB (block_size 1 << 22) into chunks; they must land
    one after the other (450000 rows 'i i.5 2i', about 10 MB, three chunks)."""
    n = 450_000
    block = "".join(f"{i} {i}.5 {2 * i}\n" for i in range(n)).encode()
    with Mapped(tmp_path, block) as m:
        data, n_rows, n_nl = readers._parse_fast_pyarrow(m.mm, m.amap, m.pos, m.end, 3, [0, 2])
    i = np.arange(n, dtype=float)
    assert n_rows == n and n_nl == n
    assert np.array_equal(data[:, 0], i) and np.array_equal(data[:, 1], 2 * i)


def test_last_snapshot_cut_short_within_the_size_bound(tmp_path, parser):
    """Reason: a last snapshot declaring 3 rows of which the file holds 2 long ones passes the size bound
    ((2 x 27 + 1) // 6 = 9 rows) but must still be refused as truncated, not read with a row of garbage."""
    rows = ["1.000000 2.000000 3.000000", "4.000000 5.000000 6.000000"]
    p = write(tmp_path, header(0, 1) + "1 2 3\n" + header(1, 3) + "".join(r + "\n" for r in rows))
    assert err(p) == f"{p}, snapshot 1 (timestep 1), line 22: truncated snapshot: header declares 3 rows, found 2"


# ----------------------------------------------------------------------------- the checking path, called directly
class ReadCsvSpy:
    """Record the separator and kept columns of every pandas.read_csv call of the checking path."""

    def __init__(self, monkeypatch):
        self.calls = []
        real = readers.pd.read_csv

        def wrapped(*a, **k):
            self.calls.append((k.get("sep"), None if k.get("usecols") is None else list(k["usecols"])))
            return real(*a, **k)

        monkeypatch.setattr(readers.pd, "read_csv", wrapped)


@pytest.mark.parametrize(
    "block,k_end,n_lines,n_spaces,keep,rows,seps",
    [
        # single-space rows (the last one's trailing blank lies beyond k_end): one pandas pass, kept columns only
        (b"1 2 3 \n4 5 6 \n7 8 9 \n", 19, 3, 8, [0, 2], [[1, 3], [4, 6], [7, 9]], [(" ", [0, 2])]),
        (b"1 2 3\n4 5 6\n\n", 11, 2, 4, [0, 1, 2], [[1, 2, 3], [4, 5, 6]], [(" ", [0, 1, 2])]),
        (b"1 2 3 \n4 5 6\n", 12, 2, 5, [1, 2], [[2, 3], [5, 6]], [(" ", [1, 2])]),  # only the first row trailing
        (b"7 8 9", 5, 1, 2, [2], [[9]], [(" ", [2])]),
        # a tab or a double blank: straight to the whitespace pass (all columns, then the kept ones)
        (b"1\t2 3\n4 5 6\n", 11, 2, 3, [0, 2], [[1, 3], [4, 6]], [(r"\s+", None)]),
        (b"1 2 3\n4  5 6\n", 12, 2, 5, [1], [[2], [5]], [(r"\s+", None)]),
        # the single-space count matches but a field is empty (a tab-free double blank and a short row)
        (b"1  3\n4 5 6\n", 10, 2, 4, [0, 1, 2], None, [(" ", [0, 1, 2]), (r"\s+", None)]),
    ],
)
def test_checking_path_passes(monkeypatch, block, k_end, n_lines, n_spaces, keep, rows, seps):
    """Reason: the checking path reads single-space blocks in one pandas pass converting only the kept columns
    (n_spaces = rows x (ncol - 1), + rows - 1 with a trailing blank), anything else by the whitespace pass;
    a block neither pass reads is refused naming its line."""
    assert block[:k_end].count(b" ") == n_spaces and not block[:k_end].endswith((b" ", b"\n"))
    spy = ReadCsvSpy(monkeypatch)
    if rows is None:
        with pytest.raises(DumpFormatError) as ei:
            readers._parse_block(block, k_end, n_lines, n_spaces, 3, keep, "f.dump", 1, 5, 10)
        assert str(ei.value) == "f.dump, snapshot 1 (timestep 5), line 10: expected 3 columns, found 2"
    else:
        data = readers._parse_block(block, k_end, n_lines, n_spaces, 3, keep, "f.dump", 1, 5, 10)
        assert data.dtype == np.float64 and data.tolist() == rows
    assert spy.calls == seps


def test_checking_path_empty_and_unexplained_blocks():
    """Reason: no rows give an empty (0, k) block; a block both passes refuse while no line is to blame (here a
    row count that does not match the block) is refused without a line number."""
    e = readers._parse_block(b"", 0, 0, 0, 3, [0, 2], "f.dump", 1, 5, 10)
    assert e.shape == (0, 2)
    with pytest.raises(DumpFormatError) as ei:
        readers._parse_block(b"1 2 3\n4 5 6\n", 11, 3, 4, 3, [0, 1, 2], "f.dump", 1, 5, 10)
    assert str(ei.value) == "f.dump, snapshot 1 (timestep 5): unparseable block"


def test_scan_bad_line():
    """Reason: the line-by-line scan names the first bad row (0-based) and why, decoding bytes leniently."""
    assert readers._scan_bad_line(b"1 2 3\n4 5\n", 3) == (1, "expected 3 columns, found 2")
    assert readers._scan_bad_line(b"1 2 3\n\n", 3) == (1, "expected 3 columns, found 0")
    assert readers._scan_bad_line(b"1 \xff 3", 3) == (0, "non-numeric value '\ufffd'")
    assert readers._scan_bad_line(b"1 2 3\n4 -inf 6", 3) == (1, "non-finite value '-inf'")
    assert readers._scan_bad_line(b"1 2 3\n4 5 6", 3) == (-1, "unparseable block")


def test_pyarrow_single_row_with_trailing_blank_before_another_snapshot(tmp_path, monkeypatch):
    """Reason: the field count comes from the block's own first row (here one row with a trailing blank,
    followed by a snapshot whose rows have none), so pyarrow reads both blocks itself."""
    monkeypatch.setattr(readers, "_COMPILED", None)
    p = write(tmp_path, header(0, 1) + "1 2 3 \n" + header(1, 2) + "4 5 6\n7 8 9\n")
    spy = Spy(monkeypatch)
    s = list(readers.iter_snapshots(p))
    assert [x.data.tolist() for x in s] == [[[1, 2, 3]], [[4, 5, 6], [7, 8, 9]]]
    assert spy.calls["_parse_fast_pyarrow"] == 2 and spy.calls["_parse_block"] == 0


def test_tilted_box_line_reads_three_numbers(tmp_path, parser):
    """Reason: a triclinic BOX BOUNDS line holds lo hi tilt; a fourth token is not read."""
    text = header(0, 1, box=("0 10 1 junk", "0 10 0 nan", "0 1 0"), flags="xy xz yz pp pp pp") + "1 2 3\n"
    (s,) = readers.iter_snapshots(write(tmp_path, text))
    assert s.box.lo.tolist() == [0, 0, 0] and s.box.hi.tolist() == [9, 10, 1] and s.box.xy == 1


def test_bad_token_ending_a_block_is_named(tmp_path, parser):
    """Reason: a non-number as the very last field of a block (here '1X', line 33) is refused with its line,
    whether the count is trusted or not."""
    rows = [ROWS[0], ROWS[1], ["6 9.75 1X"]]
    p = write(tmp_path, three(rows=rows))
    want = f"{p}, snapshot 2 (timestep 200), line 33: non-numeric value '1X'"
    assert err(p) == want and err(p, trust_count=False) == want


def test_checking_path_reads_single_space_blocks_in_one_pass(tmp_path, monkeypatch):
    """Reason: a block pyarrow refuses (every row but the last with a trailing blank) that is single-space
    separated goes through one pandas pass converting the kept columns (3 rows x 2 separators + 2 trailing
    blanks = 8 blanks)."""
    monkeypatch.setattr(readers, "_COMPILED", None)
    p = write(tmp_path, header(0, 3) + "1 2 3 \n4 5 6 \n7 8 9")
    spy = ReadCsvSpy(monkeypatch)
    (s,) = readers.iter_snapshots(p, use=["x"])
    assert s.columns == ["x", "y"] and s.data.tolist() == [[2, 3], [5, 6], [8, 9]]
    assert spy.calls == [(" ", [1, 2])]
