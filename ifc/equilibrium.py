"""Single-disk equilibrium of the Isolated Frictionless Cluster (IFC) model.

Geometry (paper, Fig. 1(a)[i]): a frictionless disk P1 of radius ``R`` and area ``v`` is
touched at three contact points whose outward unit normals are

    n_i = (cos theta_i, sin theta_i),   theta_1 = 0,  theta_2, theta_3 in degrees,

angles measured counter-clockwise from the outward normal at contact 1.  All contact forces
act along the normals; we write them as ``f_i = -F_i n_i`` so that ``F_i > 0`` is an
*inward* (compressive) force and ``F_i < 0`` a tensile one.  Contact 1 carries the prescribed
``F_1 = c`` (``c = 1``: the paper's unit inward force).  A body force ``b`` (gravity, see
:mod:`ifc.gravity`) may act at the centre.  Force balance

    c n_1 + F_2 n_2 + F_3 n_3 = b

is a 2x2 linear system with determinant ``D = sin(theta_3 - theta_2)``, solved here in closed
form (Cramer's rule); torque balance is automatic because every force passes through the
centre.

Stress.  sigma = sum_i f_i (x) r_i / v with r_i = R n_i gives, with tension positive,

    sigma = -(R/v) T,       T = sum_i F_i n_i (x) n_i      (symmetric 2x2).

Writing X = T11 - T22 = c + F2 cos 2theta2 + F3 cos 2theta3,
        Y = 2 T12     =     F2 sin 2theta2 + F3 sin 2theta3,
        S = tr T      = c + F2 + F3,
the principal stresses are sigma_{1,2} = -(R/v) (S/2 -/+ sqrt(X^2+Y^2)/2) (sigma1 >= sigma2),
the anisotropy is

    A = (sigma1 - sigma2)/(sigma1 + sigma2) = -sqrt(X^2 + Y^2) / S        (R and v cancel),

and the minor (most compressive) principal direction sigma_2 is the *major* eigenvector of T,
at the angle

    beta = (1/2) atan2(Y, X)   in degrees, normalised to (-90, 90].

The two-argument arctangent is essential: ``0.5*arctan(Y/X)`` is the paper's ``tan 2gamma``
and returns *an* eigenvector in (-45, 45), which is the sigma_2 axis only when X > 0.

Sign of c (paper): beta and A are invariant under c -> k c, k > 0; for c < 0 the principal axes
swap: beta -> beta - 90 (beta > 0), beta -> beta + 90 (beta < 0), and A -> -A.
:func:`swap_for_negative_c` applies that rule; :func:`solve_disk` with ``c = -1`` computes it
directly, and the tests check that the two agree.

Degenerate points (never a silent NaN downstream; each is flagged here and the histogram code
excludes it and counts it under the reason name):

* ``singular``  -- |sin(theta3 - theta2)| < ``TOL_SINGULAR``: the equilibrium system has no
  (or no unique) solution.  This is the hypotenuse theta3 = theta2, the line
  theta3 = theta2 + 180 (inside 'angles'), and the corner (0, 360).  Excluded and counted.
* ``zero_stress`` -- the solved forces make T vanish (|S| and sqrt(X^2+Y^2) below
  ``TOL_ZERO`` times the force scale): theta2 = 0 (f2 cancels f1) or theta3 = 360 (f3 cancels
  f1) under 'none'.  beta and A are 0/0.  Excluded and counted.
* ``isotropic`` -- sqrt(X^2+Y^2) < ``TOL_ISOTROPIC`` * |S| (e.g. (120, 240)): A = 0 is
  well defined and is kept in p(A), but beta has no value; the point is excluded from p(beta),
  p(delta), p(alpha) and counted.
* beta is snapped to multiples of 2**-24 degree (:data:`ANGLE_QUANTUM`), so exact values such as
  0, 45, 90 are exact and bin-edge ties are decided the same way by every histogram method.
* ``beta = 0`` under the c < 0 swap: the rule is assigned beta -> +90 (the same axis as -90);
  beta = -90 never occurs because beta is normalised to (-90, 90].

Shapes: every function broadcasts over array arguments of any common shape; angles in degrees.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TOL_SINGULAR = 1e-9
TOL_ZERO = 1e-9
TOL_ISOTROPIC = 1e-9

#: integer codes of :attr:`DiskState.status`
OK, SINGULAR, ZERO_STRESS, ISOTROPIC = 0, 1, 2, 3
STATUS_NAMES = {SINGULAR: "singular", ZERO_STRESS: "zero_stress", ISOTROPIC: "isotropic"}


@dataclass(frozen=True)
class DiskState:
    """Solved single-disk state; all arrays share the broadcast shape of the inputs.

    F2, F3   : inward normal forces at contacts 2, 3 (units of |f1| when c = +-1)
    X, Y, S  : invariants of T = sum F_i n_i n_i (see module docstring)
    sigma1, sigma2 : principal stresses in units of R/v (tension positive, sigma1 >= sigma2)
    beta     : inclination of the sigma_2 axis from n_1, degrees in (-90, 90], CCW positive
    A        : anisotropy (sigma1 - sigma2)/(sigma1 + sigma2)
    status   : int8 codes OK / SINGULAR / ZERO_STRESS / ISOTROPIC
    beta and A are NaN exactly where status says they are undefined (SINGULAR, ZERO_STRESS;
    ISOTROPIC for beta only); histogram code selects by status, never by NaN.
    """

    F2: np.ndarray
    F3: np.ndarray
    X: np.ndarray
    Y: np.ndarray
    S: np.ndarray
    sigma1: np.ndarray
    sigma2: np.ndarray
    beta: np.ndarray
    A: np.ndarray
    status: np.ndarray

    @property
    def beta_ok(self) -> np.ndarray:
        """Boolean mask where beta is defined."""
        return self.status == OK

    @property
    def A_ok(self) -> np.ndarray:
        """Boolean mask where A is defined (isotropic points have A = 0)."""
        return (self.status == OK) | (self.status == ISOTROPIC)


#: beta is rounded to multiples of 2**-24 degree (6e-8 deg, far below any grid or bin scale) so
#: that beta1 + beta2, 180 - |beta1 + beta2| and beta -+ 90 are exact in float64: ties at histogram
#: bin edges (beta = 45, delta = 20 exactly, ...) are then decided identically by every method.
ANGLE_QUANTUM = 2.0**-24


def snap_angle(x):
    """Round angles (degrees) to multiples of :data:`ANGLE_QUANTUM`."""
    return np.rint(np.asarray(x, dtype=float) / ANGLE_QUANTUM) * ANGLE_QUANTUM


def normalise_beta(beta_deg: np.ndarray) -> np.ndarray:
    """Map axis angles (degrees, any real) to the representative in (-90, 90]."""
    b = np.mod(np.asarray(beta_deg, dtype=float) + 90.0, 180.0) - 90.0  # [-90, 90)
    return np.where(b <= -90.0, b + 180.0, b)


def solve_forces(theta2, theta3, c=1.0, body_force=(0.0, 0.0)):
    """Closed-form equilibrium forces.

    theta2, theta3 : degrees, broadcastable arrays
    c              : inward force at contact 1 (scalar or broadcastable array)
    body_force     : (bx, by) body force on P1 in the frame where n_1 = (1, 0); arrays allowed
    Returns (F2, F3, D) with D = sin(theta3 - theta2); F2, F3 are NaN where |D| < TOL_SINGULAR.
    """
    t2 = np.deg2rad(np.asarray(theta2, dtype=float))
    t3 = np.deg2rad(np.asarray(theta3, dtype=float))
    c = np.asarray(c, dtype=float)
    bx, by = (np.asarray(v, dtype=float) for v in body_force)
    c2, s2, c3, s3 = np.cos(t2), np.sin(t2), np.cos(t3), np.sin(t3)
    D = c2 * s3 - s2 * c3  # = sin(theta3 - theta2), evaluated without cancellation issues
    rx, ry = bx - c, by
    singular = np.abs(D) < TOL_SINGULAR
    Ds = np.where(singular, 1.0, D)
    F2 = np.where(singular, np.nan, (rx * s3 - ry * c3) / Ds)
    F3 = np.where(singular, np.nan, (c2 * ry - s2 * rx) / Ds)
    return F2, F3, D


def solve_disk(theta2, theta3, c=1.0, body_force=(0.0, 0.0)) -> DiskState:
    """Solve equilibrium and principal stresses of P1 (see module docstring).

    theta2, theta3 : degrees, any broadcastable shape
    c              : force scale of contact 1 (inward positive); +1 and -1 are the paper's cases
    body_force     : body force (bx, by) on P1 in units of |f1|, frame with n_1 = (1, 0)
    """
    t2 = np.deg2rad(np.asarray(theta2, dtype=float))
    t3 = np.deg2rad(np.asarray(theta3, dtype=float))
    F2, F3, D = solve_forces(theta2, theta3, c, body_force)
    c = np.broadcast_to(np.asarray(c, dtype=float), np.shape(F2))
    X = c + F2 * np.cos(2 * t2) + F3 * np.cos(2 * t3)
    Y = F2 * np.sin(2 * t2) + F3 * np.sin(2 * t3)
    S = c + F2 + F3
    rho = np.hypot(X, Y)
    scale = np.abs(c) + np.abs(F2) + np.abs(F3)  # force scale of the configuration

    status = np.zeros(np.shape(F2), dtype=np.int8)
    singular = np.isnan(F2)
    with np.errstate(invalid="ignore"):
        zero = ~singular & (np.abs(S) <= TOL_ZERO * scale) & (rho <= TOL_ZERO * scale)
        iso = ~singular & ~zero & (rho <= TOL_ISOTROPIC * np.abs(S))
    status[singular] = SINGULAR
    status[zero] = ZERO_STRESS
    status[iso] = ISOTROPIC

    with np.errstate(invalid="ignore", divide="ignore"):
        sigma1 = -(S - rho) / 2.0
        sigma2 = -(S + rho) / 2.0
        A = np.where(singular | zero, np.nan, np.where(iso, 0.0, -rho / np.where(zero, 1.0, S)))
        beta = normalise_beta(snap_angle(0.5 * np.rad2deg(np.arctan2(Y, X))))
    beta = np.where(status == OK, beta, np.nan)
    return DiskState(F2, F3, X, Y, S, sigma1, sigma2, beta, A, status)


def swap_for_negative_c(beta: np.ndarray, A: np.ndarray):
    """The paper's rule for c < 0: beta -> beta - 90 (beta > 0), beta + 90 (beta < 0); A -> -A.

    beta = 0 is assigned +90 (the same axis as -90; see module docstring).
    Shapes: elementwise, any shape.  Returns (beta_neg, A_neg).
    """
    beta = np.asarray(beta, dtype=float)
    beta_neg = np.where(beta > 0, beta - 90.0, beta + 90.0)
    return beta_neg, -np.asarray(A, dtype=float)


def principal_stress_tensor(theta2, theta3, c=1.0, body_force=(0.0, 0.0)):
    """Full stress tensor sigma (units R/v, tension positive), shape (..., 2, 2).

    Built directly from sum_i f_i (x) r_i, independently of the invariant formulas above;
    used by the tests as a reference.
    """
    F2, F3, _ = solve_forces(theta2, theta3, c, body_force)
    c = np.broadcast_to(np.asarray(c, dtype=float), np.shape(F2))
    angles = [
        np.zeros(np.shape(F2)),
        np.deg2rad(np.broadcast_to(theta2, np.shape(F2))),
        np.deg2rad(np.broadcast_to(theta3, np.shape(F2))),
    ]
    sigma = np.zeros(np.shape(F2) + (2, 2))
    for F, t in zip((c, F2, F3), angles):
        n = np.stack([np.cos(t), np.sin(t)], axis=-1)
        f = -F[..., None] * n  # contact force on P1
        sigma += f[..., :, None] * n[..., None, :]  # f (x) r with r = R n, R/v factored out
    return sigma
