"""Command line: ``python -m ifc --step 1 --out DIR [--sampling nodes|centred]``.

Writes DIR/distributions.csv, DIR/summary.json, DIR/fig2.png, DIR/fig3.png (each file written to a
temporary name and renamed; summary.json is written last, so its presence marks a complete run).
"""
from __future__ import annotations

import argparse
import json
import os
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


def parse_args(argv=None):
    p = argparse.ArgumentParser(prog="python -m ifc", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--step", type=float, default=1.0, help="grid step in degrees (divides 360)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--sampling", choices=("nodes", "centred"), default="centred")
    p.add_argument("--method", choices=("exact", "fft", "bruteforce"), default="exact",
                   help="pair method for p(delta), p(alpha) (default exact)")
    p.add_argument("--angle-bin", type=float, default=1.0, help="bin width for beta, delta, alpha")
    p.add_argument("--A-bin", type=float, default=0.02, help="bin width for A")
    p.add_argument("--min-separation", type=float, default=60.0, help="angle constraint s (deg)")
    p.add_argument("--tensile-cap", type=float, default=0.0,
                   help="largest tensile force allowed by the force constraint, units of |f1|")
    p.add_argument("--map-step", type=float, default=0.5,
                   help="grid step (deg) of the beta/A maps in fig2.png (cell-centred)")
    p.add_argument("--no-figures", action="store_true", help="skip fig2.png / fig3.png")
    a = p.parse_args(argv)
    # validate everything before any long work
    from .constraints import angle_grid, ConstraintSet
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

    os.makedirs(a.out, exist_ok=True)
    t0 = time.perf_counter()
    res = run_model(a.step, a.sampling, angle_bin=a.angle_bin, A_bin=a.A_bin,
                    min_separation=a.min_separation, tensile_cap=a.tensile_cap, method=a.method)
    _atomic_write_text(os.path.join(a.out, "distributions.csv"), tidy_csv(res.columns))
    if not a.no_figures:
        from .figures import figure2, figure3   # matplotlib only when figures are drawn
        insets = {"beta": {}}
        edges = np.logspace(-3, np.log10(90), 40)
        for name, s in res.samples.items():
            b = np.abs(s.beta[s.beta_ok])
            h, _ = np.histogram(b, bins=edges)
            insets["beta"][name] = (np.sqrt(edges[:-1] * edges[1:]), h / (b.size * np.diff(edges)))
        figure2(os.path.join(a.out, "fig2.png"), map_step=a.map_step,
                min_separation=a.min_separation, conf=res.conf)
        figure3(os.path.join(a.out, "fig3.png"), res.columns, insets)
    summary = dict(res.summary)
    summary["seconds"] = time.perf_counter() - t0
    _atomic_write_text(os.path.join(a.out, "summary.json"), json.dumps(summary, indent=2) + "\n")
    print(json.dumps({k: summary[k] for k in ("step", "sampling", "seconds")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
