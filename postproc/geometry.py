"""Simulation-box geometry: periodic boxes (orthogonal or triclinic / Lees-Edwards) and
minimum-image branch vectors.

Conventions
-----------
* A box is the LAMMPS/LIGGGHTS parallelepiped with edge vectors
  ``a = (Lx, 0, 0)``, ``b = (xy, Ly, 0)``, ``c = (xz, yz, Lz)`` and origin ``lo``.
  Triclinic dumps carry the tilt factors ``xy xz yz`` and *bounding* boxes in the header;
  :func:`box_from_header` converts them to ``lo``/``hi``.
* The minimum image of a separation ``d`` (shape ``(n, 3)``, length units) is
  ``d - H round(H^-1 d)`` applied only along periodic directions, with ``H = [a b c]``.
  For a sheared (Lees-Edwards, tilted) box this shifts x by ``xy`` whenever y wraps.
* The periodic flag written by LIGGGHTS (``id`` keyword, 3rd value) is ignored on purpose:
  it is also set for ghost pairs across MPI sub-domains.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Box:
    """Simulation box. ``lo``, ``hi``: (3,) float, length units; tilt ``xy, xz, yz``;
    ``periodic``: (3,) bool."""

    lo: np.ndarray
    hi: np.ndarray
    xy: float = 0.0
    xz: float = 0.0
    yz: float = 0.0
    periodic: np.ndarray = field(default_factory=lambda: np.ones(3, bool))

    @property
    def lengths(self) -> np.ndarray:
        """(3,) edge lengths Lx, Ly, Lz."""
        return np.asarray(self.hi, float) - np.asarray(self.lo, float)

    @property
    def triclinic(self) -> bool:
        return bool(self.xy or self.xz or self.yz)

    @property
    def h(self) -> np.ndarray:
        """(3, 3) matrix whose columns are the edge vectors a, b, c."""
        lx, ly, lz = self.lengths
        return np.array([[lx, self.xy, self.xz], [0.0, ly, self.yz], [0.0, 0.0, lz]])


def box_from_header(flags: list[str], rows: list[list[float]]) -> Box:
    """Build a :class:`Box` from a dump ``ITEM: BOX BOUNDS`` header.

    ``flags``: tokens after ``BOX BOUNDS`` (e.g. ``['xy','xz','yz','pp','pp','pp']``);
    ``rows``: three lists ``[lo_bound, hi_bound(, tilt)]``.
    """
    tri = len(flags) >= 3 and flags[0] == "xy"
    bflags = [f for f in flags if f not in ("xy", "xz", "yz")]
    periodic = np.array([(bflags[k] == "pp") if k < len(bflags) else True for k in range(3)])
    lo_b = np.array([r[0] for r in rows], float)
    hi_b = np.array([r[1] for r in rows], float)
    if not tri:
        return Box(lo_b, hi_b, periodic=periodic)
    xy, xz, yz = (float(rows[0][2]), float(rows[1][2]), float(rows[2][2]))
    lo = lo_b.copy()
    hi = hi_b.copy()
    lo[0] -= min(0.0, xy, xz, xy + xz)
    hi[0] -= max(0.0, xy, xz, xy + xz)
    lo[1] -= min(0.0, yz)
    hi[1] -= max(0.0, yz)
    return Box(lo, hi, xy, xz, yz, periodic)


def minimum_image(d: np.ndarray, box: Box, copy: bool = True) -> np.ndarray:
    """Minimum-image separations. ``d``: (n, 3) float (length units) -> (n, 3).
    ``copy=False`` wraps a float64 ``d`` in place (for a temporary the caller owns)."""
    d = np.array(d, dtype=float, copy=True) if copy or d.dtype != np.float64 else d
    if not np.any(box.periodic):
        return d
    h = box.h
    if not box.triclinic:
        L = box.lengths
        for k in range(3):
            if box.periodic[k] and L[k] > 0:
                col = d[:, k]
                col -= L[k] * np.round(col / L[k])
        return d
    # fractional coordinates; wrap z first, then y, then x (upper-triangular H)
    for k in (2, 1, 0):
        if not box.periodic[k] or h[k, k] <= 0:
            continue
        s = np.round(d[:, k] / h[k, k])
        d -= s[:, None] * h[:, k][None, :]
    return d


def fcf_periodic_adjust(x1: np.ndarray, x2: np.ndarray, r1: np.ndarray, r2: np.ndarray, box: Box) -> np.ndarray:
    """The Force Chain Finder's periodic fix-up, reproduced for ``--layout fcf``.

    A pair whose centre distance exceeds ``r1 + r2`` is treated as periodic and ``x2`` is
    shifted by one box length along the single axis of largest ``|x1 - x2|`` (so a pair
    crossing a box corner is corrected along one axis only).  Arrays (n, 3) / (n,).
    Returns the corrected ``x2`` (n, 3).
    """
    x2 = np.array(x2, float, copy=True)
    x12 = x1 - x2
    far = np.linalg.norm(x12, axis=1) > (r1 + r2)
    if not far.any():
        return x2
    a = np.abs(x12[far])
    axis = np.where(a[:, 1] > a[:, 0], 1, 0)
    axis = np.where(a[:, 2] > a[np.arange(len(a)), axis], 2, axis)
    L = box.lengths[axis]
    sign = np.where(x12[far][np.arange(len(a)), axis] < 0, -1.0, 1.0)
    rows = np.nonzero(far)[0]
    x2[rows, axis] += sign * L
    return x2
