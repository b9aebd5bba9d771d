"""postproc.stress on hand-solved tensors, through the compiled loop and the numpy form (kernels switched off):
principal values from mean -+ radius (2D Mohr circle) or the block structure (3D), minor axes checked against
the eigen-equation and the (0, 180] direction convention, the antisymmetric ratio by hand, zero tensors, the
complex pair, and no floating-point warnings (every 0/0 is masked on purpose)."""

import math

import numpy as np
import pytest

from postproc import kernels
from postproc import stress as st

pytestmark = pytest.mark.filterwarnings("error")

R2 = math.sqrt(2.0)
T1 = [[-3.0, 1.0], [1.0, -1.0]]  # mean -2, half difference -1, shear 1: radius sqrt 2
T2 = [[-1.0, 0.0], [0.0, -4.0]]  # minor -4 along y
T3 = [[-4.0, 0.0], [0.0, -1.0]]  # minor -4 along x: direction 180 deg, (-1, 0)
T4 = [[-2.0, 0.0], [0.0, -2.0]]  # isotropic: axis (0, 1) by convention
T5 = [[-3.0, 2.0], [0.0, -1.0]]  # symmetric part T1; antisymmetric ratio |2 - 0| sqrt(1/2) / sqrt(14)
Z = [[0.0, 0.0], [0.0, 0.0]]
S12 = {  # (sigma1, sigma2, minor axis or None to check by the eigen-equation, antisymmetric ratio)
    "T1": (-2 + R2, -2 - R2, None, 0.0),
    "T2": (-1.0, -4.0, (0.0, 1.0), 0.0),
    "T3": (-1.0, -4.0, (-1.0, 0.0), 0.0),
    "T4": (-2.0, -2.0, (0.0, 1.0), 0.0),
    "T5": (-2 + R2, -2 - R2, None, 1 / math.sqrt(7.0)),
}
TENSORS = {"T1": T1, "T2": T2, "T3": T3, "T4": T4, "T5": T5, "Z": Z}


@pytest.fixture(params=["compiled", "numpy"])
def path(request, monkeypatch):
    if request.param == "numpy":
        monkeypatch.setattr(kernels, "available", lambda: False)
    elif not kernels.available():
        pytest.skip("compiled kernels not built")
    return request.param


def _check_zero(pr, k):
    """A zero tensor: both stresses 0, flagged zero, no minor axis, NaN axis and asymmetry."""
    assert pr.sigma1[k] == 0.0 and pr.sigma2[k] == 0.0 and pr.zero[k] and not pr.has_minor[k]
    assert np.isnan(pr.minor_axis[k]).all() and np.isnan(pr.asym[k])


def _check_2d(names, pr):
    for k, name in enumerate(names):
        if name == "Z":
            _check_zero(pr, k)
            continue
        s1, s2, ax, asym = S12[name]
        assert pr.sigma1[k] == pytest.approx(s1, abs=1e-14) and pr.sigma2[k] == pytest.approx(s2, abs=1e-14)
        assert pr.has_minor[k] and not pr.zero[k] and pr.minor_axis[k, 2] == 0.0
        u = pr.minor_axis[k, :2]
        assert np.linalg.norm(u) == pytest.approx(1.0, abs=1e-15)
        assert u[1] > 0 or (u[1] == 0 and u[0] < 0)  # direction angle in (0, 180]
        sym = 0.5 * (np.array(TENSORS[name]) + np.array(TENSORS[name]).T)
        np.testing.assert_allclose(sym @ u, s2 * u, atol=1e-14)
        if ax is not None:
            np.testing.assert_allclose(u, ax, atol=1e-15)
        assert pr.asym[k] == pytest.approx(asym, abs=1e-15)


@pytest.mark.parametrize(
    "names",
    [
        ["T1", "T2", "T3", "T4", "T5", "Z"],  # one zero tensor of six
        ["Z", "T1", "Z", "Z", "T5"],  # zero tensors the majority: the others are solved alone
        ["T2", "T1"],
        ["Z", "Z"],
    ],
)
def test_principal_symmetric_2d_by_hand(path, names):
    sig = np.array([TENSORS[n] for n in names])
    pr = st.principal_symmetric(sig, isotropic_tol=0.01)
    _check_2d(names, pr)
    s1, s2 = pr.sigma1, pr.sigma2
    with np.errstate(invalid="ignore"):
        np.testing.assert_allclose(pr.A, (s1 - s2) / (s1 + s2), atol=1e-15)
    assert list(pr.near_isotropic) == [n == "T4" or n == "Z" for n in names]
    assert st.principal_symmetric(sig).near_isotropic is None
    assert list(st.principal_symmetric(np.array([T2]), isotropic_tol=0.7).near_isotropic) == [True]
    shift = pr.axis_shift
    assert np.isnan(shift[[n == "Z" for n in names]]).all()


