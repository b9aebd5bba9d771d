"""Streamed readers for LAMMPS / LIGGGHTS text dumps (``dump custom`` and ``dump local``).

One snapshot at a time is held in memory: the file is memory-mapped and each snapshot's
block is parsed in place (zero-copy), converting only the columns the caller uses, by the project's
compiled parser (``_fastparse.c``, built by ``make setup``; :data:`PARSER` says which is in use)
or, when that library is not built or ``POSTPROC_PARSER=pyarrow``, by pyarrow's C++ CSV
reader.  Both give the correctly rounded double of every field, so the same bits.  The
compiled path reads exactly the header's row count; the other paths find the block's end
with a C-level search for the next ``ITEM: TIMESTEP``.  Whenever
that fast path is in any doubt (a wrong field count, an empty or
non-numeric field, a NaN, a row count differing from the header) the block is re-read by a
checking path (pandas' C parser, then a line-by-line scan) so that every malformed input
raises :class:`DumpFormatError` naming the file, the snapshot (index and timestep) and the
1-based line number.

Pair layouts (per-contact rows), normalised to the column names used in ``pairs.py``:

* ``lammps``  -- the project contract: ``id_i id_j dx dy dz fnx fny fnz ftx fty ftz``,
  ``(dx,dy,dz) = x_i - x_j`` (LAMMPS ``compute pair/local dx dy dz``), ``fn``/``ft`` the
  normal / tangential force on atom i.
* ``liggghts`` -- ``compute pair/gran/local <keywords>``; columns follow the engine's fixed
  internal order (:data:`LIGGGHTS_KEYWORD_ORDER`), not the order the keywords were typed.
* ``fcf`` -- the Force Chain Finder input: LIGGGHTS keywords ``pos id force delta``
  (13 columns ``p1x p1y p1z p2x p2y p2z id1 id2 periodic f12x f12y f12z overlap``).
"""

from __future__ import annotations

import ctypes
import io
import json
import mmap
import os
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.csv as pa_csv

from ._compiled import load_library
from .geometry import Box, box_from_header


class DumpFormatError(ValueError):
    """Malformed dump; the message names file, snapshot and line."""


def _where(path, snap_index=None, timestep=None, line=None) -> str:
    s = f"{path}"
    if snap_index is not None:
        s += f", snapshot {snap_index}"
        if timestep is not None:
            s += f" (timestep {timestep})"
    if line is not None:
        s += f", line {line}"
    return s


# --------------------------------------------------------------------------------------
# LIGGGHTS compute pair/gran/local: fixed internal column order (LIGGGHTS 3.x source,
# ComputePairGranLocal::post_force_pp): pos vel id force force_normal force_tangential
# torque torque_normal torque_tangential history contactArea delta heatFlux contactPoint ms_id
LIGGGHTS_KEYWORD_ORDER: list[tuple[str, list[str] | int]] = [
    ("pos", ["xi", "yi", "zi", "xj", "yj", "zj"]),
    ("vel", ["vxi", "vyi", "vzi", "vxj", "vyj", "vzj"]),
    ("id", ["id_i", "id_j", "periodic"]),
    ("force", ["fx", "fy", "fz"]),
    ("force_normal", ["fnx", "fny", "fnz"]),
    ("force_tangential", ["ftx", "fty", "ftz"]),
    ("torque", ["tqx", "tqy", "tqz"]),
    ("torque_normal", ["tqnx", "tqny", "tqnz"]),
    ("torque_tangential", ["tqtx", "tqty", "tqtz"]),
    ("history", -1),  # size depends on the pair style (3 for hooke + tangential history)
    ("contactArea", ["area"]),
    ("delta", ["delta"]),
    ("heatFlux", ["heatflux"]),
    ("contactPoint", ["cpx", "cpy", "cpz"]),
    ("ms_id", ["msid_i", "msid_j"]),
]
LIGGGHTS_DEFAULT_KEYWORDS = ["pos", "vel", "id", "force", "torque", "history", "contactArea"]
LAMMPS_PAIR_COLUMNS = ["id_i", "id_j", "dx", "dy", "dz", "fnx", "fny", "fnz", "ftx", "fty", "ftz"]
FCF_KEYWORDS = ["pos", "id", "force", "delta"]
LAYOUTS = ("liggghts", "lammps", "fcf")


