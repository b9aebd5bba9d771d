"""LIGGGHTS decks (inputs/liggghts/): real engine runs on tiny scenes.

Each test runs the Debian ``liggghts`` binary through ``inputs/run.py`` (the same launcher
the workflow uses) and checks physics or the output contract.  Skipped when ``liggghts`` is
not installed.  Total run time on 2 idle cores: about 1-2 minutes.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from engines import uses  # every test but the two pure-Python geometry ones starts LIGGGHTS
from scipy import stats

from inputs.run import DeckError, run_deck

ROOT = Path(__file__).resolve().parents[1]

KN, GN = 1.0e6, 317.0
TC = math.pi / math.sqrt(2.0 * KN - GN**2 / 4.0)  # two unit-mass spheres
E_THEORY = math.exp(-0.5 * GN * TC)  # e = exp(-gamma_n t_c / 2)
MIXTURE = {1: 0.95, 2: 1.0, 3: 1.05}  # type -> diameter [d_p]

# tiny scenes: a few hundred grains, a few thousand steps (seconds each)
# hopper a third of the paper's size; seed_gap 2e-4 so grains touch within the short fill
TINY_HOPPER = {
    "n_particles": 300,
    "wall_length": 30.0,
    "opening": 10.0,
    "steps_fill": 6000,
    "seed_gap": 0.0002,
    "steps_transient": 2000,
    "steps_sample": 2000,
    "dump_every": 1000,
    "series_every": 1000,
}
# gentle shaking (2 d_p, paper period): three snapshots sample a visible wall displacement
TINY_SHAKEN = dict(TINY_HOPPER, amplitude=2.0, period_tc=640.0, drop_len=6.0, head_height=6.0)
# 100x the paper's rate so the walls move ~1 d_p within the 3000 sheared steps
TINY_SHEAR = {
    "n_particles": 300,
    "gdot_hat": 8.23e-4,
    "steps_compress": 20000,
    "steps_relax": 2000,
    "steps_transient": 1000,
    "steps_sample": 2000,
    "dump_every": 1000,
    "series_every": 1000,
}


# --------------------------------------------------------------------------------------------
# dump reading (the LAMMPS text format both engines write)
# --------------------------------------------------------------------------------------------
def read_dump(path: Path) -> tuple[dict, np.ndarray]:
    """One snapshot: header dict (step, n, bounds (3, 2), tilt (3,), periodic (3,)) and data (n, ncol)."""
    lines = path.read_text().splitlines()
    head = {"step": int(lines[1]), "n": int(lines[3])}
    box_tag = lines[4].split()
    bounds = np.array([[float(v) for v in lines[5 + k].split()] for k in range(3)])
    head["tilt"] = bounds[:, 2] if bounds.shape[1] == 3 else np.zeros(3)
    head["bounds"] = bounds[:, :2]
    head["periodic"] = np.array([tag == "pp" for tag in box_tag[-3:]])
    head["columns"] = lines[8].split()[2:]
    data = np.loadtxt(lines[9:], ndmin=2) if head["n"] else np.zeros((0, len(head["columns"])))
    assert data.shape == (head["n"], len(head["columns"])), path
    return head, data


def pair_columns(meta: dict) -> dict[str, int]:
    """Column index of each named per-contact quantity, from the deck's DECK_META."""
    names = meta["deck_meta"]["pair_column_names"]
    assert "pair_columns" not in meta["deck_meta"]  # that key marks the LAMMPS layout
    assert len(names) == 19 and meta["deck_meta"]["pair_keywords"][0] == "pos"
    return {n: k for k, n in enumerate(names)}


def branch_vectors(head: dict, pairs: np.ndarray, col: dict[str, int], lengths=None) -> np.ndarray:
    """x_j - x_i by minimum image in an orthogonal or tilted (xy) box; shape (n, 3) [d_p].

    lengths = (Lx, Ly) exact box lengths (meta.json box_lx/box_ly); LIGGGHTS writes the dump
    header box with only 6 significant digits, too coarse for a 1e-8 branch-vector check."""
    xi = pairs[:, [col["x_i"], col["y_i"], col["z_i"]]]
    xj = pairs[:, [col["x_j"], col["y_j"], col["z_j"]]]
    d = xj - xi
    lo, hi = head["bounds"][:, 0], head["bounds"][:, 1]
    xy = head["tilt"][0]
    # LAMMPS writes the bounding box for tilted boxes; recover the true box lengths
    lx = (hi[0] - lo[0]) - abs(xy)
    ly = hi[1] - lo[1]
    if lengths is not None:
        lx, ly = lengths
    if head["periodic"][1]:
        shift = np.round(d[:, 1] / ly)
        d[:, 1] -= shift * ly
        d[:, 0] -= shift * xy
    if head["periodic"][0]:
        d[:, 0] -= np.round(d[:, 0] / lx) * lx
    return d


