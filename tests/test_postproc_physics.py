"""Exact and seeded-noise physics cases for postproc (stress, beta/delta/alpha, chains)."""

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).parent / "fixtures" / "postproc"))
import cases  # noqa: E402

from postproc.angles import contact_angles_2d, wrap_acute  # noqa: E402
from postproc.geometry import Box, box_from_header, minimum_image  # noqa: E402
from postproc.pipeline import Options, analyse  # noqa: E402


def run(tmp_path, *case, name="c", **kw):
    layout = kw.pop("layout", "liggghts")
    alpha = kw.pop("alpha_max", 90.0)
    window = kw.pop("y_window", None)
    p, a = cases.write_case(tmp_path / name, *case, layout=layout, **kw)
    out = tmp_path / (name + "_out")
    s = analyse([p], [a], out, Options(layout=layout, dim=2, alpha_max=alpha, case=name, n_boot=20, y_window=window))
    return (s, pd.read_parquet(out / "particles.parquet"), pd.read_parquet(out / "contacts.parquet"))


def test_straight_chain_exact(tmp_path):
    """Reason: the simplest load path has beta = delta = alpha = 0, A = -1 and one chain."""
    s, part, con = run(tmp_path, *cases.straight_chain(7))
    inner = part[~part.rattler]
    assert s["counts"]["rattlers"] == 2  # the two end loaders have one contact each
    assert len(inner) == 5
    np.testing.assert_allclose(inner["A"], -1.0, atol=1e-12)
    np.testing.assert_allclose(inner["sigma1"], 0.0, atol=1e-9)
    assert (inner["sigma2"] < 0).all()
    ok = con.dropna(subset=["alpha"])
    assert len(ok) == 4
    np.testing.assert_allclose(ok[["beta_i", "beta_j", "delta", "alpha"]].to_numpy(), 0.0, atol=1e-9)
    assert s["counts"]["chains"] == 1 and s["counts"]["chain_members"] == 5
    assert set(part.loc[part.chain_id == 0, "id"]) == {2, 3, 4, 5, 6}


def test_straight_chain_rotated_seeded(tmp_path):
    """Reason: rotating the chain by a random angle must not change any angle (seeded noise)."""
    rng = np.random.default_rng(7)
    for k, ang in enumerate(rng.uniform(-180, 180, 3)):
        s, part, con = run(tmp_path, *cases.straight_chain(6, angle_deg=ang), name=f"r{k}")
        ok = con.dropna(subset=["alpha"])
        np.testing.assert_allclose(ok[["beta_i", "beta_j", "delta", "alpha"]].to_numpy(), 0.0, atol=1e-7)
        assert s["counts"]["chains"] == 1


@pytest.mark.parametrize("t2,t3", [(100.0, 230.0), (135.0, 250.0), (70.0, 200.0), (170.0, 300.0)])
def test_four_disk_cluster_matches_closed_form(tmp_path, t2, t3):
    """Reason: ties postproc to the IFC model -- P1's beta and A from the dump pipeline equal the
    paper's tan(2 gamma) formula and, when importable, ifc.equilibrium.solve_disk."""
    pos, R, pairs, f, (F2, F3) = cases.ifc_cluster(t2, t3)
    assert F2 > 0 and F3 > 0
    s, part, con = run(tmp_path, pos, R, pairs, f, name=f"ifc{int(t2)}")
    r2, r3 = np.radians([t2, t3])
    num = F2 * np.sin(2 * r2) + F3 * np.sin(2 * r3)
    den = 1 + F2 * np.cos(2 * r2) + F3 * np.cos(2 * r3)
    beta_exp = wrap_acute(np.degrees(0.5 * np.arctan2(num, den)))
    A_exp = -np.hypot(num, den) / (1 + F2 + F3)
    row = con[(con.i == 1) & (con.j == 2)].iloc[0]  # contact 1 of P1
    assert abs(wrap_acute(row.beta_i - beta_exp)) < 1e-9
    p1 = part[part.id == 1].iloc[0]
    assert p1.A == pytest.approx(A_exp, abs=1e-12)
    try:
        from ifc.equilibrium import solve_disk
    except ImportError:
        return
    st = solve_disk(t2, t3)
    # 1e-7 deg: ifc solves the invariants by a different floating-point route (seen: 6e-9 deg)
    assert abs(wrap_acute(row.beta_i - float(st.beta))) < 1e-7
    assert p1.A == pytest.approx(float(st.A), abs=1e-9)