def liggghts_pair_columns(keywords: Sequence[str] | None, history_size: int = 3) -> list[str]:
    """Column names of a ``compute pair/gran/local`` dump for the declared keywords.

    ``keywords`` empty/None means the engine default set.  Raises ``ValueError`` for an
    unknown keyword.  ``history_size``: number of contact-history values of the pair style.
    """
    kws = list(keywords) if keywords else list(LIGGGHTS_DEFAULT_KEYWORDS)
    known = {k for k, _ in LIGGGHTS_KEYWORD_ORDER}
    bad = [k for k in kws if k not in known]
    if bad:
        raise ValueError(f"unknown compute pair/gran/local keyword(s) {bad}; known: {sorted(known)}")
    cols: list[str] = []
    for k, names in LIGGGHTS_KEYWORD_ORDER:
        if k in kws:
            if names == -1:
                cols += [f"hist{m}" for m in range(history_size)]
            else:
                cols += list(names)
    return cols


def pair_columns(layout: str, keywords=None, columns=None, history_size: int = 3) -> list[str]:
    """Normalised pair-dump column names for a layout (see module docstring)."""
    if layout == "lammps":
        cols = list(columns) if columns else list(LAMMPS_PAIR_COLUMNS)
        missing = [c for c in ("id_i", "id_j") if c not in cols]
        if missing:
            raise ValueError(f"lammps pair_columns lacks {missing}")
        return cols
    if layout == "liggghts":
        return liggghts_pair_columns(keywords, history_size)
    if layout == "fcf":
        return liggghts_pair_columns(FCF_KEYWORDS)
    raise ValueError(f"unknown layout {layout!r}; choose one of {LAYOUTS}")


def read_meta(dump_path: str | os.PathLike) -> dict:
    """``meta.json`` next to a dump (``{}`` when absent).  Keys used here:
    ``pair_keywords`` (LIGGGHTS), ``pair_columns`` (LAMMPS), ``dimension``, ``mu``."""
    p = Path(dump_path).resolve().parent / "meta.json"
    if not p.exists():
        return {}
    try:
        meta = json.loads(p.read_text())
    except json.JSONDecodeError as e:
        raise DumpFormatError(f"{p}: invalid JSON ({e})") from e
    # inputs/run.py nests the deck's own DECK_META facts under "deck_meta"
    for key, value in (meta.get("deck_meta") or {}).items():
        meta.setdefault(key, value)
    for key in ("pair_keywords", "pair_columns"):
        if isinstance(meta.get(key), str):  # DECK_META may deliver the JSON list as a string
            try:
                meta[key] = json.loads(meta[key])
            except json.JSONDecodeError as e:
                raise DumpFormatError(f"{p}: key {key!r} is not a JSON list ({e})") from e
    return meta


# --------------------------------------------------------------------------------------
@dataclass
class Snapshot:
    """One dump snapshot.  ``data``: (n_rows, n_cols) float64; ``columns``: names from the
    ``ITEM: ATOMS``/``ITEM: ENTRIES`` header; ``first_line``: 1-based line of row 0."""

    path: str
    index: int
    timestep: int
    box: Box
    columns: list[str]
    data: np.ndarray
    first_line: int

    def where(self, row: int | None = None) -> str:
        return _where(self.path, self.index, self.timestep, None if row is None else self.first_line + int(row))

    def col(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]


def _first_token(line: bytes) -> bytes:
    t = line.split()
    return t[0] if t else b""


def _header_integer(line: bytes) -> int | None:
    """The integer of a header line (timestep, row count), written as digits or as an integral
    float such as ``1e5``; None when it is anything else (a fraction, NaN, infinity, text)."""
    tok = _first_token(line)
    try:
        return int(tok)
    except ValueError:
        pass
    try:
        v = float(tok)
    except ValueError:
        return None
    return int(v) if v == v and abs(v) < 2.0**63 and v.is_integer() else None


