"""Benchmark of postproc on large inputs made by tiling the peer's compression snapshot.

    .venv/bin/python benchmarks/postproc_bench.py [--n 50] [--chain-n 100] [--snapshot 2000]
        [--reuse] [--repeats 3] [--baseline DIR | --compare-parsers | --compare-kernels] [--json PATH]

* ``--compare-parsers``: the same tree run alternately with ``POSTPROC_PARSER=pyarrow`` (pyarrow's
  CSV reader as the fast path) and ``POSTPROC_PARSER=c`` (the compiled parser, postproc/_fastparse.c);
  medians side by side.

* ``--compare-kernels``: the same tree run alternately with ``POSTPROC_KERNELS=numpy`` (the numpy
  reference analysis) and ``POSTPROC_KERNELS=c`` (the compiled loops, postproc/_kernels.c).

* ``--baseline DIR``: DIR holds an older copy of the ``postproc`` package (for example
  ``mkdir -p /tmp/base && git archive <commit> postproc | tar -x -C /tmp/base``); the
  end-to-end child is then run alternately on the baseline and on the current tree
  (``--repeats`` times each, interleaved so both see the same machine load, in ABBA order) and the medians
  of the CPU times are printed side by side.

* Tiler: the 415-sphere quasi-2D snapshot (periodic x, y) is copied into an N x N periodic
  supercell; a contact that crossed the original boundary is re-connected to the neighbouring
  copy (image shift from the minimum image in the original box), so the supercell has no
  artificial surface.  Written in the LIGGGHTS pair layout (keywords pos id force delta, 6
  significant digits like the engine) + the FCF particle layout + meta.json.
* End to end (one core: OMP/BLAS threads 1, taskset to CPU 0 when available): text dumps ->
  particles.parquet, contacts.parquet, cdfs.csv, summary.json at alpha_max = 90 deg, in a
  child process whose peak RSS is reported.  Split into parsing vs non-parsing work.  The
  output directory is emptied before the timer starts (deleting a former result's ~170 MB cost
  ~0.1 s in os.replace).  Two passes: cold (the first in a fresh process: every array is new
  memory, so page faults and kernel time count) and warm (the same process again, as for the
  second snapshot of a file).  Floors: parsing alone, and writing the output columns as raw
  bytes (one write() per column, best of 3), against the time budget of the 2e6 contacts/s goal;
  for the non-parsing work, the pipeline's parquet writer alone on the two output tables (from
  memory, best of 3) plus chain detection alone, against parsing alone.
* Chain detection alone (forward-backward test + connected components) on the N_c x N_c
  supercell's contact arrays.
* ``--json PATH``: also writes a small result file (for example
  ``benchmarks/results/postproc_bench.json``): the command, the date, the machine (CPUs, CPU
  model, niceness, load average, Python / numpy / pyarrow / scipy versions), the input size and,
  per code version, the medians over ``--repeats`` of the CPU seconds per stage, the end-to-end
  contacts/s and the peak RSS, with chain detection alone.
Results go to benchmarks/out/postproc/ (git-ignored) and are printed side by side with the
speed goals and the reference numbers measured for the authors' C++ tool.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import resource
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from machine import cpu_model

from postproc import readers
from postproc.chains import find_chains, qualifying_contacts
from postproc.dumpwrite import ATOM_COLUMNS, atoms_array, format_snapshot
from postproc.geometry import Box

ROOT = Path(__file__).resolve().parents[1]

# the vendored copy (tests/fixtures/peer); POSTPROC_PEER_DIR (a force-chain-finder folder) overrides
PEER = Path(os.environ.get("POSTPROC_PEER_DIR", ROOT / "tests" / "fixtures" / "peer")) / "compression_2d" / "post"
KW = ["pos", "id", "force", "delta"]


def load_peer(T: int):
    cols = readers.pair_columns("fcf")
    ps = next(readers.iter_snapshots(PEER / f"pair{T}.txt", trust_count=False, names=cols))
    at = next(readers.iter_snapshots(PEER / f"compress{T}.liggghts", trust_count=False))
    return ps, at, cols


def tile(T: int, N: int):
    """Supercell arrays: (atoms (n,18), pairs (m,13), box)."""
    ps, at, cols = load_peer(T)
    ids = at.col("id").astype(np.int64)
    pos = np.c_[at.col("x"), at.col("y"), at.col("z")]
    rad = at.col("radius")
    box = at.box
    L = box.lengths
    lut = np.full(ids.max() + 1, -1)
    lut[ids] = np.arange(len(ids))
    c = {n: ps.data[:, k] for k, n in enumerate(cols)}
    i = lut[c["id_i"].astype(int)]
    j = lut[c["id_j"].astype(int)]
    d = pos[j] - pos[i]
    shift = np.round(d[:, :2] / L[:2]).astype(int)  # image of j used by the contact
    n0, m0 = len(ids), len(i)
    a, b = np.meshgrid(np.arange(N), np.arange(N), indexing="ij")
    a, b = a.ravel(), b.ravel()  # copy index (a, b)
    copy = a * N + b
    offs = np.c_[a * L[0], b * L[1], np.zeros(len(a))]
    P = (pos[None, :, :] + offs[:, None, :]).reshape(-1, 3)
    I = np.tile(ids, len(a)) + np.repeat(copy, n0) * (ids.max() + 1)
    R = np.tile(rad, len(a))
    atoms = atoms_array(I, P, R)
    # contacts: copy (a,b) of i with copy (a - s_x, b - s_y) mod N of j
    aj = (a[:, None] - shift[None, :, 0]) % N
    bj = (b[:, None] - shift[None, :, 1]) % N
    ci = np.repeat(copy, m0)
    cj = (aj * N + bj).ravel()
    ii = np.tile(i, len(a))
    jj = np.tile(j, len(a))
    idi = ids[ii] + ci * (ids.max() + 1)
    idj = ids[jj] + cj * (ids.max() + 1)
    xi = P[ci * n0 + ii]
    xj = P[cj * n0 + jj]
    f = np.tile(np.c_[c["fx"], c["fy"], c["fz"]], (len(a), 1))
    ov = np.tile(c["delta"], len(a))
    pairs = np.c_[xi, xj, idi, idj, np.zeros(len(idi)), f, ov]
    sbox = Box(box.lo.copy(), box.lo + np.array([N * L[0], N * L[1], L[2]]), periodic=box.periodic)
    return atoms, pairs, sbox, cols


def write_supercell(T: int, N: int, d: Path):
    atoms, pairs, box, cols = tile(T, N)
    d.mkdir(parents=True, exist_ok=True)
    (d / "atoms.dump").write_text(format_snapshot(T, box, ATOM_COLUMNS, atoms, float_format="%.6g"))
    (d / "pairs.dump").write_text(
        format_snapshot(
            T,
            box,
            cols,
            pairs,
            kind="entries",
            float_format="%.6g",
            header_names=[f"c_3[{k + 1}]" for k in range(len(cols))],
        )
    )
    (d / "meta.json").write_text(json.dumps({"pair_keywords": KW, "dimension": 2}))
    return len(atoms), len(pairs)


# the child imports the postproc of the tree it runs in (end_to_end: working folder and PYTHONPATH)
CHILD = r"""
import json, os, resource, shutil, sys, time
import numpy as np
from postproc.pipeline import Options, analyse
d = sys.argv[1]
opts = Options(layout='liggghts', dim=2, alpha_max=90.0, case='supercell', n_boot=200)


