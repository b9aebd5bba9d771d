"""Moving granular walls in LAMMPS, the way the shaken hopper uses them (region ... move v_x v_y NULL +
fix wall/gran/region), against exact single-grain answers.

Why: the shaken hopper's walls move at up to 35 sqrt(g d_p); whether a grain is launched, braked or kicked
depends on the wall velocity entering the contact force.  Two exact checks, one grain (d = m = 1, the
paper's contact model from inputs/common/physics.in):

* restitution against a wall moving at constant V: the rebound speed relative to the wall is e_wall times
  the impact speed relative to the wall, e_wall = exp(-(gamma_n/2) pi / omega_d), omega_d =
  sqrt(k_n/m - gamma_n^2/4) (m_eff = m against a wall: e_wall = 0.604, not the pair value 0.70);
* a grain riding on a wall that moves up at constant V follows the same v_y(t) across run segments as in
  one run when the segments are run with ``pre no`` (as inputs/lammps/run_chunked.in does); a full setup
  at each segment zeroes the region's velocity for the setup force and perturbs every touching grain
  (the control case shows that this test can fail).
"""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
from engines import exe, marks  # noqa: E402

LMP = exe("lammps")
pytestmark = marks("lammps")  # every test here starts LAMMPS

KN, GAMMA_N = 1.0e6, 317.0
DT = 0.01 * math.pi / math.sqrt(2.0 * KN - GAMMA_N**2 / 4.0)

DECK = """
include {physics}
dimension 3
units lj
atom_style sphere
atom_modify map array
boundary p f p
region box block -5 5 -50 400 -5 5
create_box 1 box
create_atoms 1 single 0.0 {y0} 0.0 units box
set type 1 diameter 1.0
set group all density ${{rho}}
velocity all set 0.0 {v0} 0.0 units box
variable gran_args string "${{kn}} ${{kt}} ${{gamman}} ${{gammat}} ${{mu}} 1"
pair_style gran/hooke/history ${{gran_args}}
pair_coeff * *
comm_modify vel yes
neighbor 0.2 bin
neigh_modify delay 0 every 1 check yes
timestep ${{dt}}
fix integrate all nve/sphere
variable uy equal {V}*time
region floor block -50 50 -10 0 -50 50 side out move NULL v_uy NULL units box
fix wall all wall/gran/region hooke/history ${{gran_args}} region floor
fix grav all gravity {g} vector 0.0 -1.0 0.0
variable yg equal y[1]
variable vyg equal vy[1]
fix out all print 1 "$(time:%.10g) $(v_yg:%.12g) $(v_vyg:%.12g) $(v_uy:%.12g)" file series.txt screen no
thermo 100000
{run}
"""


def run_grain(tmp: Path, *, V: float, y0: float, v0: float, g: float, run: str) -> np.ndarray:
    """Run the one-grain deck; returns the series (t, y, v_y, wall_y), shape (n, 4)."""
    tmp.mkdir(parents=True, exist_ok=True)
    deck = DECK.format(physics=ROOT / "inputs" / "common" / "physics.in", y0=y0, v0=v0, V=V, g=g, run=run)
    (tmp / "in.grain").write_text(deck)
    proc = subprocess.run(
        [LMP, "-in", "in.grain", "-log", "log.lammps", "-screen", "none"],
        cwd=tmp,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return np.loadtxt(tmp / "series.txt")


@pytest.mark.parametrize("V", [0.0, 2.0, -1.0])
def test_rebound_off_a_moving_wall_has_the_wall_restitution(tmp_path, V):
    """No gravity; the grain flies at the wall at 3 sqrt(g d_p) relative to it; after the contact its
    speed relative to the wall is e_wall times that (within 0.5 %)."""
    s = run_grain(tmp_path, V=V, y0=2.0, v0=V - 3.0, g=0.0, run="run 60000")
    gap = s[:, 1] - 0.5 - s[:, 3]
    touching = np.flatnonzero(gap < 0.0)
    assert len(touching) > 10, "the grain never reached the wall"
    after = s[touching[-1] + 5 :]
    v_rel_out = np.median(after[:, 2]) - V
    omega_d = math.sqrt(KN - GAMMA_N**2 / 4.0)
    e_wall = math.exp(-0.5 * GAMMA_N * math.pi / omega_d)
    assert e_wall == pytest.approx(0.604, abs=1e-3)
    assert v_rel_out / 3.0 == pytest.approx(e_wall, rel=5e-3)


@pytest.mark.parametrize("pre,kick_expected", [("pre no", False), ("", True)])
def test_segmented_runs_keep_a_riding_grain_at_the_wall_speed(tmp_path, pre, kick_expected):
    """A grain resting on a wall that moves up at V = 10, run as 6 segments of 500 steps: with 'pre no'
    its v_y(t) is the unsegmented run's (to 1e-9); a full setup per segment (the control: this test can
    fail) perturbs it by ~1e-3 here (the region's velocity is zero in the setup force; up to gamma_n V dt/2
    = 0.035 for a grain pressed harder against the wall)."""
    V = 10.0
    settle = run_grain(tmp_path / "settle", V=0.0, y0=0.4999, v0=0.0, g=1.0, run="run 20000")
    y_rest = settle[-1, 1]
    single = run_grain(tmp_path / "single", V=V, y0=y_rest, v0=V, g=1.0, run="run 3000")
    run = " ".join(f"run 3000 {pre} post no every 500 NULL".split())
    seg = run_grain(tmp_path / "seg", V=V, y0=y_rest, v0=V, g=1.0, run=run)
    n = min(len(single), len(seg))
    assert n > 2900
    dev = np.abs(seg[:n, 2] - single[:n, 2])
    kick = GAMMA_N * V * DT / 2.0
    if kick_expected:
        assert 1e-4 < dev.max() < kick, (dev.max(), kick)
    else:
        assert dev.max() < 1e-9, (dev.max(), kick)