def _check_box(box: Box, rows, path, index, timestep, lines) -> None:
    """A box edge must be finite and of positive length (hi > lo): an inverted or zero-width box
    would wrap every minimum image wrongly.  Names the BOX BOUNDS line of the axis."""
    lengths = box.lengths
    for k, axis in enumerate("xyz"):
        vals = list(rows[k]) + [box.lo[k], box.hi[k]]
        if not all(np.isfinite(vals)):
            raise DumpFormatError(f"{_where(path, index, timestep, lines[k])}: non-finite {axis} box bounds {rows[k]}")
        if not lengths[k] > 0:
            what = "inverted" if lengths[k] < 0 else "zero-width"
            raise DumpFormatError(
                f"{_where(path, index, timestep, lines[k])}: {what} box along {axis}: "
                f"lo {box.lo[k]:g}, hi {box.hi[k]:g} (a box edge must have hi > lo)"
            )


class _Lines:
    """A line cursor over a memory-mapped dump: byte offset ``pos`` and 1-based ``line_no`` of the next line."""

    def __init__(self, mm):
        self.mm, self.n, self.pos, self.line_no = mm, len(mm), 0, 1

    def readline(self) -> bytes | None:
        """The next line without its newline (None at the end of the file)."""
        if self.pos >= self.n:
            return None
        e = self.mm.find(b"\n", self.pos)
        e = self.n if e < 0 else e
        s = self.mm[self.pos : e]
        self.pos = e + 1
        self.line_no += 1
        return s

    def skip_blank(self) -> bool:
        """Skip blank lines (between snapshots, at the end); False when the file is done."""
        while self.pos < self.n:
            e = self.mm.find(b"\n", self.pos)
            e = self.n if e < 0 else e
            if self.mm[self.pos : e].strip():
                return True
            self.pos = e + 1
            self.line_no += 1
        return False


def _read_header(cur: _Lines, path: str, index: int) -> tuple[int, int, int, Box, list[str]]:
    """Parse the nine header lines of snapshot ``index`` at the cursor: (timestep, declared row count,
    line of the count, box, column names of the ``ITEM: ATOMS/ENTRIES`` line).  Every malformed line is
    refused with file, snapshot and line (DumpFormatError)."""
    hdr_line = cur.line_no
    l1 = cur.readline()
    if not l1.startswith(b"ITEM: TIMESTEP"):
        raise DumpFormatError(f"{_where(path, index, None, hdr_line)}: expected 'ITEM: TIMESTEP', found {l1[:60]!r}")
    timestep = _header_integer(cur.readline() or b"")
    if timestep is None:
        raise DumpFormatError(f"{_where(path, index, None, cur.line_no - 1)}: bad timestep") from None
    l3 = cur.readline() or b""
    if not l3.startswith(b"ITEM: NUMBER OF"):
        raise DumpFormatError(
            f"{_where(path, index, timestep, cur.line_no - 1)}: expected 'ITEM: NUMBER OF ...', found {l3[:60]!r}"
        )
    count = _header_integer(cur.readline() or b"")
    if count is None or count < 0:
        raise DumpFormatError(
            f"{_where(path, index, timestep, cur.line_no - 1)}: bad count (a row count must be an integer >= 0)"
        ) from None
    count_line = cur.line_no - 1
    l5 = cur.readline() or b""
    if not l5.startswith(b"ITEM: BOX BOUNDS"):
        raise DumpFormatError(
            f"{_where(path, index, timestep, cur.line_no - 1)}: expected 'ITEM: BOX BOUNDS', found {l5[:60]!r}"
        )
    flags = l5.decode().split()[3:]
    tri = bool(flags) and flags[0] == "xy"
    rows, box_lines = [], []
    for _ in range(3):
        ln = cur.line_no
        box_lines.append(ln)
        toks = (cur.readline() or b"").split()
        try:
            rows.append([float(t) for t in toks[: 3 if tri else 2]])
            if len(rows[-1]) < (3 if tri else 2):
                raise ValueError
        except ValueError:
            raise DumpFormatError(
                f"{_where(path, index, timestep, ln)}: bad box bounds line {b' '.join(toks)[:60]!r}"
            ) from None
    box = box_from_header(flags, rows)
    _check_box(box, rows, path, index, timestep, box_lines)
    l9 = cur.readline() or b""
    if not (l9.startswith(b"ITEM: ATOMS") or l9.startswith(b"ITEM: ENTRIES")):
        raise DumpFormatError(
            f"{_where(path, index, timestep, cur.line_no - 1)}: expected "
            f"'ITEM: ATOMS' or 'ITEM: ENTRIES', found {l9[:60]!r}"
        )
    return timestep, count, count_line, box, l9.decode().split()[2:]


