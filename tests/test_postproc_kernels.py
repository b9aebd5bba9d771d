"""The compiled loops (postproc/_kernels.c) against their numpy references, on seeded random
snapshots and on the tensors where closed forms are fragile.  Sums, branch vectors and the 2D
angles must be bit-identical (the angles: the same tangent formula, then numpy's arctan on both
paths)."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / "fixtures" / "postproc"))

from postproc import angles, chains, geometry, kernels, pipeline, stress  # noqa: E402
from postproc.geometry import Box  # noqa: E402

ANGLE_TOL_DEG = 1e-11  # angles of the whole pipeline, whose axes agree to a few ulp (deg)


@pytest.fixture(autouse=True)
def compiled():
    assert kernels.available(), (
        "postproc/_kernels.so is not built (run `make setup`); the analysis would fall back to numpy"
    )


@pytest.fixture
def numpy_only(monkeypatch):
    """Switch the compiled loops off inside one test (the numpy reference runs)."""

    def run(f, *a, **kw):
        with monkeypatch.context() as m:
            m.setattr(kernels, "_LIB", None)
            return f(*a, **kw)

    return run


def random_snapshot(seed=3, n=3000, m=6000, tilt=0.0):
    """Seeded particles in a periodic box (tilted when ``tilt``) and random pairs, some across
    each boundary (positions span the box, pairs are random, so images matter)."""
    rng = np.random.default_rng(seed)
    box = Box(
        np.array([-10.0, -8.0, -0.5]), np.array([10.0, 8.0, 0.5]), xy=tilt, periodic=np.array([True, True, False])
    )
    pos = np.c_[rng.uniform(-10, 10, n), rng.uniform(-8, 8, n), rng.uniform(-0.1, 0.1, n)]
    i = rng.integers(0, n, m)
    j = (i + rng.integers(1, n, m)) % n
    force = rng.normal(size=(m, 3))
    force[rng.random(m) < 0.05] = 0.0  # some unloaded contacts
    radius = rng.uniform(0.45, 0.55, n)
    return box, pos, i, j, force, radius


@pytest.mark.parametrize("tilt", [0.0, 3.7, -9.9])
@pytest.mark.parametrize("dim", [2, 3])
def test_branch_vectors_bit_identical(tilt, dim):
    """Reason: the compiled minimum image (round half to even without a libm call) must give the
    reference's bits in orthogonal and tilted boxes."""
    box, pos, i, j, _, radius = random_snapshot(tilt=tilt)
    branch, normal, dist, li, lj = kernels.branch_vectors(i, j, pos, box.h, box.periodic, box.triclinic, dim, radius)
    ref = geometry.minimum_image(pos[j] - pos[i], box)
    if dim == 2:
        ref[:, 2] = 0.0
    np.testing.assert_array_equal(branch, ref)
    np.testing.assert_array_equal(dist, np.linalg.norm(ref, axis=1))
    np.testing.assert_array_equal(normal, ref / dist[:, None])
    np.testing.assert_array_equal(li, radius[i][:, None] * normal)
    np.testing.assert_array_equal(lj, -radius[j][:, None] * normal)


def test_round_half_even_edges():
    """Reason: exact halves round to even like numpy.round (0.5 -> 0, 1.5 -> 2, -2.5 -> -2), and
    a separation of exactly half a box goes to the same image in both."""
    box = Box(np.zeros(3), np.array([4.0, 4.0, 4.0]))
    d = np.array([[2.0, 6.0, -2.0], [-6.0, 10.0, 0.5], [1e17, -(2.0**52), 2.0]])
    pos = np.vstack([np.zeros((3, 3)), d])
    i, j = np.arange(3), np.arange(3, 6)
    branch = kernels.branch_vectors(i, j, pos, box.h, box.periodic, False, 3)[0]
    np.testing.assert_array_equal(branch, geometry.minimum_image(d, box))


@pytest.mark.parametrize("dim", [2, 3])
def test_stress_sums_bit_identical(numpy_only, dim):
    """Reason: the compiled scatter adds in the order numpy.bincount does, so the per-particle
    stress and the loaded-contact count are the same bits."""
    box, pos, i, j, force, radius = random_snapshot()
    lev_i = np.random.default_rng(1).normal(size=force.shape)
    lev_j = np.random.default_rng(2).normal(size=force.shape)
    vol = stress.volume(radius, "disk")
    args = (len(pos), i, j, force, lev_i, lev_j, vol, dim)
    sig_c, nc_c = stress.accumulate_stress(*args, count_loaded=True)
    sig_n, nc_n = numpy_only(stress.accumulate_stress, *args, count_loaded=True)
    np.testing.assert_array_equal(sig_c, sig_n)
    np.testing.assert_array_equal(nc_c, nc_n)


