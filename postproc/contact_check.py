"""An independent contact check: the overlapping pairs found from positions and radii alone
against the engine's pair dump.

For every snapshot of a run (``atoms.<step>.dump`` + ``pairs.<step>.dump``):

* **every dumped pair overlaps**: centre distance d < R_i + R_j;
* **every overlapping pair is dumped**;
* **the branch vectors agree**: the dump's x_i - x_j (LAMMPS ``dx dy dz``; LIGGGHTS ``pos`` of both
  grains, where x_j may be a periodic image) equals the minimum-image x_i - x_j of the positions;
* where the dump carries the overlap (LIGGGHTS ``delta``) it equals R_i + R_j - d.

The box is the one the engine's forces saw.  LAMMPS' ``fix deform`` (the Lees-Edwards shear) tilts
the box at the end of a step, after the forces and the ghost images of the pair dump were computed,
so the pairs and their ``dx`` belong to the tilt ``xy - gdot L_y dt`` of the dump header less one step
(measured: without it every pair across the y boundary is off by gdot L_y dt = 2.26e-4 d_p in the
tiny preset and 1-3 pairs per snapshot change sides; with it the check is exact).  LIGGGHTS prints
its header box to 6 digits, so its edges come from DECK_META (:func:`box_of`).

The search is a float64 :class:`scipy.spatial.cKDTree` over the positions and their periodic
images (shifts n a + m b (+ l c) along the periodic edges, so a Lees-Edwards tilt moves the
images of a y-wrap by ``xy``): cKDTree's own ``boxsize`` torus has no tilt, and MDAnalysis'
``self_capped_distance`` works in single precision (float32 rounds positions ~50 d_p to ~4e-6 d_p,
while overlaps here are 1e-5 to 1e-4 d_p) and its grid refuses a box 1 d_p thick (postproc/README.md).

Tolerance: the dumps print 10 significant digits, so a distance is known to
``rounding = 1e-9 sqrt(dim) (X + L)`` (X the largest |coordinate|, L the largest box edge) and
a pair whose |R_i + R_j - d| is below it is *marginal*: accepted whether dumped or not, and
counted.  Branch vectors must agree within ``rounding`` too (plus the printed digits of the
dump's own vector).  Lengths in d_p; arrays (n, 3) positions, (n,) radii.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from . import readers, scene
from .geometry import Box, minimum_image

DIGITS_REL = 1e-9  # relative rounding of a value printed with %.10g, doubled [-]


class ContactMismatch(AssertionError):
    """The engine's pair dump and the overlaps of the positions disagree; the message names the pair."""


@dataclass
class Overlaps:
    """Overlapping pairs of one snapshot: particle indices ``i < j`` (m,), branch vectors
    ``branch = x_i - x_j`` (m, 3) through the image that touches, overlaps R_i + R_j - d (m,)."""

    i: np.ndarray
    j: np.ndarray
    branch: np.ndarray
    overlap: np.ndarray


def _lattice_shifts(box: Box, dim: int) -> np.ndarray:
    """(k, 3) image shifts: every n a + m b (+ l c) with n, m, l in {-1, 0, 1} along periodic edges
    (the first row is the zero shift)."""
    h = box.h
    axes = [k for k in range(dim) if box.periodic[k]]
    shifts = [np.zeros(3)]
    for combo in itertools.product((-1, 0, 1), repeat=len(axes)):
        if any(combo):
            shifts.append(sum(c * h[:, k] for c, k in zip(combo, axes)))
    return np.array(shifts)


def wrap_into_cell(pos: np.ndarray, box: Box, dim: int) -> np.ndarray:
    """Positions (n, 3) moved by whole edge vectors into the cell lo + H [0, 1)^3 along its
    periodic edges (fractional coordinates s = H^-1 (x - lo), s -= floor(s))."""
    h = box.h
    s = np.linalg.solve(h, (np.asarray(pos, float) - box.lo).T).T
    for k in range(dim):
        if box.periodic[k]:
            s[:, k] -= np.floor(s[:, k])
    return box.lo + s @ h.T