def iter_snapshots(
    path: str | os.PathLike,
    trust_count: bool = True,
    n_columns: int | None = None,
    names: Sequence[str] | None = None,
    use: Sequence[str] | None = None,
) -> Iterator[Snapshot]:
    """Yield the snapshots of a LAMMPS-style text dump, one at a time.

    ``trust_count``: the ``NUMBER OF ATOMS/ENTRIES`` value must equal the number of data
    lines (truncation check).  With ``False`` (Force Chain Finder convention) the count is
    ignored and the block runs to the next ``ITEM: TIMESTEP``.
    ``n_columns``: expected number of data columns (e.g. from declared pair keywords);
    default: ``len(names)`` or the number of names in the ``ITEM: ATOMS/ENTRIES`` header.
    ``names``: column names to use instead of the header's (dump local headers only say
    ``c_X[i]``).  ``use``: names to parse (default all); the others are only counted, so
    ``Snapshot.columns`` lists the parsed names in file order.  The last column is always
    parsed, which keeps the per-row field-count check exact.
    """
    if names is not None:
        names = list(names)
        if n_columns is None:
            n_columns = len(names)
        elif n_columns != len(names):
            raise ValueError(f"{path}: {len(names)} names for {n_columns} columns")
    path = str(path)
    size = os.path.getsize(path)
    if size == 0:
        raise DumpFormatError(f"{path}: empty file")
    with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as mm, pa.memory_map(path) as amap:
        cur = _Lines(mm)
        n = len(mm)
        index = 0
        while True:
            if not cur.skip_blank():
                break
            timestep, count, count_line, box, header_cols = _read_header(cur, path, index)
            pos, first_line = cur.pos, cur.line_no
            ncol = n_columns if n_columns is not None else len(header_cols)
            cols = (
                names
                if names is not None
                else (header_cols if len(header_cols) == ncol else [f"c{k}" for k in range(ncol)])
            )
            if use is None:
                keep = list(range(ncol))
            else:
                want = set(use)
                keep = [k for k, c in enumerate(cols) if c in want or k == ncol - 1]
            if trust_count and count > 0:
                # every row holds ncol fields of at least one character and a separator: a count the
                # rest of the file cannot hold is refused before any array is allocated for it
                most = (n - pos + 1) // (2 * max(ncol, 1))
                if count > most:
                    raise DumpFormatError(
                        f"{_where(path, index, timestep, count_line)}: header declares {count} "
                        f"rows of {ncol} columns, but the rest of the file ({n - pos} bytes) "
                        f"holds at most {most} (truncated file or corrupt count)"
                    )
            if _COMPILED is not None and trust_count and count > 0:
                # the declared rows, then only blank lines before the next snapshot or the end:
                # no separate search for the snapshot's end
                fast = _parse_counted(mm, pos, ncol, keep, count)
                if fast is not None:
                    data, stop = fast
                    yield Snapshot(path, index, timestep, box, [cols[k] for k in keep], data, first_line)
                    cur.pos, cur.line_no = stop, first_line + count
                    index += 1
                    continue
            nxt = mm.find(b"\nITEM: TIMESTEP", pos - 1)
            end = n if nxt < 0 else nxt + 1
            # a counted block the compiled parser doubted goes straight to the checking path
            doubted = _COMPILED is not None and trust_count and count > 0
            fast = None if doubted else _parse_fast(mm, amap, pos, end, ncol, keep)
            if fast is not None and (not trust_count or fast[1] == count):
                data, _, n_newlines = fast
                yield Snapshot(path, index, timestep, box, [cols[k] for k in keep], data, first_line)
                cur.pos, cur.line_no = end, first_line + n_newlines
                index += 1
                continue
            # checking path: exact line / field accounting and precise errors
            block = mm[pos:end] if end > pos else b""
            u8 = np.frombuffer(block, np.uint8)
            n_newlines = int(np.count_nonzero(u8 == 10))
            k_end = len(block)  # end of the last non-blank character
            while k_end > 0 and block[k_end - 1] in b" \t\r\n":
                k_end -= 1
            tail = block[k_end:]
            n_lines = (n_newlines - tail.count(b"\n") + 1) if k_end else 0
            n_spaces = int(np.count_nonzero(u8 == 32)) - tail.count(b" ")
            del u8
            if trust_count and n_lines != count:
                last = first_line + n_lines
                what = "truncated snapshot" if n_lines < count else "more data lines than declared"
                raise DumpFormatError(
                    f"{_where(path, index, timestep, last)}: {what}: header declares {count} rows, found {n_lines}"
                )
            data = _parse_block(block, k_end, n_lines, n_spaces, ncol, keep, path, index, timestep, first_line)
            yield Snapshot(path, index, timestep, box, [cols[k] for k in keep], data, first_line)
            cur.pos, cur.line_no = end, first_line + n_newlines
            index += 1


