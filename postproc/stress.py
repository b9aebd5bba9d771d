"""Per-particle stress from contact forces, and its principal values / axes.

sigma_p = (1 / v_p) * sum_c f_c (x) r_c          (component [a, b] = f_a r_b)

* ``f_c``: total contact force on particle p (normal + tangential), force units;
* ``r_c``: lever arm, contact point relative to the centre of p (length units);
* ``v_p``: volume convention -- ``disk`` area pi R^2 (2D), ``sphere`` volume 4/3 pi R^3.
  beta, delta, alpha and A do not depend on it (it only scales sigma).
* Sign: tension positive, so compression gives negative eigenvalues; the *minor*
  principal stress sigma2 is the lower (most compressive) eigenvalue, sigma1 the higher,
  and A = (sigma1 - sigma2) / (sigma1 + sigma2).
* Two conventions choose the principal values and axes (:func:`principal`):
  - ``tensor``: ``symmetric`` = eigen-solution of the symmetric part (sigma + sigma^T)/2
    (the paper's sigma "is thus symmetric"); ``unsymmetrised`` = general eigen-solution of
    sigma itself, minor = most negative *real* eigenvalue with its right eigenvector (the
    authors' Force Chain Finder); a 2D tensor without real eigenvalues (complex pair) has no
    principal axes: it is flagged ``complex_pair`` and left out of every statistic;
  - ``sigma1``: ``in-plane`` = the other eigenvalue of the in-plane tensor; ``3d`` = the
    largest real eigenvalue of the 3x3 tensor, as the authors' tool takes it.  In a monolayer
    the 3x3 tensor has an out-of-plane eigenvalue of exactly 0, so ``3d`` gives
    sigma1 = max(in-plane sigma1, 0): every grain with two compressive in-plane eigenvalues
    gets sigma1 = 0 and A = -1 exactly.
  The antisymmetric norm |sigma - sigma^T| / (2 |sigma|) is reported per particle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kernels

FCF_IMAG_EPS = 1e-15  # the tool's threshold for a real eigenvalue
FCF_MINOR_MAX = -1e-14  # the tool keeps a minor stress only below this
REAL_REL_TOL = 1e-9  # an eigenvalue is real for sigma1 when |imag| <= this x its tensor's largest |eigenvalue|
ISOTROPIC_TOL = 1e-2  # default tolerance of near_isotropic [-]
TENSORS = ("symmetric", "unsymmetrised")
SIGMA1_RULES = ("in-plane", "3d")


def volume(radius: np.ndarray, convention: str) -> np.ndarray:
    """Particle volume (n,) for ``convention`` in {'disk', 'sphere'}."""
    r = np.asarray(radius, float)
    if convention == "disk":
        return np.pi * r**2
    if convention == "sphere":
        return 4.0 / 3.0 * np.pi * r**3
    raise ValueError(f"unknown volume convention {convention!r}")


def radius_levers(
    idx_i: np.ndarray, idx_j: np.ndarray, normal: np.ndarray, radius: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The 'radius' lever arms R_i n and -R_j n, (m, k) each (length units), from the unit normals
    ``normal`` (m, k) i -> j and the radii ``radius`` (n,).  The compiled stress loop forms the
    same bits without storing them."""
    return radius[idx_i][:, None] * normal, -radius[idx_j][:, None] * normal


