"""Configuration grid and the paper's constraint sets on (theta2, theta3) and the forces.

Grid.  The paper only says "incrementally varying theta2 and theta3".  :func:`angle_grid`
offers two samplings of [0, 360] with step ``h`` (degrees):

* ``"nodes"``   -- node-inclusive: theta = 0, h, 2h, ..., 360 (hits every degenerate line);
* ``"centred"`` -- cell-centred: theta = h/2, 3h/2, ..., 360 - h/2.

Configurations are all grid pairs with theta2 <= theta3 (the blue equilibrium triangle,
"theta3 >= theta2 by construction"); the hypotenuse theta2 = theta3 is singular and is excluded
and counted by :mod:`ifc.equilibrium`.

Constraint sets (paper, Fig. 1(b)), with the minimum angular separation ``s`` (60 for equal
disks) and an optional tensile cap as parameters:

* angles : theta3 >= theta2 + s,  theta2 >= s,  theta3 <= 360 - s       (no overlaps)
* forces : every contact force F_i >= -tensile_cap * |c|  (F_1 = c included).  With the default
  ``tensile_cap = 0`` this is "only inward forces", which for c = 1 is exactly the red region
  0 <= theta2 <= 180, theta3 >= 180, theta3 <= theta2 + 180, and which excludes every c < 0
  configuration (f1 itself is then tensile) -- the paper's "force-constrained sets use c > 0
  only".  ``tensile_cap > 0`` is the cohesion extension (cap in units of |f1|).
* none / both : neither / both of the above.

Sign of c.  A set without a force constraint admits c = +1 and c = -1 with equal weight; the
c = -1 solution is obtained from c = +1 by the paper's swap rule (see
:func:`ifc.equilibrium.swap_for_negative_c`), whose forces are F_i(-1) = -F_i(+1).

Pair rules (regions RI-RIV, applied only when the angle constraint is on): P2's neighbours must
satisfy theta2' >= 180 - theta2 and theta3' <= (360 - theta3) + 180.  Under the angle
constraint these bounds bind only in RI/RIV (theta2 < 180 - s) and RIII/RIV
(theta3 > 180 + s); in RII they are implied by theta2' >= s and theta3' <= 360 - s.  They are
returned by :func:`pair_bounds` as plain bounds for every P1 configuration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import equilibrium as eq

#: tolerance (degrees) for the inclusive inequalities of the constraint definitions
TOL_DEG = 1e-9
#: the paper's pair rule: a neighbour of P1 at theta2 and one of P2 at theta2' on the same side
#: of the P1-P2 branch must satisfy theta2 + theta2' >= PAIR_SUM (and likewise below the branch)
PAIR_SUM = 180.0


@dataclass(frozen=True)
class ConstraintSet:
    """A set of admissible single-disk configurations.

    name            : label used in outputs
    angles          : apply the minimum angular separation
    forces          : apply the tensile cap on all contact forces
    min_separation  : s in degrees (60 for equal disks)
    tensile_cap     : largest allowed tensile force in units of |f1| (0 = non-cohesive)
    """

    name: str
    angles: bool
    forces: bool
    min_separation: float = 60.0
    tensile_cap: float = 0.0

    def __post_init__(self):
        if not (0.0 <= self.min_separation < 120.0):
            raise ValueError(f"min_separation must be in [0, 120) degrees, got {self.min_separation}")
        if self.tensile_cap < 0:
            raise ValueError(f"tensile_cap must be >= 0, got {self.tensile_cap}")

    def angle_mask(self, theta2, theta3) -> np.ndarray:
        """Geometric admissibility, shape of the broadcast inputs (degrees)."""
        theta2, theta3 = np.asarray(theta2, float), np.asarray(theta3, float)
        m = theta3 >= theta2 - TOL_DEG
        if self.angles:
            s = self.min_separation
            m = m & (theta3 >= theta2 + s - TOL_DEG) & (theta2 >= s - TOL_DEG) & (theta3 <= 360.0 - s + TOL_DEG)
        return m

    def force_mask(self, F2, F3, sign: int) -> np.ndarray:
        """Force admissibility for c = sign (+1/-1) given the c = +1 forces F2, F3."""
        F2, F3 = np.asarray(F2, float), np.asarray(F3, float)
        if not self.forces:
            return np.ones(np.shape(F2), dtype=bool)
        cap = self.tensile_cap
        tol = 1e-12
        if sign < 0 and cap < 1.0:  # f1 itself is a unit tensile force
            return np.zeros(np.shape(F2), dtype=bool)
        with np.errstate(invalid="ignore"):
            return (sign * F2 >= -cap - tol) & (sign * F3 >= -cap - tol)

    def signs(self) -> tuple[int, ...]:
        """Signs of c that can contribute."""
        if self.forces and self.tensile_cap < 1.0:
            return (1,)
        return (1, -1)


def standard_sets(min_separation: float = 60.0, tensile_cap: float = 0.0) -> dict[str, ConstraintSet]:
    """The paper's four sets, keyed by name: none, angles, forces, both."""
    kw = dict(min_separation=min_separation, tensile_cap=tensile_cap)
    return {
        "none": ConstraintSet("none", angles=False, forces=False, **kw),
        "angles": ConstraintSet("angles", angles=True, forces=False, **kw),
        "forces": ConstraintSet("forces", angles=False, forces=True, **kw),
        "both": ConstraintSet("both", angles=True, forces=True, **kw),
    }


