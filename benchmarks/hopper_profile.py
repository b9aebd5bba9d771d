#!/usr/bin/env python3
"""Is a hopper run the filled, dense hopper the analysis assumes?  Height profile of one run.

    .venv/bin/python benchmarks/hopper_profile.py RUN_DIR [RUN_DIR ...] [--bin 5] [--last 5]
        [--phi-pile 0.7] [--csv OUT.csv]

RUN_DIR is a simulation directory written by inputs/run.py (either engine, `hopper` or
`shaken`): ``meta.json`` + ``atoms.<step>.dump`` + ``pairs.<step>.dump``.  Heights h are
measured from the outlet (LAMMPS: y = 0, LIGGGHTS: ``outlet_y``), in d_p.  For the last
``--last`` snapshots, per height bin of ``--bin`` d_p:

* ``n``: grains per snapshot; ``phi``: their disc area over the funnel area of the bin
  (funnel width opening + 2 h / tan psi, limited by the box width; below the outlet and
  above the wall tops: the box width);
* ``vy``: median vertical velocity [sqrt(g d_p)]; ``Z``: contacts per grain (a contact is a
  pair row with a non-zero normal force); ``stressed``: share of grains with >= 2 contacts.

Summary per run: grains below the outlet (stream), in the funnel (0 < h < wall top) and
above; the pile surface = the top of the highest bin, counted from the outlet up, below
which every bin has phi >= ``--phi-pile``; grains in the pile, and the mean Z and stressed
share there; everything between the pile surface and the box top is rain.  Averages over
the snapshots; the spread is the standard deviation between snapshots.
"""
from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from postproc import readers  # noqa: E402


def geometry(meta: dict) -> dict:
    """Outlet y, wall top height above the outlet, psi [deg], opening [d_p], engine, pair columns."""
    dm = meta.get("deck_meta", {})
    g = dm.get("scene_geometry")
    if isinstance(g, str):
        g = json.loads(g)
    if g:  # LAMMPS
        return {"engine": "lammps", "outlet_y": float(g["outlet_y"]),
                "wall_top": float(g["wall_top_y"]) - float(g["outlet_y"]),
                "psi": float(g["psi_deg"]), "opening": float(g["opening"]),
                "pair_columns": dm["pair_columns"], "ids": ("id_i", "id_j"), "fn": ("fnx", "fny")}
    try:  # LIGGGHTS
        return {"engine": "liggghts", "outlet_y": float(dm["outlet_y"]),
                "wall_top": float(dm["wall_top_y"]) - float(dm["outlet_y"]),
                "psi": float(dm["psi"]), "opening": float(dm["opening"]),
                "pair_columns": dm["pair_column_names"], "ids": ("id_i", "id_j"), "fn": ("fnx", "fny")}
    except KeyError as e:
        raise SystemExit(f"hopper_profile: meta.json has no hopper geometry (missing {e}); is this a hopper run?")


def _as_list(v):
    return json.loads(v) if isinstance(v, str) else list(v)


def snapshot_steps(run: Path) -> list[int]:
    steps = sorted(int(m.group(1)) for p in run.glob("atoms.*.dump")
                   if (m := re.fullmatch(r"atoms\.(\d+)\.dump", p.name)))
    if not steps:
        raise SystemExit(f"hopper_profile: no atoms.<step>.dump in {run}")
    return steps


def one_snapshot(run: Path, step: int, at: readers.Snapshot, geo: dict, edges: np.ndarray) -> pd.DataFrame:
    """Per-bin table of one snapshot (``at``: its parsed atoms dump): n, area, vy (median), contacts,
    stressed."""
    cols = _as_list(geo["pair_columns"])
    pairs = next(readers.iter_snapshots(run / f"pairs.{step}.dump", names=cols, n_columns=len(cols)))
    ids = at.col("id").astype(np.int64)
    h = at.col("y") - geo["outlet_y"]
    radius = at.col("radius")
    vy = at.col("vy")
    touching = np.hypot(pairs.col(geo["fn"][0]), pairs.col(geo["fn"][1])) > 0.0
    lookup = np.full(ids.max() + 1, -1, dtype=np.int64)
    lookup[ids] = np.arange(len(ids))
    ends = np.concatenate([pairs.col(geo["ids"][0])[touching], pairs.col(geo["ids"][1])[touching]]).astype(np.int64)
    contacts = np.bincount(lookup[ends], minlength=len(ids))
    b = np.digitize(h, edges) - 1
    ok = (b >= 0) & (b < len(edges) - 1)
    df = pd.DataFrame({"bin": b[ok], "area": np.pi * radius[ok] ** 2, "vy": vy[ok],
                       "Z": contacts[ok], "stressed": contacts[ok] >= 2})
    out = df.groupby("bin").agg(n=("area", "size"), disc_area=("area", "sum"), vy=("vy", "median"),
                                Z=("Z", "mean"), stressed=("stressed", "mean"))
    out = out.reindex(range(len(edges) - 1))
    out["n"] = out["n"].fillna(0)
    out["disc_area"] = out["disc_area"].fillna(0.0)
    out["step"] = step
    out.attrs["n_total"] = len(ids)
    out.attrs["box_width"] = float(at.box.hi[0] - at.box.lo[0])
    return out