def accumulate_stress(
    n_particles: int,
    idx_i: np.ndarray,
    idx_j: np.ndarray,
    force_i: np.ndarray,
    lever_i: np.ndarray | None,
    lever_j: np.ndarray | None,
    vol: np.ndarray,
    dim: int,
    count_loaded: bool = False,
    normal: np.ndarray | None = None,
    radius: np.ndarray | None = None,
):
    """Sum f (x) r over contacts into per-particle tensors.

    ``idx_i, idx_j``: (m,) particle indices; ``force_i``: (m, k) force on i (on j it is
    ``-force_i``); ``lever_i``/``lever_j``: (m, k) contact point minus centre of i / j, k >= dim
    (only the first ``dim`` components are used), or both None for the 'radius' levers R_i n and
    -R_j n from ``normal`` (m, k) unit i -> j and ``radius`` (n,) (length units), which the
    compiled loop forms on the fly instead of storing; ``vol``: (n,) volumes.  Returns (n, dim, dim)
    stress (force / length^(dim-1)); with ``count_loaded`` also (n,) int64, the number of
    contacts of each particle whose force is not exactly zero.  The compiled loop
    (:mod:`postproc.kernels`) gives the same bits as this numpy form."""
    formed = lever_i is None or lever_j is None  # the levers are R n, formed from normal
    if formed and (lever_i is not None or lever_j is not None or normal is None or radius is None):
        raise ValueError("give both lever arms, or neither together with normal and radius (R n levers)")
    if kernels.available() and force_i.shape[1] == 3 and (not formed or normal.shape[1] == 3):
        return kernels.accumulate_stress(
            n_particles, idx_i, idx_j, force_i, lever_i, lever_j, vol, dim, count_loaded, normal, radius
        )
    if formed:
        lever_i, lever_j = radius_levers(idx_i, idx_j, normal, radius)
    m = len(idx_i)
    # one bincount per component over the 2m (particle, contribution) pairs: f on i with i's
    # lever, -f on j with j's lever
    idx = np.concatenate([idx_i, idx_j])
    w = np.empty(2 * m)
    w_i, w_j = w[:m], w[m:]
    sig = np.empty((n_particles, dim, dim))
    with np.errstate(invalid="ignore", divide="ignore"):
        vol = np.asarray(vol, float)
        for a in range(dim):
            f_a = force_i[:, a]
            for b in range(dim):
                np.multiply(f_a, lever_i[:, b], out=w_i)
                np.multiply(f_a, lever_j[:, b], out=w_j)
                np.negative(w_j, out=w_j)
                np.divide(np.bincount(idx, w, n_particles), vol, out=sig[:, a, b])
    if not count_loaded:
        return sig
    loaded = (force_i != 0).any(axis=1)
    return sig, np.bincount(np.concatenate([idx_i[loaded], idx_j[loaded]]), minlength=n_particles)


@dataclass
class Principal:
    """Principal stresses per particle.  ``sigma1``/``sigma2``: (n,) major/minor;
    ``minor_axis``: (n, 3) unit vector (NaN when undefined); ``asym``: (n,)
    antisymmetric-norm ratio; ``has_minor``: (n,) bool (compressive minor stress)."""

    sigma1: np.ndarray
    sigma2: np.ndarray
    minor_axis: np.ndarray
    asym: np.ndarray
    has_minor: np.ndarray
    zero: np.ndarray | None = None  # (n,) bool: every tensor component is 0
    minor_angle: np.ndarray | None = None  # unused (kept for callers of the old interface)
    axis_shift: np.ndarray | None = None  # 2D: (n,) 1-|cos| to the unsymmetrised tensor's minor axis
    A: np.ndarray | None = None  # (n,) anisotropy, when computed with the axes
    near_isotropic: np.ndarray | None = None  # (n,) bool, when an isotropic_tol was given
    complex_pair: np.ndarray | None = None  # (n,) bool: the eigenvalues of the tensor form a complex pair

    @property
    def anisotropy(self) -> np.ndarray:
        """A = (sigma1 - sigma2) / (sigma1 + sigma2), (n,); NaN for zero tensors."""
        if self.A is not None:
            return self.A
        with np.errstate(invalid="ignore", divide="ignore"):
            return (self.sigma1 - self.sigma2) / (self.sigma1 + self.sigma2)

    def isotropic(self, tol: float) -> np.ndarray:
        """(n,) bool: :func:`near_isotropic` of the principal stresses (axes ill-defined)."""
        return near_isotropic(self.sigma1, self.sigma2, tol)


