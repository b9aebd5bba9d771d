"""Engine check: on a tiny real LAMMPS run (48 equal frictional disks on a perturbed
hexagonal lattice, 2D, compressed anisotropically for 400 steps to ~2 % overlap) the summed per-particle stress x volume equals the engine's own per-atom virial
(compute stress/atom ... virial), and the contract's pair-dump conventions hold
(dx = x_i - x_j; fn, ft are forces on atom i).

The dumps are taken at the setup of a `run 0`: LAMMPS' compute pair/local re-evaluates the
tangential force through pair granular's single(), which at an ordinary step differs from
the applied force by one history increment (measured ~1 % of |ft| here); at setup both agree.
"""

import json
import subprocess

import numpy as np
import pytest
from engines import exe, marks  # noqa: E402

from postproc import readers, stress
from postproc.geometry import minimum_image
from postproc.pipeline import Options, analyse, atoms_from_snapshot, contacts_from_snapshot

LMP = exe("lammps")
pytestmark = marks("lammps")  # every test here uses the module's LAMMPS run

DECK = """
units lj
dimension 2
atom_style sphere
boundary p p p
comm_modify vel yes
lattice hex 1.0
region box block 0 6 0 4 -0.5 0.5
create_box 1 box
create_atoms 1 box
displace_atoms all random 0.04 0.04 0 123 units box
set type 1 diameter 1.0
set type 1 density 1.2732
velocity all create 2.0 4321 loop geom
pair_style granular
pair_coeff * * hooke 1.0e5 50.0 tangential linear_history 2.86e4 0.5 0.5 damping mass_velocity
fix 1 all nve/sphere disc
fix 2 all enforce2d
fix 3 all deform 1 x scale 0.92 y scale 0.935 remap x
timestep 2.0e-4
compute pl all pair/local dx dy dz fx fy fz p1 p2 p3 cutoff radius
compute pid all property/local patom1 patom2 cutoff radius
compute sa all stress/atom NULL virial
run 400
unfix 3
dump dl all local 1 pairs.dump c_pid[1] c_pid[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4] c_pl[5] c_pl[6] c_pl[7] c_pl[8] c_pl[9]
dump_modify dl format float %.17g
dump da all custom 1 atoms.dump id type x y z ix iy iz vx vy vz fx fy fz omegax omegay omegaz radius c_sa[1] c_sa[2] c_sa[4]
dump_modify da sort id format float %.17g
run 0
"""


@pytest.fixture(scope="module")
def lammps_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("lmp")
    (d / "in.deck").write_text(DECK)
    subprocess.run([LMP, "-in", "in.deck", "-log", "none", "-screen", "none"], cwd=d, check=True, timeout=120)
    (d / "meta.json").write_text(json.dumps({"pair_columns": readers.LAMMPS_PAIR_COLUMNS, "dimension": 2}))
    return d


def _load(d, lever):
    ps = next(readers.iter_snapshots(d / "pairs.dump", names=readers.LAMMPS_PAIR_COLUMNS))
    at = next(readers.iter_snapshots(d / "atoms.dump"))
    atoms = atoms_from_snapshot(at)
    o = Options(layout="lammps", dim=2, lever=lever).resolved()
    con = contacts_from_snapshot(ps, atoms, o, readers.LAMMPS_PAIR_COLUMNS)
    return ps, at, atoms, con


def test_pair_dump_conventions(lammps_run):
    """Reason: the contract says dx = x_i - x_j and fn/ft act on atom i -- check both."""
    ps, at, atoms, con = _load(lammps_run, "radius")
    d = ps.data[:, 2:5]
    mi = minimum_image(atoms.pos[con.i] - atoms.pos[con.j], at.box)
    loaded = np.linalg.norm(ps.data[:, 5:8], axis=1) > 0
    assert loaded.sum() >= 20
    np.testing.assert_allclose(d[loaded], mi[loaded], atol=1e-9)
    f = ps.data[:, 5:8] + ps.data[:, 8:11]
    tot = np.zeros((len(atoms.ids), 3))
    np.add.at(tot, con.i, f)
    np.add.at(tot, con.j, -f)
    F = np.c_[at.col("fx"), at.col("fy"), at.col("fz")]
    assert np.abs(tot - F).max() <= 1e-9 * np.abs(F).max()


def test_summed_stress_equals_lammps_virial(lammps_run):
    """Reason: sum_p sigma_p v_p = sum_c f (x) b must equal -sum_i virial_i of LAMMPS; with the
    radius-weighted contact point (exact for equal disks) to round-off, with the R n lever
    within the largest overlap / distance ratio."""
    ps, at, atoms, con = _load(lammps_run, "split")
    L = np.array([at.col("c_sa[1]").sum(), at.col("c_sa[2]").sum(), at.col("c_sa[4]").sum()])
    vol = stress.volume(atoms.radius, "disk")

    def summed(c):
        lever_i, lever_j = c.levers()
        sig = stress.accumulate_stress(len(atoms.ids), c.i, c.j, c.force[:, :2], lever_i[:, :2], lever_j[:, :2], vol, 2)
        S = (sig * vol[:, None, None]).sum(axis=0)
        # LAMMPS' xy is sum (x_j - x_i)_x f_y = our [y, x] component (sigma_ab = f_a r_b)
        return np.array([S[0, 0], S[1, 1], S[1, 0]]), S

    mine, S = summed(con)
    np.testing.assert_allclose(mine, L, rtol=1e-9, atol=1e-9 * np.abs(L).max())
    assert abs(S[0, 1] - S[1, 0]) > 1e-3 * np.abs(L).max()  # friction: tensor not symmetric
    _, _, _, con_r = _load(lammps_run, "radius")
    mine_r, _ = summed(con_r)
    dist = np.linalg.norm(con_r.branch, axis=1)
    ratio = ((atoms.radius[con_r.i] + atoms.radius[con_r.j]) / dist).max() - 1
    assert 0 < ratio < 0.05
    assert np.abs(mine_r - L).max() <= ratio * np.abs(L).max()


def test_cli_on_lammps_run(lammps_run, tmp_path):
    """Reason: the whole analyse path runs on real engine output with layout from meta.json."""
    s = analyse(
        [str(lammps_run / "pairs.dump")],
        [str(lammps_run / "atoms.dump")],
        tmp_path / "o",
        Options(layout="lammps", dim=2, n_boot=20),
    )
    assert s["counts"]["contacts_with_angles"] > 10
    assert 0 < s["quantities"]["alpha"]["alpha50_deg"] < 90