def _block(t2, tz):
    s = np.zeros((3, 3))
    s[:2, :2], s[2, 2] = t2, tz
    return s


@pytest.mark.parametrize("names", [["T1", "Z", "T2"], ["Z", "T1", "Z", "Z", "T3"], ["T2", "T1"], ["Z"]])
def test_principal_symmetric_3d_by_hand(names):
    """[[T, 0], [0, -0.5]]: eigenvalues those of T and -0.5; sigma1 the largest, sigma2 the smallest (in T), the
    minor axis in the plane."""
    sig = np.array([np.zeros((3, 3)) if n == "Z" else _block(TENSORS[n], -0.5) for n in names])
    pr = st.principal_symmetric(sig)
    for k, n in enumerate(names):
        if n == "Z":
            _check_zero(pr, k)
            continue
        s1, s2, _, _ = S12[n]
        assert pr.sigma1[k] == pytest.approx(max(s1, -0.5), abs=1e-14)
        assert pr.sigma2[k] == pytest.approx(s2, abs=1e-14)
        u = pr.minor_axis[k]
        assert u[2] == pytest.approx(0.0, abs=1e-15) and np.linalg.norm(u) == pytest.approx(1.0, abs=1e-15)
        np.testing.assert_allclose(sig[k] @ u, s2 * u, atol=1e-14)
        assert pr.asym[k] == 0.0 and pr.has_minor[k]
    # the dispatcher: in-plane sigma1 is T's own, '3d' the largest eigenvalue; zero tensors keep 0
    ip, d3 = st.principal(sig), st.principal(sig, "symmetric", "3d")
    for k, n in enumerate(names):
        want = (0.0, 0.0) if n == "Z" else (S12[n][0], max(S12[n][0], -0.5))
        assert (ip.sigma1[k], d3.sigma1[k]) == pytest.approx(want, abs=1e-14)
    assert ip.A is None and not ip.complex_pair.any()
    np.testing.assert_array_equal(st.principal(sig, "symmetric", "in-plane").sigma1, ip.sigma1)
    # the symmetric part of an unsymmetric tensor: [[T5, 0], [0, -0.5]] has the in-plane sigma1 of T1
    assert st.principal(np.array([_block(T5, -0.5)])).sigma1[0] == pytest.approx(-2 + R2, abs=1e-14)
    # diag(-3, -1, +1): in-plane sigma1 is -1 (the +1 eigenvector is z), '3d' +1
    d = np.array([np.diag([-3.0, -1.0, 1.0])])
    assert st.principal(d).sigma1[0] == -1.0 and st.principal(d, sigma1="3d").sigma1[0] == 1.0
    # diag(-3, -1, -1 + 1e-6): the z eigenvalue is 1e-6 away, far beyond 1e-9 of this tensor's scale, so
    # sigma1 stays the in-plane -1, also next to a tensor 1e4 larger (the tolerance is per tensor)
    near = np.array([np.diag([-3.0, -1.0, -1.0 + 1e-6]), 1e4 * np.diag([-3.0, -1.0, 0.0])])
    assert st.principal(near).sigma1[0] == -1.0


def test_antisymmetric_ratio_by_hand():
    """|sigma - sigma^T| / (2 |sigma|): [[1, 2], [0, 1]]: |(0, 2; -2, 0)| / 2 = sqrt 2 over sqrt 6; scaled by
    0.1 the same; symmetric 0; zero NaN; [[0, 0], [3, 0]]: 3 sqrt(2) / 2 over 3.  3D [[1, 2, 0], [0, 1, 0], [0, 0, 1]]: sqrt 2 over sqrt 7."""
    two = np.array([[[1.0, 2.0], [0.0, 1.0]], [[0.1, 0.2], [0.0, 0.1]], T1, Z, [[0.0, 0.0], [3.0, 0.0]]])
    r = st.antisymmetric_ratio(two)
    np.testing.assert_allclose(r[[0, 1, 2, 4]], [1 / math.sqrt(3), 1 / math.sqrt(3), 0.0, math.sqrt(0.5)], atol=1e-15)
    assert np.isnan(r[3])
    three = np.zeros((5, 3, 3))
    three[0] = [[1, 2, 0], [0, 1, 0], [0, 0, 1]]
    three[1] = 0.01 * three[0]
    three[2] = np.diag([1.0, 2.0, 3.0])
    three[4] = [[1, 0, 2], [0, 1, 0], [0, 0, 1]]  # the antisymmetric part in xz: sqrt 2 over sqrt 7 too
    r3 = st.antisymmetric_ratio(three)
    np.testing.assert_allclose(
        r3[[0, 1, 2, 4]], [math.sqrt(2 / 7), math.sqrt(2 / 7), 0.0, math.sqrt(2 / 7)], atol=1e-15
    )
    assert np.isnan(r3[3])


