"""Real-engine tests of the LAMMPS decks (inputs/lammps), tiny scenes only.

Each scene runs once per module (fixtures below) at a few hundred grains and a few
thousand steps; the tests then check the contact model against the analytic
two-body collision, the dump contract (columns, counts, mixture, branch-vector sign
and periodic images, Lees-Edwards tilt), MPI-rank independence, and that unstable
runs are reported instead of published.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from engines import marks
from scipy import stats

from inputs.run import DeckError, run_deck

ROOT = Path(__file__).resolve().parents[1]

pytestmark = marks("lammps")  # every test here starts LAMMPS

# paper contact model (inputs/common/physics.in defaults)
KN, GAMMA_N, DT_FRAC = 1.0e6, 317.0, 0.01
TC = math.pi / math.sqrt(2.0 * KN - GAMMA_N**2 / 4.0)
RHO = 6.0 / math.pi
DIAMETERS = {1: 0.95, 2: 1.0, 3: 1.05}

# tiny scenes: same parameter names as config.yaml (preset tiny), longer hopper runs so
# that grains touch (dt = 2.2e-5 sqrt(d_p/g): 1e5 steps are 2.2 sqrt(d_p/g) of falling)
TINY_HOPPER = {
    "n_particles": 300,
    "wall_length": 30.0,
    "opening": 10.0,
    "steps_transient": 80000,
    "steps_sample": 20000,
    "dump_every": 5000,
}
TINY_SHAKEN = dict(TINY_HOPPER, amplitude=2.0, dump_every=2000)
TINY_SHEAR = {
    "n_particles": 300,
    "gdot_hat": 8.23e-4,
    "steps_compress": 10000,
    "steps_relax": 2000,
    "steps_transient": 4000,
    "steps_sample": 4000,
    "dump_every": 2000,
}


# ---------------------------------------------------------------- dump readers
def read_dump(path: Path) -> tuple[dict, pd.DataFrame]:
    """Read one LAMMPS text dump (custom or local).

    Returns (header, table): header has 'step', 'n', 'flags' (BOX BOUNDS tokens),
    'lo', 'hi' (bounding box, shape (3,)), 'tilt' (xy, xz, yz); table has one row per
    atom/entry with the dump's column names.
    """
    lines = path.read_text().splitlines()
    step, n = int(lines[1]), int(lines[3])
    flags = lines[4].split()[3:]
    rows = [list(map(float, lines[5 + k].split())) for k in range(3)]
    cols = lines[8].split()[2:]
    table = (
        pd.read_csv(path, sep=r"\s+", skiprows=9, header=None, names=cols, nrows=n)
        if n
        else pd.DataFrame({c: pd.Series(dtype=float) for c in cols})
    )
    lo = np.array([r[0] for r in rows])
    hi = np.array([r[1] for r in rows])
    tilt = np.array([r[2] if len(r) > 2 else 0.0 for r in rows])
    if "xy" in flags:  # bounding box -> true box (LAMMPS Howto_triclinic)
        xy, xz, yz = tilt
        lo[0] -= min(0.0, xy, xz, xy + xz)
        hi[0] -= max(0.0, xy, xz, xy + xz)
        lo[1] -= min(0.0, yz)
        hi[1] -= max(0.0, yz)
    return {"step": step, "n": n, "flags": flags, "lo": lo, "hi": hi, "tilt": tilt}, table


def branch_from_positions(atoms: pd.DataFrame, pairs: pd.DataFrame, head: dict, xy: float | None = None) -> np.ndarray:
    """Minimum-image x_i - x_j, shape (n_pairs, 2), with the xy tilt (Lees-Edwards) applied
    when y wraps; only periodic directions are wrapped.  ``xy`` overrides the header tilt."""
    pos = atoms.set_index("id")[["x", "y"]]
    d = pos.loc[pairs["id_i"]].to_numpy() - pos.loc[pairs["id_j"]].to_numpy()
    lx, ly = (head["hi"] - head["lo"])[:2]
    xy = head["tilt"][0] if xy is None else xy
    periodic = [f == "pp" for f in head["flags"] if f not in ("xy", "xz", "yz")]
    if periodic[1]:
        ny = np.round(d[:, 1] / ly)
        d[:, 1] -= ny * ly
        d[:, 0] -= ny * xy
    if periodic[0]:
        d[:, 0] -= np.round(d[:, 0] / lx) * lx
    return d


def snapshots(out: Path, kind: str) -> list[Path]:
    return sorted(out.glob(f"{kind}.*.dump"), key=lambda p: int(p.name.split(".")[1]))


# ---------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Lazily run each tiny scene once per module: runs('hopper') -> (out_dir, meta)."""
    base = tmp_path_factory.mktemp("lammps_decks")
    cache: dict[tuple, tuple[Path, dict]] = {}

    def get(scene: str, ntasks: int = 1, **overrides):
        variables = {"hopper": TINY_HOPPER, "shaken": TINY_SHAKEN, "shear": TINY_SHEAR, "collision": {}}[
            scene
        ] | overrides
        key = (scene, ntasks, tuple(sorted(variables.items())))
        if key not in cache:
            out = base / f"{scene}_np{ntasks}_{len(cache)}"
            meta = run_deck("lammps", scene, out, variables, ntasks=ntasks, quiet=True)
            cache[key] = (out, meta)
        return cache[key]

    return get


