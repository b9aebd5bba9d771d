#!/usr/bin/env python3
"""Is a hopper run the filled, dense hopper the analysis assumes?  Height profile of one run.

    .venv/bin/python benchmarks/hopper_profile.py RUN_DIR [RUN_DIR ...] [--bin 5] [--last 5]
        [--phi-pile 0.7] [--csv OUT.csv]

RUN_DIR is a simulation directory written by inputs/run.py (either engine, `hopper` or `shaken`).
A thin user of postproc.flow.HopperFlow (an MDAnalysis AnalysisBase over the atoms trajectory, the
same code as the workflow's profile.png and flow.json): for the last ``--last`` snapshots, per height
bin of ``--bin`` d_p above the outlet, the grains, area fraction over the funnel area, mean v_y and
|v|, contacts per grain and share with >= 2 contacts; per run the grains below the outlet, in the
funnel and above the wall tops, the pile surface (top of the contiguous bins with phi >= ``--phi-pile``
from the outlet up), the grains, Z and >= 2-contact share in the pile, and the outflow through the outlet.
Means over the snapshots; +- is the standard deviation between snapshots.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from postproc import flow, pictures

ROOT = Path(__file__).resolve().parent.parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--bin", type=float, default=5.0, help="height bin [d_p]")
    ap.add_argument("--last", type=int, default=5, help="number of last snapshots averaged")
    ap.add_argument("--phi-pile", type=float, default=0.7, help="area fraction that counts as pile")
    ap.add_argument("--csv", type=Path, default=None, help="write the profiles (all runs) to this CSV")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore", RuntimeWarning)  # NaN means of an empty pile print as nan
    tables = []
    for run in args.runs:
        f = flow.run_flow(run, pile_phi=args.phi_pile, bin_height=args.bin, last=args.last)
        if f is None:
            raise SystemExit(f"hopper_profile: {run} is not a hopper run")
        r = f.results
        n = int(r.count[0].sum())
        sd = lambda a: float(np.nanstd(a, ddof=1)) if len(a) > 1 else 0.0  # noqa: E731
        prof = pictures.profile_table(f)
        print(
            f"\n{run}  (snapshots {r.steps[0]}..{r.steps[-1]}, N = {n}, wall top h = "
            f"{f.funnel.wall_top_y - f.funnel.outlet_y:.1f})"
        )
        print(prof.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
        print(
            f"stream (h < 0) {np.mean(r.n_stream):.0f} ({np.mean(r.n_stream) / n:.1%}), funnel "
            f"{np.mean(r.n_funnel):.0f} ({np.mean(r.n_funnel) / n:.1%} +- {sd(r.n_funnel) / n:.1%}), above the walls "
            f"{np.mean(r.n_above):.0f}; pile surface h = {np.mean(r.pile_surface):.0f} (phi >= {args.phi_pile} below), "
            f"pile {np.mean(r.n_pile):.0f} grains ({np.mean(r.n_pile) / n:.1%}), Z in the pile "
            f"{np.nanmean(r.z_pile):.2f} +- {sd(r.z_pile):.2f}, >= 2 contacts {np.nanmean(r.stressed_pile):.1%}; "
            f"outflow {r.discharge:.3g} per sqrt(d_p/g); funnel drift {r.steadiness['drift']:+.1%}"
        )
        prof.insert(0, "run", str(run))
        tables.append(prof)
    if args.csv:
        pd.concat(tables).to_csv(args.csv, index=False)
        print(f"\nwrote {args.csv}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
