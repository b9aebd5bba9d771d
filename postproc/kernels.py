"""Compiled loops of the analysis hot path (``_kernels.c``), loaded with ctypes.

``KERNELS`` says which implementation this process uses: ``"c"`` (``postproc/_kernels.so``,
built by ``make setup``) or ``"numpy"`` (the library is not built, or
``POSTPROC_KERNELS=numpy``).  ``POSTPROC_KERNELS=c`` makes a missing library an error.
The numpy functions in :mod:`postproc.stress`, :mod:`postproc.angles` and
:mod:`postproc.geometry` are the reference; each wrapper below is called by them when the
library is loaded, with the same arguments and results (tests/test_postproc_kernels.py).
Every wrapper takes and returns numpy arrays; shapes and units are those of the reference.
"""

from __future__ import annotations

import ctypes

import numpy as np

from ._compiled import load_library

_P, _I64, _I32 = ctypes.c_void_p, ctypes.c_int64, ctypes.c_int32


def _declare(lib):
    lib.pk_branch_vectors.argtypes = [_I64, _P, _P, _P, _I64, _I64, _P, _P, _I32, _I32, _P, _P, _P, _P, _P, _P]
    lib.pk_accumulate_stress.argtypes = [_I64, _I64, _I32, _P, _P, _P, _P, _P, _P, _P, _P, _P, _P]
    lib.pk_principal_2d.argtypes = [_I64, _P, ctypes.c_double, _P, _P, _P, _P, _P, _I64, _I64, _P, _P, _P]
    lib.pk_angle_tangents.argtypes = [_I64, _P, _P, _P, _P, _I64, _I64, _P, _P, _P, _P, _P, _P]
    lib.pk_angle_finish.argtypes = [_I64, _P, _P, _P, _P]
    lib.pk_fine_counts.argtypes = [_I64, _P, _P, _I32, _P, _I64, _P]
    for f in (
        lib.pk_branch_vectors,
        lib.pk_accumulate_stress,
        lib.pk_principal_2d,
        lib.pk_angle_tangents,
        lib.pk_angle_finish,
        lib.pk_fine_counts,
    ):
        f.restype = None


def _load():
    return load_library("_kernels.so", "POSTPROC_KERNELS", "numpy", _declare)


_LIB = _load()
KERNELS = "c" if _LIB is not None else "numpy"


def available() -> bool:
    return _LIB is not None


def _f8(a, shape=None) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    if shape is not None and a.shape != shape:
        raise ValueError(f"expected shape {shape}, got {a.shape}")
    return a


def _i8(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.int64)


def _u1(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.uint8)


def _ptr(a: np.ndarray) -> int:
    return a.ctypes.data


def _rows3(a, what: str):
    """An (n, 3) float64 array in row-major or column-major layout, uncopied when it is either,
    with its (row, column) strides in elements: (a, rs, cs)."""
    a = np.asarray(a)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{what}: expected (n, 3), got {a.shape}")
    if a.dtype != np.float64 or not (a.flags.c_contiguous or a.flags.f_contiguous):
        a = np.ascontiguousarray(a, dtype=np.float64)
    if a.flags.c_contiguous:
        return a, 3, 1
    return a, 1, len(a)


def column_major_rows3(n: int) -> np.ndarray:
    """A new (n, 3) float64 array stored column by column, so each [:, k] is contiguous (the
    particle table takes such columns without a copy)."""
    return np.empty((3, n)).T


def _check_index(idx: np.ndarray, n: int, what: str):
    """The loops trust their indices: refuse any outside [0, n) here (O(m), ~1 ms per 1e6)."""
    if len(idx) and (idx.min() < 0 or idx.max() >= n):
        raise IndexError(f"{what}: particle index outside [0, {n})")


def branch_vectors(idx_i, idx_j, pos, h, periodic, triclinic: bool, dim: int, radius=None):
    """Minimum-image branch vectors pos[j] - pos[i] (m, 3), unit normals (m, 3) and
    lengths (m,); ``pos``: (n, 3), row- or column-major (not copied);
    ``h``: (3, 3) box matrix (columns = edge vectors), ``periodic``: (3,).
    With ``radius`` (n,) also the 'radius' lever arms R_i n and -R_j n, (m, 3) each."""
    ii, jj = _i8(idx_i), _i8(idx_j)
    m = len(ii)
    pos, rs, cs = _rows3(pos, "positions")
    _check_index(ii, len(pos), "branch_vectors")
    _check_index(jj, len(pos), "branch_vectors")
    branch, normal, dist = np.empty((m, 3)), np.empty((m, 3)), np.empty(m)
    hh, per = _f8(h, (3, 3)), _u1(periodic)
    levers = ()
    rad = lev_i = lev_j = None
    if radius is not None:
        rad = _f8(radius, (len(pos),))
        lev_i, lev_j = np.empty((m, 3)), np.empty((m, 3))
        levers = (lev_i, lev_j)
    _LIB.pk_branch_vectors(
        m,
        _ptr(ii),
        _ptr(jj),
        _ptr(pos),
        rs,
        cs,
        _ptr(hh),
        _ptr(per),
        int(triclinic),
        dim,
        _ptr(branch),
        _ptr(normal),
        _ptr(dist),
        *(None if a is None else _ptr(a) for a in (rad, lev_i, lev_j)),
    )
    return (branch, normal, dist, *levers)