# ---------------------------------------------------------------- collision
def _collision_measure(out: Path, radsum: float) -> tuple[float, float]:
    """Contact duration (linear interpolation of the overlap zero crossings) and
    restitution (ratio of relative normal speeds after/before) from collision.txt."""
    data = np.loadtxt(out / "collision.txt")
    t, x1, x2, v1, v2 = data[:, 1], data[:, 2], data[:, 3], data[:, 4], data[:, 5]
    gap = (x2 - x1) - radsum
    k = np.flatnonzero(np.diff(np.sign(gap)) != 0)
    assert len(k) == 2, f"expected one contact (2 crossings), got {len(k)}"
    tz = t[k] - gap[k] * (t[k + 1] - t[k]) / (gap[k + 1] - gap[k])
    e = (v2[-1] - v1[-1]) / (v1[0] - v2[0])
    return tz[1] - tz[0], e


@pytest.mark.parametrize("type_1,type_2", [(2, 2), (1, 3)], ids=["two_d_p_grains_paper_tc", "small_large_pair_meff"])
def test_collision_duration_and_restitution(runs, type_1, type_2):
    """Head-on collision: duration = pi/sqrt(k_n/m_eff - gamma_n^2/4) and e =
    exp(-gamma_n t_c / 2) within 1 % (sphere masses rho pi d^3/6 fix m_eff)."""
    out, meta = runs("collision", type_1=type_1, type_2=type_2)
    m1, m2 = (RHO * math.pi * DIAMETERS[t] ** 3 / 6.0 for t in (type_1, type_2))
    meff = m1 * m2 / (m1 + m2)
    tc = math.pi / math.sqrt(KN / meff - GAMMA_N**2 / 4.0)
    e_theory = math.exp(-GAMMA_N * tc / 2.0)
    radsum = 0.5 * (DIAMETERS[type_1] + DIAMETERS[type_2])
    duration, e = _collision_measure(out, radsum)
    if (type_1, type_2) == (2, 2):
        assert tc == pytest.approx(TC, rel=1e-12)
        assert meta["deck_meta"]["tc"] == pytest.approx(TC, rel=1e-9)
        assert TC == pytest.approx(2.2355e-3, rel=1e-4)  # paper value
    assert duration == pytest.approx(tc, rel=0.01)
    assert e == pytest.approx(e_theory, rel=0.01)


