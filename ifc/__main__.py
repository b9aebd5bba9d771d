"""Command line: ``python -m ifc --step 1 --out DIR [--sampling nodes|centred]``.

Writes DIR/distributions.csv, DIR/summary.json, DIR/fig2.png, DIR/fig3.png: built in a sibling
scratch folder and published as one set (``postproc.atomic.publish_files``: the folder is swapped,
so a reader sees the previous four files or the new four, never a mix).  Every option is checked
before the model runs, the memory a grid needs included.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
import time

import numpy as np


def _atomic_write_text(path, text):
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp_", dir=d)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def finite(text: str) -> float:
    """argparse type: a finite number (NaN and infinities refused)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


# Peak memory of a run, measured (exact method, one process; tests/test_bad_inputs.py holds the
# bound): ~200 MB of interpreter and libraries, ~900 bytes per (theta2, theta3) cell of the model
# grid (step 1: 296 MB, step 0.5: 651 MB peak RSS) and ~150 bytes per cell of the Fig. 2 maps
# (map step 0.5: 289 MB, 0.25: 511 MB).
BASE_BYTES = 200e6
BYTES_PER_GRID_CELL = 900.0
BYTES_PER_MAP_CELL = 150.0


def memory_estimate(step: float, map_step: float | None) -> float:
    """Estimated peak memory [bytes] of a run with grid ``step`` and, when figures are drawn,
    map grid ``map_step`` (degrees)."""
    est = BASE_BYTES + BYTES_PER_GRID_CELL * (360.0 / step) ** 2
    if map_step is not None:
        est += BYTES_PER_MAP_CELL * (360.0 / map_step) ** 2
    return est