def find_overlaps(pos: np.ndarray, radius: np.ndarray, box: Box, dim: int = 2) -> Overlaps:
    """Every pair with centre distance d < R_i + R_j, through the periodic images of ``box``.
    ``pos`` (n, 3) float64, ``radius`` (n,); with ``dim`` 2 only x, y count (z ignored).
    The box's periodic edges must be longer than the largest diameter (one image per pair)."""
    pos = np.asarray(pos, np.float64)
    radius = np.asarray(radius, np.float64)
    n = len(pos)
    if n == 0:
        return Overlaps(np.empty(0, np.int64), np.empty(0, np.int64), np.empty((0, 3)), np.empty(0))
    cut = 2.0 * float(radius.max())
    if any(box.periodic[k] and box.h[k, k] <= cut for k in range(dim)):
        raise ValueError(f"periodic box edge {box.lengths[:dim]} not longer than the largest diameter {cut}")
    x = wrap_into_cell(pos, box, dim)
    x[:, dim:] = 0.0
    shifts = _lattice_shifts(box, dim)
    shifts[:, dim:] = 0.0
    images = (x[None, :, :] + shifts[:, None, :]).reshape(-1, 3)
    tree = cKDTree(x[:, :dim])
    rows = tree.sparse_distance_matrix(cKDTree(images[:, :dim]), cut, output_type="ndarray")
    i = rows["i"].astype(np.int64)
    k = rows["j"].astype(np.int64)
    j, s = k % n, k // n
    keep = i < j  # each unordered pair once (its mirror (j, i, -s) is dropped)
    i, j, s = i[keep], j[keep], s[keep]
    branch = x[i] - images[k[keep]]
    d = np.sqrt(np.einsum("ij,ij->i", branch[:, :dim], branch[:, :dim]))
    overlap = radius[i] + radius[j] - d
    touch = overlap > 0.0
    return Overlaps(i[touch], j[touch], branch[touch], overlap[touch])


def box_of(snap_box: Box, deck: dict) -> Box:
    """The box of a snapshot, with LIGGGHTS' edges from DECK_META ``box_lx``/``box_ly``/
    ``box_xlo``/``box_ylo`` when present (its dump header prints 6 digits: 43.9808 for
    43.9807621135, enough to misplace a periodic image by 4e-5 d_p); they must agree with the
    header to its digits."""
    if "box_lx" not in deck or snap_box.triclinic:
        return snap_box
    lo, hi = np.array(snap_box.lo, float), np.array(snap_box.hi, float)
    for k, (lo_key, len_key) in enumerate((("box_xlo", "box_lx"), ("box_ylo", "box_ly"))):
        if lo_key in deck and len_key in deck:
            lo_k, len_k = float(deck[lo_key]), float(deck[len_key])
            scale = max(abs(lo_k), abs(lo_k + len_k), 1.0)
            if abs(lo_k - lo[k]) > 1e-5 * scale or abs(lo_k + len_k - hi[k]) > 1e-5 * scale:
                raise ValueError(
                    f"DECK_META box {lo_key}={lo_k} {len_key}={len_k} does not match the dump header [{lo[k]}, {hi[k]}]"
                )
            lo[k], hi[k] = lo_k, lo_k + len_k
    return Box(lo, hi, snap_box.xy, snap_box.xz, snap_box.yz, snap_box.periodic)


@dataclass
class SnapshotCheck:
    """Outcome of one snapshot: counts, the worst deviations and the offending pairs (by id)."""

    step: int
    n_dumped: int
    n_found: int
    n_marginal: int
    rounding: float
    max_branch_error: float
    max_overlap_error: float | None
    missing: list = field(default_factory=list)  # [(id_i, id_j, overlap)] found, not dumped
    not_touching: list = field(default_factory=list)  # [(id_i, id_j, R_i + R_j - d)] dumped, no overlap
    duplicates: list = field(default_factory=list)  # [(id_i, id_j)] dumped more than once
    branch_mismatch: list = field(default_factory=list)  # [(id_i, id_j, |error|)]

    @property
    def ok(self) -> bool:
        return not (self.missing or self.not_touching or self.duplicates or self.branch_mismatch)

    def problem(self) -> str:
        """One line naming the first offending pair of each kind ('' when ok)."""
        parts = []
        if self.missing:
            a, b, o = self.missing[0]
            parts.append(
                f"{len(self.missing)} overlapping pair(s) not in the pair dump, e.g. {a}-{b} (overlap {o:.3g} d_p)"
            )
        if self.not_touching:
            a, b, o = self.not_touching[0]
            parts.append(
                f"{len(self.not_touching)} dumped pair(s) that do not touch, e.g. {a}-{b} (R_i + R_j - d = {o:.3g} d_p)"
            )
        if self.duplicates:
            a, b = self.duplicates[0]
            parts.append(f"{len(self.duplicates)} pair(s) dumped twice, e.g. {a}-{b}")
        if self.branch_mismatch:
            a, b, e = self.branch_mismatch[0]
            parts.append(f"{len(self.branch_mismatch)} branch vector(s) differ, e.g. {a}-{b} by {e:.3g} d_p")
        return f"step {self.step}: " + "; ".join(parts) if parts else ""