def timed_analyse(out):
    shutil.rmtree(out, ignore_errors=True)     # deleting an older result is not the analysis' cost
    r0 = resource.getrusage(resource.RUSAGE_SELF)
    t = time.perf_counter(); c0 = time.process_time()
    s = analyse([d + '/pairs.dump'], [d + '/atoms.dump'], out, opts)
    wall, cpu = time.perf_counter() - t, time.process_time() - c0
    r1 = resource.getrusage(resource.RUSAGE_SELF)
    return s, wall, cpu, r1.ru_stime - r0.ru_stime, r1.ru_minflt - r0.ru_minflt


s, wall, cpu, sys_cpu, faults = timed_analyse(d + '/analysis')          # cold: first pass of a fresh process
s2, _, cpu2, sys_cpu2, faults2 = timed_analyse(d + '/analysis_warm')  # warm: the same process again
maxrss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024   # of the analysis, before the floors
from postproc import readers
t = time.perf_counter(); c0 = time.process_time()
from postproc.pipeline import ATOM_USED, PAIR_USED
cols = readers.pair_columns('liggghts', ['pos','id','force','delta'])
for _ in readers.iter_snapshots(d + '/pairs.dump', names=cols, use=PAIR_USED): pass  # as analyse (liggghts)
for _ in readers.iter_snapshots(d + '/atoms.dump', use=ATOM_USED): pass
parse_only = time.perf_counter() - t; parse_cpu = time.process_time() - c0
# floor of the write stage: the same column bytes as the two parquet files, one write() per column
import pyarrow.parquet as pq
arrays = [np.ascontiguousarray(c.to_numpy()) for f in ('particles', 'contacts')
          for c in pq.read_table(d + f'/analysis/{f}.parquet').columns]