_WS = b" \t\r\n"


def _parse_threads() -> bool:
    """Use pyarrow's CSV thread pool only when more than one CPU is available to this
    process (on one core the pool only adds overhead); ``POSTPROC_PARSE_THREADS=0|1``
    overrides."""
    env = os.environ.get("POSTPROC_PARSE_THREADS")
    if env is not None:
        return env != "0"
    try:
        return len(os.sched_getaffinity(0)) > 1
    except (AttributeError, OSError):
        return (os.cpu_count() or 1) > 1


USE_THREADS = _parse_threads()


def _declare(lib):
    i64, p = ctypes.c_int64, ctypes.c_void_p
    lib.fp_count_rows.argtypes = [p, i64]
    lib.fp_count_rows.restype = i64
    lib.fp_parse_rows.argtypes = [p, i64, ctypes.c_int32, p, i64, ctypes.c_int32, p, p, p, p]
    lib.fp_parse_rows.restype = ctypes.c_int


def _load_compiled():
    """The compiled parser (``postproc/_fastparse.so``) or None when it is not built or
    ``POSTPROC_PARSER=pyarrow`` asks for the pyarrow path.  ``POSTPROC_PARSER=c`` makes a
    missing library an error instead of a silent fallback."""
    return load_library("_fastparse.so", "POSTPROC_PARSER", "pyarrow", _declare)


_COMPILED = _load_compiled()
PARSER = "c" if _COMPILED is not None else "pyarrow"  # which fast path this process uses


def _parse_fast(mm, amap, pos: int, end: int, ncol: int, keep: list[int]):
    """Fast path for the data block ``[pos, end)`` of a snapshot (see the module docstring):
    ``(data, n_rows, n_newlines)`` with ``data`` (n_rows, len(keep)) float64, column-major,
    or ``None`` when the block is not plainly well formed.  With the compiled parser this
    serves blocks whose header count is not trusted (fcf) or is 0; others go through
    :func:`_parse_counted`."""
    if _COMPILED is None:
        return _parse_fast_pyarrow(mm, amap, pos, end, ncol, keep)
    return _parse_fast_compiled(mm, pos, end, ncol, keep)


def _slots(ncol: int, keep: list[int]) -> np.ndarray:
    slot = np.full(ncol, -1, np.int32)
    slot[keep] = np.arange(len(keep), dtype=np.int32)
    return slot