def snapshots(out: Path, kind: str) -> list[Path]:
    return sorted(out.glob(f"{kind}.*.dump"), key=lambda p: int(p.name.split(".")[1]))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Run each tiny scene once per module (reused by several tests)."""
    base = tmp_path_factory.mktemp("liggghts")
    cache: dict[str, tuple[Path, dict]] = {}

    def get(name: str, scene: str, variables: dict, ntasks: int = 1):
        if name not in cache:
            out = base / name
            meta = run_deck(
                "liggghts", scene, out, {k: str(v) for k, v in variables.items()}, ntasks=ntasks, quiet=True
            )
            cache[name] = (out, meta)
        return cache[name]

    return get


# --------------------------------------------------------------------------------------------
# geometry generator (pure Python, no engine)
# --------------------------------------------------------------------------------------------
def test_make_geometry_hopper_walls_and_packing(tmp_path):
    """psi = wall angle to the horizontal: STL rectangles end at y_out + L sin psi; the packing is
    exactly equimolar, inside the funnel and overlap-free (exact geometry, seeded RNG)."""
    from inputs import make_geometry

    rc = make_geometry.main(
        [
            "hopper",
            "--out",
            str(tmp_path),
            "--natoms",
            "301",
            "--psi",
            "30",
            "--wall-length",
            "20",
            "--opening",
            "8",
            "--seed",
            "7",
        ]
    )
    assert rc == 0
    geo = {line.split()[1]: float(line.split()[3]) for line in (tmp_path / "geometry.in").read_text().splitlines()}
    assert geo["geo_y_top"] - geo["geo_y_out"] == pytest.approx(20.0 * math.sin(math.radians(30)))
    assert geo["geo_half_top"] == pytest.approx(4.0 + 20.0 * math.cos(math.radians(30)))
    verts = np.array(
        [
            l.split()[1:]
            for l in (tmp_path / "hopper_right.stl").read_text().splitlines()
            if l.strip().startswith("vertex")
        ],
        float,
    )
    np.testing.assert_allclose(sorted(set(np.round(verts[:, 0], 9))), [4.0, geo["geo_half_top"]])
    rows = [l.split() for l in (tmp_path / "particles.in").read_text().splitlines()]
    types = np.array([int(r[1]) for r in rows])
    xy = np.array([[float(r[3]), float(r[4])] for r in rows])
    assert sorted(np.bincount(types)[1:]) == [100, 100, 101]
    radius = 0.5 * np.array([MIXTURE[t] for t in types])
    gap = np.linalg.norm(xy[:, None] - xy[None], axis=-1) - radius[:, None] - radius[None]
    np.fill_diagonal(gap, 1.0)
    assert gap.min() > 0.0
    tan_psi = math.tan(math.radians(30))
    below_wall = (xy[:, 1] - geo["geo_y_out"]) - (np.abs(xy[:, 0]) - 4.0) * tan_psi
    perpendicular = below_wall * math.cos(math.radians(30))
    outside = np.abs(xy[:, 0]) > 4.0
    assert np.all(perpendicular[outside] > radius[outside])


def test_make_geometry_reports_bad_input(tmp_path):
    """A bad psi gives a clear message and a geometry.in that makes the deck print DECK_FAILED."""
    from inputs import make_geometry

    rc = make_geometry.main(["hopper", "--out", str(tmp_path), "--natoms", "10", "--psi", "95"])
    assert rc == 1
    text = (tmp_path / "geometry.in").read_text()
    assert "DECK_FAILED" in text and "psi" in text


# --------------------------------------------------------------------------------------------
# physics: two-sphere head-on collision
# --------------------------------------------------------------------------------------------
@uses("liggghts")
def test_collision_duration_and_restitution_match_theory(runs):
    """t_c and e of a head-on collision of two unit spheres equal the paper's formulas within 1 %."""
    out, meta = runs("collision", "collision", {"v_rel": 1.0})
    data = np.loadtxt(out / "collision.txt")
    t, x1, x2, v1, v2 = data[:, 1], data[:, 2], data[:, 3], data[:, 4], data[:, 5]
    overlap = 1.0 - (x2 - x1)  # d_p - centre distance
    inside = np.flatnonzero(overlap > 0.0)
    assert inside.size > 50 and inside[-1] + 1 < len(t), "collision not resolved / not finished"
    a, b = inside[0], inside[-1]
    t_in = t[a - 1] - overlap[a - 1] * (t[a] - t[a - 1]) / (overlap[a] - overlap[a - 1])
    t_out = t[b] - overlap[b] * (t[b + 1] - t[b]) / (overlap[b + 1] - overlap[b])
    duration = t_out - t_in
    restitution = -(v2[-1] - v1[-1]) / (v2[0] - v1[0])
    assert duration == pytest.approx(TC, rel=0.01)
    assert restitution == pytest.approx(E_THEORY, rel=0.01)
    assert meta["deck_meta"]["tc"] == pytest.approx(TC, rel=1e-9)