raw = d + '/analysis/raw_columns.bin'
raw_write_cpu = float('inf')
for _ in range(3):                  # a floor: the best of 3 (a new file each time)
    c0 = time.process_time()
    with open(raw, 'wb') as fh:
        for a in arrays:
            fh.write(memoryview(a).cast('B'))
    raw_write_cpu = min(raw_write_cpu, time.process_time() - c0)
    raw_bytes = os.path.getsize(raw)
    os.remove(raw)
# floor of the required output format: the same two tables written by the pipeline's own parquet
# writer, from memory, best of 3 (the encoding alone, no analysis)
try:
    from postproc.pipeline import parquet_writer
except ImportError:                 # a --baseline tree from before it: the same settings
    def parquet_writer(path, schema, compression):
        return pq.ParquetWriter(path, schema, compression=compression, use_dictionary=False,
                                write_statistics=['snapshot'])
tables = [pq.read_table(d + f'/analysis/{f}.parquet') for f in ('particles', 'contacts')]
parquet_write_cpu = float('inf')
for _ in range(3):
    c0 = time.process_time()
    for k, tbl in enumerate(tables):
        w = parquet_writer(raw + str(k), tbl.schema, opts.parquet_compression)
        w.write_table(tbl)
        w.close()
    parquet_write_cpu = min(parquet_write_cpu, time.process_time() - c0)
    for k in range(len(tables)):
        os.remove(raw + str(k))
from postproc import kernels
print(json.dumps({'parser': readers.PARSER, 'kernels': kernels.KERNELS, 'wall': wall, 'cpu': cpu,
                  'sys_cpu': sys_cpu, 'page_faults': faults, 'warm_cpu': cpu2, 'warm_sys_cpu': sys_cpu2,
                  'warm_page_faults': faults2, 'warm_cpu_seconds': s2['cpu_seconds'],
                  'parse_only': parse_only, 'parse_cpu': parse_cpu, 'raw_write_cpu': raw_write_cpu,
                  'raw_write_bytes': raw_bytes, 'parquet_write_cpu': parquet_write_cpu, 'seconds': s['seconds'], 'cpu_seconds': s['cpu_seconds'],
                  'counts': s['counts'], 'maxrss_mb': maxrss_mb}))