@pytest.mark.parametrize("dim", [2, 3])
def test_radius_levers_formed_in_the_loop_same_bits(numpy_only, dim):
    """Reason: the stress loop forms the 'radius' levers R_i n, -R_j n itself (they are not
    stored); that must give the same bits as passing the stored levers, compiled and numpy."""
    box, pos, i, j, force, radius = random_snapshot()
    _, normal, _, lev_i, lev_j = kernels.branch_vectors(i, j, pos, box.h, box.periodic, False, dim, radius)
    np.testing.assert_array_equal(lev_i, radius[i][:, None] * normal)
    vol = stress.volume(radius, "disk")
    stored = stress.accumulate_stress(len(pos), i, j, force, lev_i, lev_j, vol, dim, count_loaded=True)
    for run in (lambda f, *a, **k: f(*a, **k), numpy_only):
        formed = run(
            stress.accumulate_stress,
            len(pos),
            i,
            j,
            force,
            None,
            None,
            vol,
            dim,
            count_loaded=True,
            normal=normal,
            radius=radius,
        )
        np.testing.assert_array_equal(formed[0], stored[0])
        np.testing.assert_array_equal(formed[1], stored[1])
    con = pipeline.Contacts(i, j, force, normal, None, None, normal, lever_radius=radius)
    for built, kept in zip(con.levers(), (lev_i, lev_j)):
        np.testing.assert_array_equal(built, kept)
    with pytest.raises(ValueError, match="normal and radius"):
        stress.accumulate_stress(len(pos), i, j, force, None, None, vol, dim)
    with pytest.raises(ValueError, match="both lever arms"):
        stress.accumulate_stress(len(pos), i, j, force, lev_i, None, vol, dim, normal=normal, radius=radius)


def test_column_major_positions_and_axes_not_copied():
    """Reason: the kernels read (n, 3) positions and axes in either layout through strides; a
    column-major input (the parser's block) must give the same numbers as its row-major copy."""
    box, pos, i, j, force, radius = random_snapshot()
    pos_f = np.asfortranarray(pos)
    a = kernels.branch_vectors(i, j, pos, box.h, box.periodic, False, 2)
    b = kernels.branch_vectors(i, j, pos_f, box.h, box.periodic, False, 2)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    rng = np.random.default_rng(9)
    phi = rng.uniform(0, np.pi, len(pos))
    axis = np.c_[np.cos(phi), np.sin(phi), np.zeros(len(pos))]
    has = rng.random(len(pos)) > 0.1
    r_c = kernels.contact_angles_2d(i, j, a[1], axis, has)
    r_f = kernels.contact_angles_2d(i, j, a[1], np.asfortranarray(axis), has)
    for x, y in zip(r_c, r_f):
        np.testing.assert_array_equal(x, y)
    assert kernels.principal_2d(np.tile([[-2.0, 0.5], [0.5, -1.0]], (4, 1, 1)))["minor_axis"][:, 0].flags.c_contiguous


def fragile_tensors():
    """Tensors where a closed form can go wrong: zero, isotropic (Mohr radius 0), diagonal with
    sxx < syy (axis along x, the theta = 180 branch), -0 shear, complex eigenvalues of the
    unsymmetrised tensor, pure antisymmetric, tension, tiny and huge scales (squares must stay
    normal doubles: components within ~1e-150..1e150, see stress.minor_axis_2d), plus seeded
    noise."""
    t = [
        [[0, 0], [0, 0]],
        [[-3, 0], [0, -3]],
        [[-1, 0], [0, -5]],
        [[-5, 0], [0, -1]],
        [[-5, -0.0], [-0.0, -1]],
        [[-2, 3], [-3, -2]],
        [[0, 1], [-1, 0]],
        [[4, 1], [1, 2]],
        [[-1e-140, 2e-141], [2e-141, -3e-140]],
        [[-1e150, 1e149], [3e149, -2e150]],
        [[-1, 1e-17], [1e-17, -1]],
        [[-1, 0], [0, -1 - 1e-15]],
    ]
    rng = np.random.default_rng(11)
    noise = rng.normal(size=(4000, 2, 2)) * 10.0 ** rng.uniform(-3, 3, (4000, 1, 1))
    return np.concatenate([np.array(t, float), noise])


