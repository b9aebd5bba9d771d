"""postproc.chains and postproc.angles, function by function, on hand-made contact sets and axes."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from postproc import angles, chains, kernels

# 8 particles: a 3-chain {0, 1, 2}, a pair {3, 4} (below the minimum size) and a 3-chain {5, 6, 7}
I = np.array([0, 1, 3, 5, 6])
J = np.array([1, 2, 4, 6, 7])


def test_qualifying_contacts_forward_backward_rule():
    """Reason: both ends must be stressed; with alpha_max < 90 a contact qualifies iff alpha < alpha_max
    strictly (NaN never does); with alpha_max >= 90 every contact between stressed particles does."""
    i, j = np.array([0, 0, 0, 0, 1]), np.array([1, 1, 1, 1, 2])
    alpha = np.array([10.0, 30.0, 29.999, np.nan, 5.0])
    stressed = np.array([True, True, False])
    q = chains.qualifying_contacts(i, j, alpha, stressed, 30.0)
    assert q.tolist() == [True, False, True, False, False]
    q90 = chains.qualifying_contacts(i, j, alpha, stressed, 90.0)
    assert q90.tolist() == [True, True, True, True, False]
    assert chains.qualifying_contacts(i, j, alpha, stressed, 120.0).tolist() == q90.tolist()


def test_above_mean_keeps_contacts_between_strong_particles_only():
    """Reason: |sigma2| of the stressed particles 0, 1, 2 is 1, 2, 6 (particle 3, unstressed, is left out
    of the mean), mean 3: only particle 2 is strictly above it, so only the contact 2-2 qualifies; |sigma2|
    equal to the mean is not above it; with no stressed particle nothing qualifies."""
    i, j = np.array([0, 1, 2, 2]), np.array([1, 2, 3, 2])
    mag = np.array([-1.0, -2.0, -6.0, -9.0])
    stressed = np.array([True, True, True, False])
    alpha = np.zeros(4)
    q = chains.qualifying_contacts(i, j, alpha, stressed, 90.0, minor_stress=mag, above_mean=True)
    assert q.tolist() == [False, False, False, True]
    # equal to the mean is not above it: mags [3, 3, 3] -> mean 3 -> none
    q3 = chains.qualifying_contacts(
        i, j, alpha, stressed, 90.0, minor_stress=np.array([3.0, 3.0, 3.0, 0.0]), above_mean=True
    )
    assert not q3.any()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no mean of an empty selection is taken
        none = chains.qualifying_contacts(i, j, alpha, np.zeros(4, bool), 90.0, minor_stress=mag, above_mean=True)
    assert not none.any()
    # the filter adds to the alpha test, it does not replace it: the strong pair 2-2 at alpha 40 fails alpha_max 30
    q40 = chains.qualifying_contacts(
        i, j, np.array([0.0, 0.0, 0.0, 40.0]), stressed, 30.0, minor_stress=mag, above_mean=True
    )
    assert not q40.any()


def test_find_chains_drops_small_components_and_numbers_by_smallest_id():
    """Reason: components {0,1,2}, {3,4}, {5,6,7}: the pair is dropped (min size 3); ids [50, 10, 20, 30, 40,
    5, 60, 70] number the chain holding id 5 first, then the one holding 10 (and, with min_size 2, the pair
    holding 30 last); without ids the index order numbers {0,1,2} first."""
    q = np.ones(len(I), bool)
    ids = np.array([50, 10, 20, 30, 40, 5, 60, 70])
    ch = chains.find_chains(8, I, J, q, ids)
    assert ch.chain_id.tolist() == [1, 1, 1, -1, -1, 0, 0, 0]
    assert ch.sizes.tolist() == [3, 3] and ch.count == 2 and ch.n_members == 6
    assert ch.qualifies is q
    ch0 = chains.find_chains(8, I, J, q)
    assert ch0.chain_id.tolist() == [0, 0, 0, -1, -1, 1, 1, 1]
    ch2 = chains.find_chains(8, I, J, q, ids, min_size=2)
    assert ch2.chain_id.tolist() == [1, 1, 1, 2, 2, 0, 0, 0] and ch2.sizes.tolist() == [3, 3, 2]


def test_find_chains_uses_only_qualifying_contacts_in_either_direction():
    """Reason: a non-qualifying contact does not join particles; a contact listed j -> i joins them as well
    (weak components); a lone particle is no chain."""
    q = np.array([True, False, True, True, True])
    ch = chains.find_chains(8, I, J, q)
    assert ch.chain_id.tolist() == [-1, -1, -1, -1, -1, 0, 0, 0] and ch.sizes.tolist() == [3]
    rev = chains.find_chains(3, np.array([1, 2]), np.array([0, 1]), np.ones(2, bool))
    assert rev.chain_id.tolist() == [0, 0, 0]
    empty = chains.find_chains(4, np.array([], int), np.array([], int), np.array([], bool))
    assert empty.count == 0 and (empty.chain_id == -1).all() and empty.n_members == 0


def test_chain_numbering_with_ids_not_increasing_along_the_index():
    """Reason: ids decreasing with the index: chains are still numbered by their smallest id (the general
    path): ids [9, 8, 7, 6, 5, 4, 3, 2] -> {5,6,7} (smallest id 2) is chain 0."""
    q = np.ones(len(I), bool)
    ch = chains.find_chains(8, I, J, q, np.arange(9, 1, -1))
    assert ch.chain_id.tolist() == [1, 1, 1, -1, -1, 0, 0, 0]


def test_chain_numbering_when_the_first_id_is_smallest_but_ids_do_not_increase():
    """Reason: ids [1, 50, 60, 65, 20, 30, 40, 70, 80] with chains X = {0, 7, 8}, Y = {1, 2, 3}, Z = {4, 5, 6}:
    numbered by smallest id X (1), Z (20), Y (50), not by first index (X, Y, Z)."""
    ids = np.array([1, 50, 60, 65, 20, 30, 40, 70, 80])
    i, j = np.array([0, 7, 1, 2, 4, 5]), np.array([7, 8, 2, 3, 5, 6])
    ch = chains.find_chains(9, i, j, np.ones(6, bool), ids)
    assert ch.chain_id.tolist() == [0, 2, 2, 2, 1, 1, 1, 0, 0]


# ------------------------------------------------------------------------------ angles ----
@pytest.mark.parametrize(
    "x,want",
    [
        (0.0, 0.0),
        (45.0, 45.0),
        (89.9, 89.9),
        (90.0, -90.0),
        (-90.0, -90.0),
        (135.0, -45.0),
        (-135.0, 45.0),
        (180.0, 0.0),
        (270.0, -90.0),
        (-1.0, -1.0),
    ],
)
def test_wrap_acute_scalar_and_array(x, want):
    """Reason: the signed acute line angle in [-90, 90): hand values, the same for a scalar and an array."""
    assert angles.wrap_acute(x) == pytest.approx(want, abs=1e-12)
    assert angles.wrap_acute(np.array([x]))[0] == pytest.approx(want, abs=1e-12)


def test_wrap_acute_folds_the_rounded_top_end_into_the_range():
    """Reason: for the angle just below -90 (nextafter), y = angle + 90 = -1.4e-14 and y mod 180 rounds to
    180: the result must be folded to -90, inside [-90, 90), for a scalar and an array alike."""
    x = np.nextafter(-90.0, -np.inf)
    assert angles.wrap_acute(x) == -90.0
    assert angles.wrap_acute(np.array([x, 0.0]))[0] == -90.0


def test_line_angle_2d_signs_and_the_perpendicular_case():
    """Reason: from n = +x: an axis at +30 deg -> +30 (counter-clockwise positive), at -30 -> -30, along
    +-y (n . u = 0, also exactly, without a warning) -> -90 (the +90 end is folded), along -x -> 0 (a line,
    not a direction)."""
    n = np.ones(5), np.zeros(5)
    t = np.radians([30.0, -30.0, 90.0, -90.0, 180.0])
    got = angles.line_angle_2d(n[0], n[1], np.cos(t), np.sin(t))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # n . u = 0 exactly divides by zero, silently
        exact = angles.line_angle_2d(np.ones(2), np.zeros(2), np.array([0.0, 0.0]), np.array([1.0, -1.0]))
    np.testing.assert_allclose(exact, [-90.0, -90.0])
    np.testing.assert_allclose(got, [30.0, -30.0, -90.0, -90.0, 0.0], atol=1e-9)


def test_delta_at_exactly_90_is_not_folded():
    """Reason: beta_i + beta_j = 90 exactly gives delta = 90 (the fold is 180 - s for s > 90 only)."""
    n = np.array([[1.0, 0.0]])
    ax = lambda d: np.array([[np.cos(np.radians(d)), np.sin(np.radians(d))]])  # noqa: E731
    bi, bj, d, a = angles.contact_angles_2d(n, ax(45.0), ax(-45.0))
    assert (bi[0], bj[0]) == pytest.approx((45.0, 45.0))
    assert d[0] == pytest.approx(90.0) and a[0] == pytest.approx(45.0)
    bi, bj, d, a = angles.contact_angles_2d(n, ax(-60.0), ax(-30.0))  # beta = -60, 30: |sum| 30
    assert (bi[0], bj[0], d[0], a[0]) == pytest.approx((-60.0, 30.0, 30.0, 60.0))


@pytest.mark.parametrize("compiled", [True, False])
def test_indexed_angles_and_contact_forces(monkeypatch, compiled):
    """Reason: per-particle axes looked up by index; a particle without axes gives NaN beta on its side and
    NaN delta/alpha; fn = -f . n (compressive positive) and ft = |f + fn n| (hand: f = (-3, 4) on i along
    n = +x -> fn 3, ft 4); with and without the compiled loop."""
    if not compiled:
        monkeypatch.setattr(kernels, "available", lambda: False)
    elif not kernels.available():
        pytest.skip("compiled loops not built")
    t = np.radians([20.0, -10.0, 0.0])
    axis = np.c_[np.cos(t), np.sin(t), np.zeros(3)]
    has = np.array([True, True, False])
    i, j = np.array([0, 0]), np.array([1, 2])
    normal = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    force = np.array([[-3.0, 4.0, 0.0], [-1.0, 0.0, 0.0]])
    bi, bj, d, a, fn, ft = angles.contact_angles_2d_indexed(i, j, normal, axis, has, force)
    np.testing.assert_allclose([bi[0], bj[0], d[0], a[0]], [20.0, 10.0, 30.0, 20.0], atol=1e-9)
    assert bi[1] == pytest.approx(20.0) and np.isnan(bj[1]) and np.isnan(d[1]) and np.isnan(a[1])
    np.testing.assert_allclose(fn, [3.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(ft, [4.0, 0.0], atol=1e-12)
    out = angles.contact_angles_2d_indexed(i, j, normal, axis, has)
    assert len(out) == 4


def test_contact_angles_3d_are_unsigned_line_angles():
    """Reason: normal x; axis_i along (1, 1, 0)/sqrt(2) -> beta_i 45; axis_j along -z -> beta_j 90; delta
    between them 90; alpha = max = 90; an axis along -x is 0 from +x (lines, not directions)."""
    n = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    ai = np.array([[1.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]) / np.array([[np.sqrt(2)], [1.0]])
    aj = np.array([[0.0, 0.0, -1.0], [np.cos(0.3), np.sin(0.3), 0.0]])
    bi, bj, d, a = angles.contact_angles_3d(n, ai, aj)
    np.testing.assert_allclose(bi, [45.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(bj, [90.0, np.degrees(0.3)], atol=1e-12)
    np.testing.assert_allclose(d, [90.0, np.degrees(0.3)], atol=1e-12)
    np.testing.assert_allclose(a, [90.0, np.degrees(0.3)], atol=1e-12)