"""


def one_core_env():
    env = dict(os.environ)
    for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "ARROW_NUM_THREADS"):
        env[v] = "1"
    return env


def end_to_end(d: Path, root: Path = ROOT, parser: str = "auto", kernels: str = "auto") -> dict:
    """One end-to-end child run; ``parser``: POSTPROC_PARSER for it (auto | c | pyarrow);
    ``kernels``: POSTPROC_KERNELS (auto | c | numpy)."""
    cmd = [sys.executable, "-c", CHILD, str(Path(d).resolve())]
    if shutil.which("taskset"):
        cmd = ["taskset", "-c", "0"] + cmd
    env = one_core_env()
    env["POSTPROC_PARSER"] = parser
    env["POSTPROC_KERNELS"] = kernels
    env["PYTHONPATH"] = os.pathsep.join([str(root)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=root)
    if r.returncode:
        raise RuntimeError(f"end-to-end child failed (rc {r.returncode}):\n{r.stderr[-3000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def chain_only(T: int, N: int, repeats: int = 3) -> dict:
    """Chain detection alone on supercell contact arrays (alpha_max 90 and 45 deg)."""
    atoms, pairs, box, cols = tile(T, N)
    n = len(atoms)
    rng = np.random.default_rng(0)
    ids = atoms[:, 0].astype(np.int64)
    order = np.argsort(ids)
    i = order[np.searchsorted(ids[order], pairs[:, 6].astype(np.int64))]
    j = order[np.searchsorted(ids[order], pairs[:, 7].astype(np.int64))]
    alpha = rng.uniform(0, 90, len(i))
    stressed = np.ones(n, bool)
    out = {"contacts": int(len(i)), "particles": int(n)}
    for amax in (90.0, 45.0):
        best = np.inf
        for _ in range(repeats):
            t = time.process_time()
            q = qualifying_contacts(i, j, alpha, stressed, amax)
            ch = find_chains(n, i, j, q, ids)
            best = min(best, time.process_time() - t)
        out[f"alpha{int(amax)}"] = {"seconds": best, "contacts_per_s": len(i) / best, "chains": ch.count}
    return out


def _median_run(rs: list[dict]) -> dict:
    """Element-wise median of the numeric fields of several end-to-end results."""
    out = dict(rs[-1])
    for k in (
        "wall",
        "cpu",
        "sys_cpu",
        "page_faults",
        "warm_cpu",
        "warm_sys_cpu",
        "warm_page_faults",
        "parse_only",
        "parse_cpu",
        "raw_write_cpu",
        "raw_write_bytes",
        "parquet_write_cpu",
        "maxrss_mb",
    ):
        out[k] = float(np.median([r[k] for r in rs]))
    for k in ("seconds", "cpu_seconds", "warm_cpu_seconds"):
        out[k] = {q: float(np.median([r[k][q] for r in rs])) for q in rs[0][k]}
    return out


def _side_by_side(med: dict, n_pairs: int, n_atoms: int, repeats: int, what: str):
    b, c = med["baseline"], med["current"]
    print(f"\nside by side ({what}), medians of {repeats} interleaved runs each (CPU seconds, 1 core):")
    print(f"{'':34s} {'baseline':>10s} {'current':>10s} {'base/cur':>9s}")

    def row(name, vb, vc, fmt="10.3f"):
        print(f"{name:34s} {vb:{fmt}} {vc:{fmt}} {vb / vc if vc else float('nan'):9.2f}")

    for q in ("parse", "compute", "write", "total"):
        row(f"analyse CPU s: {q}", b["cpu_seconds"][q], c["cpu_seconds"][q])
    row("parse-only CPU s (both files)", b["parse_cpu"], c["parse_cpu"])
    row("end-to-end CPU s (cold: fresh process)", b["cpu"], c["cpu"])
    row("end-to-end CPU s (warm: second pass)", b["warm_cpu"], c["warm_cpu"])
    row("end-to-end wall s (child)", b["wall"], c["wall"])
    row("peak RSS MB", b["maxrss_mb"], c["maxrss_mb"], "10.0f")
    for lab, e in (("baseline", b), ("current", c)):
        s = e["cpu_seconds"]
        print(
            f"  {lab:9s} (parser {e.get('parser', '?')}, kernels {e.get('kernels', 'numpy')}): {n_pairs / e['cpu']:.3g} contacts/s end to end (CPU), "
            f"non-parsing/parsing = {(s['total'] - s['parse']) / s['parse']:.2f}"
        )
    print(f"({n_pairs} contacts, {n_atoms} particles; base/cur > 1 means the current code is faster)")


def machine_facts() -> dict:
    """CPUs, CPU model, niceness, load average and library versions of the machine running this."""
    model = cpu_model()
    import pyarrow
    import scipy

    return {
        "cpus": os.cpu_count(),
        "cpu_model": model or platform.processor() or None,
        "platform": platform.platform(),
        "niceness": os.nice(0),
        "child_pinned_to_cpu0": bool(shutil.which("taskset")),
        "load_average_at_start_1_5_15min": [round(v, 2) for v in os.getloadavg()],
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pyarrow": pyarrow.__version__,
        "scipy": scipy.__version__,
    }


def result_json(a, med: dict, versions, what: str, n_pairs: int, n_atoms: int, d: Path, c: dict, machine: dict) -> dict:
    """The small machine-readable result of ``--json``: medians over the repeats, CPU seconds on one core."""

    def version(e: dict) -> dict:
        s = e["cpu_seconds"]
        return {
            "parser": e.get("parser"),
            "kernels": e.get("kernels"),
            "cpu_seconds_per_stage": {k: round(v, 4) for k, v in s.items()},
            "end_to_end_cpu_seconds": {"cold": round(e["cpu"], 4), "warm": round(e["warm_cpu"], 4)},
            "of_which_kernel_cpu_seconds": {"cold": round(e["sys_cpu"], 4), "warm": round(e["warm_sys_cpu"], 4)},
            "end_to_end_contacts_per_s": {"cold": round(n_pairs / e["cpu"]), "warm": round(n_pairs / e["warm_cpu"])},
            "parse_only_cpu_seconds": round(e["parse_cpu"], 4),
            "non_parsing_over_parsing": round((s["total"] - s["parse"]) / s["parse"], 3),
            "wall_seconds_child": round(e["wall"], 4),
            "peak_rss_mb": round(e["maxrss_mb"]),
        }

    return {
        "benchmark": "benchmarks/postproc_bench.py",
        "command": "python benchmarks/postproc_bench.py " + shlex.join(sys.argv[1:]),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "machine": machine,
        "input": {
            "snapshot": a.snapshot,
            "supercell_n": a.n,
            "particles": n_atoms,
            "contacts": n_pairs,
            "atoms_text_bytes": (d / "atoms.dump").stat().st_size,
            "pairs_text_bytes": (d / "pairs.dump").stat().st_size,
            "alpha_max_deg": 90.0,
            "layout": "liggghts",
            "dim": 2,
        },
        "repeats": a.repeats,
        "statistic": "median over the repeats; CPU seconds (process_time) of one child process pinned to "
        "one core; stages as summary.json cpu_seconds (total also holds the CDF tables, "
        "bootstrap and summary); cold = first pass of a fresh process, warm = a second pass",
        "comparison": what if len(versions) > 1 else None,
        "versions": {k: version(med[k]) for k, *_ in versions},
        "chain_detection_alone": {
            "contacts": c["contacts"],
            "particles": c["particles"],
            "statistic": "best of 3, CPU seconds",
            **{
                k: {"cpu_seconds": round(c[k]["seconds"], 4), "contacts_per_s": round(c[k]["contacts_per_s"])}
                for k in ("alpha90", "alpha45")
            },
        },
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=50, help="supercell N for the end-to-end run (50 -> 1.04 M particles)")
    ap.add_argument("--chain-n", type=int, default=100, help="supercell N for chain detection alone")
    ap.add_argument("--snapshot", type=int, default=2000)
    ap.add_argument("--reuse", action="store_true", help="reuse an existing supercell text dump")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "out" / "postproc"))
    ap.add_argument("--repeats", type=int, default=1, help="end-to-end runs per code version (medians)")
    ap.add_argument("--baseline", default=None, help="directory holding an older postproc package to time side by side")
    ap.add_argument(
        "--compare-parsers",
        action="store_true",
        help="time the pyarrow fast path (baseline) against the compiled parser (current), same code",
    )
    ap.add_argument(
        "--compare-kernels",
        action="store_true",
        help="time the numpy analysis (baseline) against the compiled loops (current), same code",
    )
    ap.add_argument(
        "--json",
        default=None,
        metavar="PATH",
        help="also write a small result file (command, date, machine, medians), "
        "e.g. benchmarks/results/postproc_bench.json",
    )
    a = ap.parse_args()
    machine = machine_facts()  # before the work: the load average the runs started under
    out = Path(a.out)
    d = out / f"supercell_{a.n}"
    t = time.perf_counter()
    if a.reuse and (d / "meta.json").exists():
        n_atoms = next(readers.iter_snapshots(d / "atoms.dump")).data.shape[0]
        n_pairs = next(readers.iter_snapshots(d / "pairs.dump", n_columns=13)).data.shape[0]
    else:
        n_atoms, n_pairs = write_supercell(a.snapshot, a.n, d)
    t_write = time.perf_counter() - t
    print(
        f"tiled peer snapshot T={a.snapshot} into {a.n}x{a.n}: {n_atoms} particles, {n_pairs} contacts "
        f"({t_write:.1f} s to write/read the text)"
    )
    if sum(map(bool, (a.baseline, a.compare_parsers, a.compare_kernels))) > 1:
        ap.error("--baseline, --compare-parsers and --compare-kernels are exclusive")
    if a.compare_parsers:
        versions = [("current", ROOT, "c", "auto"), ("baseline", ROOT, "pyarrow", "auto")]
        what = "baseline = pyarrow CSV fast path, current = compiled parser"
    elif a.compare_kernels:
        versions = [("current", ROOT, "auto", "c"), ("baseline", ROOT, "auto", "numpy")]
        what = "baseline = numpy analysis, current = compiled loops (postproc/_kernels.c)"
    else:
        versions = [("current", ROOT, "auto", "auto")] + (
            [("baseline", Path(a.baseline), "auto", "auto")] if a.baseline else []
        )
        what = f"baseline = {a.baseline}, current = this tree"
    runs = {k: [] for k, *_ in versions}
    for r in range(a.repeats):
        # interleaved, so both versions see the same load, and in alternating order (ABBA...): a run
        # that follows another child can differ from the first (identical parse code measured 0.115
        # vs 0.149 s median with a fixed order)
        for k, root, parser, kern in versions if r % 2 == 0 else versions[::-1]:
            runs[k].append(end_to_end(d, root, parser, kern))
    med = {k: _median_run(v) for k, v in runs.items()}
    if len(versions) > 1:
        _side_by_side(med, n_pairs, n_atoms, a.repeats, what)
    e = med["current"]
    s = e["cpu_seconds"]  # CPU time: the machine is shared, wall time is not reliable
    nonparse = s["total"] - s["parse"]  # everything except reading + parsing
    c = chain_only(a.snapshot, a.chain_n)
    w = e["warm_cpu_seconds"]
    rows = [
        ("end-to-end contacts/s (1 core, wall)", n_pairs / e["wall"], 2e6, 80e3),
        ("end-to-end contacts/s (1 core, CPU time)", n_pairs / e["cpu"], 2e6, 80e3),
        ("end-to-end contacts/s (warm 2nd pass, CPU)", n_pairs / e["warm_cpu"], 2e6, 80e3),
        ("end-to-end contacts/s (cold, user CPU only)", n_pairs / (e["cpu"] - e["sys_cpu"]), 2e6, 80e3),
        ("end-to-end rows/s (contacts+particles)", (n_pairs + n_atoms) / e["wall"], None, None),
        ("parse-only contacts/s (CPU time)", n_pairs / e["parse_cpu"], None, None),
        ("parse-only rows/s (CPU time)", (n_pairs + n_atoms) / e["parse_cpu"], None, None),
        ("non-parsing / parsing CPU time", nonparse / s["parse"], 1.0, None),
        ("non-parsing / parsing (warm 2nd pass)", (w["total"] - w["parse"]) / w["parse"], 1.0, None),
        ("chain detection contacts/s (alpha 90, CPU)", c["alpha90"]["contacts_per_s"], 3e6, 2.25e6),
        ("chain detection contacts/s (alpha 45, CPU)", c["alpha45"]["contacts_per_s"], 3e6, 2.25e6),
    ]
    print(f"\n{'metric':42s} {'measured':>12s} {'goal':>10s} {'meas/goal':>9s} {'tool':>10s} {'meas/tool':>9s}")
    for name, v, g, tool in rows:
        gs = f"{g:10.3g}" if g else f"{'-':>10s}"
        rg = (f"{g / v:9.2f}" if name.startswith("non-parsing") else f"{v / g:9.2f}") if g else f"{'-':>9s}"
        ts = f"{tool:10.3g}" if tool else f"{'-':>10s}"
        rt = f"{v / tool:9.1f}" if tool else f"{'-':>9s}"
        print(f"{name:42s} {v:12.4g} {gs} {rg} {ts} {rt}")
    print(
        "(for 'non-parsing / parsing' the meas/goal column is goal/measured: >= 1 meets the goal;"
        " tool = authors' C++ tool as measured on this machine: 73-87 k contacts/s whole file, "
        "1.7-2.8 M contacts/s chain search, stack overflow at 259 k particles with alpha = pi/2)"
    )
    print(
        f"\n1 M-particle case: {n_atoms} particles at alpha_max = 90 deg ran without a crash; "
        f"wall {e['wall']:.1f} s, CPU {e['cpu']:.1f} s (CPU: parse {s['parse']:.1f} s, compute {s['compute']:.1f} s, "
        f"write {s['write']:.1f} s, CDFs+summary {s['total'] - s['parse'] - s['compute'] - s['write']:.1f} s), chains {e['counts']['chains']}, "
        f"fraction in chains {e['counts']['fraction_in_chains']:.3f}; peak RSS {e['maxrss_mb']:.0f} MB"
    )
    budget = n_pairs / 2e6
    floor = e["parse_cpu"] + e["raw_write_cpu"]
    print(
        f"cold pass: {e['sys_cpu']:.2f} s of the CPU time in the kernel, {e['page_faults']:.0f} page faults; "
        f"warm pass: {e['warm_sys_cpu']:.2f} s, {e['warm_page_faults']:.0f}"
    )
    print(
        f"floors: parsing alone {e['parse_cpu']:.3f} s + writing the output columns as raw bytes "
        f"({e['raw_write_bytes'] / 1e6:.0f} MB, one write() per column) {e['raw_write_cpu']:.3f} s = {floor:.3f} s "
        f"against the {budget:.3f} s that 2e6 contacts/s allows ({floor / budget:.2f}x the budget before any analysis)"
    )
    # the two stages the issue fixes the tool for (parquet output, scipy.sparse.csgraph chains),
    # each timed alone: a floor for the non-parsing work whatever the analysis costs
    chain_s = n_pairs / c["alpha90"]["contacts_per_s"]  # at this supercell's size
    lib_floor = e["parquet_write_cpu"] + chain_s
    print(
        f"floors of the non-parsing work: the parquet writer alone on the two output tables (from memory, "
        f"best of 3) {e['parquet_write_cpu']:.3f} s + chain detection alone ({n_pairs} contacts at the rate "
        f"below) {chain_s:.3f} s = {lib_floor:.3f} s = {lib_floor / e['parse_cpu']:.2f}x parsing alone, before "
        f"stress, axes and angles; with parsing: {(lib_floor + e['parse_cpu']) / budget:.2f}x the budget"
    )
    print(
        f"chain detection alone on {c['contacts']} contacts / {c['particles']} particles: "
        f"{c['alpha90']['seconds']:.3f} s (alpha 90), {c['alpha45']['seconds']:.3f} s (alpha 45) CPU, best of 3"
    )
    res = {"n": a.n, "particles": n_atoms, "contacts": n_pairs, "end_to_end": e, "chain_only": c, "runs": runs}
    (out / "results.json").write_text(json.dumps(res, indent=2))
    if a.json:
        small = result_json(a, med, versions, what, n_pairs, n_atoms, d, c, machine)
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps(small, indent=2) + "\n")
        print(f"wrote {a.json}")
    print(
        f"peak RSS of this driver (tiler + chain test): "
        f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB"
    )


if __name__ == "__main__":
    main()
