"""Per-contact alignment angles between principal stress axes and branch vectors.

All angles are in **degrees**.

2D (paper, Fig. 1(a)): for a contact (i, j) with unit normal n pointing from i to j,
* beta_i = signed acute angle from the outward normal of i at the contact (n) to the
  minor axis of i, counter-clockwise positive, in [-90, 90);
* beta_j = the same for j, measured *clockwise* from j's outward normal (-n), as the
  paper measures P2's angles clockwise;
* delta = |beta_i + beta_j|, or 180 - |beta_i + beta_j| when that exceeds 90
  (the acute angle between the two minor axes), in [0, 90];
* alpha = max(|beta_i|, |beta_j|), in [0, 90] (the Peters et al. forward-backward angle).

3D: axes and normals are unsigned lines, so beta_i = arccos|m_i . n| in [0, 90],
delta = arccos|m_i . m_j|, alpha = max(beta_i, beta_j).
"""

from __future__ import annotations

import numpy as np

from . import kernels


def wrap_acute(angle_deg: np.ndarray) -> np.ndarray:
    """Map an angle between two *lines* to the signed acute range [-90, 90).

    ``y - 180 floor(y / 180)`` with y = angle + 90 (4-5x faster than ``np.mod`` for floats);
    a tiny negative y, for which y mod 180 rounds to 180 (``np.mod`` returns 180 there), is
    folded back to 0, so the result is always inside [-90, 90)."""
    y = np.asarray(angle_deg, dtype=float) + 90.0
    r = np.floor(y * (1.0 / 180.0))
    r *= -180.0
    r += y
    if r.ndim == 0:
        return r - 270.0 if r >= 180.0 else r - 90.0
    r[r >= 180.0] -= 180.0
    r -= 90.0
    return r


def line_angle_2d(normal_x, normal_y, axis_x, axis_y) -> np.ndarray:
    """Signed acute angle (deg, [-90, 90)) from the unit normal to the line along the unit
    axis, counter-clockwise positive.  tan has period 180 deg, so atan(n x u / n . u) is the
    line angle already, in [-90, 90] (n . u = 0 gives +-90); +90 is folded to -90.  Arrays (m,)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ang = np.arctan((normal_x * axis_y - normal_y * axis_x) / (normal_x * axis_x + normal_y * axis_y))
    np.multiply(ang, 180.0 / np.pi, out=ang)
    ang[ang >= 90.0] -= 180.0
    return ang


def contact_angles_2d(normal: np.ndarray, axis_i: np.ndarray, axis_j: np.ndarray):
    """``normal``: (m, 2+) unit vector i->j; ``axis_i/axis_j``: (m, 2+) unit minor axes.
    Returns (beta_i, beta_j, delta, alpha), each (m,), degrees (NaN where an axis is NaN)."""
    nx, ny = normal[:, 0], normal[:, 1]
    beta_i = line_angle_2d(nx, ny, axis_i[:, 0], axis_i[:, 1])
    beta_j = -line_angle_2d(nx, ny, axis_j[:, 0], axis_j[:, 1])
    s = np.abs(beta_i + beta_j)
    delta = np.where(s > 90.0, 180.0 - s, s)
    alpha = np.maximum(np.abs(beta_i), np.abs(beta_j))
    return beta_i, beta_j, delta, alpha


def contact_angles_2d_indexed(
    idx_i: np.ndarray,
    idx_j: np.ndarray,
    normal: np.ndarray,
    axis: np.ndarray,
    has_axes: np.ndarray,
    force: np.ndarray | None = None,
):
    """:func:`contact_angles_2d` for contacts given by particle indices ``idx_i/idx_j`` (m,)
    into per-particle minor axes ``axis`` (n, 3); ``has_axes`` (n,) bool: beta of a particle
    without axes is NaN, delta and alpha are NaN unless both have axes.  With ``force`` (m, 3,
    on i) also returns fn = -f . n (compressive positive) and ft = |f + fn n| (force units).
    Runs the compiled loop of :mod:`postproc.kernels` when it is built (same formulas)."""
    if kernels.available():
        return kernels.contact_angles_2d(idx_i, idx_j, normal, axis, has_axes, force)
    b_i, b_j, dlt, alp = contact_angles_2d(normal, np.take(axis, idx_i, axis=0), np.take(axis, idx_j, axis=0))
    wi, wj = has_axes[idx_i], has_axes[idx_j]
    b_i[~wi] = np.nan
    b_j[~wj] = np.nan
    both = wi & wj
    dlt[~both] = np.nan
    alp[~both] = np.nan
    if force is None:
        return b_i, b_j, dlt, alp
    fn = -np.einsum("ij,ij->i", force, normal)
    ft = np.sqrt(((force + fn[:, None] * normal) ** 2).sum(axis=1))
    return b_i, b_j, dlt, alp, fn, ft


def _acute_line_angle(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Acute angle (deg) between lines along u and v, (m, 3); atan2 keeps precision near 0."""
    c = np.abs(np.einsum("ij,ij->i", u, v))
    s = np.linalg.norm(np.cross(u, v), axis=1)
    return np.degrees(np.arctan2(s, c))


def contact_angles_3d(normal: np.ndarray, axis_i: np.ndarray, axis_j: np.ndarray):
    """Unsigned 3D version; arrays (m, 3) unit vectors.  Returns (beta_i, beta_j, delta,
    alpha) in degrees."""
    beta_i = _acute_line_angle(axis_i, normal)
    beta_j = _acute_line_angle(axis_j, normal)
    delta = _acute_line_angle(axis_i, axis_j)
    return beta_i, beta_j, delta, np.maximum(beta_i, beta_j)