@uses("liggghts")
def test_collision_pair_dump_columns_and_force_sign(runs):
    """Per-contact columns follow DECK_META; 'force' is the force ON i (repulsive: points from j to i)."""
    out, meta = runs("collision", "collision", {"v_rel": 1.0})
    col = pair_columns(meta)
    rows = []
    for path in snapshots(out, "pairs"):
        head, pairs = read_dump(path)
        assert len(head["columns"]) == 19
        rows.extend(pairs)
    rows = np.array(rows)
    assert len(rows) >= 5, "no contact captured in the pair dumps"
    branch = branch_vectors(
        {"bounds": np.array([[-3, 3]] * 3), "tilt": np.zeros(3), "periodic": np.zeros(3, bool)}, rows, col
    )
    fn = rows[:, [col["fnx"], col["fny"], col["fnz"]]]
    f = rows[:, [col["fx"], col["fy"], col["fz"]]]
    np.testing.assert_allclose(np.linalg.norm(branch, axis=1) + rows[:, col["delta"]], 1.0, atol=1e-8)
    compress = rows[:, col["delta"]] > 2e-4  # well inside the contact the spring dominates
    assert np.all(np.einsum("ij,ij->i", f[compress], branch[compress]) < 0)
    np.testing.assert_allclose(f, fn + rows[:, [col["ftx"], col["fty"], col["ftz"]]], atol=1e-9)
    assert set(rows[:, col["id_i"]].astype(int)) | set(rows[:, col["id_j"]].astype(int)) == {1, 2}


# --------------------------------------------------------------------------------------------
# each scene runs and writes parseable dumps with the expected count and mixture
# --------------------------------------------------------------------------------------------
def check_atoms_dump(path: Path, natoms: int) -> np.ndarray:
    head, atoms = read_dump(path)
    assert head["columns"] == [
        "id",
        "type",
        "x",
        "y",
        "z",
        "ix",
        "iy",
        "iz",
        "vx",
        "vy",
        "vz",
        "fx",
        "fy",
        "fz",
        "omegax",
        "omegay",
        "omegaz",
        "radius",
    ]
    assert head["n"] == natoms
    np.testing.assert_array_equal(atoms[:, 0], np.arange(1, natoms + 1))  # sorted by id
    types = atoms[:, 1].astype(int)
    counts = np.bincount(types, minlength=4)[1:]
    assert counts.max() - counts.min() <= 1, f"not equimolar: {counts}"
    np.testing.assert_allclose(2 * atoms[:, 17], [MIXTURE[t] for t in types], rtol=1e-9)
    np.testing.assert_allclose(atoms[:, 4], 0.0, atol=1e-12)  # monolayer at z = 0
    np.testing.assert_allclose(atoms[:, 10], 0.0, atol=1e-12)
    return atoms


