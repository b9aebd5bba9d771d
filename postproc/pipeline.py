"""``analyse``: pair + atom dumps -> particles.parquet, contacts.parquet, cdfs.csv,
summary.json (see README.md for every convention).

Per snapshot: ids are mapped to the particle file, branch vectors built by minimum image,
forces and lever arms summed into per-particle stress, principal axes found, beta/delta/
alpha computed per contact and force chains detected.  Only one snapshot is in memory;
CDFs are accumulated as fixed-grid histograms.  Outputs are written into a sibling scratch
folder and published as one set only when the whole run succeeded (``postproc.atomic``: the
output folder is swapped, so a reader never sees new tables beside an old summary).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from . import angles, atomic, cdfs, chains, geometry, kernels, readers, scene, stats, stress
from .readers import DumpFormatError, Snapshot

PARTICLE_COLUMNS = [
    "snapshot",
    "id",
    "x",
    "y",
    "z",
    "radius",
    "n_contacts",
    "sigma1",
    "sigma2",
    "A",
    "minor_x",
    "minor_y",
    "minor_z",
    "minor_stress",
    "chain_id",
    "rattler",
    "asym",
    "near_isotropic",
]
# columns the analysis reads (others are only counted by the reader)
ATOM_USED = ["id", "x", "y", "z", "xu", "yu", "zu", "xs", "ys", "zs", "radius", "diameter"]
# pair-file positions are read only for fcf (the tool uses them); otherwise the particle file's
# positions (same timestep, checked) give the branch vectors, which halves the pair parsing
PAIR_USED = [
    "id_i",
    "id_j",
    "fx",
    "fy",
    "fz",
    "fnx",
    "fny",
    "fnz",
    "ftx",
    "fty",
    "ftz",
    "dx",
    "dy",
    "dz",
    "delta",
    "cpx",
    "cpy",
    "cpz",
]
PAIR_POSITIONS = ["xi", "yi", "zi", "xj", "yj", "zj"]
CONTACT_COLUMNS = ["snapshot", "i", "j", "fn", "ft", "beta_i", "beta_j", "delta", "alpha", "in_chain"]
# a contact slides when |f_t| >= SLIDING_RATIO mu f_n (the Coulomb cap, less 1 % for the engines'
# rounding and LAMMPS' one-increment lag of the dumped tangential force)
SLIDING_RATIO = 0.99
SAMPLES = ("stressed", "chains")


@dataclass
class Options:
    """Analysis options.  ``alpha_max``: degrees.  ``volume``: auto|disk|sphere;
    ``lever``: auto|radius|split|overlap|contact (see README)."""

    layout: str = "liggghts"
    dim: int = 2
    alpha_max: float = 90.0
    case: str = "case"
    volume: str = "auto"
    lever: str = "auto"
    # principal-stress conventions (stress.principal): auto = the tool's for fcf
    # (unsymmetrised, 3d), else symmetric, in-plane
    tensor: str = "auto"
    sigma1: str = "auto"
    # a particle with fewer loaded contacts is a rattler (no stress statistics, no chains)
    min_contacts: int = 2
    # statistics over every stressed particle ("stressed") or, as the authors' tool reports them,
    # over the members of force chains and the contacts between them ("chains"; with alpha_max 90
    # every cluster of >= 3 particles with a compressive minor stress)
    sample: str = "stressed"
    above_mean: bool = False
    mu: float = 0.5
    pair_keywords: list | None = None
    pair_columns: list | None = None
    history_size: int = 3
    ifc_csv: str | None = None
    use_ifc_model: bool = False  # import ifc and run its model (slow, ~40 s) when no CSV
    n_boot: int = 200
    seed: int = 0
    isotropic_tol: float = stress.ISOTROPIC_TOL  # flag |sigma1 - sigma2| <= tol (|sigma1| + |sigma2|): axes ill-defined
    write_parquet: bool = True
    parquet_compression: str = "none"  # none | lz4 | snappy | zstd (none: fastest; lz4 ~4x smaller files)
    # (lo, hi) [dump length units]: analyse only particles with lo <= y <= hi and contacts between two of
    # them (the region of a scene where no artificial force acts, e.g. a hopper's funnel without its
    # outlet stream and re-entry zone).  Stresses still sum every contact of a particle.  None: all.
    y_window: tuple | None = None
    # dense pile only (hoppers): per snapshot, the window's top is lowered to the pile surface,
    # the top of the highest height bin below which every bin from the outlet up has an area
    # fraction >= pile_phi (scene.pile_surface); needs the funnel geometry
    pile_phi: float | None = None
    funnel: scene.Funnel | None = None

    def resolved(self) -> Options:
        o = replace(self)
        if o.layout not in readers.LAYOUTS:
            raise ValueError(f"unknown layout {o.layout!r}; choose one of {readers.LAYOUTS}")
        if o.layout == "fcf":
            o.dim = 3
        if o.dim not in (2, 3):
            raise ValueError(f"--dim must be 2 or 3, got {o.dim}")
        if o.volume == "auto":
            o.volume = "sphere" if (o.layout == "fcf" or o.dim == 3) else "disk"
        if not (isinstance(o.mu, (int, float)) and math.isfinite(o.mu) and o.mu >= 0):
            raise ValueError(f"--mu must be a finite friction coefficient >= 0, got {o.mu!r}")
        if o.tensor == "auto":
            o.tensor = "unsymmetrised" if o.layout == "fcf" else "symmetric"
        if o.sigma1 == "auto":
            o.sigma1 = "3d" if o.layout == "fcf" else "in-plane"
        if o.tensor not in stress.TENSORS:
            raise ValueError(f"--tensor must be one of {', '.join(stress.TENSORS)}, got {o.tensor!r}")
        if o.sigma1 not in stress.SIGMA1_RULES:
            raise ValueError(f"--sigma1 must be one of {', '.join(stress.SIGMA1_RULES)}, got {o.sigma1!r}")
        if isinstance(o.min_contacts, bool) or not isinstance(o.min_contacts, int) or not 1 <= o.min_contacts <= 12:
            raise ValueError(f"--min-contacts must be an integer in [1, 12], got {o.min_contacts!r}")
        if o.sample not in SAMPLES:
            raise ValueError(f"--sample must be one of {', '.join(SAMPLES)}, got {o.sample!r}")
        if o.pile_phi is not None:
            if not (isinstance(o.pile_phi, (int, float)) and 0.0 < o.pile_phi < 1.0):
                raise ValueError(f"--pile-phi must be an area fraction in (0, 1), got {o.pile_phi!r}")
            if o.funnel is None:
                raise ValueError("--pile-phi needs the funnel geometry (--funnel OUTLET_Y PSI OPENING WALL_TOP_Y)")
        if not (isinstance(o.isotropic_tol, (int, float)) and 0.0 <= o.isotropic_tol < 1.0):
            raise ValueError(f"--isotropic-tol must be in [0, 1), got {o.isotropic_tol}")
        if not (isinstance(o.alpha_max, (int, float)) and 0.0 < o.alpha_max <= 180.0):
            raise ValueError(f"--alpha-max must be in (0, 180] degrees, got {o.alpha_max}")
        if o.y_window is not None:
            lo, hi = (float(v) for v in o.y_window)
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise ValueError(f"--y-window needs two finite numbers LO < HI, got {o.y_window}")
            o.y_window = (lo, hi)
        if isinstance(o.n_boot, bool) or not isinstance(o.n_boot, int) or not 1 <= o.n_boot <= 1_000_000:
            raise ValueError(f"--n-boot must be an integer in [1, 1000000] (bootstrap replicas), got {o.n_boot!r}")
        if isinstance(o.history_size, bool) or not isinstance(o.history_size, int) or not 0 <= o.history_size <= 64:
            raise ValueError(f"--history-size must be an integer in [0, 64], got {o.history_size!r}")
        if isinstance(o.seed, bool) or not isinstance(o.seed, int) or o.seed < 0:
            raise ValueError(f"--seed must be an integer >= 0, got {o.seed!r}")
        if o.parquet_compression not in ("none", "lz4", "snappy", "zstd"):
            raise ValueError(f"--parquet-compression must be none, lz4, snappy or zstd, got {o.parquet_compression!r}")
        return o


# ------------------------------------------------------------------------ atoms ----
@dataclass
class Atoms:
    """Particles of one snapshot: ``ids`` (n,) int64, ``pos`` (n, 3) read-only and column-major
    (often a view of the parser's column block), ``radius`` (n,); lengths in the dump's units."""

    ids: np.ndarray
    pos: np.ndarray
    radius: np.ndarray
    snap: Snapshot
    _lookup: np.ndarray | None = None
    _order: np.ndarray | None = None

    def index_of(self, ids: np.ndarray) -> np.ndarray:
        """Indices of ``ids`` (m,), -1 where an id is absent."""
        ids = np.asarray(ids, np.int64)
        if self._lookup is not None:
            if len(ids) and ids.min() >= 0 and ids.max() < len(self._lookup):
                return self._lookup[ids]
            out = np.full(len(ids), -1, np.int64)
            ok = (ids >= 0) & (ids < len(self._lookup))
            out[ok] = self._lookup[ids[ok]]
            return out
        k = np.searchsorted(self.ids[self._order], ids)
        k = np.clip(k, 0, len(self.ids) - 1)
        idx = self._order[k]
        return np.where(self.ids[idx] == ids, idx, -1)


def atoms_from_snapshot(snap: Snapshot) -> Atoms:
    cols = snap.columns
    if snap.data.shape[1] != len(cols):
        raise DumpFormatError(f"{snap.where()}: {snap.data.shape[1]} columns but header names {len(cols)}")
    if "id" not in cols:
        raise DumpFormatError(f"{snap.where()}: particle dump has no 'id' column")
    ids_f = snap.col("id")
    ids = ids_f.astype(np.int64)
    bad = np.nonzero(ids != ids_f)[0]
    if len(bad):
        raise DumpFormatError(f"{snap.where(bad[0])}: non-integer particle id {ids_f[bad[0]]}")
    # positions (n, 3) column-major, so that pos[:, k] is contiguous (the particle table takes it
    # uncopied); a view of the parser's column block when x y z are adjacent columns there
    L, lo = snap.box.lengths, snap.box.lo
    k_x = cols.index("x") if "x" in cols else -1
    block = snap.data
    in_block = (
        k_x >= 0 and cols[k_x : k_x + 3] == ["x", "y", "z"] and block.flags.f_contiguous and block.dtype == np.float64
    )
    if in_block:
        pos = block[:, k_x : k_x + 3]
    else:
        pos = kernels.column_major_rows3(len(ids))
        pos[:, 2] = 0.0
    for k, ax in enumerate("" if in_block else "xyz"):
        if ax in cols:
            pos[:, k] = snap.col(ax)
        elif ax + "u" in cols:
            pos[:, k] = snap.col(ax + "u")
        elif ax + "s" in cols:
            pos[:, k] = lo[k] + snap.col(ax + "s") * L[k]
        elif ax != "z":
            raise DumpFormatError(f"{snap.where()}: particle dump has no '{ax}' column")
    if "radius" in cols:
        rad = snap.col("radius").copy()
    elif "diameter" in cols:
        rad = 0.5 * snap.col("diameter")
    else:
        raise DumpFormatError(f"{snap.where()}: particle dump has no 'radius' column")
    bad = np.nonzero(~(rad > 0))[0]
    if len(bad):
        raise DumpFormatError(f"{snap.where(bad[0])}: particle id {ids[bad[0]]} has radius {rad[bad[0]]}")
    dense = bool(len(ids)) and ids.min() >= 0 and ids.max() <= 10 * len(ids) + 1000
    if not dense or np.bincount(ids).max() > 1:  # O(n) check when ids are dense
        uniq, cnt = np.unique(ids, return_counts=True)
        if (cnt > 1).any():
            dup = uniq[cnt > 1][0]
            raise DumpFormatError(f"{snap.where(np.nonzero(ids == dup)[0][1])}: duplicate particle id {dup}")
    pos.flags.writeable = False  # a view of the snapshot's data: never to be changed
    a = Atoms(ids, pos, rad, snap)
    if dense:
        lut = np.full(ids.max() + 1, -1, np.int64)
        lut[ids] = np.arange(len(ids))
        a._lookup = lut
    else:
        a._order = np.argsort(ids)
    return a


# ---------------------------------------------------------------------- contacts ----
@dataclass
class Contacts:
    """Contacts of one snapshot, normalised.  Arrays (m,) / (m, 3), lengths and forces in the
    dump's units.  ``lever_i = lever_j = None`` with ``lever_radius`` (n,) set means the
    'radius' levers R_i n and -R_j n: the compiled stress loop forms them from ``normal`` and
    the radii, and :meth:`levers` builds them as arrays when they are wanted."""

    i: np.ndarray  # particle index of i
    j: np.ndarray
    force: np.ndarray  # total force on i
    branch: np.ndarray  # x_j - x_i (minimum image), i -> j
    lever_i: np.ndarray | None  # contact point - x_i
    lever_j: np.ndarray | None  # contact point - x_j
    normal: np.ndarray | None = None  # (m, 3) unit branch vector (computed if None)
    lever_radius: np.ndarray | None = None  # (n,) radii, when the levers are R n

    def __post_init__(self):
        if self.normal is None:
            self.normal = self.branch / np.linalg.norm(self.branch, axis=1)[:, None]
        if (self.lever_i is None or self.lever_j is None) and self.lever_radius is None:
            raise ValueError("Contacts: lever arms or lever_radius must be given")

    def levers(self) -> tuple[np.ndarray, np.ndarray]:
        """(lever_i, lever_j), (m, 3) each."""
        if self.lever_i is not None:
            return self.lever_i, self.lever_j
        return stress.radius_levers(self.i, self.j, self.normal, self.lever_radius)


#: a contact's centres lie at most (R_i + R_j)(1 + CONTACT_REACH_TOL) apart: the grains touch
#: (overlap >= 0) up to the dumps' rounding (10 significant digits in positions; LIGGGHTS' dump header
#: box has 6, which moves a periodic image by <= 5e-4 d_p in a 100 d_p box), far below 1 % of a diameter
CONTACT_REACH_TOL = 0.01


def _check_unique_pairs(snap: Snapshot, ii, jj, ids_i, ids_j, n_atoms: int) -> None:
    """Each contact once per snapshot: a second row for the same two particles (either order)
    would count its force twice.  One sort of (m,) int64 keys; the rows are located only on failure."""
    if len(ii) < 2:
        return
    key = np.minimum(ii, jj) * np.int64(n_atoms) + np.maximum(ii, jj)
    s = np.sort(key)
    dup = np.nonzero(s[1:] == s[:-1])[0]
    if len(dup):
        rows = np.nonzero(key == s[dup[0]])[0]
        raise DumpFormatError(
            f"{snap.where(rows[1])}: contact {int(ids_i[rows[1]])}-{int(ids_j[rows[1]])} "
            f"appears again (first at line {snap.first_line + int(rows[0])}); each contact "
            f"is one row per snapshot"
        )


def _check_reach(snap: Snapshot, dist, radius, ii, jj, ids_i, ids_j) -> None:
    """Touching grains only: |branch| <= (R_i + R_j)(1 + CONTACT_REACH_TOL).  ``dist`` (m,) [length]."""
    reach = radius[ii] + radius[jj]
    bad = np.nonzero(dist > reach * (1.0 + CONTACT_REACH_TOL))[0]
    if len(bad):
        r = bad[0]
        raise DumpFormatError(
            f"{snap.where(r)}: contact {int(ids_i[r])}-{int(ids_j[r])} joins centres "
            f"{dist[r]:.6g} apart, more than R_i + R_j = {reach[r]:.6g} (+{CONTACT_REACH_TOL:.0%}): "
            f"the grains do not touch (wrong branch vector, box or particle file)"
        )


def contacts_from_snapshot(snap: Snapshot, atoms: Atoms, opts: Options, columns: list[str]) -> Contacts:
    d = snap.data
    if len(snap.columns) != d.shape[1] or not set(snap.columns) <= set(columns):
        raise DumpFormatError(
            f"{snap.where()}: pair dump columns {snap.columns} do not follow the "
            f"declared layout ({opts.layout}): {columns}"
        )
    c = {name: d[:, k] for k, name in enumerate(snap.columns)}
    for need in ("id_i", "id_j"):
        if need not in c:
            raise DumpFormatError(
                f"{snap.where()}: pair layout has no {need!r} column (LIGGGHTS needs the 'id' keyword)"
            )
    ids_i, ids_j = c["id_i"].astype(np.int64), c["id_j"].astype(np.int64)
    bad = np.nonzero((ids_i != c["id_i"]) | (ids_j != c["id_j"]))[0]
    if len(bad):
        r = bad[0]
        col = "id_i" if ids_i[r] != c["id_i"][r] else "id_j"
        raise DumpFormatError(f"{snap.where(r)}: non-integer particle id {float(c[col][r]):.10g} in column {col}")
    ii = atoms.index_of(ids_i)
    jj = atoms.index_of(ids_j)
    miss = np.nonzero((ii < 0) | (jj < 0))[0]
    if len(miss):
        r = miss[0]
        pid = int(c["id_i"][r]) if ii[r] < 0 else int(c["id_j"][r])
        raise DumpFormatError(
            f"{snap.where(r)}: particle id {pid} is missing from the particle file {atoms.snap.where()}"
        )
    self_pair = np.nonzero(ii == jj)[0]
    if len(self_pair):
        raise DumpFormatError(
            f"{snap.where(self_pair[0])}: contact of particle {int(c['id_i'][self_pair[0]])} with itself"
        )
    _check_unique_pairs(snap, ii, jj, ids_i, ids_j, len(atoms.ids))

    def vec(prefix_x, prefix_y, prefix_z):
        return np.stack([c[prefix_x], c[prefix_y], c.get(prefix_z, np.zeros(len(d)))], axis=1)

    if "fx" in c:
        force = vec("fx", "fy", "fz")
    elif "fnx" in c:
        force = vec("fnx", "fny", "fnz")
        if "ftx" in c:
            force += vec("ftx", "fty", "ftz")
    else:
        raise DumpFormatError(f"{snap.where()}: pair layout carries no force columns")

    box = snap.box if snap.box is not None else atoms.snap.box
    lever = opts.lever
    if lever == "auto":
        lever = "overlap" if opts.layout == "fcf" else ("contact" if "cpx" in c else "radius")
    xi = xj = None
    if "xi" in c:
        xi, xj = vec("xi", "yi", "zi"), vec("xj", "yj", "zj")
    if "dx" not in c and xi is None and kernels.available():
        # minimum image of pos[j] - pos[i], normal and length in one compiled loop
        branch, n, dist = kernels.branch_vectors(ii, jj, atoms.pos, box.h, box.periodic, box.triclinic, opts.dim)
    else:
        if xi is None:
            xi, xj = np.take(atoms.pos, ii, axis=0), np.take(atoms.pos, jj, axis=0)
        if "dx" in c:
            branch = vec("dx", "dy", "dz")
            np.negative(branch, out=branch)  # LAMMPS: (dx,dy,dz) = x_i - x_j
        elif opts.layout == "fcf":
            branch = geometry.fcf_periodic_adjust(xi, xj, atoms.radius[ii], atoms.radius[jj], box) - xi
        else:
            branch = geometry.minimum_image(xj - xi, box, copy=False)
        if opts.dim == 2:  # a fresh array here
            branch[:, 2] = 0.0
        dist = np.linalg.norm(branch, axis=1)
        n = None
    if opts.dim == 2:
        force[:, 2] = 0.0  # a fresh array
    bad = np.nonzero(~(dist > 0))[0]
    if len(bad):
        raise DumpFormatError(
            f"{snap.where(bad[0])}: coincident centres for contact {int(c['id_i'][bad[0]])}-{int(c['id_j'][bad[0]])}"
        )
    if opts.layout == "fcf":  # its branch keeps the tool's one-axis periodic fix-up: check the minimum image
        gap = geometry.minimum_image(xj - xi, box, copy=False)
        if opts.dim == 2:
            gap[:, 2] = 0.0
        _check_reach(snap, np.linalg.norm(gap, axis=1), atoms.radius, ii, jj, ids_i, ids_j)
    else:
        _check_reach(snap, dist, atoms.radius, ii, jj, ids_i, ids_j)
    if n is None:
        n = branch / dist[:, None]
    lever_radius = None
    if lever == "radius":
        lever_radius = atoms.radius  # R n levers: formed by stress.accumulate_stress, not stored
        li = lj = None
    elif lever == "split":
        Ri, Rj = atoms.radius[ii], atoms.radius[jj]
        w = (Ri / (Ri + Rj))[:, None]
        li, lj = w * branch, -(1 - w) * branch
    elif lever == "overlap":
        Ri, Rj = atoms.radius[ii], atoms.radius[jj]
        delta = c["delta"] if "delta" in c else (Ri + Rj - dist)
        li = (Ri - delta / 2)[:, None] * n
        lj = -(Rj - delta / 2)[:, None] * n
    elif lever == "contact":
        if "cpx" not in c:
            raise DumpFormatError(f"{snap.where()}: --lever contact needs the contactPoint keyword")
        cp = vec("cpx", "cpy", "cpz")
        if xi is None:
            xi, xj = np.take(atoms.pos, ii, axis=0), np.take(atoms.pos, jj, axis=0)
        li = geometry.minimum_image(cp - xi, box)
        lj = geometry.minimum_image(cp - xj, box)
        if opts.dim == 2:
            li[:, 2] = 0.0
            lj[:, 2] = 0.0
    else:
        raise ValueError(f"unknown lever convention {lever!r}")
    return Contacts(ii, jj, force, branch, li, lj, n, lever_radius)


# --------------------------------------------------------------------- snapshot ----
@dataclass
class SnapshotResult:
    """Per-snapshot result.  ``particle_columns`` / ``contact_columns``: dicts of (n,) / (m,)
    numpy arrays named and typed as :data:`PARTICLE_SCHEMA` / :data:`CONTACT_SCHEMA`
    (``particles`` / ``contacts`` give them as DataFrames, :meth:`tables` as pyarrow)."""

    particle_columns: dict
    contact_columns: dict
    samples: dict  # quantity -> [(values, mask, take_abs)] (cdfs.PooledCDF.add_parts)
    n_rattlers: int
    n_near_isotropic: int
    chains: chains.Chains
    asym: np.ndarray
    axis_shift: np.ndarray
    n_outside: tuple = (0, 0)  # (particles, contacts) dropped by Options.y_window
    n_complex: int = 0  # stressed particles whose tensor has a complex eigenvalue pair
    # contacts of the delta/alpha sample carrying a compressive normal force: their fn (force
    # units) and how many slide (|f_t| >= SLIDING_RATIO mu f_n)
    fn_loaded: np.ndarray | None = None
    n_sliding: int = 0
    # the alpha sample by the smaller loaded-contact count of the contact's two grains: {"1": mask,
    # "2+": mask, "3+": mask} ((m,) bool; "3+" is part of "2+")
    alpha_by_contacts: dict | None = None

    def sample(self, quantity: str) -> np.ndarray:
        """The values of ``quantity`` (A, delta, alpha, beta) that enter its distribution."""
        return np.concatenate(
            [
                (np.abs(v) if a else v) if m is None else (np.abs(v[m]) if a else v[m])
                for v, m, a in self.samples[quantity]
            ]
        )

    @property
    def A(self) -> np.ndarray:
        return self.sample("A")

    @property
    def delta(self) -> np.ndarray:
        return self.sample("delta")

    @property
    def alpha(self) -> np.ndarray:
        return self.sample("alpha")

    @property
    def beta(self) -> np.ndarray:
        return self.sample("beta")

    @property
    def particles(self) -> pd.DataFrame:
        return pd.DataFrame(self.particle_columns)

    @property
    def contacts(self) -> pd.DataFrame:
        return pd.DataFrame(self.contact_columns)

    @property
    def n_particles(self) -> int:
        return len(self.particle_columns["id"])

    @property
    def n_contacts(self) -> int:
        return len(self.contact_columns["i"])

    def tables(self) -> tuple[pa.Table, pa.Table]:
        """(particles, contacts) as pyarrow tables.  Undefined values are stored as NaN (not as
        parquet nulls): pandas reads them back as NaN either way, and no validity bitmap is built."""
        return (_to_table(self.particle_columns, PARTICLE_SCHEMA), _to_table(self.contact_columns, CONTACT_SCHEMA))


def parquet_writer(path, schema: pa.Schema, compression: str) -> pq.ParquetWriter:
    """The writer of particles.parquet / contacts.parquet: no dictionaries, statistics only for
    the snapshot column (row-group pruning by snapshot)."""
    return pq.ParquetWriter(path, schema, compression=compression, use_dictionary=False, write_statistics=["snapshot"])


def _to_table(cols: dict, schema: pa.Schema) -> pa.Table:
    arrays = [pa.array(cols[f.name], type=f.type) for f in schema]
    return pa.Table.from_arrays(arrays, schema=schema)


def _schema(dtypes: dict) -> pa.Schema:
    """Arrow schema (with the pandas metadata ``Table.from_pandas`` would attach), every field
    non-nullable: undefined values are NaN, never nulls, so parquet stores no definition levels
    (the write takes ~30 % less CPU: 145 vs 210 ms for the 1 M-particle supercell)."""
    sch = pa.Schema.from_pandas(pd.DataFrame({k: np.empty(0, t) for k, t in dtypes.items()}), preserve_index=False)
    return pa.schema([pa.field(f.name, f.type, nullable=False) for f in sch], metadata=sch.metadata)


_F8, _I8 = np.float64, np.int64
PARTICLE_SCHEMA = _schema(
    {
        "snapshot": _I8,
        "id": _I8,
        "x": _F8,
        "y": _F8,
        "z": _F8,
        "radius": _F8,
        "n_contacts": np.int32,
        "sigma1": _F8,
        "sigma2": _F8,
        "A": _F8,
        "minor_x": _F8,
        "minor_y": _F8,
        "minor_z": _F8,
        "minor_stress": _F8,
        "chain_id": _I8,
        "rattler": bool,
        "asym": _F8,
        "near_isotropic": bool,
    }
)
CONTACT_SCHEMA = _schema(
    {
        "snapshot": _I8,
        "i": _I8,
        "j": _I8,
        "fn": _F8,
        "ft": _F8,
        "beta_i": _F8,
        "beta_j": _F8,
        "delta": _F8,
        "alpha": _F8,
        "in_chain": bool,
    }
)
assert PARTICLE_SCHEMA.names == PARTICLE_COLUMNS and CONTACT_SCHEMA.names == CONTACT_COLUMNS


def analyse_snapshot(atoms: Atoms, con: Contacts, opts: Options, timestep: int) -> SnapshotResult:
    npart = len(atoms.ids)
    dim = opts.dim
    ci, cj = con.i, con.j
    vol = stress.volume(atoms.radius, opts.volume)
    # n_contacts counts the contacts with a nonzero force
    sig, n_contacts = stress.accumulate_stress(
        npart,
        ci,
        cj,
        con.force,
        con.lever_i,
        con.lever_j,
        vol,
        dim,
        count_loaded=True,
        normal=con.normal,
        radius=con.lever_radius,
    )
    pr = stress.principal(sig, opts.tensor, opts.sigma1, opts.isotropic_tol)
    zero_stress = pr.zero if pr.zero is not None else stress.all_zero_rows(sig.reshape(npart, -1))
    rattler = (n_contacts < opts.min_contacts) | zero_stress
    complex_pair = pr.complex_pair
    if opts.layout == "fcf":
        eligible = pr.has_minor  # the tool's only requirement
        with_axes = pr.has_minor
    else:
        eligible = pr.has_minor & ~rattler
        with_axes = ~rattler & np.isfinite(pr.minor_axis[:, 0])
    A = pr.anisotropy
    axis = pr.minor_axis
    # principal axes are ill-defined when sigma1 ~ sigma2: flag (and count) such particles so that
    # their beta is not mistaken for information; they stay in the statistics
    near_isotropic = pr.near_isotropic & ~rattler
    if opts.y_window is None and opts.pile_phi is None:
        inside = None
    else:
        y = atoms.pos[:, 1]
        lo, hi = opts.y_window if opts.y_window is not None else (-np.inf, np.inf)
        if opts.pile_phi is not None:
            hi = min(
                hi,
                scene.pile_surface(
                    y, atoms.radius, opts.funnel, opts.pile_phi, box_width=float(atoms.snap.box.lengths[0])
                ),
            )
        inside = (y >= lo) & (y <= hi)
    normal = con.normal
    f = con.force
    if dim == 2:
        b_i, b_j, dlt, alp, fn, ft = angles.contact_angles_2d_indexed(ci, cj, normal, axis, with_axes, f)
        wi, wj = with_axes[ci], with_axes[cj]
    else:
        b_i, b_j, dlt, alp = angles.contact_angles_3d(normal, axis[ci], axis[cj])
        wi, wj = with_axes[ci], with_axes[cj]
        b_i[~wi] = np.nan  # beta of a particle needs only its own axis
        b_j[~wj] = np.nan
        dlt[~(wi & wj)] = np.nan
        alp[~(wi & wj)] = np.nan
        fn = -np.einsum("ij,ij->i", f, normal)
        ft = np.sqrt(((f + fn[:, None] * normal) ** 2).sum(axis=1))
    q = chains.qualifying_contacts(
        ci, cj, alp, eligible if inside is None else eligible & inside, opts.alpha_max, pr.sigma2, opts.above_mean
    )
    ch = chains.find_chains(npart, ci, cj, q, atoms.ids)
    part = {
        "snapshot": np.full(npart, timestep, np.int64),
        "id": atoms.ids,
        "x": atoms.pos[:, 0],
        "y": atoms.pos[:, 1],
        "z": atoms.pos[:, 2],
        "radius": atoms.radius,
        "n_contacts": n_contacts.astype(np.int32),
        "sigma1": pr.sigma1,
        "sigma2": pr.sigma2,
        "A": A,
        "minor_x": axis[:, 0],
        "minor_y": axis[:, 1],
        "minor_z": axis[:, 2],
        "minor_stress": pr.sigma2,
        "chain_id": ch.chain_id,
        "rattler": rattler,
        "asym": pr.asym,
        "near_isotropic": near_isotropic,
    }
    cont = {
        "snapshot": np.full(len(ci), timestep, np.int64),
        "i": atoms.ids[ci],
        "j": atoms.ids[cj],
        "fn": fn,
        "ft": ft,
        "beta_i": b_i,
        "beta_j": b_j,
        "delta": dlt,
        "alpha": alp,
        "in_chain": q & (ch.chain_id[ci] >= 0),
    }
    # statistics: particles that are not rattlers (and inside the window), contacts between two
    # such particles; beta of every contact side whose particle counts
    if inside is None:
        n_outside = (0, 0)
        stressed = ~rattler
        # without a window: a contact side counts iff its particle has axes (= is not a rattler)
        ri, rj = (~wi, ~wj) if opts.layout != "fcf" else (rattler[ci], rattler[cj])
    else:
        in_c = inside[ci] & inside[cj]
        n_outside = (int(npart - inside.sum()), int(len(ci) - in_c.sum()))
        part = {k: v[inside] for k, v in part.items()}  # the window's particles ...
        cont = {k: v[in_c] for k, v in cont.items()}  # ... and the contacts between them
        stressed = ~rattler & inside
        ri, rj = rattler[ci] | ~in_c, rattler[cj] | ~in_c
    ok = wi & wj & ~ri & ~rj
    if opts.tensor == "symmetric" and pr.axis_shift is not None:  # 2D: computed with the axes
        shift = pr.axis_shift[stressed]
    elif opts.tensor == "symmetric":
        shift = stress.axis_shift_from_symmetrising(sig[stressed], axis[stressed])
    else:  # the minor axis of the unsymmetrised tensor against that of its symmetric part
        sel = pr.has_minor if opts.layout == "fcf" else pr.has_minor & stressed
        if inside is not None:
            sel = sel & inside
        sym = stress.principal_symmetric(sig[sel])
        shift = 1.0 - np.abs(np.einsum("ij,ij->i", axis[sel], sym.minor_axis))
    n_complex = int(np.count_nonzero(complex_pair & ~rattler if inside is None else complex_pair & ~rattler & inside))
    # the statistics' sample: every stressed particle and the contacts between two of them, or
    # (sample = chains, the authors' tool) only the chain members and the chain contacts
    sample_p, sample_c, side_i, side_j = stressed, ok, ~ri, ~rj
    if opts.sample == "chains":
        member = ch.chain_id >= 0
        sample_p = stressed & member
        chain_c = q & member[ci] & member[cj]
        sample_c, side_i, side_j = ok & chain_c, side_i & chain_c, side_j & chain_c
    # a 2D tensor with a complex eigenvalue pair has A = NaN and no axes: the histograms skip it
    samples = {
        "A": [(A, sample_p, False)],
        "delta": [(dlt, sample_c, False)],
        "alpha": [(alp, sample_c, False)],
        "beta": [(b_i, side_i, True), (b_j, side_j, True)],
    }
    loaded = sample_c & (fn > 0)
    fn_loaded = fn[loaded]
    n_sliding = int(np.count_nonzero(ft[loaded] >= SLIDING_RATIO * opts.mu * fn_loaded))
    fewest = np.minimum(n_contacts[ci], n_contacts[cj])
    by_contacts = {"1": sample_c & (fewest == 1), "2+": sample_c & (fewest >= 2), "3+": sample_c & (fewest >= 3)}
    return SnapshotResult(
        part,
        cont,
        samples,
        int(npart - stressed.sum()) if inside is None else int((rattler & inside).sum()),
        int(np.count_nonzero(near_isotropic if inside is None else near_isotropic & inside)),
        ch,
        pr.asym[stressed],
        shift[np.isfinite(shift)],
        n_outside,
        n_complex,
        fn_loaded,
        n_sliding,
        by_contacts,
    )


# ----------------------------------------------------------------------- driver ----
def _layout_from_meta(pairs: Sequence[str], opts: Options) -> Options:
    """Options completed from the run's meta.json: the pair layout, and the friction coefficient
    the run was made with (its deck variable ``mu``), which wins over ``--mu``."""
    meta = readers.read_meta(pairs[0]) if pairs else {}
    o = replace(opts)
    run_mu = meta.get("mu", (meta.get("variables") or {}).get("mu"))
    if run_mu is not None:
        try:
            o.mu = float(run_mu)
        except (TypeError, ValueError):
            raise DumpFormatError(
                f"{Path(pairs[0]).resolve().parent / 'meta.json'}: mu = {run_mu!r} is not a number"
            ) from None
    if o.pair_keywords is None and meta.get("pair_keywords"):
        o.pair_keywords = list(meta["pair_keywords"])
    if o.pair_columns is None and meta.get("pair_columns"):
        o.pair_columns = list(meta["pair_columns"])
    return o


def _pair_snapshots(pairs, atoms_paths, opts, columns):
    trust = opts.layout != "fcf"
    used = PAIR_USED + (PAIR_POSITIONS if opts.layout == "fcf" else [])
    pit = readers.open_dumps(pairs, trust_count=trust, names=columns, use=used)
    ait = readers.open_dumps(atoms_paths, trust_count=trust, use=ATOM_USED)
    while True:
        ps = next(pit, None)
        as_ = next(ait, None)
        if ps is None and as_ is None:
            return
        if ps is None or as_ is None:
            have = as_ if ps is None else ps
            raise DumpFormatError(
                f"{have.where()}: no matching {'pair' if ps is None else 'particle'} "
                f"snapshot (the pair and particle files hold different numbers of snapshots)"
            )
        if opts.layout != "fcf" and ps.timestep != as_.timestep:
            raise DumpFormatError(
                f"{ps.where()}: timestep {ps.timestep} does not match particle "
                f"snapshot {as_.where()} (timestep {as_.timestep})"
            )
        yield ps, as_


OUTPUTS = ("particles.parquet", "contacts.parquet", "cdfs.csv", "summary.json")


def check_out_dir(out: Path) -> None:
    """``--out`` must be a folder of its own (or absent) whose parent this process can write (the
    outputs are built in a sibling scratch folder); checked before any work (ValueError naming it)."""
    if os.path.lexists(out) and not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a folder")
    if out.is_dir():
        sub = [e.name for e in out.iterdir() if e.is_dir() and not e.is_symlink() and not atomic.is_scratch(e.name)]
        if sub:
            raise ValueError(
                f"--out {out}: holds the folder(s) {', '.join(sorted(sub)[:3])}; give the analysis a "
                f"folder of its own (its outputs are published by replacing the folder as a whole)"
            )
    target = out.parent
    while not target.exists() and target != target.parent:
        target = target.parent
    if not target.is_dir() or not os.access(target, os.W_OK | os.X_OK):
        raise ValueError(f"--out {out}: cannot write into {target} (permission denied or not a folder)")


def _check_inputs(paths) -> None:
    for p in paths:
        if not Path(p).is_file():
            raise FileNotFoundError(f"{p}: no such file")
        if not os.access(p, os.R_OK):
            raise ValueError(f"{p}: cannot read the file (permission denied)")


def _ifc_curves(opts: Options):
    """(IFC table or None, note or None), loaded before any work: a given ``--ifc`` file must be a
    readable, well-formed IFC table (ValueError naming the file); without it the model is run
    (``--ifc-model``) or the KS distances to IFC are left out, with a note."""
    if opts.ifc_csv:
        return cdfs.load_ifc(opts.ifc_csv), None
    if opts.use_ifc_model:
        try:
            return cdfs.load_ifc(None), None
        except ImportError as e:
            return None, f"IFC curves unavailable: {e}"
    return None, "IFC curves unavailable (give --ifc CSV, or --ifc-model to run the ifc package)"


def analyse(pairs: Sequence[str], atoms_paths: Sequence[str], out_dir: str | os.PathLike, opts: Options) -> dict:
    """Run the analysis; returns the summary dict (also written to out_dir/summary.json).

    Every input is checked before the work starts (files readable, ``--out`` a folder of its own in a
    writable place, options in range, the ``--ifc`` table well formed); the four outputs are written
    into a sibling scratch folder and published together (:func:`postproc.atomic.publish_files`)."""
    t0 = time.perf_counter()
    _check_inputs(list(pairs) + list(atoms_paths))
    opts = _layout_from_meta(pairs, opts).resolved()
    meta = readers.read_meta(pairs[0]) if pairs else {}
    columns = readers.pair_columns(opts.layout, opts.pair_keywords, opts.pair_columns, opts.history_size)
    out = Path(out_dir).resolve()
    check_out_dir(out)
    ifc_df, ifc_note = _ifc_curves(opts)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic.remove_stale(out.parent, f".{out.name}.tmp-")
    scratch = out.parent / f".{out.name}.tmp-{os.getpid()}"
    shutil.rmtree(scratch, ignore_errors=True)
    scratch.mkdir()
    tmp = {k: scratch / k for k in OUTPUTS}
    pooled = {q: cdfs.PooledCDF(q) for q in cdfs.QUANTITIES}
    pooled_fn = cdfs.PooledCDF("log10_fn")
    pooled_by_contacts = {k: cdfs.PooledCDF("alpha") for k in ("1", "2+", "3+")}
    sliding = ([], [])  # per snapshot: sliding contacts, loaded contacts
    writers: dict[str, pq.ParquetWriter] = {}
    tot = dict(
        snapshots=0,
        contacts=0,
        contacts_with_angles=0,
        particles=0,
        rattlers=0,
        chains=0,
        chain_members=0,
        near_isotropic=0,
        complex_pairs=0,
        particles_outside_window=0,
        contacts_outside_window=0,
    )
    sizes_all, asym_all, shift_all, per_snap = [], [], [], []
    t_parse = t_compute = t_write = 0.0
    c_parse = c_compute = c_write = 0.0  # CPU time (process_time) of the same stages
    c0 = time.process_time()
    try:
        it = _pair_snapshots(pairs, atoms_paths, opts, columns)
        while True:
            ta, ca = time.perf_counter(), time.process_time()
            nxt = next(it, None)
            if nxt is None:
                break
            ps, as_ = nxt
            tb, cb = time.perf_counter(), time.process_time()
            atoms = atoms_from_snapshot(as_)
            con = contacts_from_snapshot(ps, atoms, opts, columns)
            res = analyse_snapshot(atoms, con, opts, ps.timestep)
            tc, cc = time.perf_counter(), time.process_time()
            for q, parts in res.samples.items():
                pooled[q].add_parts(parts)
            with np.errstate(divide="ignore"):
                pooled_fn.add(np.log10(res.fn_loaded))
            sliding[0].append(res.n_sliding)
            sliding[1].append(len(res.fn_loaded))
            for k, mask in res.alpha_by_contacts.items():
                pooled_by_contacts[k].add_parts([(res.samples["alpha"][0][0], mask, False)])
            if opts.write_parquet:
                for name, tbl in zip(("particles.parquet", "contacts.parquet"), res.tables()):
                    if name not in writers:
                        writers[name] = parquet_writer(tmp[name], tbl.schema, opts.parquet_compression)
                    writers[name].write_table(tbl)
            td, cd = time.perf_counter(), time.process_time()
            c_parse += cb - ca
            c_compute += cc - cb
            c_write += cd - cc
            t_parse += tb - ta
            t_compute += tc - tb
            t_write += td - tc
            tot["snapshots"] += 1
            tot["contacts"] += res.n_contacts
            tot["contacts_with_angles"] += int(np.count_nonzero(res.samples["alpha"][0][1]))
            tot["particles"] += res.n_particles
            tot["rattlers"] += res.n_rattlers
            tot["near_isotropic"] += res.n_near_isotropic
            tot["complex_pairs"] += res.n_complex
            tot["particles_outside_window"] += res.n_outside[0]
            tot["contacts_outside_window"] += res.n_outside[1]
            tot["chains"] += res.chains.count
            tot["chain_members"] += res.chains.n_members
            sizes_all.append(res.chains.sizes)
            asym_all.append(res.asym[np.isfinite(res.asym)])
            shift_all.append(res.axis_shift)
            per_snap.append(
                {
                    "snapshot": ps.timestep,
                    "pairs_file": ps.path,
                    "atoms_file": as_.path,
                    "contacts": res.n_contacts,
                    "particles": res.n_particles,
                    "rattlers": res.n_rattlers,
                    "chains": res.chains.count,
                    "chain_members": res.chains.n_members,
                }
            )
        if tot["snapshots"] == 0:
            raise DumpFormatError(f"{pairs[0] if pairs else '?'}: no snapshots found")
        for w in writers.values():
            w.close()
        writers.clear()
        summary = _summarise(
            pooled,
            tot,
            sizes_all,
            asym_all,
            shift_all,
            per_snap,
            opts,
            meta,
            pooled_fn,
            sliding,
            pooled_by_contacts,
            ifc=(ifc_df, ifc_note),
        )
        tables = [pooled[q].table(opts.case, opts.n_boot, opts.seed) for q in cdfs.QUANTITIES]
        for q in ("delta", "alpha", "beta"):
            e = cdfs.FINE_EDGES[q][:: cdfs.OUTPUT_STRIDE[q]]
            f = cdfs.uniform_beta_cdf(q, e)
            tables.append(pd.DataFrame({"case": "uniform_beta", "quantity": q, "x": e, "cdf": f, "lo": f, "hi": f}))
        pd.concat(tables, ignore_index=True).to_csv(tmp["cdfs.csv"], index=False)
        summary["seconds"] = {
            "parse": t_parse,
            "compute": t_compute,
            "write": t_write,
            "total": time.perf_counter() - t0,
        }
        summary["cpu_seconds"] = {
            "parse": c_parse,
            "compute": c_compute,
            "write": c_write,
            "total": time.process_time() - c0,
        }
        tmp["summary.json"].write_text(json.dumps(summary, indent=2, default=_json_default))
        if not opts.write_parquet:
            for name in ("particles.parquet", "contacts.parquet"):
                tmp.pop(name)
        atomic.publish_files(tmp, out)
        return summary
    finally:
        for w in writers.values():
            w.close()
        shutil.rmtree(scratch, ignore_errors=True)


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return None if not np.isfinite(o) else float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o))


def _nan_to_none(x):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


# Thresholds of the paper's statements on P(A), each an edge of the fine A grid: tensile sigma1
# is A < -1, counted as A <= A_TENSILE (0.01 below -1, past the grid step and rounding); the
# jump at A = -1 is the mass in A_JUMP = (-1.01, -0.99]; "A -> -infinity" is A <= A_PURE_SHEAR
A_TENSILE = -1.01
A_JUMP = (-1.01, -0.99)
A_PURE_SHEAR = -3.0


def _a_statistics(pc: cdfs.PooledCDF, n_boot: int, seed: int) -> dict:
    """Fractions of P(A) the paper's statements are about, with block-bootstrap intervals."""
    if not pc.n:
        return {
            "P_A_below_m1.01": None,
            "P_A_below_m1.01_ci95": [None, None],
            "jump_at_m1": None,
            "jump_at_m1_ci95": [None, None],
            "P_A_below_m3": None,
            "P_A_below_m3_ci95": [None, None],
        }
    reps = pc.bootstrap_counts(n_boot, seed)
    out = {}
    for key, f in (
        ("P_A_below_m1.01", lambda c: pc.cdf_at(A_TENSILE, c)),
        ("jump_at_m1", lambda c: pc.cdf_at(A_JUMP[1], c) - pc.cdf_at(A_JUMP[0], c)),
        ("P_A_below_m3", lambda c: pc.cdf_at(A_PURE_SHEAR, c)),
    ):
        out[key] = float(f(None))
        out[key + "_ci95"] = stats.interval(f(reps))
    return out


def _summarise(
    pooled,
    tot,
    sizes_all,
    asym_all,
    shift_all,
    per_snap,
    opts,
    meta,
    pooled_fn=None,
    sliding=None,
    by_contacts=None,
    ifc=None,
) -> dict:
    """The summary dict; ``ifc``: (IFC table or None, note or None) from :func:`_ifc_curves`."""
    ifc_df, ifc_note = ifc if ifc is not None else _ifc_curves(opts)
    if ifc_df is None and ifc_note is None:
        ifc_note = "IFC curves unavailable (the model returned no table)"
    sizes = np.concatenate(sizes_all) if sizes_all else np.zeros(0, int)
    asym = np.concatenate(asym_all) if asym_all else np.zeros(0)
    shift = np.concatenate(shift_all) if shift_all else np.zeros(0)
    mu = opts.mu
    q_out = {}
    for q, pc in pooled.items():
        d = {
            "n": pc.n,
            "ks_ifc_both": _nan_to_none(pc.ks(cdfs.ifc_cdf(ifc_df, q, "both"))),
            "ks_uniform_beta": _nan_to_none(pc.ks(None if q == "A" else (lambda x, q=q: cdfs.uniform_beta_cdf(q, x)))),
        }
        if q == "alpha":
            reps = pc.bootstrap_counts(opts.n_boot, opts.seed)
            a50 = [pc.quantile(0.5, f) for f in pc.cdf_at_edges(reps)]
            peaks = [pc.peak(counts=c) for c in reps]
            d.update(
                {
                    "alpha50_deg": _nan_to_none(pc.quantile(0.5)),
                    "alpha50_ci95_deg": stats.interval(a50),
                    "alpha_peak_deg": _nan_to_none(pc.peak()),
                    "alpha_peak_ci95_deg": stats.interval(peaks),
                    "alpha_peak_bin_deg": stats.PEAK_BIN_DEG,
                    "atan_mu_deg": math.degrees(math.atan(mu)),
                    "mu": mu,
                }
            )
        if q == "alpha" and by_contacts:
            d["by_fewest_contacts"] = {
                k: {
                    "n": b.n,
                    "alpha50_deg": _nan_to_none(b.quantile(0.5)) if b.n else None,
                    "alpha_peak_deg": _nan_to_none(b.peak()) if b.n else None,
                }
                for k, b in by_contacts.items()
            }
        if q == "delta":
            reps = pc.cdf_at_edges(pc.bootstrap_counts(opts.n_boot, opts.seed))
            d["delta50_deg"] = _nan_to_none(pc.quantile(0.5))
            d["delta50_ci95_deg"] = stats.interval([pc.quantile(0.5, f) for f in reps])
        if q == "A":
            d["A50"] = _nan_to_none(pc.quantile(0.5))
            d.update(_a_statistics(pc, opts.n_boot, opts.seed))
        q_out[q] = d
    forces = {
        "n_loaded_contacts": 0,
        "fn_median": None,
        "fn_median_ci95": [None, None],
        "sliding_fraction": None,
        "sliding_fraction_ci95": [None, None],
        "sliding_ratio": SLIDING_RATIO,
        "mu": mu,
        "note": "contacts of the delta/alpha sample with f_n > 0; f_n in the dump's force unit; "
        "sliding: |f_t| >= sliding_ratio mu f_n",
    }
    if pooled_fn is not None and pooled_fn.n:
        reps = pooled_fn.cdf_at_edges(pooled_fn.bootstrap_counts(opts.n_boot, opts.seed))
        forces["n_loaded_contacts"] = pooled_fn.n
        forces["fn_median"] = 10.0 ** pooled_fn.quantile(0.5)
        forces["fn_median_ci95"] = [
            None if v is None else 10.0**v for v in stats.interval([pooled_fn.quantile(0.5, f) for f in reps])
        ]
    if sliding is not None:
        forces["sliding_fraction"], forces["sliding_fraction_ci95"] = stats.ratio_interval(
            sliding[0], sliding[1], opts.n_boot, opts.seed
        )
    n_part = max(tot["particles"], 1)
    u, c = np.unique(sizes, return_counts=True)
    return {
        "case": opts.case,
        "layout": opts.layout,
        "dim": opts.dim,
        "alpha_max_deg": opts.alpha_max,
        "conventions": {
            "volume": opts.volume,
            "lever": opts.lever,
            "tensor": opts.tensor,
            "sigma1": opts.sigma1,
            "min_contacts": opts.min_contacts,
            "pile_phi": opts.pile_phi,
            "sample": opts.sample,
            "principal": {
                "symmetric": "eigen-solution of the symmetric part",
                "unsymmetrised": "general eigen-solution of the unsymmetrised "
                "tensor, minor = most negative real eigenvalue",
            }[opts.tensor],
            "angles": "degrees",
            "stress_sign": "tension positive",
            "above_mean_filter": opts.above_mean,
            "y_window": list(opts.y_window) if opts.y_window is not None else None,
        },
        "counts": {
            **tot,
            "fraction_in_chains": tot["chain_members"] / n_part,
            "fraction_near_isotropic": tot["near_isotropic"] / max(tot["particles"] - tot["rattlers"], 1),
            "fraction_complex_pairs": tot["complex_pairs"] / max(tot["particles"] - tot["rattlers"], 1),
            "isotropic_tol": opts.isotropic_tol,
        },
        "chain_length_distribution": {str(int(k)): int(v) for k, v in zip(u, c)},
        "asymmetry": {
            "antisym_ratio_median": _nan_to_none(float(np.median(asym))) if len(asym) else None,
            "antisym_ratio_p90": _nan_to_none(float(np.percentile(asym, 90))) if len(asym) else None,
            "antisym_ratio_max": _nan_to_none(float(asym.max())) if len(asym) else None,
            "minor_axis_shift_from_symmetrising_median": float(np.median(shift)) if len(shift) else None,
            "minor_axis_shift_from_symmetrising_max": float(shift.max()) if len(shift) else None,
            "note": "shift = 1-|cos| between minor axes of the unsymmetrised tensor "
            "(general eigen-solution) and of its symmetric part",
        },
        "quantities": q_out,
        "forces": forces,
        "ifc": ifc_note or ("from " + (opts.ifc_csv or "ifc.distributions()")),
        "per_snapshot": per_snap,
    }
