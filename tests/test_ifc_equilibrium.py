"""Single-disk statements of the paper (section Results, Fig. 2) checked on the IFC solver."""

import numpy as np
import pytest
from scipy.optimize import brentq

from ifc import constraints as cs
from ifc import equilibrium as eq


@pytest.fixture
def random_configs():
    """Seeded random (theta2, theta3) inside the equilibrium triangle, away from singular lines."""
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0, 360, size=(4000, 2)), axis=1)
    keep = np.abs(np.sin(np.deg2rad(t[:, 1] - t[:, 0]))) > 1e-3
    return t[keep, 0], t[keep, 1]


def test_isotropic_point_120_240():
    st = eq.solve_disk(120.0, 240.0)
    assert st.status == eq.ISOTROPIC
    assert st.A == 0.0 and np.isnan(st.beta)
    sigma = eq.principal_stress_tensor(120.0, 240.0)
    np.testing.assert_allclose(sigma, sigma[0, 0] * np.eye(2), atol=1e-12)
    assert sigma[0, 0] < 0  # compressive


def test_hexagon_edges_in_line_contact_beta0_A_minus1():
    t = np.linspace(61, 120, 30)  # lower edge theta3 = 180 inside the hexagon
    st = eq.solve_disk(t, 180.0)
    np.testing.assert_allclose(st.beta, 0.0, atol=1e-9)
    np.testing.assert_allclose(st.A, -1.0, atol=1e-12)
    np.testing.assert_allclose(st.sigma1, 0.0, atol=1e-12)
    t = np.linspace(240, 299, 30)  # right edge theta2 = 180
    st = eq.solve_disk(180.0, t)
    np.testing.assert_allclose(st.beta, 0.0, atol=1e-9)
    np.testing.assert_allclose(st.A, -1.0, atol=1e-12)


def test_reflection_symmetry(random_configs):
    t2, t3 = random_configs
    a, b = eq.solve_disk(t2, t3), eq.solve_disk(360 - t3, 360 - t2)
    np.testing.assert_allclose(a.A, b.A, atol=1e-9)
    # beta antisymmetric as an axis: beta_b = -beta_a (mod 180)
    d = np.mod(a.beta + b.beta + 90.0, 180.0) - 90.0
    np.testing.assert_allclose(d, 0.0, atol=1e-6)
    away = np.abs(np.abs(a.beta) - 90) > 1e-6
    np.testing.assert_allclose(a.beta[away], -b.beta[away], atol=1e-6)


def test_beta_jumps_minus90_to_90_across_symmetry_line():
    t2 = np.array([92.0, 100.0, 110.0, 119.0])  # segment 90 < theta2 < 120 of the line (X < 0)
    eps = 1e-4
    below = eq.solve_disk(t2, 360 - t2 - eps).beta
    above = eq.solve_disk(t2, 360 - t2 + eps).beta
    assert np.all(np.abs(np.abs(below) - 90) < 0.1) and np.all(np.abs(np.abs(above) - 90) < 0.1)
    assert np.all(np.sign(below) == -np.sign(above))
    # elsewhere on the line (theta2 < 90 or > 120) beta = 0 and is continuous
    t2 = np.array([10.0, 45.0, 85.0, 130.0, 150.0, 170.0])
    on = eq.solve_disk(t2, 360.0 - t2)
    np.testing.assert_allclose(on.beta, 0.0, atol=1e-6)


def test_pm45_on_curves_X_equals_zero():
    """On 1 + F2 cos2theta2 + F3 cos2theta3 = 0 the sigma_2 axis is at exactly +-45; the paper's
    one-argument arctan of tan 2gamma jumps from -45 to +45 there, the true axis is continuous."""
    X = lambda t3, t2: eq.solve_disk(t2, t3).X  # noqa: E731
    hits = 0
    for t2 in (30.0, 60.0, 90.0):
        grid = np.linspace(t2 + 1, 359, 2000)
        x = eq.solve_disk(t2, grid).X
        for i in np.flatnonzero(np.sign(x[:-1]) * np.sign(x[1:]) < 0):
            if abs(np.sin(np.deg2rad(grid[i] - t2))) < 0.05:
                continue  # sign change through the singular line
            r = brentq(X, grid[i], grid[i + 1], args=(t2,), xtol=1e-12)
            st = eq.solve_disk(t2, r)
            assert abs(abs(st.beta) - 45.0) < 1e-6
            lo, hi = eq.solve_disk(t2, r - 1e-5), eq.solve_disk(t2, r + 1e-5)
            single = lambda s: 0.5 * np.degrees(np.arctan(s.Y / s.X))  # noqa: E731
            assert abs(single(lo) - single(hi)) > 89.9  # arctan branch jumps by 90
            assert abs(lo.beta - hi.beta) < 1e-2  # sigma_2 axis is continuous
            hits += 1
    assert hits >= 3


