"""Simple-shear runs set by strain: the deck variables of ``inputs/<engine>/in.shear`` for a run of
given particle count, timestep, shear rate and sampled strain.

Run lengths are set in STRAIN: ``steps = strain / (gdot dt)``, gdot = gdot_hat x rate_factor x
(k_n/(rho d_p^3))^(1/2), dt = dt_frac t_c; compression and relaxation keep the decks' default
physical durations, so a larger timestep or rate is cheaper for the same sampled strain.  The
contact physics and the timestep guard's limit are read from ``common/physics.in``
(:mod:`inputs.physics`).  Used by ``benchmarks/speed_accuracy.py`` and ``tests/test_stability.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from inputs import deckvars
from inputs.physics import contact_physics, timestep_limits

INPUTS_DIR = Path(__file__).resolve().parent
_PHYS = contact_physics()
TC = _PHYS.tc  # collision time t_c [sqrt(d_p/g)] (2.2355e-3)
GDOT_HAT_PAPER = 8.23e-6  # the paper's gdot / (k_n/(rho d_p^3))^(1/2) [-]
GDOT_PAPER = _PHYS.shear_rate(GDOT_HAT_PAPER)  # the paper's shear rate [sqrt(g/d_p)] (5.955e-3)
#: deck variables a shear run cannot do without (the others are left at the deck's default when
#: a deck does not declare them)
ESSENTIAL = ("n_particles", "dt_frac", "gdot_hat", "steps_transient", "steps_sample", "dump_every")


@dataclass(frozen=True)
class ShearRun:
    """One shear simulation.  Strains are shear strains (gdot t); n_snapshots = dumps sampled."""

    engine: str = "lammps"
    n_particles: int = 400
    dt_frac: float = 0.01  # dt / t_c
    rate_factor: float = 1.0  # gdot / gdot_paper
    strain_transient: float = 0.25
    strain_sample: float = 0.1
    n_snapshots: int = 20
    seed: int = 1
    compress_time: float = (
        50000 * 0.01 * TC
    )  # frictionless compression [sqrt(d_p/g)] (decks' default steps at 0.01 t_c)
    relax_time: float = 10000 * 0.01 * TC  # damped relaxation before shear [sqrt(d_p/g)]

    @property
    def dt(self) -> float:
        return self.dt_frac * TC

    @property
    def gdot(self) -> float:
        return self.rate_factor * GDOT_PAPER

    def steps(self) -> dict:
        """Steps of each phase and the dump interval (a multiple of 10 steps)."""
        per_strain = 1.0 / (self.gdot * self.dt)
        every = max(int(round(self.strain_sample * per_strain / self.n_snapshots)), 10)
        every = int(math.ceil(every / 10.0) * 10)  # LAMMPS fix ave/time samples every 10 steps
        sample = every * self.n_snapshots
        transient = int(math.ceil(self.strain_transient * per_strain / every) * every)
        compress = int(math.ceil(self.compress_time / self.dt / 100.0) * 100)
        relax = int(math.ceil(self.relax_time / self.dt / 100.0) * 100)
        return {
            "steps_compress": compress,
            "steps_relax": relax,
            "steps_transient": transient,
            "steps_sample": sample,
            "dump_every": every,
        }

    def steps_total(self) -> int:
        s = self.steps()
        return s["steps_compress"] + s["steps_relax"] + s["steps_transient"] + s["steps_sample"]

    def deck_vars(self) -> dict:
        """Every deck variable this run sets (a timestep above the guard's limit turns the guard off)."""
        s = self.steps()
        v = {
            "n_particles": self.n_particles,
            "dt_frac": self.dt_frac,
            "gdot_hat": GDOT_HAT_PAPER * self.rate_factor,
            "seed": self.seed,
            **s,
        }
        if self.dt_frac > timestep_limits().guard:
            v["allow_large_timestep"] = "true"
            v["dt_max_frac"] = 10.0
        if self.engine == "lammps":
            v["series_every"] = min(1000, s["dump_every"])
            v["thermo_every"] = max(s["dump_every"], 1000)
        else:
            v["check_every"] = min(2000, s["dump_every"])
            v["thermo_every"] = max(s["dump_every"], 2000)
        return v

    def engine_vars(self, inputs_dir: Path = INPUTS_DIR) -> dict:
        """:meth:`deck_vars` that ``inputs_dir``/<engine>/in.shear declares; SystemExit when it
        declares none for an :data:`ESSENTIAL` one."""
        declared = deckvars.declared(Path(inputs_dir) / self.engine / "in.shear", inputs_dir)
        out = {k: val for k, val in self.deck_vars().items() if k in declared}
        bad = [k for k in ESSENTIAL if k not in out]
        if bad:
            raise SystemExit(
                f"inputs/{self.engine}/in.shear declares no variable for {', '.join(bad)}; cannot set up the run"
            )
        return out


def paper_run() -> ShearRun:
    """The paper's scale: N = 5000, dt = 0.01 t_c, paper rate, 2e6 + 2e6 steps, 20 snapshots."""
    strain = 2.0e6 * GDOT_PAPER * 0.01 * TC
    return ShearRun(n_particles=5000, strain_transient=strain, strain_sample=strain, n_snapshots=20)