def near_isotropic(sigma1: np.ndarray, sigma2: np.ndarray, tol: float = ISOTROPIC_TOL) -> np.ndarray:
    """(n,) bool: |sigma1 - sigma2| <= tol (|sigma1| + |sigma2|), principal stresses too close for a
    meaningful axis (|A| <= tol for stresses of one sign; never for stresses of both signs).  With
    relative stress errors e the axis moves by ~e/|A| rad; the default 0.01 matches the ~1 % error
    of LAMMPS' dumped tangential force, so an unflagged axis is good to about a degree or better."""
    return np.abs(sigma1 - sigma2) <= tol * (np.abs(sigma1) + np.abs(sigma2))


def antisymmetric_ratio(sig: np.ndarray) -> np.ndarray:
    """|sigma - sigma^T| / (2 |sigma|) (Frobenius norms), (n,); NaN for zero tensors."""
    if sig.shape[1] == 2:
        num = np.abs(sig[:, 0, 1] - sig[:, 1, 0]) * np.sqrt(0.5)
        den = np.sqrt(np.einsum("nij,nij->n", sig, sig))
    else:
        num = np.linalg.norm(sig - np.swapaxes(sig, 1, 2), axis=(1, 2)) / 2
        den = np.linalg.norm(sig, axis=(1, 2))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / den, np.nan)


def all_zero_rows(flat: np.ndarray) -> np.ndarray:
    """(n,) bool: every entry of row k of ``flat`` (n, k) is 0 (fast for k = 4)."""
    nonzero = np.ascontiguousarray(flat != 0)
    if nonzero.shape[1] == 4:  # four bools per row read as one uint32
        return nonzero.view(np.uint32)[:, 0] == 0
    return ~nonzero.any(axis=1)