def test_single_arctan_wrong_axis_where_X_negative(random_configs):
    t2, t3 = random_configs
    st = eq.solve_disk(t2, t3)
    ok = st.status == eq.OK
    single = 0.5 * np.degrees(np.arctan(st.Y / st.X))
    wrong = np.abs(np.mod(single - st.beta + 90, 180) - 90) > 1e-6
    np.testing.assert_array_equal(wrong[ok], (st.X < 0)[ok])
    assert 0.15 < np.mean(wrong[ok]) < 0.35  # "roughly a quarter"


def test_A_reaches_pm2_under_angles_and_tends_to_pm3_under_none():
    assert eq.solve_disk(60.0, 120.0).A == pytest.approx(-2.0, abs=1e-12)
    assert eq.solve_disk(60.0, 300.0).A == pytest.approx(2.0, abs=1e-12)
    conf = cs.configurations(1.0, "nodes")
    ok = conf.state.A_ok
    ang = cs.standard_sets()["angles"].angle_mask(conf.theta2, conf.theta3) & ok
    assert np.max(np.abs(conf.state.A[ang])) == pytest.approx(2.0, abs=1e-9)
    allA = np.abs(conf.state.A[ok])
    assert 2.99 < allA.max() < 3.0
    # approaches 3 towards the vertex (0, 0)
    vals = [abs(eq.solve_disk(e, 2 * e).A) for e in (1.0, 0.1, 0.01)]
    assert vals[0] < vals[1] < vals[2] < 3.0 and 3.0 - vals[2] < 1e-3


def test_negative_c_swap_rule_matches_direct_computation(random_configs):
    t2, t3 = random_configs
    pos, neg = eq.solve_disk(t2, t3, 1.0), eq.solve_disk(t2, t3, -1.0)
    b_rule, A_rule = eq.swap_for_negative_c(pos.beta, pos.A)
    np.testing.assert_allclose(neg.A, -pos.A, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(A_rule, neg.A, rtol=1e-12, atol=1e-12)
    d = np.mod(b_rule - neg.beta + 90, 180) - 90
    np.testing.assert_allclose(d, 0.0, atol=1e-6)
    # scale invariance for c > 0
    s3 = eq.solve_disk(t2, t3, 3.7)
    np.testing.assert_allclose(s3.A, pos.A, atol=1e-12)
    np.testing.assert_allclose(s3.beta, pos.beta, atol=1e-6)
    # beta = 0 is assigned +90 by the rule
    assert eq.swap_for_negative_c(np.array([0.0]), np.array([0.0]))[0][0] == 90.0


def test_forces_inward_exactly_on_red_region():
    conf = cs.configurations(2.0, "nodes")
    st = conf.state
    defined = st.status != eq.SINGULAR
    inward = (st.F2 >= -1e-12) & (st.F3 >= -1e-12)
    t2, t3 = conf.theta2, conf.theta3
    red = (t2 >= 0) & (t2 <= 180) & (t3 >= 180) & (t3 <= t2 + 180)
    np.testing.assert_array_equal(inward[defined], red[defined])
    fmask = cs.standard_sets()["forces"].force_mask(st.F2, st.F3, 1)
    np.testing.assert_array_equal(fmask[defined], red[defined])


def test_force_balance_and_eigen_solution_to_roundoff(random_configs):
    t2, t3 = random_configs
    rng = np.random.default_rng(2)
    c = rng.uniform(-3, 3, t2.size)
    body = (rng.normal(size=t2.size), rng.normal(size=t2.size))
    F2, F3, _ = eq.solve_forces(t2, t3, c, body)
    n = lambda t: np.stack([np.cos(np.deg2rad(t)), np.sin(np.deg2rad(t))], -1)  # noqa: E731
    total = -(c[:, None] * n(0 * t2) + F2[:, None] * n(t2) + F3[:, None] * n(t3)) + np.stack(body, -1)
    scale = np.abs(c) + np.abs(F2) + np.abs(F3) + 1
    assert np.max(np.abs(total) / scale[:, None]) < 1e-12
    st = eq.solve_disk(t2, t3, 1.0)
    sig = eq.principal_stress_tensor(t2, t3, 1.0)
    w, v = np.linalg.eigh(sig)
    np.testing.assert_allclose(w[:, 0], st.sigma2, atol=1e-10 * np.abs(w).max())
    np.testing.assert_allclose(w[:, 1], st.sigma1, atol=1e-10 * np.abs(w).max())
    ok = st.status == eq.OK
    axis = np.degrees(np.arctan2(v[:, 1, 0], v[:, 0, 0]))  # eigenvector of sigma_2
    d = np.mod(axis - st.beta + 90, 180) - 90
    np.testing.assert_allclose(d[ok], 0.0, atol=1e-5)


def test_degenerate_points_flagged_not_nan_downstream():
    st = eq.solve_disk(np.array([0.0, 30.0, 10.0, 100.0]), np.array([90.0, 360.0, 10.0, 280.0]))
    assert list(st.status) == [eq.ZERO_STRESS, eq.ZERO_STRESS, eq.SINGULAR, eq.SINGULAR]