@pytest.mark.parametrize("scene,variables", [("hopper", TINY_HOPPER), ("shaken", TINY_SHAKEN), ("shear", TINY_SHEAR)])
@uses("liggghts")
def test_scene_runs_and_dumps_parse(runs, scene, variables):
    """Tiny scene: dumps at the configured steps, N grains, exact equimolar mixture, time series."""
    out, meta = runs(scene, scene, variables)
    first = meta["deck_meta"]["dump_first_step"]
    atom_files = snapshots(out, "atoms")
    pair_files = snapshots(out, "pairs")
    assert len(atom_files) >= 2 and [p.name for p in pair_files] == [
        p.name.replace("atoms", "pairs") for p in atom_files
    ]
    assert int(atom_files[0].name.split(".")[1]) == first
    assert meta["deck_meta"]["dimension"] == 2 and meta["deck_meta"]["plane"] == "xy"
    for path in atom_files:
        check_atoms_dump(path, variables["n_particles"])
    col = pair_columns(meta)
    pairs = np.concatenate([read_dump(p)[1] for p in pair_files])
    assert len(pairs) > 0, "no contact in any snapshot"
    ids = pairs[:, [col["id_i"], col["id_j"]]]
    assert ids.min() >= 1 and ids.max() <= variables["n_particles"] and np.all(ids[:, 0] != ids[:, 1])
    if scene in ("hopper", "shaken"):
        assert snapshots(out, "walls"), "no wall-contact dumps"
        series = np.loadtxt(out / "discharge.txt")
        assert series.shape[1] == 7 and np.all(np.diff(series[:, 0]) > 0)
    else:
        series = np.loadtxt(out / "stress.txt")
        assert series.shape[1] == 10 and np.all(np.isfinite(series))
        assert np.mean(series[:, 5]) < 0, "shear stress pxy should oppose the imposed shear"


@uses("liggghts")
def test_shaken_walls_move(runs):
    """Shaken hopper: the exported wall mesh (wallmesh.<step>.stl) sits at y_w(0) + A sin(2 pi t/T),
    and the wall-contact points lie on the displaced walls."""
    out, meta = runs("shaken", "shaken", TINY_SHAKEN)
    dm = meta["deck_meta"]
    amp, period = dm["amplitude"], dm["shm_period"]
    tan_psi = math.tan(math.radians(dm["psi"]))
    shifts = []
    for path in sorted(out.glob("wallmesh.*.stl")):
        step = int(path.name.split(".")[1])
        shift = amp * math.sin(2.0 * math.pi * (step - dm["shm_t0_step"]) * dm["dt"] / period)
        vertices = np.array(
            [line.split()[1:] for line in path.read_text().splitlines() if line.strip().startswith("vertex")], float
        )
        assert vertices[:, 1].min() == pytest.approx(dm["outlet_y"] + shift, abs=1e-4)  # 6 digits
        shifts.append(shift)
        walls_file = out / f"walls.{step}.dump"
        head, walls = read_dump(walls_file)
        if head["n"]:
            static = dm["outlet_y"] + (np.abs(walls[:, 0]) - 0.5 * dm["opening"]) * tan_psi
            np.testing.assert_allclose(walls[:, 1] - static, shift, atol=1e-4)  # << wall speed * dt
    assert len(shifts) >= 2 and max(shifts) - min(shifts) > 0.1, "snapshots do not sample the motion"


# shaken long enough for the walls (2 d_p at the paper's period: 8.8 sqrt(g d_p), 38 g) to throw grains
# above the wall tops; the in.shaken defaults for drop_len and head_height
TINY_SHAKEN_LAUNCH = dict(
    TINY_HOPPER,
    amplitude=2.0,
    period_tc=640.0,
    steps_fill=4000,
    steps_transient=80000,
    steps_sample=20000,
    dump_every=2000,
    series_every=2000,
)


