"""Python view of ``inputs/common/physics.in`` -- the decks' one definition of the contact physics.

The defaults are *read* from physics.in (its ``variable NAME index VALUE`` lines), so Python code
(benchmarks, config checks) never restates k_n, gamma_n, mu, dt/t_c or the timestep limits.  Units: d_p = m = g = 1.

    >>> from inputs.physics import contact_physics
    >>> round(contact_physics().tc, 7)
    0.0022355
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path

PHYSICS_IN = Path(__file__).resolve().parent / "common" / "physics.in"
_INDEX = re.compile(r"^\s*variable\s+([A-Za-z_]\w*)\s+index\s+(\S+)", re.MULTILINE)


@cache
def index_defaults(path: str = str(PHYSICS_IN)) -> dict[str, float]:
    """``{name: value}`` of every numeric ``index`` variable of physics.in."""
    out = {}
    for name, value in _INDEX.findall(Path(path).read_text()):
        try:
            out[name] = float(value)
        except ValueError as exc:
            raise ValueError(f"{path}: index variable {name} = {value!r} is not a number") from exc
    return out


def critical_gamma(kn_hat: float, mref: float = 1.0) -> float:
    """gamma_n at which two m-particles are critically damped, 2 sqrt(2 k_n m) [m sqrt(g/d_p)]."""
    return 2.0 * math.sqrt(2.0 * kn_hat * mref)


@dataclass(frozen=True)
class ContactPhysics:
    """Derived values, named and computed as in physics.in (two m-particles for t_c)."""

    kn_hat: float
    gn_hat: float
    mu: float
    dt_frac: float
    dp: float = 1.0
    mref: float = 1.0
    gacc: float = 1.0

    @property
    def rho(self) -> float:
        """Material density of the spheres [m/d_p^3]."""
        return 6.0 * self.mref / (math.pi * self.dp**3)

    @property
    def kn(self) -> float:
        return self.kn_hat * self.mref * self.gacc / self.dp

    @property
    def gamman(self) -> float:
        return self.gn_hat * self.mref * math.sqrt(self.gacc / self.dp)

    @property
    def tc(self) -> float:
        """Collision time pi (2 k_n/m - gamma_n^2/4m^2)^(-1/2) [sqrt(d_p/g)]."""
        return math.pi / math.sqrt(2.0 * self.kn / self.mref - self.gamman**2 / (4.0 * self.mref**2))

    @property
    def dt(self) -> float:
        return self.dt_frac * self.tc

    def shear_rate(self, gdot_hat: float) -> float:
        """gdot from the paper's gdot / (k_n / (rho d_p^3))^(1/2) [sqrt(g/d_p)]."""
        return gdot_hat * math.sqrt(self.kn / (self.rho * self.dp**3))


@dataclass(frozen=True)
class TimestepLimits:
    """The timestep limits of physics.in [dt/t_c]: ``guard`` (``dt_max_frac``), above which the
    decks refuse to run unless ``allow_large_timestep`` is true, and ``hard``
    (``dt_max_frac_hard``), the most the workflow accepts even then."""

    guard: float
    hard: float


def timestep_limits() -> TimestepLimits:
    """physics.in's ``dt_max_frac`` and ``dt_max_frac_hard``."""
    d = index_defaults()
    return TimestepLimits(guard=d["dt_max_frac"], hard=d["dt_max_frac_hard"])


def restitution(kn_hat: float, gn_hat: float, mref: float = 1.0) -> float:
    """Normal restitution of two m-particles, e = exp(-gamma_n t_c / 2) (contact.in: the engines
    multiply gamma_n by m_eff = m/2, so the overlap decays at gamma_n/2) [-]."""
    cp = ContactPhysics(kn_hat=kn_hat, gn_hat=gn_hat, mu=0.0, dt_frac=0.0, mref=mref)
    return math.exp(-cp.gamman * cp.tc / 2.0)


#: deck variables of each scene that are physical times written in steps and that the stiffness
#: lever rescales (the preparation's counts follow kn_steps inside the decks, physics.in)
STIFFNESS_STEP_KEYS = ("steps_transient", "steps_sample", "dump_every")


@dataclass(frozen=True)
class StiffnessLever:
    """One run of the stiffness lever: the base run's physics and deck values at k_n = ``kn_hat``
    with the same restitution and the same PHYSICAL times, rates and periods.

    With f = sqrt(kn_hat / kn_base) (t_c(kn_base)/t_c(kn_hat) at fixed e):
      * gn_hat -> gn_hat f (gamma_n / sqrt(k_n) fixed: e and t_c sqrt(k_n) unchanged);
      * steps_transient, steps_sample, dump_every -> steps f (dt = dt_frac t_c grows as 1/f), the
        transient and the window kept whole multiples of dump_every so the snapshot count stays;
      * gdot_hat -> gdot_hat / f (gdot_hat is gdot over sqrt(k_n/(rho d_p^3)): the physical gdot stays);
      * period_tc -> period_tc f (the shaking period in t_c units: the physical period stays).
    The preparation's step counts and the overlap guard follow k_n inside the decks (physics.in,
    kn_steps and overlap_limit), so they are not touched here."""

    kn_hat: float
    kn_base: float

    @property
    def factor(self) -> float:
        return math.sqrt(self.kn_hat / self.kn_base)

    def physics(self, base: dict) -> dict:
        """The base physics (kn_hat, gn_hat, mu, dt_frac, ...) at this stiffness."""
        out = dict(base)
        out["kn_hat"] = float(self.kn_hat)
        out["gn_hat"] = float(base["gn_hat"]) * self.factor
        return out

    def scene_vars(self, base: dict) -> dict:
        """The base deck values of one scene at this stiffness (keys the scene lacks stay absent)."""
        f, out = self.factor, dict(base)
        if "dump_every" in base:
            dump = int(base["dump_every"])
            new_dump = max(1, math.floor(dump * f + 0.5))
            out["dump_every"] = new_dump
            for key in ("steps_transient", "steps_sample"):
                if key in base:
                    n = int(base[key])
                    out[key] = (n // dump) * new_dump if n % dump == 0 else max(1, math.floor(n * f + 0.5))
        else:
            for key in ("steps_transient", "steps_sample"):
                if key in base:
                    out[key] = max(1, math.floor(int(base[key]) * f + 0.5))
        if "gdot_hat" in base:
            out["gdot_hat"] = float(base["gdot_hat"]) / f
        if "period_tc" in base:
            out["period_tc"] = float(base["period_tc"]) * f
        return out


def stiffness_reference() -> float:
    """physics.in's ``kn_ref``: the stiffness at which the decks' step counts and overlap guard are given."""
    return index_defaults()["kn_ref"]


def contact_physics(**overrides: float) -> ContactPhysics:
    """physics.in's defaults, with optional overrides (e.g. ``dt_frac=0.02``)."""
    d = index_defaults()
    values = {k: d[k] for k in ("kn_hat", "gn_hat", "mu", "dt_frac", "dp", "mref", "gacc")}
    values.update(overrides)
    return ContactPhysics(**values)
