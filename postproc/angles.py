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


def contact_angles_2d(normal: np.ndarray, axis_i: np.ndarray, axis_j: np.ndarray):
    """``normal``: (m, 2+) unit vector i->j; ``axis_i/axis_j``: (m, 2+) minor axes.
    Returns (beta_i, beta_j, delta, alpha), each (m,), degrees (NaN where undefined)."""
    phi_i = np.degrees(np.arctan2(axis_i[:, 1], axis_i[:, 0]))
    phi_j = np.degrees(np.arctan2(axis_j[:, 1], axis_j[:, 0]))
    return contact_angles_2d_from_directions(normal[:, 0], normal[:, 1], phi_i, phi_j)


def contact_angles_2d_from_directions(normal_x: np.ndarray, normal_y: np.ndarray,
                                      phi_i: np.ndarray, phi_j: np.ndarray):
    """Same as :func:`contact_angles_2d`, with the minor axes given by their direction
    angles ``phi_i``/``phi_j`` (m,) in degrees (any branch: lines are taken modulo 180) and
    the unit normal by its components (m,).  Saves the per-contact ``atan2`` of the axes."""
    psi = np.degrees(np.arctan2(normal_y, normal_x))
    beta_i = wrap_acute(phi_i - psi)
    beta_j = -wrap_acute(phi_j - psi)
    s = np.abs(beta_i + beta_j)
    delta = np.where(s > 90.0, 180.0 - s, s)
    alpha = np.maximum(np.abs(beta_i), np.abs(beta_j))
    return beta_i, beta_j, delta, alpha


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