@uses("liggghts")
def test_shaken_lid_stops_launched_grains_below_the_top(runs):
    """in.shaken's lid (head_lid 1): grains thrown above the wall tops rise there freely (not braked
    below the head zone) but are stopped within the head zone, several d_p below the periodic top, and
    none crosses the top upwards.  Without the lid the same run reached 0.4 d_p below the top."""
    out, meta = runs("shaken_launch", "shaken", TINY_SHAKEN_LAUNCH)
    dm = meta["deck_meta"]
    wall_top = dm["wall_top_y"]
    rising, y_max, upward_wraps, previous_iy = 0, -np.inf, 0, None
    for path in snapshots(out, "atoms"):
        head, atoms = read_dump(path)
        box_top = head["bounds"][1, 1]
        y, iy, vy = atoms[:, 3], atoms[:, 6], atoms[:, 9]
        rising += int(np.sum((y > wall_top) & (vy > 1.0)))
        y_max = max(y_max, y.max())
        if previous_iy is not None:
            upward_wraps += int(np.sum(iy > previous_iy))
        previous_iy = iy
    assert rising > 0, "no grain was launched above the wall tops: the test exercises nothing"
    # stopping distance at the wall speed 8.8 / cap_rate 10 = 0.9 d_p above the head zone's bottom
    # (wall top + amplitude + 1); 3 d_p is a third of the zone depth
    assert y_max < box_top - 3.0, (y_max, box_top)
    assert upward_wraps == 0


@uses("liggghts")
def test_hopper_speed_cap_group_is_exact(runs):
    """The speed caps act only on a group of grains near their zones, re-drawn before every chunk
    (hopper_scene.in, hop_cap_refresh.in).  Over a discharge that carries grains through the drop
    zone, the run is digit for digit the one whose group holds every grain (cap_vbound huge).
    Caps at 2 sqrt(g d_p) so that they act (the grains leave the outlet at ~3-5)."""
    flow = dict(
        TINY_HOPPER, dt_frac=0.02, steps_transient=40000, steps_sample=0, dump_every=0, drop_vcap=2.0, head_vcap=2.0
    )
    out_a, meta_a = runs("hopper_flow", "hopper", flow)
    out_b, _ = runs("hopper_flow_all", "hopper", dict(flow, cap_vbound=1.0e9))
    series = np.loadtxt(out_a / "discharge.txt")
    assert series[-1, 2] >= 10, "too few grains discharged to exercise the caps"
    assert (out_a / "discharge.txt").read_text() == (out_b / "discharge.txt").read_text()
    sizes = [int(s) for s in re.findall(r"^(\d+) atoms in group hop_cap", (out_a / "log.engine").read_text(), re.M)]
    sizes_all = re.findall(r"^(\d+) atoms in group hop_cap", (out_b / "log.engine").read_text(), re.M)
    assert set(sizes_all) == {str(flow["n_particles"])}
    assert max(sizes[-5:]) < 0.5 * flow["n_particles"]


# --------------------------------------------------------------------------------------------
# periodic boundaries: contacts across them carry the right branch vector
# --------------------------------------------------------------------------------------------
@uses("liggghts")
def test_shear_contacts_across_periodic_boundary(runs):
    """Tiny shear: every contact's min-image branch vector satisfies |b| = r_i + r_j - delta, fn || b;
    contacts across the x-periodic boundary exist (LIGGGHTS shear uses rough walls in y)."""
    out, meta = runs("shear", "shear", TINY_SHEAR)
    col = pair_columns(meta)
    head, pairs = read_dump(snapshots(out, "pairs")[-1])
    _, atoms = read_dump(snapshots(out, "atoms")[-1])
    radius = atoms[:, 17]
    i = pairs[:, col["id_i"]].astype(int) - 1
    j = pairs[:, col["id_j"]].astype(int) - 1
    dm = meta["deck_meta"]
    b = branch_vectors(head, pairs, col, lengths=(dm["box_lx"], dm["box_ly"]))
    np.testing.assert_allclose(np.linalg.norm(b, axis=1), radius[i] + radius[j] - pairs[:, col["delta"]], atol=2e-8)
    fn = pairs[:, [col["fnx"], col["fny"], col["fnz"]]]
    cross = np.cross(fn, b)
    assert np.abs(cross).max() <= 1e-6 * np.abs(fn).max() * np.abs(b).max()
    # friction is back on after the frictionless compression (property/global re-defined)
    ft = np.linalg.norm(pairs[:, [col["ftx"], col["fty"], col["ftz"]]], axis=1)
    assert np.mean(ft > 1e-3 * np.linalg.norm(fn, axis=1)) > 0.5
    raw = pairs[:, col["x_j"]] - pairs[:, col["x_i"]]
    across_x = np.abs(raw) > 2.0
    assert across_x.sum() >= 3, "no contact across the x-periodic boundary"
    assert head["periodic"][0] and not head["periodic"][1]