def _dumped_branch(pairs: readers.Snapshot, box: Box, dim: int) -> np.ndarray | None:
    """x_i - x_j (m, 3) as the pair dump states it, or None when it carries neither dx nor pos."""
    cols = pairs.columns
    if "dx" in cols:
        b = np.stack(
            [pairs.col("dx"), pairs.col("dy"), pairs.col("dz") if "dz" in cols else np.zeros(len(pairs.data))], axis=1
        )
    elif "xi" in cols:
        xi = np.stack([pairs.col(c) for c in ("xi", "yi", "zi")], axis=1)
        xj = np.stack([pairs.col(c) for c in ("xj", "yj", "zj")], axis=1)
        b = minimum_image(xi - xj, box, copy=False)
    else:
        return None
    b[:, dim:] = 0.0
    return b


def tilt_lag(meta: dict) -> float:
    """How far the tilt of the forces lags the dump header's [d_p]: gdot L_y dt for a LAMMPS
    Lees-Edwards shear (DECK_META ``gdot``, ``dt``, ``box_side`` = L_y), else 0."""
    deck = meta.get("deck_meta") or {}
    if meta.get("engine") != "lammps" or not {"gdot", "dt", "box_side"} <= set(deck):
        return 0.0
    return float(deck["gdot"]) * float(deck["box_side"]) * float(deck["dt"])


def check_snapshot(
    atoms: readers.Snapshot,
    pairs: readers.Snapshot,
    dim: int = 2,
    deck: dict | None = None,
    lag: float = 0.0,
    limit: int = 20,
) -> SnapshotCheck:
    """Compare one snapshot's pair dump with the overlaps of its atoms dump (same step).
    ``lag``: the forces' tilt is the header's ``xy - lag`` (:func:`tilt_lag`); ``limit``:
    offending pairs kept per kind."""
    if atoms.timestep != pairs.timestep:
        raise ValueError(f"{pairs.where()}: timestep {pairs.timestep} but atoms {atoms.where()} at {atoms.timestep}")
    box = box_of(atoms.box, deck or {})
    if lag and box.triclinic:
        box = Box(box.lo, box.hi, box.xy - lag, box.xz, box.yz, box.periodic)
    ids = atoms.col("id").astype(np.int64)
    pos = np.stack(
        [atoms.col("x"), atoms.col("y"), atoms.col("z") if "z" in atoms.columns else np.zeros(len(ids))], axis=1
    )
    radius = atoms.col("radius") if "radius" in atoms.columns else 0.5 * atoms.col("diameter")
    found = find_overlaps(pos, radius, box, dim)
    X = float(np.max(np.abs(pos[:, :dim]))) if len(pos) else 0.0
    rounding = DIGITS_REL * math.sqrt(dim) * (X + float(np.max(box.lengths[:dim])))

    order = np.argsort(ids)
    pid_i = pairs.col("id_i").astype(np.int64)
    pid_j = pairs.col("id_j").astype(np.int64)
    k_i = order[np.clip(np.searchsorted(ids[order], pid_i), 0, len(ids) - 1)]
    k_j = order[np.clip(np.searchsorted(ids[order], pid_j), 0, len(ids) - 1)]
    unknown = np.flatnonzero((ids[k_i] != pid_i) | (ids[k_j] != pid_j))
    if len(unknown):
        r = unknown[0]
        raise ContactMismatch(f"{pairs.where(r)}: pair {pid_i[r]}-{pid_j[r]} names a grain not in {atoms.where()}")
    flip = k_i > k_j  # orient every dumped pair as (lower index, higher)
    lo_k, hi_k = np.where(flip, k_j, k_i), np.where(flip, k_i, k_j)
    n = len(ids)
    key_dumped = lo_k * n + hi_k
    key_found = found.i * n + found.j

    uniq, first, counts = np.unique(key_dumped, return_index=True, return_counts=True)
    dup_rows = first[counts > 1]
    out = SnapshotCheck(atoms.timestep, len(key_dumped), len(key_found), 0, rounding, 0.0, None)
    out.duplicates = [(int(pid_i[r]), int(pid_j[r])) for r in dup_rows[:limit]]

    in_found = np.isin(uniq, key_found)
    in_dumped = np.isin(key_found, uniq)
    marginal = np.abs(found.overlap) <= rounding
    miss = np.flatnonzero(~in_dumped & ~marginal)
    out.missing = [(int(ids[found.i[m]]), int(ids[found.j[m]]), float(found.overlap[m])) for m in miss[:limit]]
    # dumped but not found: how far apart are they (R_i + R_j - d < 0), by the minimum image
    absent = first[~in_found]
    if len(absent):
        b = minimum_image(pos[lo_k[absent]] - pos[hi_k[absent]], box)
        b[:, dim:] = 0.0
        gap = radius[lo_k[absent]] + radius[hi_k[absent]] - np.linalg.norm(b, axis=1)
        bad = np.flatnonzero(gap < -rounding)
        out.not_touching = [(int(pid_i[absent[r]]), int(pid_j[absent[r]]), float(gap[r])) for r in bad[:limit]]
        out.n_marginal += int(len(absent) - len(bad))
    out.n_marginal += int(np.count_nonzero(~in_dumped & marginal))

    # branch vectors of the pairs both sides agree on
    dumped_b = _dumped_branch(pairs, box, dim)
    if dumped_b is not None and len(uniq):
        sorted_found = np.argsort(key_found)
        rows = first[in_found]
        f_idx = sorted_found[np.searchsorted(key_found[sorted_found], uniq[in_found])]
        mine = found.branch[f_idx]
        theirs = np.where(flip[rows, None], -dumped_b[rows], dumped_b[rows])
        err = np.linalg.norm(theirs - mine, axis=1)
        out.max_branch_error = float(err.max()) if len(err) else 0.0
        tol = rounding + DIGITS_REL * math.sqrt(dim) * np.linalg.norm(theirs, axis=1)
        bad = np.flatnonzero(err > tol)
        out.branch_mismatch = [(int(pid_i[rows[r]]), int(pid_j[rows[r]]), float(err[r])) for r in bad[:limit]]
        if "delta" in pairs.columns and len(rows):
            out.max_overlap_error = float(np.max(np.abs(pairs.col("delta")[rows] - found.overlap[f_idx])))
    return out