# ---------------------------------------------------------------- common dump checks
def _check_snapshot(out: Path, step_file: Path, n_expected: int) -> tuple[dict, pd.DataFrame, pd.DataFrame]:
    head_a, atoms = read_dump(out / step_file.name.replace("pairs", "atoms"))
    head_p, pairs = read_dump(step_file)
    assert list(atoms.columns) == [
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
    assert list(pairs.columns) == ["id_i", "id_j", "dx", "dy", "dz", "fnx", "fny", "fnz", "ftx", "fty", "ftz"]
    assert head_a["n"] == n_expected and atoms["id"].nunique() == n_expected
    counts = atoms["type"].value_counts().to_dict()
    third = n_expected // 3
    assert counts == {1: n_expected - 2 * third, 2: third, 3: third}
    np.testing.assert_allclose(atoms["radius"], atoms["type"].map(DIAMETERS) / 2, rtol=1e-9)
    assert np.all(atoms["z"] == 0.0) and np.all(pairs["dz"] == 0.0)
    return head_a, atoms, pairs


def _check_pairs(atoms: pd.DataFrame, pairs: pd.DataFrame, head: dict, xy_force: float | None = None) -> np.ndarray:
    """Branch vector = x_i - x_j through the right periodic image; contacts touch;
    fn is along d (repulsive: fn . d > 0 unless damping dominates) and ft is normal to d.
    Returns the naive (unwrapped-by-nothing) difference for boundary bookkeeping."""
    d = pairs[["dx", "dy"]].to_numpy()
    pos = atoms.set_index("id")[["x", "y"]]
    if len(pairs) == 0:
        return np.zeros((0, 2))
    np.testing.assert_allclose(d, branch_from_positions(atoms, pairs, head, xy_force), atol=2e-6)
    rad = atoms.set_index("id")["radius"]
    radsum = rad.loc[pairs["id_i"]].to_numpy() + rad.loc[pairs["id_j"]].to_numpy()
    dist = np.hypot(d[:, 0], d[:, 1])
    assert np.all(dist < radsum) and np.all(dist > 0.9 * radsum)
    fn = pairs[["fnx", "fny"]].to_numpy()
    ft = pairs[["ftx", "fty"]].to_numpy()
    # angles from |d| |f|: fn parallel to d, ft perpendicular (1e-6: float dump precision;
    # a snapshot taken from a run's setup force call would show |cos| ~ 3e-4, see README)
    norm_n = dist * np.hypot(fn[:, 0], fn[:, 1]) + 1e-300
    norm_t = dist * np.hypot(ft[:, 0], ft[:, 1]) + 1e-300
    assert np.all(np.abs(fn[:, 0] * d[:, 1] - fn[:, 1] * d[:, 0]) / norm_n < 1e-6)
    assert np.all(np.abs(np.einsum("ij,ij->i", ft, d)) / norm_t < 1e-6)
    return pos.loc[pairs["id_i"]].to_numpy() - pos.loc[pairs["id_j"]].to_numpy()


def touching_pairs(
    atoms: pd.DataFrame, head: dict, xy: float | None = None, slack: float = 0.0
) -> set[tuple[int, int]]:
    """All (id_a < id_b) pairs whose minimum-image distance is below r_a + r_b + slack
    (brute force, O(N^2) -- tiny scenes only)."""
    ids = atoms["id"].to_numpy()
    a, b = np.triu_indices(len(ids), 1)
    fake = pd.DataFrame({"id_i": ids[a], "id_j": ids[b]})
    d = branch_from_positions(atoms, fake, head, xy)
    r = atoms["radius"].to_numpy()
    hit = np.hypot(d[:, 0], d[:, 1]) < r[a] + r[b] + slack
    return set(zip(ids[a][hit].tolist(), ids[b][hit].tolist()))


def assert_dump_complete(atoms, pairs, head, xy=None, slack=1e-7):
    """Every pair overlapping by more than `slack` is in the pair dump, exactly once, and
    every dumped pair overlaps by more than -slack (slack: dump precision, %.10g)."""
    dumped = [tuple(sorted(p)) for p in pairs[["id_i", "id_j"]].astype(int).itertuples(index=False)]
    assert len(dumped) == len(set(dumped))
    assert touching_pairs(atoms, head, xy, -slack) <= set(dumped) <= touching_pairs(atoms, head, xy, slack)


# ---------------------------------------------------------------- hopper / shaken
def _wall_distance(cx, cy, opening, psi_deg):
    """Distance of points from the inner face lines of the two inclined walls."""
    s, c = math.sin(math.radians(psi_deg)), math.cos(math.radians(psi_deg))
    return np.abs((np.abs(cx) - opening / 2) * s - cy * c)


@pytest.mark.parametrize("scene", ["hopper", "shaken"])
def test_hopper_scenes_run_and_dump(runs, scene):
    """Tiny hopper/shaken hopper: count, mixture, contract columns, branch vectors,
    wall contact points on the (moving) wall lines, discharge series present."""
    out, meta = runs(scene)
    dm = meta["deck_meta"]
    assert dm["dimension"] == 2 and dm["pair_columns"][:2] == ["id_i", "id_j"]
    assert dm["scene_geometry"]["psi_reading"] == "wall angle to the horizontal"
    files = snapshots(out, "pairs")
    v = TINY_HOPPER if scene == "hopper" else TINY_SHAKEN
    start, end, every = v["steps_transient"], v["steps_transient"] + v["steps_sample"], v["dump_every"]
    assert [int(f.name.split(".")[1]) for f in files] == list(range(start, end + 1, every))
    n_contacts = 0
    n_wall = 0
    period = dm["shaking"]["period"]
    for f in files:
        head, atoms, pairs = _check_snapshot(out, f, v["n_particles"])
        assert head["flags"] == ["ff", "pp", "pp"]
        _check_pairs(atoms, pairs, head)
        assert_dump_complete(atoms, pairs, head)
        n_contacts += len(pairs)
        _, walls = read_dump(out / f.name.replace("pairs", "walls"))
        hop = walls[walls["hopper_contact"] > 0.5]
        t = head["step"] * dm["dt"]
        uy = dm["shaking"]["amplitude"] * math.sin(2 * math.pi * t / period) if scene == "shaken" else 0.0
        dist = _wall_distance(hop["hopper_cx"].to_numpy(), hop["hopper_cy"].to_numpy() - uy, v["opening"], 60.0)
        np.testing.assert_allclose(dist, 0.0, atol=1e-6)
        n_wall += len(hop)
    assert n_contacts > 0
    if scene == "hopper":
        assert n_wall > 0
    series = np.loadtxt(out / "discharge.txt")
    assert series.shape[1] == 7 and series[-1, 0] == end and np.all(series[:, 4] <= v["n_particles"])


def test_shaken_calm_zone_lies_above_the_walls_and_lets_launches_rise(runs):
    """in.shaken (calm_above_walls 1): the calm zone starts calm_gap above the highest wall top, so
    grains thrown by the walls rise above the wall tops unbraked (with the static hopper's zone above the
    pile, none did in the same run), and the zone is a lid: no grain crosses the periodic top upwards."""
    out, meta = runs("shaken")
    dm = meta["deck_meta"]
    geometry = dm["scene_geometry"]
    wall_top, amplitude = geometry["wall_top_y"], dm["shaking"]["amplitude"]
    assert geometry["calm_zone"][0] == pytest.approx(wall_top + amplitude + 2.0, abs=1e-9)
    rising, upward_wraps, previous_iy = 0, 0, None
    for path in snapshots(out, "atoms"):
        head, atoms = read_dump(path)
        atoms = atoms.sort_values("id")
        rising += int(np.sum((atoms["y"] > wall_top) & (atoms["vy"] > 1.0)))
        assert atoms["y"].max() <= head["hi"][1]
        iy = atoms["iy"].to_numpy()
        if previous_iy is not None:
            upward_wraps += int(np.sum(iy > previous_iy))
        previous_iy = iy
    assert rising > 0, "no grain was launched above the wall tops: the test exercises nothing"
    assert upward_wraps == 0


def test_spreader_keeps_the_stream_clear_of_the_top_corners(runs):
    """Below the outlet the spreader holds grains within X_fan = inner wall face at the box top -
    keep_gap (their image above the box top stays clear of grains resting on the inclined walls).
    A discharging hopper carries grains to the box bottom; none is beyond X_fan + 0.25 d_p."""
    flow = dict(TINY_HOPPER, dt_frac=0.02, steps_transient=40000, steps_sample=10000, dump_every=2000)
    out, meta = runs("hopper", **flow)
    dm = meta["deck_meta"]
    fan_x = dm["stream_half_width"]
    psi = math.radians(dm["scene_geometry"]["psi_deg"])
    assert (
        fan_x == pytest.approx(dm["side_walls"]["x"] - (1.5 * 1.05 + 0.5) / math.sin(psi), abs=1e-6)
        or dm["side_walls"]["full_geometry"] == 1
    )
    below = []
    for path in snapshots(out, "atoms"):
        _, atoms = read_dump(path)
        below.append(atoms.loc[atoms["y"] < -2.0, "x"].abs().to_numpy())
    below = np.concatenate(below)
    assert len(below) >= 20, "too few grains below the outlet to test the spreader"
    assert below.max() <= fan_x + 0.25


def test_hopper_near_wall_group_is_exact(runs):
    """The inclined-wall fixes act only on the grains within near_margin of a wall, a group redrawn
    every near_every steps (run_chunked.in).  Over a discharge that carries grains along the walls and
    out, the run is digit for digit the one whose group holds every grain (near_margin huge), and the
    group really is a minority of the grains (else the test would prove nothing)."""
    flow = dict(TINY_HOPPER, dt_frac=0.02, steps_transient=40000, steps_sample=0, dump_every=0)
    out_a, _ = runs("hopper", **flow)
    out_b, _ = runs("hopper", **flow, near_margin=1.0e6)
    series = np.loadtxt(out_a / "discharge.txt")
    assert series[-1, 2] >= 10, "too few grains discharged to exercise the walls"
    assert (out_a / "discharge.txt").read_text() == (out_b / "discharge.txt").read_text()
    pattern = r"^(\d+) atoms in group hop_near"
    sizes = [int(n) for n in re.findall(pattern, (out_a / "log.engine").read_text(), re.M)]
    sizes_all = {int(n) for n in re.findall(pattern, (out_b / "log.engine").read_text(), re.M)}
    assert sizes_all == {flow["n_particles"]}
    assert len(sizes) >= flow["steps_transient"] // 500 and max(sizes[-5:]) < 0.5 * flow["n_particles"]


# ---------------------------------------------------------------- shear
def test_shear_runs_and_contacts_cross_every_periodic_boundary(runs):
    """Tiny shear: phi, tilt grows as gdot t L_y, contacts across x, across the sheared
    y boundary (image shifted by xy) and across both, all with the right branch vector."""
    out, meta = runs("shear")
    dm = meta["deck_meta"]
    gdot = 8.23e-4 * math.sqrt(KN / RHO)
    assert dm["gdot"] == pytest.approx(gdot, rel=1e-9)
    assert 8.23e-6 * math.sqrt(KN / RHO) == pytest.approx(5.955e-3, rel=1e-3)
    crossed = {"x": 0, "y": 0, "xy": 0}
    files = snapshots(out, "pairs")
    assert len(files) == 3
    for f in files:
        head, atoms, pairs = _check_snapshot(out, f, TINY_SHEAR["n_particles"])
        assert head["flags"][:3] == ["xy", "xz", "yz"] and head["flags"][3:] == ["pp", "pp", "pp"]
        lx, ly = (head["hi"] - head["lo"])[:2]
        area = (np.pi * atoms["radius"] ** 2).sum()
        assert area / (lx * ly) == pytest.approx(0.82, rel=1e-6)
        strain = head["step"] * TC * DT_FRAC * gdot
        assert head["tilt"][0] == pytest.approx(strain * ly, rel=1e-6)
        # forces (and dx) are computed before fix deform tilts the box at the end of the
        # step, the header shows the tilt after it: the force-time tilt is one step less
        xy_force = head["tilt"][0] - gdot * TC * DT_FRAC * ly
        naive = _check_pairs(atoms, pairs, head, xy_force)
        assert_dump_complete(atoms, pairs, head, xy_force)
        wy_all = np.abs(naive[:, 1]) > ly / 2
        with_header_tilt = branch_from_positions(atoms, pairs, head)
        np.testing.assert_allclose(
            np.abs(with_header_tilt[wy_all, 0] - pairs["dx"][wy_all]), gdot * TC * DT_FRAC * ly, rtol=1e-3
        )
        wx = np.abs(naive[:, 0]) > lx / 2 + abs(head["tilt"][0])
        wy = np.abs(naive[:, 1]) > ly / 2
        crossed["x"] += int(np.sum(wx & ~wy))
        crossed["y"] += int(np.sum(wy & ~wx))
        crossed["xy"] += int(np.sum(wx & wy))
        # a y-wrapped contact's x separation carries the tilt: |dx| stays < radsum only
        # if xy is subtracted, i.e. the dump's image is the sheared one
        if np.any(wy):
            assert head["tilt"][0] != 0.0
    assert crossed["x"] > 0 and crossed["y"] > 0, crossed
    stress = np.loadtxt(out / "stress.txt")
    assert stress.shape[1] == 11
    np.testing.assert_allclose(stress[:, 2], 0.82, rtol=1e-6)
    assert np.all(stress[-3:, 3] > 0) and np.all(stress[-3:, 4] > 0)  # compressive pressure
    assert np.all(stress[-3:, 5] < 0)  # shear resists +gdot: P_xy < 0 (sigma_xy > 0)


def test_one_and_two_ranks_agree(runs):
    """Same tiny hopper (walls, periodic y, sub-domain boundary) on 1 and 2 MPI ranks:
    same particle count and mixture, complete pair dumps, pooled contact numbers within
    Poisson scatter (3 sigma) and |f_n| distributions not distinguishable (two-sample KS,
    p > 0.01)."""
    out1, _ = runs("hopper")
    out2, meta2 = runs("hopper", ntasks=2)
    assert meta2["ntasks"] == 2
    f1, f2 = snapshots(out1, "pairs"), snapshots(out2, "pairs")
    assert [p.name for p in f1] == [p.name for p in f2]
    fn1, fn2 = [], []
    for a, b in zip(f1, f2):
        _, _, p1 = _check_snapshot(out1, a, TINY_HOPPER["n_particles"])
        h2, atoms2, p2 = _check_snapshot(out2, b, TINY_HOPPER["n_particles"])
        assert_dump_complete(atoms2, p2, h2)
        fn1.append(np.hypot(p1["fnx"], p1["fny"]))
        fn2.append(np.hypot(p2["fnx"], p2["fny"]))
    fn1, fn2 = np.concatenate(fn1), np.concatenate(fn2)
    assert len(fn1) >= 20
    assert abs(len(fn1) - len(fn2)) <= 3.0 * math.sqrt(len(fn1) + len(fn2))
    assert stats.ks_2samp(fn1, fn2).pvalue > 0.01


def test_two_rank_shear_dump_complete(runs):
    """Sheared box on 2 ranks: every touching pair (x, tilted-y and sub-domain images)
    is dumped exactly once with the force-time branch vector."""
    out, meta = runs("shear", ntasks=2)
    gdot = meta["deck_meta"]["gdot"]
    for f in snapshots(out, "pairs"):
        head, atoms, pairs = _check_snapshot(out, f, TINY_SHEAR["n_particles"])
        ly = (head["hi"] - head["lo"])[1]
        xy_force = head["tilt"][0] - gdot * TC * DT_FRAC * ly
        _check_pairs(atoms, pairs, head, xy_force)
        assert_dump_complete(atoms, pairs, head, xy_force)


# ---------------------------------------------------------------- failure detection
def test_large_timestep_refused_before_running(tmp_path):
    """dt_frac above dt_max_frac is refused at once unless allow_large_timestep."""
    with pytest.raises(DeckError, match="dt_frac=0.5"):
        run_deck("lammps", "shear", tmp_path / "refused", dict(TINY_SHEAR, dt_frac=0.5), quiet=True)
    assert not (tmp_path / "refused").exists() and (tmp_path / "refused.failed").exists()


def test_large_timestep_detected_while_running(tmp_path):
    """A forced dt = 0.7 t_c (Verlet limit of the contact oscillator is 2/pi t_c) blows up;
    the guard halts the run and run.py reports it; nothing is published."""
    with pytest.raises(DeckError, match="unstable run halted"):
        run_deck(
            "lammps",
            "shear",
            tmp_path / "blowup",
            dict(TINY_SHEAR, dt_frac=0.7, allow_large_timestep="true"),
            quiet=True,
        )
    assert not (tmp_path / "blowup").exists()
    meta = json.loads((tmp_path / "blowup.failed" / "meta.json").read_text())
    assert meta["ok"] is False


# ---------------------------------------------------------------- MDAnalysis and the contact check
@pytest.mark.parametrize("scene", ["hopper", "shear"])
def test_mdanalysis_reads_the_dumps_as_the_project_reader(runs, scene):
    """Reason: MDAnalysis' LAMMPS dump reader (all atoms dumps as one trajectory, radius as an extra column)
    gives the project reader's ids, positions, velocities, radii and box; the shear's box is tilted."""
    from trajectory_support import assert_mdanalysis_reads_as_the_project_reader

    out, _ = runs(scene)
    tilt = assert_mdanalysis_reads_as_the_project_reader(out)
    assert (tilt > 0) == (scene == "shear")


@pytest.mark.parametrize("scene", ["hopper", "shaken", "shear"])
def test_contact_check_finds_exactly_the_dumped_pairs(runs, scene):
    """Reason: the float64 search over periodic (and Lees-Edwards) images finds exactly the engine's pairs
    with the same branch vectors, given the one-step tilt lag of the forces (a dump would otherwise differ)."""
    from postproc import contact_check

    out, _ = runs(scene)
    result = contact_check.check_run(out)
    assert result["ok"], result["problem"]
    assert result["pairs_dumped"] == result["pairs_found"] > 0 and result["marginal"] == 0
    assert result["max_branch_error"] < 1e-7
    assert (result["tilt_lag"] > 0) == (scene == "shear")


@pytest.mark.parametrize("how", ["missing", "apart"])
def test_corrupted_pair_dump_fails_the_contact_check_naming_the_pair(runs, tmp_path, how):
    """Reason: a pair dump that lost a contact, or holds two grains far apart, fails with that pair named."""
    from trajectory_support import corrupted_copy

    from postproc import contact_check

    out, _ = runs("shear")
    bad, (a, b) = corrupted_copy(out, tmp_path / "bad", how)
    result = contact_check.check_run(bad)
    assert not result["ok"]
    named = {f"{a}-{b}", f"{b}-{a}"}
    assert any(n in result["problem"] for n in named), result["problem"]
    assert ("not in the pair dump" if how == "missing" else "do not touch") in result["problem"]


# ---------------------------------------------------------------- stiffness lever
STIFFNESS_FIXTURE = ROOT / "tests" / "fixtures" / "stiffness" / "default_decks.json"


@pytest.mark.parametrize("scene", ["hopper", "shaken", "shear"])
def test_default_stiffness_runs_the_decks_as_before_the_lever(runs, scene):
    """Reason: at k_n = kn_ref = 1e6 the decks that follow the stiffness (physics.in kn_steps,
    overlap_limit) resolve to exactly the commands and variable values of the decks before the lever
    (tests/fixtures/stiffness/default_decks.json, made by tests/deck_reference.py from
    those decks on these tiny scenes): the same step counts, guard limit and DECK_META facts."""
    from inputs.deckvars import resolved_log

    old = json.loads(STIFFNESS_FIXTURE.read_text())["runs"][f"lammps/{scene}"]
    given = {"hopper": TINY_HOPPER, "shaken": TINY_SHAKEN, "shear": TINY_SHEAR}[scene]
    assert {k: str(v) for k, v in given.items()} == old["variables_given"]
    out, meta = runs(scene)
    new = resolved_log((out / "log.engine").read_text(errors="replace"), ROOT / "inputs")
    assert new["commands"] == old["commands"]
    differ = {k: (v, new["variables"].get(k)) for k, v in old["variables"].items() if new["variables"].get(k) != v}
    assert differ == {}
    assert {k: meta["deck_meta"].get(k) for k in old["deck_meta"]} == old["deck_meta"]