def principal_symmetric(sig: np.ndarray, isotropic_tol: float | None = None) -> Principal:
    """Principal values/axes of the symmetric part.  ``sig``: (n, 2, 2) or (n, 3, 3).

    Zero tensors (particles without load) get sigma1 = sigma2 = 0 and NaN axis / asym.
    When they are the majority the eigen-solution (closed form in 2D, see
    :func:`minor_axis_2d`; batched ``eigh`` in 3D) is computed for the others only.  In 2D the
    compiled loop of :mod:`postproc.kernels` runs the same formulas when it is built.
    ``isotropic_tol``: also fill ``A`` and ``near_isotropic`` (see :meth:`Principal.isotropic`)."""
    n, dim, _ = sig.shape
    if dim == 2 and kernels.available():  # the same formulas, one compiled loop
        k = kernels.principal_2d(sig, 0.0 if isotropic_tol is None else isotropic_tol)
        return Principal(
            k["sigma1"],
            k["sigma2"],
            k["minor_axis"],
            k["asym"],
            (k["sigma2"] < 0) & ~k["zero"],
            k["zero"],
            None,
            k["axis_shift"],
            k["A"],
            None if isotropic_tol is None else k["near_isotropic"],
        )
    flat = sig.reshape(n, dim * dim)
    zero = all_zero_rows(flat)
    n_zero = int(np.count_nonzero(zero))
    nz = np.flatnonzero(~zero) if 2 * n_zero > n else None  # compress only if it pays
    rows = slice(None) if nz is None else nz
    if dim == 2:
        # contiguous components of the (kept) tensors
        sxx, s01, s10, syy = (flat if nz is None else np.take(flat, nz, axis=0)).T.copy()
        sxy = 0.5 * (s01 + s10)
        mean = 0.5 * (sxx + syy)
        half_diff = 0.5 * (sxx - syy)
        rad = np.sqrt(half_diff * half_diff + sxy * sxy)  # stresses are far from overflow
        ux, uy = minor_axis_2d(half_diff, sxy, rad)
        with np.errstate(invalid="ignore", divide="ignore"):
            den = np.sqrt(sxx * sxx + syy * syy + s01 * s01 + s10 * s10)
            asym_k = np.abs(s01 - s10) * np.sqrt(0.5) / den
        shift_k = _axis_shift_2d(sxx, s01, s10, syy, ux, uy)
        if nz is None:
            s1, s2 = mean + rad, mean - rad
            axis = np.empty((n, 3))
            axis[:, 0], axis[:, 1], axis[:, 2] = ux, uy, 0.0
            asym, shift = asym_k, shift_k
            if n_zero:
                s1[zero] = 0.0
                s2[zero] = 0.0
                axis[zero] = np.nan
                asym[zero] = np.nan
                shift[zero] = np.nan
        else:
            s1, s2 = np.zeros(n), np.zeros(n)
            s1[nz], s2[nz] = mean + rad, mean - rad
            axis = np.full((n, 3), np.nan)
            flat_axis, i3 = axis.reshape(-1), 3 * nz  # 1D scatters beat a row scatter
            flat_axis[i3], flat_axis[i3 + 1], flat_axis[i3 + 2] = ux, uy, 0.0
            asym, shift = np.full(n, np.nan), np.full(n, np.nan)
            asym[nz], shift[nz] = asym_k, shift_k
    else:
        s1, s2 = np.zeros(n), np.zeros(n)
        axis = np.full((n, 3), np.nan)
        asym = np.full(n, np.nan)
        t = (flat if nz is None else flat[nz]).reshape(-1, 3, 3)
        if len(t):
            w, v = np.linalg.eigh(0.5 * (t + np.swapaxes(t, 1, 2)))
            s1[rows], s2[rows] = w[:, -1], w[:, 0]
            axis[rows] = v[:, :, 0]
            asym[rows] = antisymmetric_ratio(t)
        if nz is None and n_zero:
            s1[zero] = 0.0
            s2[zero] = 0.0
            axis[zero] = np.nan
            asym[zero] = np.nan
    pr = Principal(s1, s2, axis, asym, (s2 < 0) & ~zero, zero, None, shift if dim == 2 else None)
    if isotropic_tol is not None:
        pr.A, pr.near_isotropic = pr.anisotropy, pr.isotropic(isotropic_tol)
    return pr


def minor_axis_2d(half_diff: np.ndarray, shear: np.ndarray, radius: np.ndarray):
    """Unit minor axis (ux, uy), each (n,), of symmetric 2x2 tensors given by
    ``half_diff`` = (s_xx - s_yy)/2, ``shear`` = s_xy and ``radius`` = sqrt(half_diff^2 + shear^2)
    (the Mohr circle).  The axis is the eigenvector of sigma2 = mean - radius, at the direction
    angle theta = atan2(shear, half_diff)/2 + 90 deg in (0, 180]; from the half-angle formulas
    sin(theta) = sqrt((r + h)/2r), |cos(theta)| = sqrt((r - h)/2r), with the larger of the two
    computed from its square root and the other from sin(2 theta) = -shear/r (no trigonometry,
    no cancellation).  An isotropic tensor (radius 0) gets (0, 1), the theta = 90 deg axis.
    The squares must not underflow or overflow: components within ~1e-150..1e150 (any physical
    stress in any unit system)."""
    h, s, r = half_diff, shear, radius
    with np.errstate(invalid="ignore", divide="ignore"):
        two_r = 2 * r
        along_y = h >= 0
        y = np.sqrt((r + h) / two_r)
        x = np.sqrt((r - h) / two_r)
        ux = np.where(along_y, -s / (two_r * y), np.where(s >= 0, -x, x))
        uy = np.where(along_y, y, np.abs(s) / (two_r * x))
    iso = r == 0
    if iso.any():
        ux[iso], uy[iso] = 0.0, 1.0
    return ux, uy