U = {  # unsymmetrised 2D: (sigma1, sigma2, minor axis) by hand
    "upper": ([[-2.0, 1.0], [0.0, -1.0]], -1.0, -2.0, (-1.0, 0.0)),  # (A + 2) v = 0: v = (1, 0) -> 180 deg
    "lower": ([[-1.0, 0.0], [1.0, -2.0]], -1.0, -2.0, (0.0, 1.0)),  # v = (0, 1)
    "double": ([[1.0, 1.0], [0.0, 1.0]], 1.0, 1.0, (-1.0, 0.0)),  # disc 0: a real double eigenvalue 1
    "iso": ([[-2.0, 0.0], [0.0, -2.0]], -2.0, -2.0, (0.0, 1.0)),
    "tilted": ([[-3.0, 2.0], [0.5, -1.0]], -2 + R2, -2 - R2, None),  # h^2 + bc = 1 + 1 = 2
    "down": ([[-3.0, -2.0], [-0.5, -1.0]], -2 + R2, -2 - R2, None),  # eigenvector with y < 0 before the flip
    "neg_b": ([[-2.0, -1.0], [0.0, -1.0]], -1.0, -2.0, (-1.0, 0.0)),  # v = (b, 0) = (-1, 0) already at 180 deg
    "pos": ([[-4.0, 10.0], [-0.1, 0.0]], -2 + math.sqrt(3), -2 - math.sqrt(3), None),  # h^2 + bc = 3, v in x, y > 0
    "null_minor": ([[0.0, 0.0], [0.0, 1.0]], 1.0, 0.0, (-1.0, 0.0)),  # sigma2 = 0: no compressive minor
    "tension": ([[0.5, 0.0], [0.0, 1.0]], 1.0, 0.5, (-1.0, 0.0)),
}


def test_principal_unsymmetrised_2d_by_hand(path):
    names = list(U) + ["complex", "zero"]
    sig = np.array([U[n][0] for n in U] + [[[0.0, 1.0], [-1.0, 0.0]], Z])
    pr = st.principal_unsymmetrised_2d(sig, isotropic_tol=0.01)
    for k, n in enumerate(names[:-2]):
        a, s1, s2, ax = U[n]
        assert (pr.sigma1[k], pr.sigma2[k]) == pytest.approx((s1, s2), abs=1e-14), n
        u = pr.minor_axis[k]
        assert u[2] == 0.0 and np.linalg.norm(u[:2]) == pytest.approx(1.0, abs=1e-15)
        assert u[1] > 0 or (u[1] == 0 and u[0] < 0), n
        np.testing.assert_allclose(np.array(a) @ u[:2], s2 * u[:2], atol=1e-14)
        if ax is not None:
            np.testing.assert_allclose(u[:2], ax, atol=1e-15)
        assert pr.has_minor[k] == (s2 < 0) and not pr.complex_pair[k] and not pr.zero[k]
    c, z = len(names) - 2, len(names) - 1
    assert pr.complex_pair[c] and np.isnan([pr.sigma1[c], pr.sigma2[c], pr.A[c]]).all()
    assert np.isnan(pr.minor_axis[c]).all() and not pr.has_minor[c]
    assert pr.zero[z] and pr.sigma1[z] == 0.0 and pr.sigma2[z] == 0.0 and np.isnan(pr.minor_axis[z]).all()
    assert not pr.has_minor[z] and not pr.complex_pair[z]
    np.testing.assert_array_equal(pr.zero, [False] * (len(names) - 1) + [True])
    assert pr.near_isotropic[names.index("iso")] and pr.near_isotropic[names.index("double")]
    assert not pr.near_isotropic[names.index("upper")]
    # |(-1) - (-4)| = 3 <= 0.7 (1 + 4): near-isotropic at tolerance 0.7, not at the default 0.01
    assert list(st.principal_unsymmetrised_2d(np.array([T2]), isotropic_tol=0.7).near_isotropic) == [True]
    assert st.principal_unsymmetrised_2d(sig).A is None
    # the dispatcher, 2D: '3d' takes sigma1 = max(in-plane sigma1, 0)
    d3 = st.principal(sig, "unsymmetrised", "3d", isotropic_tol=0.01)
    assert d3.sigma1[names.index("upper")] == 0.0 and d3.sigma1[names.index("double")] == 1.0
    assert d3.A[names.index("upper")] == -1.0 and np.isnan(d3.sigma1[c])
    ip = st.principal(sig, "unsymmetrised", isotropic_tol=0.01)
    assert ip.A[names.index("upper")] == pytest.approx((-1 + 2) / (-1 - 2))
    assert st.principal(sig, "unsymmetrised").A is None