def test_principal_2d_same_as_reference(numpy_only):
    """Reason: the compiled eigen-solution is the numpy closed form loop by loop: values, A,
    flags and axes identical; the axis is a unit minor eigenvector of the symmetric part."""
    sig = fragile_tensors()
    c = stress.principal_symmetric(sig, isotropic_tol=1e-2)
    r = numpy_only(stress.principal_symmetric, sig, isotropic_tol=1e-2)
    for name in ("sigma1", "sigma2", "A", "minor_axis", "asym", "axis_shift", "zero", "near_isotropic", "has_minor"):
        np.testing.assert_array_equal(getattr(c, name), getattr(r, name), err_msg=name)
    ok = ~c.zero
    sym = 0.5 * (sig + np.swapaxes(sig, 1, 2))[ok]
    u = c.minor_axis[ok, :2]
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0, atol=1e-15)
    # sym u = sigma2 u (relative to the tensor's scale)
    scale = np.abs(sym).max(axis=(1, 2))
    resid = np.einsum("nij,nj->ni", sym, u) - c.sigma2[ok, None] * u
    assert (np.abs(resid).max(axis=1) <= 1e-14 * scale).all()
    # the axis direction angle is in (0, 180]: uy > 0, or uy = 0 and ux = -1 ... or +1 for -0 shear
    assert ((u[:, 1] > 0) | ((u[:, 1] == 0) & (np.abs(u[:, 0]) == 1))).all()
    eig = np.linalg.eigvalsh(sym)
    assert (np.abs(c.sigma2[ok] - eig[:, 0]) <= 1e-13 * scale).all()


def test_contact_angles_same_as_reference(numpy_only):
    """Reason: compiled beta/delta/alpha/fn/ft are the numpy form's bits (the loop computes the
    same tangent, numpy's arctan converts it on both paths), with NaN exactly where a particle has
    no axes."""
    box, pos, i, j, force, radius = random_snapshot(m=20000)
    _, normal, _ = kernels.branch_vectors(i, j, pos, box.h, box.periodic, False, 2)
    rng = np.random.default_rng(5)
    phi = rng.uniform(0, np.pi, len(pos))
    axis = np.c_[np.cos(phi), np.sin(phi), np.zeros(len(pos))]
    axis[:3] = [[1, 0, 0], [0, 1, 0], [-1, 0, 0]]  # axes along and across x
    normal[:4, :2] = [[1, 0], [0, 1], [-1, 0], [0, -1]]  # ... against normals along x, y
    i[:4], j[:4] = [0, 1, 2, 0], [1, 2, 0, 2]
    has = rng.random(len(pos)) > 0.1
    force[:, 2] = 0.0
    c = angles.contact_angles_2d_indexed(i, j, normal, axis, has, force)
    r = numpy_only(angles.contact_angles_2d_indexed, i, j, normal, axis, has, force)
    for name, a, b in zip(("beta_i", "beta_j", "delta", "alpha", "fn", "ft"), c, r):
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b), err_msg=name)
        np.testing.assert_array_equal(a, b, err_msg=name)
    b_i, b_j, dlt, alp = c[:4]
    fin = np.isfinite(b_i)
    assert (b_i[fin] >= -90).all() and (b_i[fin] < 90).all()
    fin = np.isfinite(b_j)
    assert (b_j[fin] > -90).all() and (b_j[fin] <= 90).all()
    np.testing.assert_array_equal(np.isnan(dlt), ~(has[i] & has[j]))
    # the hand-set contacts: axis along the normal -> 0, across it -> -90 (folded from +90)
    if has[0] and has[1]:
        assert b_i[0] == 0.0 and b_j[0] in (-90.0, 90.0)