def principal_general(sig: np.ndarray, eig=None) -> Principal:
    """Force Chain Finder convention: general eigen-solution of the unsymmetrised 3x3
    tensor; minor = most negative real eigenvalue (kept if < -1e-14); sigma1 = the largest
    real eigenvalue.  ``sig``: (n, 3, 3); ``eig``: its ``np.linalg.eig`` if already known."""
    n = sig.shape[0]
    w, v = np.linalg.eig(sig) if eig is None else eig
    real = np.abs(w.imag) <= FCF_IMAG_EPS
    wr = np.where(real, w.real, np.inf)
    kmin = np.argmin(wr, axis=1)  # first index on ties, as the tool
    s2 = wr[np.arange(n), kmin]
    s1 = np.where(real, w.real, -np.inf).max(axis=1)
    has = s2 < FCF_MINOR_MAX
    axis = v[np.arange(n), :, kmin].real.copy()
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    axis[~has] = np.nan
    s2 = np.where(np.isfinite(s2), s2, np.nan)
    s1 = np.where(np.isfinite(s1), s1, np.nan)
    return Principal(s1, s2, axis, antisymmetric_ratio(sig), has)


def axis_shift_from_symmetrising(sig: np.ndarray, sym_axis: np.ndarray | None = None) -> np.ndarray:
    """1 - |cos| between the minor axis of the unsymmetrised tensor (general eigen-solution)
    and of its symmetric part, (n,); NaN where either is undefined.  ``sig``: (n, d, d);
    ``sym_axis``: (n, 3) minor axes of the symmetric part if already known."""
    d = sig.shape[1]
    s_axis = principal_symmetric(sig).minor_axis if sym_axis is None else sym_axis
    if d == 3:
        g = principal_general(sig).minor_axis
    else:
        return _axis_shift_2d(sig[:, 0, 0], sig[:, 0, 1], sig[:, 1, 0], sig[:, 1, 1], s_axis[:, 0], s_axis[:, 1])
    return 1.0 - np.abs(np.einsum("ij,ij->i", g, s_axis))


def _axis_shift_2d(a, b, c, e, ux, uy):
    """1 - |cos| between the minor axis (ux, uy) of the symmetric part of [[a, b], [c, e]]
    (arrays (n,)) and the right eigenvector of the lower real eigenvalue of the tensor itself
    (closed form); NaN where that eigenvalue is complex."""
    half = 0.5 * (a - e)
    disc = half * half + b * c
    with np.errstate(invalid="ignore"):
        lam = 0.5 * (a + e) - np.sqrt(disc)  # NaN when complex
    p, q = lam - a, lam - e
    n1 = b * b + p * p  # |eigenvector (b, lam - a)|^2 ...
    n2 = q * q + c * c  # ... or |(lam - e, c)|^2, whichever is longer
    first = n1 >= n2
    vx = np.where(first, b, q)
    vy = np.where(first, p, c)
    nv = np.sqrt(np.maximum(n1, n2))  # stresses are far from over/underflow
    diag = (nv == 0) & np.isfinite(lam)  # already diagonal: axis along lower entry
    with np.errstate(invalid="ignore", divide="ignore"):
        dot = np.abs(vx * ux + vy * uy) / nv
    if diag.any():
        dot[diag] = np.where(a[diag] <= e[diag], np.abs(ux[diag]), np.abs(uy[diag]))
    return 1.0 - dot