def _periodic_pair_case(shift, box):
    """Two 3-disk chains joined across the boundary; returns the written case."""
    pos, R, pairs, f = cases.straight_chain(6, angle_deg=0.0)
    pos = pos + shift
    return pos, R, pairs, f


@pytest.mark.parametrize("xy", [0.0, 1.7])
def test_contact_across_each_periodic_boundary(tmp_path, xy):
    """Reason: a chain wrapped through x, y (and a tilted box) must give the same angles,
    stresses and single chain as the unwrapped one."""
    L = 4.0
    box = Box(np.array([0.0, 0.0, -0.5]), np.array([L, L, 0.5]), xy=xy)
    for k, ang in enumerate((0.0, 90.0, 45.0)):
        pos, R, pairs, f = cases.straight_chain(6, angle_deg=ang)
        pos = pos + np.array([2.5, 2.5, 0.0])
        s0, p0, c0 = run(tmp_path, pos, R, pairs, f, name=f"free{k}{xy}")
        # wrap the positions into the (possibly tilted) box
        H = box.h
        frac = np.linalg.solve(H, (pos - box.lo).T).T
        frac[:, :2] -= np.floor(frac[:, :2])
        wrapped = box.lo + frac @ H.T
        assert np.abs(wrapped - pos).max() > 1.0  # at least one disk really wrapped
        s1, p1, c1 = run(tmp_path, wrapped, R, pairs, f, box=box, name=f"wrap{k}{xy}")
        np.testing.assert_allclose(p1["sigma2"], p0["sigma2"], rtol=1e-9)
        np.testing.assert_allclose(c1["alpha"].fillna(-1), c0["alpha"].fillna(-1), atol=1e-7)
        assert s1["counts"]["chains"] == 1


def test_minimum_image_triclinic_exact():
    """Reason: in a tilted box a y-wrap must shift x by the tilt (Lees-Edwards)."""
    box = Box(np.zeros(3), np.array([10.0, 10.0, 1.0]), xy=3.0)
    d = minimum_image(np.array([[0.5, 9.8, 0.0], [9.9, 0.0, 0.0]]), box)
    np.testing.assert_allclose(d, [[0.5 - 3.0, -0.2, 0.0], [-0.1, 0.0, 0.0]], atol=1e-12)
    b = box_from_header(["xy", "xz", "yz", "pp", "pp", "pp"], [[0.0, 13.0, 3.0], [0.0, 10.0, 0.0], [0.0, 1.0, 0.0]])
    np.testing.assert_allclose([b.lo[0], b.hi[0], b.xy], [0.0, 10.0, 3.0])


def test_y_window_keeps_inside_particles_with_their_full_stress(tmp_path):
    """Reason: a hopper is analysed in its funnel only (--y-window); a particle at the window's edge keeps
    the stress of ALL its contacts, while particles outside and contacts touching them are dropped."""
    case = cases.straight_chain(7, angle_deg=90.0)  # y = 0, 0.999, ..., 5.994
    s_all, part_all, _ = run(tmp_path, *case, name="all")
    s, part, con = run(tmp_path, *case, name="win", y_window=(1.5, 4.5))
    assert list(part["id"]) == [3, 4, 5] and not part["rattler"].any()
    merged = part.merge(part_all, on="id", suffixes=("", "_all"))
    np.testing.assert_allclose(merged["sigma2"], merged["sigma2_all"], rtol=1e-12)  # edge particles too
    np.testing.assert_allclose(merged["A"], -1.0, atol=1e-12)
    assert sorted(map(tuple, con[["i", "j"]].to_numpy())) == [(3, 4), (4, 5)]
    c = s["counts"]
    assert (c["particles"], c["contacts"], c["particles_outside_window"], c["contacts_outside_window"]) == (3, 2, 4, 4)
    assert c["chains"] == 1 and c["chain_members"] == 3 and s["quantities"]["alpha"]["n"] == 2
    assert s["conventions"]["y_window"] == [1.5, 4.5] and s_all["conventions"]["y_window"] is None