def test_pipeline_same_with_and_without_compiled_loops(tmp_path, numpy_only):
    """Reason: the whole per-snapshot analysis (periodic and tilted box, rattlers, unloaded
    contacts) gives the same particle and contact tables either way."""
    box, pos, i, j, force, radius = random_snapshot(n=800, m=1500, tilt=2.5)
    import cases

    # touching pairs only (the analysis refuses grains that do not touch): every pair of the seeded
    # particles within R_i + R_j by minimum image, the first 1500 of them with the seeded forces
    a, b = np.triu_indices(len(pos), 1)
    d = np.linalg.norm(geometry.minimum_image(pos[b] - pos[a], box)[:, :2], axis=1)
    near = np.nonzero(d < 0.99 * (radius[a] + radius[b]))[0][:1500]
    pairs, force = np.c_[a[near], b[near]], force[: len(near)]
    pair_path, atom_path = cases.write_case(tmp_path / "d", pos, radius, pairs, force, box=box)
    from postproc import readers

    cols = readers.pair_columns("liggghts", cases.LIGGGHTS_KW)
    ps = next(readers.iter_snapshots(pair_path, names=cols))
    at = next(readers.iter_snapshots(atom_path))
    opts = pipeline.Options(layout="liggghts", dim=2).resolved()

    def run():
        atoms = pipeline.atoms_from_snapshot(at)
        con = pipeline.contacts_from_snapshot(ps, atoms, opts, cols)
        return pipeline.analyse_snapshot(atoms, con, opts, ps.timestep)

    c, r = run(), numpy_only(run)
    assert c.n_rattlers == r.n_rattlers and c.chains.count == r.chains.count > 0
    for table in ("particle_columns", "contact_columns"):
        for k, a in getattr(c, table).items():
            b = getattr(r, table)[k]
            if a.dtype.kind == "f":
                np.testing.assert_allclose(a, b, rtol=1e-12, atol=ANGLE_TOL_DEG, err_msg=k)
            else:
                np.testing.assert_array_equal(a, b, err_msg=k)


def test_chain_numbering_fast_path_equals_general():
    """Reason: chains are numbered by their smallest particle id; the shortcut taken when ids
    increase with index must number them as the general (sorting) path does."""
    rng = np.random.default_rng(2)
    n, m = 3000, 2500
    i = rng.integers(0, n, m)
    j = rng.integers(0, n, m)
    ok = i != j
    i, j = i[ok], j[ok]
    q = rng.random(len(i)) < 0.8
    ids = np.arange(n) * 3 + 7  # increasing: the shortcut
    fast = chains.find_chains(n, i, j, q, ids)
    perm = rng.permutation(n)  # same graph, shuffled storage
    inv = np.argsort(perm)
    slow = chains.find_chains(n, inv[i], inv[j], q, ids[perm])
    assert fast.count == slow.count > 10
    np.testing.assert_array_equal(fast.chain_id, slow.chain_id[inv])
    np.testing.assert_array_equal(fast.sizes, slow.sizes)


def test_kernels_refuse_out_of_range_indices():
    """Reason: the loops trust their indices, so the wrappers must refuse a bad one before any
    memory is touched."""
    box, pos, i, j, force, radius = random_snapshot(n=50, m=40)
    j = j.copy()
    j[7] = 50
    with pytest.raises(IndexError, match="outside"):
        kernels.branch_vectors(i, j, pos, box.h, box.periodic, False, 2)
    with pytest.raises(IndexError, match="outside"):
        kernels.accumulate_stress(50, i, j, force, force, force, np.ones(50), 2)


def test_fine_counts_same_as_searchsorted():
    """Reason: the compiled histogram must bin exactly as searchsorted(edges, v, 'left') does,
    edges and their float neighbours included, with masks and |v|, NaN and inf skipped."""
    from postproc.cdfs import FINE_EDGES

    rng = np.random.default_rng(9)
    for e in FINE_EDGES.values():
        v = np.concatenate(
            [
                rng.uniform(e[0] - 10, e[-1] + 10, 100_000),
                e,
                -e,
                np.nextafter(e, np.inf),
                np.nextafter(e, -np.inf),
                [-1e300, 1e300, -0.0, np.nan, np.inf, -np.inf],
            ]
        )
        mask = rng.random(len(v)) < 0.7
        for take_abs in (False, True):
            counts = np.zeros(len(e) + 1, np.int64)
            kernels.fine_counts(v, e, counts, mask, take_abs)
            w = np.abs(v) if take_abs else v
            w = w[mask & np.isfinite(w)]
            ref = np.bincount(np.searchsorted(e, w, side="left"), minlength=len(e) + 1)
            np.testing.assert_array_equal(counts, ref)