def principal_unsymmetrised_2d(sig: np.ndarray, isotropic_tol: float | None = None) -> Principal:
    """General eigen-solution of unsymmetrised 2x2 tensors ``sig`` (n, 2, 2), closed form.

    Eigenvalues m -+ sqrt(h^2 + s_xy s_yx) with m = (s_xx + s_yy)/2, h = (s_xx - s_yy)/2:
    sigma2 = the lower, sigma1 = the higher, the minor axis = the right eigenvector of sigma2
    (sigma v = sigma2 v), unit length, with y >= 0 (a line: the sign is a convention).  Where
    h^2 + s_xy s_yx < 0 the pair is complex: ``complex_pair`` is set, sigma1, sigma2, the
    axis and A are NaN and ``has_minor`` is False.  Zero tensors get 0, 0 and NaN axes.  A
    multiple of the identity has every direction as eigenvector: it gets (0, 1), as in
    :func:`minor_axis_2d`.  Returns a :class:`Principal` (axes (n, 3), z = 0)."""
    n = sig.shape[0]
    a, b, c, e = sig[:, 0, 0], sig[:, 0, 1], sig[:, 1, 0], sig[:, 1, 1]
    zero = all_zero_rows(sig.reshape(n, 4))
    half = 0.5 * (a - e)
    disc = half * half + b * c
    cplx = disc < 0
    with np.errstate(invalid="ignore"):
        root = np.sqrt(disc)
    mean = 0.5 * (a + e)
    s1, s2 = mean + root, mean - root
    p, q = s2 - a, s2 - e
    n1, n2 = b * b + p * p, q * q + c * c  # |(b, s2 - a)|^2 and |(s2 - e, c)|^2
    first = n1 >= n2
    vx, vy = np.where(first, b, q), np.where(first, p, c)
    norm = np.sqrt(np.maximum(n1, n2))
    degenerate = ~(norm > 0)  # a multiple of the identity (or zero, or complex)
    with np.errstate(invalid="ignore", divide="ignore"):
        ux, uy = vx / norm, vy / norm
    ux[degenerate], uy[degenerate] = 0.0, 1.0
    flip = (uy < 0) | ((uy == 0) & (ux > 0))  # the line's direction angle in (0, 180]
    ux[flip], uy[flip] = -ux[flip], -uy[flip]
    axis = np.empty((n, 3))
    axis[:, 0], axis[:, 1], axis[:, 2] = ux, uy, 0.0
    undefined = cplx | zero
    axis[undefined] = np.nan
    s1[cplx], s2[cplx] = np.nan, np.nan
    s1[zero], s2[zero] = 0.0, 0.0
    pr = Principal(s1, s2, axis, antisymmetric_ratio(sig), (s2 < 0) & ~undefined, zero, None, None, complex_pair=cplx)
    if isotropic_tol is not None:
        pr.A, pr.near_isotropic = pr.anisotropy, pr.isotropic(isotropic_tol)
    return pr


def _in_plane_sigma1_3d(values: np.ndarray, vectors: np.ndarray, minor: np.ndarray) -> np.ndarray:
    """sigma1 of a 3D tensor taken in the plane: the largest real eigenvalue other than the
    minor one (index ``minor`` (n,)) whose eigenvector lies closer to the xy plane than to z
    (|v_z| <= 1/sqrt(2)); NaN if none.  ``values`` (n, 3) real (NaN where complex),
    ``vectors`` (n, 3, 3) columns = eigenvectors (real parts)."""
    n = len(values)
    tilt = np.abs(vectors[:, 2, :]) / np.linalg.norm(vectors, axis=1)
    ok = np.isfinite(values) & (tilt <= np.sqrt(0.5))
    ok[np.arange(n), minor] = False
    best = np.where(ok, values, -np.inf).max(axis=1)
    # two equal eigenvalues besides the minor span a plane of eigenvectors, which always meets
    # the xy plane: sigma1 is their common value, whatever directions the solver returned
    rows = np.arange(n)
    rest = np.sort(np.where(np.arange(3)[None, :] == minor[:, None], 3, np.arange(3)[None, :]), axis=1)
    a, b = values[rows, rest[:, 0]], values[rows, rest[:, 1]]
    scale = np.max(np.where(np.isfinite(values), np.abs(values), 0.0), axis=1)
    with np.errstate(invalid="ignore"):
        equal = np.abs(a - b) <= REAL_REL_TOL * scale  # False where either is NaN
    return np.where(equal, np.fmax(a, b), best)