def test_rattlers_counted(tmp_path):
    """Reason: particles with < 2 loaded contacts or zero stress are excluded and counted."""
    pos, R, pairs, f = cases.straight_chain(5)
    pos = np.vstack([pos, [[20, 20, 0], [30, 30, 0], [31 - 1e-3, 30, 0]]])
    pairs = np.vstack([pairs, [[6, 7]]])
    f = np.vstack([f, [[0, 0, 0]]])  # a touching pair with zero force
    s, part, con = run(tmp_path, pos, R, pairs, f)
    # loaders 1 and 5, isolated 6, zero-force pair 7-8
    assert s["counts"]["rattlers"] == 5
    assert set(part.loc[part.rattler, "id"]) == {1, 5, 6, 7, 8}
    assert part.loc[part.id == 7, "n_contacts"].item() == 0
    assert s["quantities"]["A"]["n"] == 3


def test_angle_signs_exact():
    """Reason: the paper's sign rules -- beta_i CCW from n, beta_j clockwise from -n, so aligned
    axes give delta = 0 and mirror-symmetric axes give |beta_i + beta_j|."""
    n = np.array([[1.0, 0.0]])
    ax = lambda deg: np.array([[np.cos(np.radians(deg)), np.sin(np.radians(deg))]])  # noqa: E731
    bi, bj, d, a = contact_angles_2d(n, ax(30), ax(30))
    assert (bi[0], bj[0], d[0], a[0]) == pytest.approx((30, -30, 0, 30))
    bi, bj, d, a = contact_angles_2d(n, ax(30), ax(-20))
    assert (bi[0], bj[0], d[0], a[0]) == pytest.approx((30, 20, 50, 30))
    bi, bj, d, a = contact_angles_2d(n, ax(80), ax(-70))  # |b1 + b2| = 150 -> 30
    assert (d[0], a[0]) == pytest.approx((30, 80))


def test_chains_independent_of_visiting_order(tmp_path):
    """Reason: shuffling particle order / ids in the files must not change chain membership."""
    rng = np.random.default_rng(3)
    n = 60
    pos = np.c_[rng.uniform(0, 8, n), rng.uniform(0, 8, n), np.zeros(n)]
    d = pos[:, None, :] - pos[None, :, :]
    dist = np.linalg.norm(d, axis=2)
    i, j = np.nonzero(np.triu(dist < 1.4, 1))
    f = -(pos[j] - pos[i]) * rng.uniform(0.5, 2.0, len(i))[:, None] + rng.normal(0, 0.3, (len(i), 3)) * [1, 1, 0]
    s0, p0, _ = run(tmp_path, pos, 0.7, np.c_[i, j], f, name="o0", alpha_max=40.0)
    perm = rng.permutation(n)
    inv = np.argsort(perm)
    ids = np.arange(1, n + 1)
    s1, p1, _ = run(tmp_path, pos[perm], 0.7, np.c_[inv[j], inv[i]], -f, ids=ids[perm], name="o1", alpha_max=40.0)
    m0 = p0.set_index("id")["chain_id"].sort_index()
    m1 = p1.set_index("id")["chain_id"].sort_index()
    assert s0["counts"]["chains"] > 0
    assert ((m0 >= 0) == (m1 >= 0)).all()
    g0 = p0[p0.chain_id >= 0].groupby("chain_id")["id"].apply(frozenset)
    g1 = p1[p1.chain_id >= 0].groupby("chain_id")["id"].apply(frozenset)
    assert set(g0) == set(g1)