def check_run(sim: str | Path, dim: int | None = None) -> dict:
    """Check every snapshot of a run folder; the result as a JSON-ready dict with ``ok`` and,
    when not ok, ``problem`` naming the first offending pair."""
    sim = Path(sim)
    meta = scene.read_run_meta(sim)
    deck = meta.get("deck_meta") or {}
    dim = int(dim or deck.get("dimension", 2))
    pairs_files, atoms_files = scene.run_dumps(sim, "pairs"), scene.run_dumps(sim, "atoms")
    steps = [scene.dump_step(p) for p in atoms_files]
    if not atoms_files or steps != [scene.dump_step(p) for p in pairs_files]:
        raise ValueError(f"{sim}: atoms and pairs dumps do not pair up by step")
    names = scene.pair_names(meta)
    lag = tilt_lag(meta)
    snaps = []
    for a_path, p_path in zip(atoms_files, pairs_files):
        atoms = next(readers.iter_snapshots(a_path))
        pairs = next(readers.iter_snapshots(p_path, names=names))
        snaps.append(check_snapshot(atoms, pairs, dim, deck, lag))
    bad = [s for s in snaps if not s.ok]
    overlap_errors = [s.max_overlap_error for s in snaps if s.max_overlap_error is not None]
    return {
        "ok": not bad,
        "method": "float64 scipy cKDTree over periodic images",
        "dimension": dim,
        "tilt_lag": lag,
        "snapshots": len(snaps),
        "pairs_dumped": sum(s.n_dumped for s in snaps),
        "pairs_found": sum(s.n_found for s in snaps),
        "marginal": sum(s.n_marginal for s in snaps),
        "rounding_max": max((s.rounding for s in snaps), default=0.0),
        "max_branch_error": max((s.max_branch_error for s in snaps), default=0.0),
        "max_overlap_error": max(overlap_errors) if overlap_errors else None,
        "problem": bad[0].problem() if bad else "",
        "per_snapshot": [
            {
                "step": s.step,
                "dumped": s.n_dumped,
                "found": s.n_found,
                "marginal": s.n_marginal,
                "missing": s.missing,
                "not_touching": s.not_touching,
                "duplicates": s.duplicates,
                "branch_mismatch": s.branch_mismatch,
            }
            for s in snaps
        ],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Check a run's pair dumps against the overlaps of its atoms dumps.")
    ap.add_argument("sim", type=Path, help="run folder of inputs/run.py")
    ap.add_argument("--out", type=Path, help="write the result as JSON here")
    ap.add_argument("--dim", type=int, choices=(2, 3), default=None, help="default: DECK_META dimension (2)")
    args = ap.parse_args(argv)
    result = check_run(args.sim, args.dim)
    if args.out:
        args.out.write_text(json.dumps(result, indent=1) + "\n")
    print(
        f"contact check {args.sim}: {result['snapshots']} snapshots, {result['pairs_dumped']} dumped, "
        f"{result['pairs_found']} found, {result['marginal']} marginal, max branch error "
        f"{result['max_branch_error']:.3g} d_p: {'ok' if result['ok'] else 'MISMATCH ' + result['problem']}"
    )
    if not result["ok"]:
        print(f"contact check {args.sim}: {result['problem']}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