def principal(
    sig: np.ndarray, tensor: str = "symmetric", sigma1: str = "in-plane", isotropic_tol: float | None = None
) -> Principal:
    """Principal values and minor axes of per-particle tensors ``sig`` (n, d, d), d = 2 or 3,
    under one convention (module docstring): ``tensor`` in :data:`TENSORS`, ``sigma1`` in
    :data:`SIGMA1_RULES`.  ``A`` is filled from the chosen sigma1; ``near_isotropic`` (when
    ``isotropic_tol`` is given) compares the two in-plane eigenvalues in 2D and the largest
    and smallest real eigenvalues in 3D, whatever the sigma1 rule, so it flags the same grains
    under either rule.  ``complex_pair`` is always set ((n,)
    bool; all False for the symmetric part, whose eigenvalues are real)."""
    if tensor not in TENSORS:
        raise ValueError(f"unknown tensor convention {tensor!r}; choose one of {', '.join(TENSORS)}")
    if sigma1 not in SIGMA1_RULES:
        raise ValueError(f"unknown sigma1 rule {sigma1!r}; choose one of {', '.join(SIGMA1_RULES)}")
    n, dim, _ = sig.shape
    if dim == 2:
        pr = (
            principal_symmetric(sig, isotropic_tol)
            if tensor == "symmetric"
            else principal_unsymmetrised_2d(sig, isotropic_tol)
        )
        if pr.complex_pair is None:
            pr.complex_pair = np.zeros(n, bool)
        if sigma1 == "3d":  # the 3x3 embedding's third eigenvalue is exactly 0
            with np.errstate(invalid="ignore"):
                pr.sigma1 = np.where(np.isnan(pr.sigma1), np.nan, np.maximum(pr.sigma1, 0.0))
            pr.A = None
            if isotropic_tol is not None:
                pr.A = pr.anisotropy
        elif isotropic_tol is not None and pr.A is None:
            pr.A = pr.anisotropy
        return pr
    if tensor == "unsymmetrised":
        w, v = np.linalg.eig(sig)
        pr = principal_general(sig, (w, v))
        pr.near_isotropic = pr.isotropic(isotropic_tol) if isotropic_tol is not None else None
        # sigma1 counts an eigenvalue as real when its imaginary part is rounding next to the
        # tensor's scale (the tool prints the real parts: a numerically zero out-of-plane pair
        # is two zeros there); the minor stays the tool's choice (|imag| <= FCF_IMAG_EPS)
        scale = np.abs(w).max(axis=1, keepdims=True)
        real = (np.abs(w.imag) <= FCF_IMAG_EPS) | (np.abs(w.imag) <= REAL_REL_TOL * scale)
        pr.complex_pair = ~real.all(axis=1)
        wr = np.where(real, w.real, np.nan)
        minor = np.argmin(np.where(np.abs(w.imag) <= FCF_IMAG_EPS, w.real, np.inf), axis=1)
        with np.errstate(invalid="ignore"):
            if sigma1 == "in-plane":
                pr.sigma1 = _nan_if_inf(_in_plane_sigma1_3d(wr, v.real, minor))
            else:
                pr.sigma1 = _nan_if_inf(np.where(np.isfinite(wr), wr, -np.inf).max(axis=1))
    else:
        pr = principal_symmetric(sig, isotropic_tol)
        pr.A = None
        pr.complex_pair = np.zeros(n, bool)
        if sigma1 == "in-plane":
            w, v = np.linalg.eigh(0.5 * (sig + np.swapaxes(sig, 1, 2)))
            s1 = _nan_if_inf(_in_plane_sigma1_3d(w, v, np.zeros(n, np.intp)))
            pr.sigma1 = np.where(pr.zero, 0.0, s1)
    pr.A = pr.anisotropy if isotropic_tol is not None else None
    return pr


def _nan_if_inf(x: np.ndarray) -> np.ndarray:
    return np.where(np.isfinite(x), x, np.nan)