def accumulate_stress(
    n: int, idx_i, idx_j, force, lever_i, lever_j, vol, dim: int, count_loaded: bool = False, normal=None, radius=None
):
    """(n, dim, dim) stress (and, with ``count_loaded``, (n,) int64 number of contacts with a
    nonzero force); ``force``/``lever_*``: (m, 3) (only the first ``dim`` components are used).
    ``lever_i = lever_j = None``: the 'radius' levers R_i n, -R_j n, formed in the loop from
    ``normal`` (m, 3) and ``radius`` (n,) (the same bits as stored ones)."""
    ii, jj = _i8(idx_i), _i8(idx_j)
    m = len(ii)
    f = _f8(force, (m, 3))
    if lever_i is None and lever_j is None:
        if normal is None or radius is None:
            raise ValueError("radius levers need both normal and radius")
        li = lj = None
        nv, rad = _f8(normal, (m, 3)), _f8(radius, (n,))
    else:
        li, lj = (_f8(a, (m, 3)) for a in (lever_i, lever_j))
        nv = rad = None
    v = _f8(vol, (n,))
    _check_index(ii, n, "accumulate_stress")
    _check_index(jj, n, "accumulate_stress")
    sig = np.empty((n, dim, dim))
    loaded = np.empty(n, np.int64) if count_loaded else None
    _LIB.pk_accumulate_stress(
        n,
        m,
        dim,
        _ptr(ii),
        _ptr(jj),
        _ptr(f),
        *(None if a is None else _ptr(a) for a in (li, lj)),
        _ptr(v),
        _ptr(sig),
        None if loaded is None else _ptr(loaded),
        *(None if a is None else _ptr(a) for a in (nv, rad)),
    )
    return (sig, loaded) if count_loaded else sig


def principal_2d(sig, isotropic_tol: float = 0.0):
    """dict of sigma1, sigma2, A (n,), near_isotropic (n,) bool (|sigma1 - sigma2| <=
    tol (|sigma1| + |sigma2|)), minor_axis (n, 3) (column-major: each component contiguous),
    asym, axis_shift (n,), zero (n,) bool."""
    s = _f8(sig)
    n = s.shape[0]
    if s.shape != (n, 2, 2):
        raise ValueError(f"expected (n, 2, 2) tensors, got {s.shape}")
    out = {k: np.empty(n) for k in ("sigma1", "sigma2", "A", "asym", "axis_shift")}
    out["minor_axis"] = axis = column_major_rows3(n)
    near, zero = np.empty(n, np.uint8), np.empty(n, np.uint8)
    _LIB.pk_principal_2d(
        n,
        _ptr(s),
        float(isotropic_tol),
        _ptr(out["sigma1"]),
        _ptr(out["sigma2"]),
        _ptr(out["A"]),
        _ptr(near),
        _ptr(axis),
        1,
        n,
        _ptr(out["asym"]),
        _ptr(out["axis_shift"]),
        _ptr(zero),
    )
    out["near_isotropic"], out["zero"] = near.view(bool), zero.view(bool)
    return out


def contact_angles_2d(idx_i, idx_j, normal, axis, has_axes, force=None):
    """beta_i, beta_j, delta, alpha (m,) in degrees (and fn, ft (m,) when ``force`` (m, 3) is
    given); ``normal``: (m, 3) unit i -> j; ``axis``: (n, 3) minor axes, row- or column-major;
    ``has_axes``: (n,)."""
    ii, jj = _i8(idx_i), _i8(idx_j)
    m = len(ii)
    nv, has = _f8(normal, (m, 3)), _u1(has_axes)
    ax, rs, cs = _rows3(axis, "axes")
    n = len(has)
    if ax.shape != (n, 3):
        raise ValueError(f"expected ({n}, 3) axes, got {ax.shape}")
    _check_index(ii, n, "contact_angles_2d")
    _check_index(jj, n, "contact_angles_2d")
    beta_i, beta_j, delta, alpha = (np.empty(m) for _ in range(4))
    fn = ft = None
    f = None
    if force is not None:
        f = _f8(force, (m, 3))
        fn, ft = np.empty(m), np.empty(m)
    _LIB.pk_angle_tangents(
        m,
        _ptr(ii),
        _ptr(jj),
        _ptr(nv),
        _ptr(ax),
        rs,
        cs,
        _ptr(has),
        None if f is None else _ptr(f),
        _ptr(beta_i),
        _ptr(beta_j),
        None if fn is None else _ptr(fn),
        None if ft is None else _ptr(ft),
    )
    with np.errstate(invalid="ignore"):  # NaN (no axes) stays NaN
        np.arctan(beta_i, out=beta_i)
        np.arctan(beta_j, out=beta_j)
    _LIB.pk_angle_finish(m, _ptr(beta_i), _ptr(beta_j), _ptr(delta), _ptr(alpha))
    out = (beta_i, beta_j, delta, alpha)
    return (*out, fn, ft) if force is not None else tuple(out)


def fine_counts(values, edges, counts, mask=None, take_abs: bool = False):
    """Add the histogram of the finite ``values`` (m,) (|values| with ``take_abs``; only where
    ``mask`` (m,) is true, if given) on the sorted grid ``edges`` (k,) into ``counts`` (k+1,)
    int64, in place: counts[i] += #{edges[i-1] < v <= edges[i]} (0: underflow, k: overflow)."""
    v, e = _f8(values), _f8(edges)
    if len(e) < 2 or not (np.diff(e) > 0).all():
        raise ValueError("edges must be at least two strictly increasing values")
    if counts.dtype != np.int64 or counts.shape != (len(e) + 1,) or not counts.flags.c_contiguous:
        raise ValueError("counts must be a contiguous int64 array of len(edges) + 1")
    mk = None if mask is None else _u1(mask)
    if mk is not None and mk.shape != v.shape:
        raise ValueError(f"mask shape {mk.shape} != values shape {v.shape}")
    _LIB.pk_fine_counts(len(v), _ptr(v), None if mk is None else _ptr(mk), int(take_abs), _ptr(e), len(e), _ptr(counts))