def _parse_counted(mm, pos: int, ncol: int, keep: list[int], count: int):
    """Compiled parse of exactly ``count`` rows from ``pos``: ``(data, stop)``, ``stop`` the offset
    past the last row's newline, or None unless those rows are well formed AND what follows them
    is only blank lines up to ``ITEM: TIMESTEP`` or the end of the file (anything else, e.g. more
    data rows than declared, goes to the checking path)."""
    n = len(mm)
    raw = np.frombuffer(mm, np.uint8, count=n - pos, offset=pos)
    data = np.empty((count, len(keep)), np.float64, order="F")
    got, bad_row, consumed = ctypes.c_int64(0), ctypes.c_int64(0), ctypes.c_int64(0)
    rc = _COMPILED.fp_parse_rows(
        raw.ctypes.data,
        n - pos,
        ncol,
        _slots(ncol, keep).ctypes.data,
        count,
        1,
        data.ctypes.data,
        ctypes.byref(got),
        ctypes.byref(bad_row),
        ctypes.byref(consumed),
    )
    del raw
    if rc != 0 or got.value != count:
        return None
    stop = pos + consumed.value
    k = stop
    while k < n and mm[k] in _WS:
        k += 1
    if k < n and (mm[k : k + 14] != b"ITEM: TIMESTEP" or mm[k - 1] != 10):  # ITEM must start a line
        return None
    return data, stop


def _parse_fast_compiled(mm, pos: int, end: int, ncol: int, keep: list[int]):
    """The compiled parser on the mmap'd block [pos, end), zero-copy; None on any doubt."""
    if end <= pos:
        return None
    raw = np.frombuffer(mm, np.uint8, count=end - pos, offset=pos)
    ptr = raw.ctypes.data
    n_rows = int(_COMPILED.fp_count_rows(ptr, end - pos))
    if n_rows == 0:
        return None
    data = np.empty((n_rows, len(keep)), np.float64, order="F")
    got, bad_row, consumed = ctypes.c_int64(0), ctypes.c_int64(0), ctypes.c_int64(0)
    rc = _COMPILED.fp_parse_rows(
        ptr,
        end - pos,
        ncol,
        _slots(ncol, keep).ctypes.data,
        n_rows,
        0,
        data.ctypes.data,
        ctypes.byref(got),
        ctypes.byref(bad_row),
        ctypes.byref(consumed),
    )
    del raw
    if rc != 0 or got.value != n_rows:
        return None
    # newlines in the block = rows - 1 + those after the last row (blank lines at the end)
    k = end
    while k > pos and mm[k - 1] in _WS:
        k -= 1
    return data, n_rows, n_rows - 1 + mm[k:end].count(b"\n")


def _parse_fast_pyarrow(mm, amap, pos: int, end: int, ncol: int, keep: list[int]):
    """Zero-copy fast path for the data block ``[pos, end)`` of a snapshot: pyarrow's C++
    CSV reader on single-space separated fields (a trailing space per row allowed),
    converting only the columns ``keep``.  Returns ``(data, n_rows, n_newlines)`` with
    ``data`` (n_rows, len(keep)) float64 (column-major, so each column is contiguous) and
    ``n_newlines`` the number of newlines in the block, or ``None`` whenever the block is
    not plainly well formed (the caller then runs the checking path, which finds the line).
    Blank lines inside the block give an all-null row and so also return ``None``."""
    k = end
    while k > pos and mm[k - 1] in _WS:  # strip blank lines / whitespace at the end
        k -= 1
    if k == pos:
        return None
    nl = mm.find(b"\n", k, end)  # keep the last row's trailing spaces
    stop = end if nl < 0 else nl
    nl1 = mm.find(b"\n", pos, stop)
    first = mm[pos : stop if nl1 < 0 else nl1].rstrip(b"\r")
    nfields = ncol + (1 if first.endswith(b" ") else 0)
    names = [f"f{c}" for c in range(nfields)]
    try:
        table = pa_csv.read_csv(
            pa.BufferReader(amap.read_at(stop - pos, pos)),
            read_options=pa_csv.ReadOptions(column_names=names, block_size=1 << 22, use_threads=USE_THREADS),
            parse_options=pa_csv.ParseOptions(
                delimiter=" ", quote_char=False, double_quote=False, escape_char=False, ignore_empty_lines=False
            ),
            convert_options=pa_csv.ConvertOptions(
                include_columns=[names[c] for c in keep],
                column_types={names[c]: pa.float64() for c in keep},
                null_values=[""],
                strings_can_be_null=False,
                quoted_strings_can_be_null=False,
            ),
        )
    except (pa.ArrowInvalid, pa.ArrowException):
        return None
    n_rows = table.num_rows
    data = np.empty((n_rows, len(keep)), np.float64, order="F")
    for c, col in enumerate(table.columns):
        if col.null_count:
            return None
        r = 0
        for chunk in col.chunks:
            m = len(chunk)
            data[r : r + m, c] = chunk.to_numpy(zero_copy_only=True)
            r += m
    del table
    if not np.isfinite(data).all():
        return None
    return data, n_rows, n_rows - 1 + mm[stop:end].count(b"\n")