SAMPLINGS = ("nodes", "centred")


def angle_grid(step: float, sampling: str = "centred") -> np.ndarray:
    """1D grid of angles in degrees, shape (n,).

    step     : grid step h in degrees; 360/h must be an integer
    sampling : "nodes" (0, h, ..., 360) or "centred" (h/2, ..., 360 - h/2)
    """
    if sampling not in SAMPLINGS:
        raise ValueError(f"sampling must be one of {SAMPLINGS}, got {sampling!r}")
    if not (step > 0):
        raise ValueError(f"step must be > 0, got {step}")
    n = 360.0 / step
    if abs(n - round(n)) > 1e-9:
        raise ValueError(f"step must divide 360 exactly, got {step}")
    n = int(round(n))
    if sampling == "nodes":
        return np.arange(n + 1) * step
    return (np.arange(n) + 0.5) * step


@dataclass(frozen=True)
class Configurations:
    """All grid configurations theta2 <= theta3 with their c = +1 solution.

    theta2, theta3 : degrees, shape (N,)
    i2, i3         : integer grid indices of theta2, theta3, shape (N,)
    state          : :class:`ifc.equilibrium.DiskState` for c = +1, arrays of shape (N,)
    grid           : the 1D angle grid, shape (n,)
    """

    theta2: np.ndarray
    theta3: np.ndarray
    i2: np.ndarray
    i3: np.ndarray
    state: eq.DiskState
    grid: np.ndarray
    step: float
    sampling: str


def configurations(step: float, sampling: str = "centred") -> Configurations:
    """Enumerate and solve the equilibrium triangle on the grid (vectorised)."""
    g = angle_grid(step, sampling)
    i2, i3 = np.triu_indices(g.size)  # i2 <= i3
    t2, t3 = g[i2], g[i3]
    return Configurations(t2, t3, i2, i3, eq.solve_disk(t2, t3, 1.0), g, step, sampling)


def pair_bounds(theta2, theta3):
    """Bounds on P2's neighbours implied by P1 at (theta2, theta3) (regions RI-RIV).

    Returns (theta2p_min, theta3p_max) in degrees, same shape as the inputs: P2 must have
    theta2' >= theta2p_min and theta3' <= theta3p_max.  Only meaningful with the angle
    constraint on (the bounds are non-binding in RII by construction).
    """
    theta2, theta3 = np.asarray(theta2, float), np.asarray(theta3, float)
    return PAIR_SUM - theta2, (360.0 - theta3) + PAIR_SUM


def region(theta2, theta3, min_separation: float = 60.0) -> np.ndarray:
    """Region label 1..4 (RI..RIV) of P1 configurations, paper's quadrants about (120, 240)."""
    lo = 180.0 - min_separation
    hi = 180.0 + min_separation
    t2le = np.asarray(theta2) <= lo + TOL_DEG
    t3gt = np.asarray(theta3) > hi + TOL_DEG
    return np.where(t2le, np.where(t3gt, 4, 1), np.where(t3gt, 3, 2)).astype(np.int8)
