"""Minimal writers for LAMMPS-style text dumps (used by test fixtures, the benchmark tiler
and anyone who needs a small synthetic dump).  Float format ``%.15g`` unless given."""

from __future__ import annotations

import io
from collections.abc import Sequence

import numpy as np
import pandas as pd

from .geometry import Box

ATOM_COLUMNS = [
    "id",
    "type",
    "x",
    "y",
    "z",
    "ix",
    "iy",
    "iz",
    "vx",
    "vy",
    "vz",
    "fx",
    "fy",
    "fz",
    "omegax",
    "omegay",
    "omegaz",
    "radius",
]


def _box_lines(box: Box) -> str:
    flags = " ".join("pp" if p else "ff" for p in box.periodic)
    if not box.triclinic:
        rows = "\n".join(f"{box.lo[k]:.15g} {box.hi[k]:.15g}" for k in range(3))
        return f"ITEM: BOX BOUNDS {flags}\n{rows}\n"
    xy, xz, yz = box.xy, box.xz, box.yz
    xlo_b = box.lo[0] + min(0.0, xy, xz, xy + xz)
    xhi_b = box.hi[0] + max(0.0, xy, xz, xy + xz)
    ylo_b = box.lo[1] + min(0.0, yz)
    yhi_b = box.hi[1] + max(0.0, yz)
    return (
        f"ITEM: BOX BOUNDS xy xz yz {flags}\n{xlo_b:.15g} {xhi_b:.15g} {xy:.15g}\n"
        f"{ylo_b:.15g} {yhi_b:.15g} {xz:.15g}\n{box.lo[2]:.15g} {box.hi[2]:.15g} {yz:.15g}\n"
    )


def format_snapshot(
    timestep: int,
    box: Box,
    columns: Sequence[str],
    data: np.ndarray,
    kind: str = "atoms",
    float_format: str = "%.15g",
    header_names: Sequence[str] | None = None,
) -> str:
    """Text of one snapshot.  ``kind``: 'atoms' (dump custom) or 'entries' (dump local).
    ``data``: (n, len(columns)); columns named id/type/ix/iy/iz/id_i/id_j are written as ints."""
    n = len(data)
    item = "ATOMS" if kind == "atoms" else "ENTRIES"
    names = " ".join(header_names if header_names is not None else columns)
    head = (
        f"ITEM: TIMESTEP\n{int(timestep)}\nITEM: NUMBER OF {item}\n{n}\n" + _box_lines(box) + f"ITEM: {item} {names}\n"
    )
    df = pd.DataFrame(np.asarray(data, float), columns=list(columns))
    for c in ("id", "type", "ix", "iy", "iz", "id_i", "id_j", "periodic"):
        if c in df:
            df[c] = df[c].astype(np.int64)
    buf = io.StringIO()
    df.to_csv(buf, sep=" ", header=False, index=False, float_format=float_format)
    return head + buf.getvalue()


def atoms_array(ids, pos, radius) -> np.ndarray:
    """(n, 18) array in the Force-Chain-Finder particle layout (:data:`ATOM_COLUMNS`)."""
    n = len(ids)
    a = np.zeros((n, len(ATOM_COLUMNS)))
    a[:, 0] = ids
    a[:, 1] = 1
    a[:, 2:5] = np.asarray(pos, float)[:, :3] if np.shape(pos)[1] >= 3 else np.c_[pos, np.zeros(n)]
    a[:, 17] = radius
    return a