def _scan_bad_line(body: bytes, ncol: int) -> tuple[int, str]:
    """Slow path, only after a parse failure: (0-based row, reason) of the first bad line."""
    for k, raw in enumerate(body.split(b"\n")):
        toks = raw.split()
        if len(toks) != ncol:
            return k, f"expected {ncol} columns, found {len(toks)}"
        for t in toks:
            try:
                v = float(t)
            except ValueError:
                return k, f"non-numeric value {t.decode(errors='replace')!r}"
            if not np.isfinite(v):
                return k, f"non-finite value {t.decode(errors='replace')!r}"
    return -1, "unparseable block"


def _parse_block(
    block: bytes, k_end: int, n_lines: int, n_spaces: int, ncol: int, keep: list[int], path, index, timestep, first_line
) -> np.ndarray:
    """Parse the ``n_lines`` rows of ``ncol`` fields in ``block[:k_end]``; return the columns
    ``keep`` (n_lines, len(keep)).  ``n_spaces``: number of b' ' in ``block[:k_end]``.

    Fast path: single-space separated fields (what LAMMPS/LIGGGHTS write, with or without a
    trailing space) read by pandas' C parser, converting only the kept columns.  Any doubt
    (other whitespace, a wrong field count, a NaN) falls back to a whitespace-regex parse of
    all columns with full validation, which raises :class:`DumpFormatError` on bad data."""
    if n_lines == 0:
        return np.empty((0, len(keep)))
    nl = block.find(b"\n", 0, k_end)
    first = block[: nl if nl >= 0 else k_end]
    trailing = first.endswith(b" ")
    nfields = ncol + (1 if trailing else 0)
    # field-count check for single-space data: exactly (ncol - 1) separators per row (+1 with
    # a trailing space; the last row's trailing space lies beyond k_end).  A short row also
    # shows up as NaN in the last column, which is always parsed, so no long row can hide.
    if n_spaces == n_lines * (ncol - 1) + ((n_lines - 1) if trailing else 0):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", pd.errors.ParserWarning)
                df = pd.read_csv(
                    io.BytesIO(block),
                    sep=" ",
                    header=None,
                    engine="c",
                    dtype=np.float64,
                    names=range(nfields),
                    usecols=keep,
                    index_col=False,
                )
            data = df.to_numpy(dtype=np.float64, copy=False)
            if data.shape == (n_lines, len(keep)) and np.isfinite(data).all():
                return data
        except (ValueError, pd.errors.ParserError, pd.errors.ParserWarning):
            pass
    body = block[:k_end]
    try:  # slow path: any whitespace, all columns
        with warnings.catch_warnings():
            warnings.simplefilter("error", pd.errors.ParserWarning)
            df = pd.read_csv(
                io.BytesIO(body),
                sep=r"\s+",
                header=None,
                engine="c",
                dtype=np.float64,
                names=range(ncol),
                index_col=False,
            )
        data = df.to_numpy(dtype=np.float64, copy=False)
        if data.shape == (n_lines, ncol) and np.isfinite(data).all():
            return np.ascontiguousarray(data[:, keep])
    except (ValueError, pd.errors.ParserError, pd.errors.ParserWarning):
        pass
    row, why = _scan_bad_line(body, ncol)
    line = first_line + row if row >= 0 else None
    raise DumpFormatError(f"{_where(path, index, timestep, line)}: {why}")


def open_dumps(
    paths: Sequence[str],
    trust_count: bool = True,
    n_columns: int | None = None,
    names: Sequence[str] | None = None,
    use: Sequence[str] | None = None,
) -> Iterator[Snapshot]:
    """Chain :func:`iter_snapshots` over several files (snapshot index runs per file)."""
    for p in paths:
        yield from iter_snapshots(p, trust_count=trust_count, n_columns=n_columns, names=names, use=use)