FIXTURE_DECK = """
# fixture: four particle pairs in contact (delta = 5e-4), positions from -var p<k>x/p<k>y
include ${inputs_dir}/common/physics.in
include ${inputs_dir}/liggghts/engine.in
boundary p p f
${region_box}
create_box 3 box
neighbor 0.2 bin
neigh_modify delay 0
include ${inputs_dir}/liggghts/contact.in
create_atoms 1 single ${p1x} ${p1y} 0 units box
create_atoms 1 single ${p2x} ${p2y} 0 units box
create_atoms 1 single ${p3x} ${p3y} 0 units box
create_atoms 1 single ${p4x} ${p4y} 0 units box
create_atoms 1 single ${p5x} ${p5y} 0 units box
create_atoms 1 single ${p6x} ${p6y} 0 units box
create_atoms 1 single ${p7x} ${p7y} 0 units box
create_atoms 1 single ${p8x} ${p8y} 0 units box
set atom * diameter 1.0 density ${rho}
fix integr all nve/sphere
variable dump_every index 1
include ${inputs_dir}/liggghts/output.in
run 0
print "DECK_DONE"
"""


def fixture_positions(tilt: float) -> dict[str, float]:
    """Pairs (1,2) inside, (3,4) across x, (5,6) across y, (7,8) across the corner, in the box
    [-5,5]^2 with tilt xy (images: (x + 10, y) and (x + tilt, y + 10)); centre distance 0.9995."""
    gap = 0.9995
    x_start = lambda y: -5.0 + tilt * (y + 5.0) / 10.0  # left edge of the box at height y
    p = {1: (-1.0, 0.0), 2: (-1.0 + gap, 0.0)}
    p[3] = (x_start(-2.5) + 0.4, -2.5)
    p[4] = (p[3][0] - (gap - 0.4) + 10.0 - 0.4, -2.5)  # image 4 - (10, 0) left of 3
    p[5] = (0.96 * tilt, 4.6)
    p[6] = (p[5][0] - tilt, 4.6 + gap - 10.0)  # image 6 + (tilt, 10) above 5
    c = gap / math.sqrt(2.0)
    p[7] = (x_start(4.8) + 0.3, 4.8)
    p[8] = (p[7][0] - c - tilt + 10.0, 4.8 + c - 10.0)  # image 8 + (tilt - 10, 10): up-left of 7
    return {f"p{k}{ax}": v for k, xy in p.items() for ax, v in zip("xy", xy)}


def run_fixture(tmp_path: Path, tilt: float, triclinic: bool):
    """Write the fixture deck with literal values and run it; returns (meta, header, pairs)."""
    # values are written into the deck: a "-var NAME VALUE" with a negative VALUE is taken by the
    # engines' command-line parser as a new switch (LIGGGHTS then aborts without a message)
    region = (
        f"region box prism -5 5 -5 5 -0.6 0.6 {tilt!r} 0 0 units box"
        if triclinic
        else "region box block -5 5 -5 5 -0.6 0.6 units box"
    )
    text = FIXTURE_DECK.replace("${region_box}", region)
    for name, value in fixture_positions(tilt).items():
        text = text.replace("${" + name + "}", repr(value))
    deck = tmp_path / "in.fixture"
    deck.write_text(text)
    meta = run_deck("liggghts", "collision", tmp_path / "out", {}, deck=deck, quiet=True)
    head, pairs = read_dump(tmp_path / "out" / "pairs.0.dump")
    return meta, head, pairs