def test_principal_symmetric_2d_dispatcher(path):
    sig = np.array([T1, Z, T2])
    d3 = st.principal(sig, sigma1="3d", isotropic_tol=0.01)
    np.testing.assert_array_equal(d3.sigma1, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(d3.A[[0, 2]], [-1.0, -1.0])
    ip = st.principal(sig, isotropic_tol=0.01)
    assert ip.A[2] == pytest.approx((-1 + 4) / (-1 - 4))
    assert not ip.complex_pair.any() and ip.complex_pair.shape == (3,)
    assert st.principal(sig, sigma1="3d").A is None


def test_principal_refuses_unknown_conventions():
    sig = np.array([T1])
    with pytest.raises(ValueError, match=r"^unknown tensor convention 'x'; choose one of symmetric, unsymmetrised$"):
        st.principal(sig, "x")
    with pytest.raises(ValueError, match=r"^unknown sigma1 rule 'y'; choose one of in-plane, 3d$"):
        st.principal(sig, sigma1="y")


def test_principal_unsymmetrised_3d_by_hand():
    """Upper-triangular 3x3 tensors: eigenvalues on the diagonal.  diag(-3, -1, 0) + an off-diagonal 1: minor -3
    with axis x, in-plane sigma1 -1, '3d' sigma1 0 (the z eigenvalue); the rotation block [[0, 1], [-1, 0]]
    (eigenvalues +-i) with zz -1 is a complex pair: minor -1, no real sigma1 in the plane."""
    a = np.array([[-3.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 0.0]])
    b = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    sig = np.array([a, b, 2 * a])
    ip = st.principal(sig, "unsymmetrised", isotropic_tol=0.01)
    d3 = st.principal(sig, "unsymmetrised", "3d", isotropic_tol=0.01)
    assert ip.sigma2[0] == pytest.approx(-3.0) and ip.sigma1[0] == pytest.approx(-1.0)
    assert d3.sigma1[0] == pytest.approx(0.0, abs=1e-15) and d3.sigma1[2] == pytest.approx(0.0, abs=1e-15)
    assert ip.sigma1[2] == pytest.approx(-2.0) and ip.sigma2[2] == pytest.approx(-6.0)
    np.testing.assert_allclose(np.abs(ip.minor_axis[0]), [1.0, 0.0, 0.0], atol=1e-15)
    assert list(ip.complex_pair) == [False, True, False]
    # 'real' is judged against each tensor's own scale: b stays complex next to a tensor 1e10 larger
    assert list(st.principal(np.array([b, 1e10 * a]), "unsymmetrised").complex_pair) == [True, False]
    assert st.principal_general(sig).sigma1.dtype == np.float64
    assert ip.sigma2[1] == pytest.approx(-1.0) and np.isnan(ip.sigma1[1]) and d3.sigma1[1] == pytest.approx(-1.0)
    assert ip.A[0] == pytest.approx((-1 + 3) / (-1 - 3)) and d3.A[0] == pytest.approx(-1.0)
    assert list(ip.near_isotropic) == [False, True, False]  # b: largest = smallest real eigenvalue, -1
    assert st.principal(sig, "unsymmetrised").A is None and st.principal(sig, "unsymmetrised").near_isotropic is None


def test_volume_conventions():
    """pi R^2 and 4/3 pi R^3; an integer radius of 3e6 (e.g. micrometres) must not overflow R^3 in int64."""
    np.testing.assert_allclose(st.volume([1.0, 2.0], "disk"), [math.pi, 4 * math.pi], rtol=1e-15)
    assert st.volume(np.array([3_000_000]), "sphere")[0] == pytest.approx(4 / 3 * math.pi * 2.7e19, rel=1e-15)
    assert st.volume(np.array([3_000_000_000]), "disk")[0] == pytest.approx(math.pi * 9e18, rel=1e-15)
    with pytest.raises(ValueError, match=r"^unknown volume convention 'cube'$"):
        st.volume([1.0], "cube")


def test_accumulate_stress_2d_by_hand(path):
    """Two disks of radius 1 (area pi) touching along x, force (-2, 1) on disk 0 (on disk 1 the opposite); a
    third disk without contacts (volume 0: 0/0, NaN, quietly).  sigma_0 = f (x) r / v with r = (1, 0):
    [[-2, 0], [1, 0]] / pi; disk 1: -f (x) (-1, 0): the same."""
    idx_i, idx_j = np.array([0]), np.array([1])
    f = np.array([[-2.0, 1.0]])
    n = np.array([[1.0, 0.0]])
    vol = np.array([math.pi, math.pi, 0.0])
    want = np.array([[-2.0, 0.0], [1.0, 0.0]]) / math.pi
    for sig in (
        st.accumulate_stress(3, idx_i, idx_j, f, n, -n, vol, 2),
        st.accumulate_stress(3, idx_i, idx_j, f, None, None, vol, 2, normal=n, radius=np.ones(3)),
    ):
        assert sig.shape == (3, 2, 2)
        np.testing.assert_allclose(sig[0], want, rtol=1e-15)
        np.testing.assert_allclose(sig[1], want, rtol=1e-15)
        assert np.isnan(sig[2]).all()
    sig, loaded = st.accumulate_stress(3, idx_i, idx_j, f, n, -n, vol, 2, count_loaded=True)
    np.testing.assert_array_equal(loaded, [1, 1, 0])
    f3, n3 = np.array([[-2.0, 1.0, 0.0]]), np.array([[1.0, 0.0, 0.0]])
    sig3, loaded3 = st.accumulate_stress(3, idx_i, idx_j, f3, None, None, vol, 2, True, normal=n3, radius=np.ones(3))
    np.testing.assert_allclose(sig3[0], want, rtol=1e-15)
    np.testing.assert_array_equal(loaded3, [1, 1, 0])
    msg = r"^give both lever arms, or neither together with normal and radius \(R n levers\)$"
    with pytest.raises(ValueError, match=msg):
        st.accumulate_stress(3, idx_i, idx_j, f, None, None, vol, 2, normal=n)
    with pytest.raises(ValueError, match=msg):
        st.accumulate_stress(3, idx_i, idx_j, f, None, None, vol, 2, radius=np.ones(3))
    with pytest.raises(ValueError, match=msg):
        st.accumulate_stress(3, idx_i, idx_j, f, n, None, vol, 2, normal=n, radius=np.ones(3))


def test_axis_shift_by_hand():
    """1 - |cos| between the symmetric part's minor axis and the tensor's own: T5 = [[-3, 2], [0, -1]] has the
    right eigenvector (1, 0) of -3 and its symmetric part T1 the axis (-1, sqrt 2 - 1)/|.|, so the shift is
    1 - 1/sqrt(4 - 2 sqrt 2); a symmetric tensor 0; the rotation block (complex pair) NaN; diag(-1, -4): the
    lower entry's axis y, shift 0."""
    sig = np.array([T5, T1, [[0.0, 1.0], [-1.0, 0.0]], T2])
    s = st.axis_shift_from_symmetrising(sig)
    assert s[0] == pytest.approx(1 - 1 / math.sqrt(4 - 2 * R2), abs=1e-15)
    assert s[1] == pytest.approx(0.0, abs=1e-15) and np.isnan(s[2]) and s[3] == 0.0
    axis = st.principal_symmetric(sig).minor_axis
    np.testing.assert_array_equal(st.axis_shift_from_symmetrising(sig, axis), s)
    three = np.array([_block(T5, -0.5), _block(T1, -0.5)])
    # a 3D minor axis along z (diag(-1, -2, -5)): the shift is 0, not the in-plane block's
    assert st.axis_shift_from_symmetrising(np.array([np.diag([-1.0, -2.0, -5.0])]))[0] == 0.0
    s3 = st.axis_shift_from_symmetrising(three)
    np.testing.assert_allclose(s3, [1 - 1 / math.sqrt(4 - 2 * R2), 0.0], atol=1e-15)