def test_dim3_chain_along_oblique_axis(tmp_path):
    """Reason: the 3D path (full tensors, sphere volume, unsigned angles) on an exact case."""
    pos, R, pairs, f = cases.straight_chain(6)
    u = np.array([1.0, 2.0, 2.0]) / 3.0
    pos = np.outer(np.linalg.norm(pos, axis=1), u)
    f = -10.0 * np.tile(u, (len(pairs), 1))
    box = Box(np.full(3, -50.0), np.full(3, 50.0))
    p, a = cases.write_case(tmp_path / "d3", pos, R, pairs, f, box=box, meta={"dimension": 3})
    s = analyse([p], [a], tmp_path / "o3", Options(layout="liggghts", dim=3, n_boot=10))
    part = pd.read_parquet(tmp_path / "o3" / "particles.parquet")
    con = pd.read_parquet(tmp_path / "o3" / "contacts.parquet").dropna(subset=["alpha"])
    inner = part[~part.rattler]
    np.testing.assert_allclose(np.abs(inner[["minor_x", "minor_y", "minor_z"]].to_numpy() @ u), 1.0, atol=1e-9)
    np.testing.assert_allclose(
        inner["sigma2"], -10.0 * (2 * R - 1e-3) / (4 / 3 * np.pi * R**3) * 2 * R / (2 * R - 1e-3), rtol=1e-9
    )
    np.testing.assert_allclose(con[["beta_i", "beta_j", "delta", "alpha"]].to_numpy(), 0.0, atol=1e-6)
    assert s["counts"]["chains"] == 1 and s["dim"] == 3


def test_liggghts_split_forces_and_contact_point(tmp_path):
    """Reason: force_normal + force_tangential columns and the dumped contact point give the
    same stress as the total force with the R n lever (equal disks, contact point at R n)."""
    from postproc.dumpwrite import ATOM_COLUMNS, atoms_array, format_snapshot
    from postproc.readers import liggghts_pair_columns

    rng = np.random.default_rng(5)
    pos, R, pairs, f, _ = cases.ifc_cluster(110.0, 240.0)
    f = f + np.c_[rng.normal(0, 0.2, (3, 2)), np.zeros(3)]  # add friction-like parts
    ids = np.arange(1, 5)
    i, j = pairs[:, 0], pairs[:, 1]
    n = (pos[j] - pos[i]) / np.linalg.norm(pos[j] - pos[i], axis=1, keepdims=True)
    fn = np.einsum("ij,ij->i", f, n)[:, None] * n
    cp = pos[i] + R * n
    kw = ["id", "force_normal", "force_tangential", "contactPoint"]
    cols = liggghts_pair_columns(kw)
    rows = np.c_[ids[i], ids[j], np.zeros(3), fn, f - fn, cp]
    box = cases.Box(np.array([-5.0, -5.0, -0.5]), np.array([5.0, 5.0, 0.5]))
    d = tmp_path / "lg"
    d.mkdir()
    (d / "pairs.dump").write_text(format_snapshot(0, box, cols, rows, kind="entries"))
    (d / "atoms.dump").write_text(format_snapshot(0, box, ATOM_COLUMNS, atoms_array(ids, pos, np.full(4, R))))
    (d / "meta.json").write_text(__import__("json").dumps({"pair_keywords": kw, "dimension": 2}))
    analyse([str(d / "pairs.dump")], [str(d / "atoms.dump")], tmp_path / "o1", Options(layout="liggghts", n_boot=10))
    p_split = pd.read_parquet(tmp_path / "o1" / "particles.parquet").set_index("id")
    s, p_tot, _ = run(tmp_path, pos, R, pairs, f, name="tot")
    p_tot = p_tot.set_index("id")
    np.testing.assert_allclose(
        p_split.loc[1, ["sigma1", "sigma2", "A"]].to_numpy(float),
        p_tot.loc[1, ["sigma1", "sigma2", "A"]].to_numpy(float),
        rtol=1e-9,
    )
    assert p_tot.loc[1, "asym"] > 1e-3  # tangential parts make the tensor asymmetric