@uses("liggghts")
def test_fixture_contact_across_each_periodic_boundary(tmp_path):
    """Orthogonal periodic box: a contact inside, across x, across y and across the corner are all
    seen (delta = 5e-4, periodic flag set) and the min-image branch vector is the true one."""
    meta, head, pairs = run_fixture(tmp_path, 0.0, triclinic=False)
    col = pair_columns(meta)
    ids = {tuple(sorted(p)) for p in pairs[:, [col["id_i"], col["id_j"]]].astype(int)}
    assert ids == {(1, 2), (3, 4), (5, 6), (7, 8)}, f"contacts seen by the engine: {ids}"
    np.testing.assert_allclose(pairs[:, col["delta"]], 5e-4, atol=1e-9)
    inside = pairs[:, col["id_i"]] + pairs[:, col["id_j"]] == 3
    np.testing.assert_array_equal(pairs[:, col["periodic"]], np.where(inside, 0.0, 1.0))
    b = branch_vectors(head, pairs, col)
    np.testing.assert_allclose(np.linalg.norm(b, axis=1), 0.9995, atol=1e-8)
    fn = pairs[:, [col["fnx"], col["fny"], col["fnz"]]]
    np.testing.assert_allclose(np.linalg.norm(fn, axis=1), KN * 5e-4, rtol=1e-6)
    # force on i points from j to i: f . (x_j - x_i) < 0
    assert np.all(np.einsum("ij,ij->i", fn, b) < 0)


@uses("liggghts")
def test_liggghts_triclinic_box_has_no_periodic_contacts(tmp_path):
    """Engine fact behind the rough-wall shear: Debian LIGGGHTS 3.8 builds NO ghost atoms in a
    triclinic box (prism), so no contact across any periodic boundary exists (here: tilt 2.5, only
    the inside pair).  If this test fails, LIGGGHTS got fixed: Lees-Edwards may be possible."""
    meta, head, pairs = run_fixture(tmp_path, 2.5, triclinic=True)
    col = pair_columns(meta)
    assert head["tilt"][0] == pytest.approx(2.5)
    ids = {tuple(sorted(p)) for p in pairs[:, [col["id_i"], col["id_j"]]].astype(int)}
    assert ids == {(1, 2)}
    log = (tmp_path / "out" / "log.engine").read_text()
    assert "Nghost:    0 ave 0 max 0 min" in log


# --------------------------------------------------------------------------------------------
# MPI: same scene on 1 and 2 ranks
# --------------------------------------------------------------------------------------------
@uses("liggghts")
def test_one_and_two_ranks_agree_statistically(runs):
    """Tiny shear on 1 and 2 MPI ranks: same N and mixture; normal-force distributions agree (KS)."""
    out1, _ = runs("shear", "shear", TINY_SHEAR)
    out2, meta2 = runs("shear_np2", "shear", TINY_SHEAR, ntasks=2)
    assert meta2["ntasks"] == 2
    col = pair_columns(meta2)
    fns = []
    for out in (out1, out2):
        atoms = check_atoms_dump(snapshots(out, "atoms")[-1], TINY_SHEAR["n_particles"])
        assert atoms.shape[0] == TINY_SHEAR["n_particles"]
        fn = []
        for path in snapshots(out, "pairs"):
            _, pairs = read_dump(path)
            fn.append(np.linalg.norm(pairs[:, [col["fnx"], col["fny"], col["fnz"]]], axis=1))
        fns.append(np.concatenate(fn))
    # each contact reported once (newton off: a pair across ranks must not be doubled)
    assert abs(len(fns[1]) - len(fns[0])) < 0.2 * len(fns[0])
    ks = stats.ks_2samp(fns[0], fns[1], method="asymp")
    assert ks.pvalue > 1e-3, f"force distributions differ between 1 and 2 ranks: {ks}"


# --------------------------------------------------------------------------------------------
# instability detection
# --------------------------------------------------------------------------------------------
@uses("liggghts")
def test_static_timestep_guard_reports(tmp_path):
    """dt/t_c above dt_max_frac is refused before any step, with a DECK_FAILED reason."""
    with pytest.raises(DeckError, match="timestep too large"):
        run_deck("liggghts", "collision", tmp_path / "out", {"dt_frac": "0.1"}, quiet=True)
    assert not (tmp_path / "out").exists() and (tmp_path / "out.failed").is_dir()


@uses("liggghts")
def test_too_large_timestep_detected_dynamically(tmp_path):
    """With the guard lifted, dt = 0.7 t_c (beyond Verlet stability) blows up the dense packing:
    the run stops with DECK_FAILED (overlap or speed), no complete-looking output."""
    variables = dict(TINY_SHEAR, dt_frac=0.7, allow_large_timestep="true", steps_compress=4000)
    with pytest.raises(DeckError, match="overlap|speed|lost particles"):
        run_deck("liggghts", "shear", tmp_path / "out", {k: str(v) for k, v in variables.items()}, quiet=True)
    assert not (tmp_path / "out").exists()
    failure = json.loads((tmp_path / "out.failed" / "meta.json").read_text())["failure"]
    assert any("DECK_FAILED" in r or "deck reported" in r for r in failure)