def available_memory() -> float:
    """Memory this machine can give a new process [bytes]: MemAvailable, else the physical memory."""
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemAvailable:"):
                return float(line.split()[1]) * 1024
    except OSError:
        pass
    return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def parse_args(argv=None):
    p = argparse.ArgumentParser(
        prog="python -m ifc", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--step", type=finite, default=1.0, help="grid step in degrees (divides 360)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--sampling", choices=("nodes", "centred"), default="centred")
    p.add_argument(
        "--method",
        choices=("exact", "fft", "bruteforce"),
        default="exact",
        help="pair method for p(delta), p(alpha) (default exact)",
    )
    p.add_argument("--angle-bin", type=finite, default=1.0, help="bin width for beta, delta, alpha")
    p.add_argument("--A-bin", type=finite, default=0.02, help="bin width for A")
    p.add_argument("--min-separation", type=finite, default=60.0, help="angle constraint s (deg)")
    p.add_argument(
        "--tensile-cap",
        type=finite,
        default=0.0,
        help="largest tensile force allowed by the force constraint, units of |f1|",
    )
    p.add_argument(
        "--map-step", type=finite, default=0.5, help="grid step (deg) of the beta/A maps in fig2.png (cell-centred)"
    )
    p.add_argument("--no-figures", action="store_true", help="skip fig2.png / fig3.png")
    a = p.parse_args(argv)
    # validate everything before any long work, the memory first (a grid is allocated to check the step)
    for name, v in (("--step", a.step), ("--map-step", a.map_step)):
        if not v > 0:
            p.error(f"{name} must be > 0, got {v:g}")
    need, have = memory_estimate(a.step, None if a.no_figures else a.map_step), available_memory()
    if need > have:
        maps = (
            ""
            if a.no_figures
            else (
                f", Fig. 2 maps {360 / a.map_step:.0f} x {360 / a.map_step:.0f} at "
                f"~{BYTES_PER_MAP_CELL:.0f} bytes per cell"
            )
        )
        p.error(
            f"--step {a.step:g}{'' if a.no_figures else f' with --map-step {a.map_step:g}'} needs about "
            f"{need / 1e9:.3g} GB of memory (model grid {360 / a.step:.0f} x {360 / a.step:.0f} at "
            f"~{BYTES_PER_GRID_CELL:.0f} bytes per cell{maps}), more than the {have / 1e9:.3g} GB available"
        )

    from .constraints import ConstraintSet, angle_grid

    try:
        angle_grid(a.step, a.sampling)
        angle_grid(a.map_step, "centred")
        ConstraintSet("check", True, True, a.min_separation, a.tensile_cap)
        for name, w, span in (("--angle-bin", a.angle_bin, 90.0), ("--A-bin", a.A_bin, 6.0)):
            n = span / w
            if not (w > 0 and abs(n - round(n)) < 1e-9):
                raise ValueError(f"{name} must be > 0 and divide {span}, got {w}")
    except ValueError as exc:
        p.error(str(exc))
    if a.method == "bruteforce" and a.step < 2:
        p.error("--method bruteforce is a test reference; use it only with --step >= 2")
    return a


def main(argv=None) -> int:
    a = parse_args(argv)
    from .model import run_model, tidy_csv

    if os.path.lexists(a.out) and not os.path.isdir(a.out):
        print(f"python -m ifc: error: --out {a.out}: exists and is not a folder", file=sys.stderr)
        return 2
    try:
        os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    except OSError as exc:
        print(f"python -m ifc: error: --out {a.out}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    parent = os.path.dirname(os.path.abspath(a.out))
    if not os.access(parent, os.W_OK | os.X_OK):
        print(f"python -m ifc: error: --out {a.out}: cannot write into {parent} (permission denied)", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    res = run_model(
        a.step,
        a.sampling,
        angle_bin=a.angle_bin,
        A_bin=a.A_bin,
        min_separation=a.min_separation,
        tensile_cap=a.tensile_cap,
        method=a.method,
    )
    empty = [
        name
        for name, v in res.summary.items()
        if isinstance(v, dict) and "n_configs" in v and not (v["n_configs"] and v["n_pairs"])
    ]
    if empty:
        print(
            f"python -m ifc: error: --step {a.step:g} ({a.sampling}) leaves no admissible configuration or "
            f"pair in the set(s) {', '.join(empty)}; no distribution can be formed (use a finer step, e.g. <= 10)",
            file=sys.stderr,
        )
        return 2
    from postproc import atomic

    out = os.path.abspath(a.out)
    scratch = os.path.join(os.path.dirname(out), f".{os.path.basename(out)}.tmp-{os.getpid()}")
    atomic.remove_stale(os.path.dirname(out), f".{os.path.basename(out)}.tmp-")
    os.makedirs(scratch, exist_ok=True)
    try:
        _atomic_write_text(os.path.join(scratch, "distributions.csv"), tidy_csv(res.columns))
        names = ["distributions.csv", "summary.json"]
        if not a.no_figures:
            from .figures import figure2, figure3  # matplotlib only when figures are drawn

            insets = {"beta": {}}
            edges = np.logspace(-3, np.log10(90), 40)
            for name, s in res.samples.items():
                b = np.abs(s.beta[s.beta_ok])
                h, _ = np.histogram(b, bins=edges)
                insets["beta"][name] = (np.sqrt(edges[:-1] * edges[1:]), h / (b.size * np.diff(edges)))
            figure2(
                os.path.join(scratch, "fig2.png"), map_step=a.map_step, min_separation=a.min_separation, conf=res.conf
            )
            figure3(os.path.join(scratch, "fig3.png"), res.columns, insets)
            names += ["fig2.png", "fig3.png"]
        summary = dict(res.summary)
        summary["seconds"] = time.perf_counter() - t0
        _atomic_write_text(os.path.join(scratch, "summary.json"), json.dumps(summary, indent=2) + "\n")
        try:
            atomic.publish_files({n: os.path.join(scratch, n) for n in names}, out)
        except atomic.PublishError as exc:
            print(f"python -m ifc: error: {exc}", file=sys.stderr)
            return 2
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    print(json.dumps({k: summary[k] for k in ("step", "sampling", "seconds")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