@pytest.mark.parametrize("t2,t3,flagged", [(120.0, 240.0, True), (125.0, 240.0, False)])
def test_isotropic_cluster_is_flagged_not_random(tmp_path, t2, t3, flagged):
    """Reason: at the IFC's maximally symmetric point (120, 240) sigma1 = sigma2, so P1's principal
    axes are undefined; the particle must be flagged and counted, and a 5-degree perturbation
    (|A| ~ 0.1, far above the 1e-2 tolerance) must not be."""
    pos, R, pairs, f, _ = cases.ifc_cluster(t2, t3)
    s, part, _ = run(tmp_path, pos, R, pairs, f, name=f"iso{int(t2)}")
    p1 = part[part.id == 1].iloc[0]
    assert bool(p1.near_isotropic) is flagged
    assert s["counts"]["near_isotropic"] == int(flagged)
    assert bool(abs(p1.A) < 1e-9) is flagged
    assert not part.loc[part.rattler, "near_isotropic"].any()  # rattlers are never flagged


def test_fast_binning_and_wrapping_equal_numpy_reference():
    """Reason: the O(1) histogram index and the floor-based angle wrap replace searchsorted and
    np.mod on the hot path; they must agree exactly, edges and their float neighbours included."""
    from postproc.cdfs import FINE_EDGES, _edge_index

    rng = np.random.default_rng(7)
    for e in FINE_EDGES.values():
        v = np.concatenate(
            [
                rng.uniform(e[0] - 10, e[-1] + 10, 200_000),
                e,
                np.nextafter(e, np.inf),
                np.nextafter(e, -np.inf),
                [-1e300, 1e300, -0.0],
            ]
        )
        assert np.array_equal(_edge_index(v, e), np.searchsorted(e, v, side="left"))
    x = np.concatenate(
        [
            rng.uniform(-1e3, 1e3, 200_000),
            [-90.0, 90.0, 270.0, -270.0, -90 - 1e-15, np.nextafter(90.0, 0), 1e-300, -1e-300],
        ]
    )
    w = wrap_acute(x)
    assert np.array_equal(w, np.mod(x + 90.0, 180.0) - 90.0)
    assert w.min() >= -90.0 and w.max() < 90.0
    # a tiny negative y = angle + 90: np.mod(y, 180) rounds to 180 (angle 90, outside the range);
    # wrap_acute folds it to -90, inside [-90, 90)
    y = -1e-15
    assert np.mod(y, 180.0) == 180.0
    assert wrap_acute(y - 90.0) == -90.0 and wrap_acute(np.array([y - 90.0]))[0] == -90.0


def test_axis_shift_2d_closed_form_matches_general_eigensolver():
    """Reason: the 2D symmetrising shift (closed form, computed with the principal axes) must
    equal the general eigen-solution of the unsymmetrised tensor (seeded compressive tensors)."""
    from postproc import stress

    rng = np.random.default_rng(11)
    n = 2000
    sym = rng.normal(size=(n, 2, 2))
    sym = -(np.einsum("nij,nkj->nik", sym, sym) + 0.1 * np.eye(2))  # compressive, symmetric
    sig = sym + 0.3 * rng.normal(size=(n, 1, 1)) * np.array([[0.0, 1.0], [-1.0, 0.0]])
    pr = stress.principal_symmetric(sig)
    emb = np.zeros((n, 3, 3))
    emb[:, :2, :2] = sig
    emb[:, 2, 2] = 1.0  # tensile out of plane: never the minor axis
    g = stress.principal_general(emb).minor_axis
    expected = 1.0 - np.abs(np.einsum("ij,ij->i", g, pr.minor_axis))
    ok = np.isfinite(expected)
    assert ok.mean() > 0.9
    np.testing.assert_allclose(pr.axis_shift[ok], expected[ok], atol=1e-9)
    np.testing.assert_allclose(stress.axis_shift_from_symmetrising(sig)[ok], expected[ok], atol=1e-9)