# --------------------------------------------------------------------------------------------
# MDAnalysis and the contact check on real LIGGGHTS dumps
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("scene,variables", [("hopper", TINY_HOPPER), ("shear", TINY_SHEAR)])
@uses("liggghts")
def test_mdanalysis_reads_the_dumps_as_the_project_reader(runs, scene, variables):
    """Reason: MDAnalysis' LAMMPS dump reader reads LIGGGHTS' atoms dumps as one trajectory with the project
    reader's ids, positions, velocities, radii and (untilted) box."""
    from trajectory_support import assert_mdanalysis_reads_as_the_project_reader

    out, _ = runs(scene, scene, variables)
    assert assert_mdanalysis_reads_as_the_project_reader(out) == 0.0


@pytest.mark.parametrize("scene,variables", [("hopper", TINY_HOPPER), ("shaken", TINY_SHAKEN), ("shear", TINY_SHEAR)])
@uses("liggghts")
def test_contact_check_finds_exactly_the_dumped_pairs(runs, scene, variables):
    """Reason: the float64 search (box edges from DECK_META, the header has 6 digits) finds exactly the
    engine's pairs, their branch vectors and overlaps (the 'delta' column)."""
    from postproc import contact_check

    out, _ = runs(scene, scene, variables)
    result = contact_check.check_run(out)
    assert result["ok"], result["problem"]
    assert result["pairs_dumped"] == result["pairs_found"] > 0 and result["marginal"] == 0
    assert result["max_branch_error"] < 1e-7 and result["max_overlap_error"] < 1e-7


@pytest.mark.parametrize("how", ["missing", "apart"])
@uses("liggghts")
def test_corrupted_pair_dump_fails_the_contact_check_naming_the_pair(runs, tmp_path, how):
    """Reason: a LIGGGHTS pair dump that lost a contact, or holds two grains far apart, fails naming the pair."""
    from trajectory_support import corrupted_copy

    from postproc import contact_check

    out, _ = runs("hopper", "hopper", TINY_HOPPER)
    bad, (a, b) = corrupted_copy(out, tmp_path / "bad", how)
    result = contact_check.check_run(bad)
    assert not result["ok"]
    assert any(n in result["problem"] for n in (f"{a}-{b}", f"{b}-{a}")), result["problem"]


# --------------------------------------------------------------------------------------------
# stiffness lever
# --------------------------------------------------------------------------------------------
STIFFNESS_FIXTURE = ROOT / "tests" / "fixtures" / "stiffness" / "default_decks.json"


@uses("liggghts")
@pytest.mark.parametrize("scene,variables", [("hopper", TINY_HOPPER), ("shaken", TINY_SHAKEN), ("shear", TINY_SHEAR)])
def test_default_stiffness_runs_the_decks_as_before_the_lever(runs, scene, variables):
    """Reason: at k_n = kn_ref = 1e6 the decks that follow the stiffness (physics.in kn_steps,
    overlap_limit) resolve to exactly the commands and variable values of the decks before the lever
    (tests/fixtures/stiffness/default_decks.json, made by tests/deck_reference.py from
    those decks on these tiny scenes): the same step counts, guard limit and DECK_META facts."""
    from inputs.deckvars import resolved_log

    old = json.loads(STIFFNESS_FIXTURE.read_text())["runs"][f"liggghts/{scene}"]
    assert {k: str(v) for k, v in variables.items()} == old["variables_given"]
    out, meta = runs(scene, scene, variables)
    new = resolved_log((out / "log.engine").read_text(errors="replace"), ROOT / "inputs")
    assert new["commands"] == old["commands"]
    differ = {k: (v, new["variables"].get(k)) for k, v in old["variables"].items() if new["variables"].get(k) != v}
    assert differ == {}
    assert {k: meta["deck_meta"].get(k) for k in old["deck_meta"]} == old["deck_meta"]