def profile(run: Path, bin_width: float, last: int, phi_pile: float) -> tuple[pd.DataFrame, dict]:
    meta = json.loads((run / "meta.json").read_text())
    geo = geometry(meta)
    steps = snapshot_steps(run)[-last:]
    atoms = {s: next(readers.iter_snapshots(run / f"atoms.{s}.dump")) for s in steps}
    y_lo, y_hi = float(atoms[steps[0]].box.lo[1]), float(atoms[steps[0]].box.hi[1])
    h_lo, h_hi = y_lo - geo["outlet_y"], y_hi - geo["outlet_y"]
    edges = np.arange(math.floor(h_lo / bin_width) * bin_width, h_hi + bin_width, bin_width)
    tables = [one_snapshot(run, s, atoms[s], geo, edges) for s in steps]
    width_box = tables[0].attrs["box_width"]
    mid = 0.5 * (edges[:-1] + edges[1:])
    width = np.where((mid > 0) & (mid < geo["wall_top"]),
                     np.minimum(geo["opening"] + 2.0 * mid / math.tan(math.radians(geo["psi"])), width_box),
                     width_box)
    lo_clip = np.maximum(edges[:-1], h_lo)
    hi_clip = np.minimum(edges[1:], h_hi)
    bin_area = width * (hi_clip - lo_clip)
    stack = pd.concat(tables)
    stack["phi"] = stack["disc_area"] / np.tile(bin_area, len(tables))
    prof = stack.groupby(level=0).agg(n=("n", "mean"), phi=("phi", "mean"), vy=("vy", "mean"),
                                      Z=("Z", "mean"), stressed=("stressed", "mean"))
    prof.insert(0, "h_hi", edges[1:])
    prof.insert(0, "h_lo", edges[:-1])
    # pile surface: top of the contiguous run of dense bins from the outlet up
    inside = np.flatnonzero(edges[:-1] >= 0)
    dense = prof["phi"].to_numpy()[inside] >= phi_pile
    n_dense = int(np.argmin(dense)) if not dense.all() else len(dense)
    surface = float(edges[inside[0] + n_dense]) if n_dense else 0.0
    per_snap = []
    for t in tables:
        h_mid = 0.5 * (edges[:-1] + edges[1:])
        n = t["n"].to_numpy()
        pile = (h_mid > 0) & (h_mid < surface)
        zsum = (t["Z"].fillna(0) * t["n"]).to_numpy()
        ssum = (t["stressed"].fillna(0) * t["n"]).to_numpy()
        per_snap.append({
            "stream": n[h_mid < 0].sum(), "funnel": n[(h_mid > 0) & (h_mid < geo["wall_top"])].sum(),
            "above_walls": n[h_mid > geo["wall_top"]].sum(), "pile": n[pile].sum(),
            "Z_pile": zsum[pile].sum() / max(n[pile].sum(), 1), "stressed_pile": ssum[pile].sum() / max(n[pile].sum(), 1),
            "Z_all": zsum.sum() / max(n.sum(), 1)})
    ps = pd.DataFrame(per_snap)
    summary = {"run": str(run), "engine": geo["engine"], "snapshots": steps, "n_total": tables[0].attrs["n_total"],
               "wall_top_h": geo["wall_top"], "box_h": [h_lo, h_hi], "pile_surface_h": surface,
               **{f"{k}_mean": float(ps[k].mean()) for k in ps}, **{f"{k}_sd": float(ps[k].std(ddof=1)) if len(ps) > 1
                                                                     else 0.0 for k in ps}}
    return prof, summary


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--bin", type=float, default=5.0, help="height bin [d_p]")
    ap.add_argument("--last", type=int, default=5, help="number of last snapshots averaged")
    ap.add_argument("--phi-pile", type=float, default=0.7, help="area fraction that counts as pile")
    ap.add_argument("--csv", type=Path, default=None, help="write the profiles (all runs) to this CSV")
    args = ap.parse_args(argv)
    rows = []
    for run in args.runs:
        prof, s = profile(run, args.bin, args.last, args.phi_pile)
        n = s["n_total"]
        print(f"\n{run}  ({s['engine']}, snapshots {s['snapshots'][0]}..{s['snapshots'][-1]}, N = {n}, "
              f"wall top h = {s['wall_top_h']:.1f}, box h = [{s['box_h'][0]:.1f}, {s['box_h'][1]:.1f}])")
        print(prof.to_string(float_format=lambda v: f"{v:.3g}"))
        print(f"stream (h < 0) {s['stream_mean']:.0f} ({s['stream_mean'] / n:.1%}), funnel {s['funnel_mean']:.0f} "
              f"({s['funnel_mean'] / n:.1%} +- {s['funnel_sd'] / n:.1%}), above the walls {s['above_walls_mean']:.0f}; "
              f"pile surface h = {s['pile_surface_h']:.0f} (phi >= {args.phi_pile} below), pile {s['pile_mean']:.0f} "
              f"grains ({s['pile_mean'] / n:.1%}), Z in the pile {s['Z_pile_mean']:.2f} +- {s['Z_pile_sd']:.2f}, "
              f">= 2 contacts {s['stressed_pile_mean']:.1%}; Z over all grains {s['Z_all_mean']:.2f}")
        prof.insert(0, "run", str(run))
        rows.append(prof)
    if args.csv:
        pd.concat(rows).to_csv(args.csv, index=False)
        print(f"\nwrote {args.csv}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
