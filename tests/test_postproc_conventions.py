"""The principal-stress conventions (--tensor, --sigma1) and the study that uses them.

Expected values are hand calculations: a single sliding contact, a monolayer grain with two
compressive eigenvalues, a grain whose unsymmetrised tensor has a complex eigenvalue pair,
a funnel of known area fraction, a stress series of known mean.  The peer check holds every
sigma1 rule against the Force Chain Finder's own principal stresses."""

import json
import math
import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).parent / "fixtures" / "postproc"))
import cases  # noqa: E402

from postproc import angles, scene, stress  # noqa: E402
from postproc.pipeline import Options, analyse  # noqa: E402

PHI = math.atan(0.5)  # a contact sliding at mu = 0.5
R = 0.5


def sliding_contact_tensor():
    """One contact on a disk of radius R at n = +x, force on the disk pointing inward at PHI to -n
    (tangential part +y), lever R n; sigma = f (x) r / (pi R^2), (1, 2, 2)."""
    f = np.array([-math.cos(PHI), math.sin(PHI)])
    r = np.array([R, 0.0])
    return (np.outer(f, r) / (math.pi * R * R))[None]


def beta_of(pr):
    return float(angles.line_angle_2d(np.array([1.0]), np.array([0.0]), pr.minor_axis[:, 0], pr.minor_axis[:, 1])[0])


def test_sliding_contact_symmetric_part_bisects_force_and_normal():
    """Reason: the symmetric part of f (x) r has its minor axis halfway between -n and f
    (beta = -phi/2) and A = -1/cos(phi) < -1 (tensile sigma1)."""
    pr = stress.principal(sliding_contact_tensor(), "symmetric", "in-plane", 1e-2)
    assert beta_of(pr) == pytest.approx(-math.degrees(PHI) / 2, abs=1e-12)
    assert pr.A[0] == pytest.approx(-1.0 / math.cos(PHI), rel=1e-14)
    assert pr.sigma1[0] > 0


def test_sliding_contact_unsymmetrised_minor_along_the_force():
    """Reason: f (x) r is rank one with right eigenvector f: the minor axis lies along the force
    (beta = -phi), the other eigenvalue is exactly 0, so A = -1 exactly."""
    pr = stress.principal(sliding_contact_tensor(), "unsymmetrised", "in-plane", 1e-2)
    assert beta_of(pr) == pytest.approx(-math.degrees(PHI), abs=1e-12)
    assert pr.sigma1[0] == 0.0 and pr.A[0] == -1.0
    assert pr.sigma2[0] == pytest.approx(-R * math.cos(PHI) / (math.pi * R * R), rel=1e-14)


@pytest.mark.parametrize("tensor", ["symmetric", "unsymmetrised"])
def test_sigma1_rules_on_a_monolayer_grain(tensor):
    """Reason: two compressive in-plane eigenvalues -3 and -1: in-plane sigma1 = -1 gives
    A = 2/-4 = -0.5; the 3x3 tensor of a monolayer has a third eigenvalue 0, so '3d' takes
    sigma1 = 0 and A = -1 exactly.  A tensile eigenvalue (+1) is sigma1 under both rules
    (A = 4/-2 = -2).  The same in dim 3 with a zero z row and column."""
    two = np.array([[[-3.0, 0.0], [0.0, -1.0]], [[-3.0, 0.0], [0.0, 1.0]]])
    three = np.zeros((2, 3, 3))
    three[:, :2, :2] = two
    rot = np.array([[math.cos(0.3), -math.sin(0.3)], [math.sin(0.3), math.cos(0.3)]])
    two_rot = rot @ two @ rot.T  # not diagonal: the rules must not depend on axes
    for sig in (two, two_rot, three):
        inplane = stress.principal(sig, tensor, "in-plane", 1e-2)
        flat = stress.principal(sig, tensor, "3d", 1e-2)
        np.testing.assert_allclose(inplane.sigma1, [-1.0, 1.0], atol=1e-12)
        np.testing.assert_allclose(inplane.A, [-0.5, -2.0], rtol=1e-12)
        np.testing.assert_allclose(flat.sigma1, [0.0, 1.0], atol=1e-12)
        np.testing.assert_allclose(flat.A, [-1.0, -2.0], rtol=1e-12)
        np.testing.assert_allclose(flat.sigma2, [-3.0, -3.0], rtol=1e-12)
        assert not flat.near_isotropic.any() and not inplane.near_isotropic.any()


def test_complex_pair_flagged_in_2d():
    """Reason: [[-1, 2], [-2, -1]] has eigenvalues -1 +- 2i: no principal axes; the symmetric
    part (-1 times the identity) has real ones."""
    sig = np.array([[[-1.0, 2.0], [-2.0, -1.0]]])
    pr = stress.principal(sig, "unsymmetrised", "in-plane", 1e-2)
    assert pr.complex_pair[0] and not pr.has_minor[0]
    assert np.isnan(pr.sigma1[0]) and np.isnan(pr.A[0]) and np.isnan(pr.minor_axis[0]).all()
    sym = stress.principal(sig, "symmetric", "in-plane", 1e-2)
    assert not sym.complex_pair[0] and sym.sigma2[0] == -1.0 and sym.near_isotropic[0]


def spinning_grain_case():
    """A grain at the origin pushed by four neighbours at +-x, +-y with normal part a = 2 and
    tangential part t = 1, all turning it the same way, so sigma = (2R/v)[[-a, -t], [t, -a]]
    (eigenvalues -a +- i t); plus a straight chain of 6 far away (4 stressed grains)."""
    a, t = 2.0, 1.0
    normals = np.array([[1, 0], [-1, 0], [0, 1], [0, -1]], float)
    tangents = np.c_[-normals[:, 1], normals[:, 0]]  # n rotated by +90 deg
    pos = np.vstack([[0, 0], (2 * R - 1e-3) * normals])
    force = -a * normals + t * tangents
    pairs = np.c_[np.zeros(4, int), np.arange(1, 5)]
    cpos, _, cpairs, cforce = cases.straight_chain(6)
    pos = np.vstack([pos, cpos[:, :2] + [0.0, 20.0]])
    pairs = np.vstack([pairs, cpairs + 5])
    force = np.vstack([np.c_[force, np.zeros(4)], cforce])
    return pos, R, pairs, force


@pytest.mark.parametrize("tensor,n_A,n_complex", [("unsymmetrised", 4, 1), ("symmetric", 5, 0)])
def test_complex_pair_counted_and_excluded_never_nan(tmp_path, tensor, n_A, n_complex):
    """Reason: through the whole analysis the spinning grain is counted as a complex pair and left
    out of P(A) under the unsymmetrised tensor (4 chain grains remain), kept (A = 0, isotropic)
    under the symmetric one; summary.json is valid JSON without NaN, cdfs.csv has no NaN."""
    p, at = cases.write_case(tmp_path / "c", *spinning_grain_case())
    out = tmp_path / "out"
    s = analyse([p], [at], out, Options(layout="liggghts", dim=2, tensor=tensor, n_boot=20))
    assert s["counts"]["complex_pairs"] == n_complex
    assert s["conventions"]["tensor"] == tensor
    assert s["quantities"]["A"]["n"] == n_A
    text = (out / "summary.json").read_text()
    json.loads(text, parse_constant=lambda c: pytest.fail(f"summary.json holds {c}"))
    table = pd.read_csv(out / "cdfs.csv")
    assert not table[["cdf", "lo", "hi"]].isna().any().any()
    grain = pd.read_parquet(out / "particles.parquet").set_index("id").loc[1]
    assert np.isnan(grain["A"]) == (tensor == "unsymmetrised")


def test_options_refuse_unknown_conventions():
    """Reason: a misspelt convention or a pile without its funnel is named before any work."""
    with pytest.raises(ValueError, match="--tensor"):
        Options(tensor="symmetrical").resolved()
    with pytest.raises(ValueError, match="--sigma1"):
        Options(sigma1="3D").resolved()
    with pytest.raises(ValueError, match="--pile-phi needs the funnel"):
        Options(pile_phi=0.7).resolved()
    with pytest.raises(ValueError, match="--min-contacts"):
        Options(min_contacts=0).resolved()
    with pytest.raises(ValueError, match="--mu"):
        Options(mu=float("nan")).resolved()


def test_fcf_layout_keeps_the_tools_conventions():
    """Reason: --layout fcf is the named combination unsymmetrised + 3d, others stay symmetric."""
    fcf, plain = Options(layout="fcf").resolved(), Options(layout="lammps").resolved()
    assert (fcf.tensor, fcf.sigma1, fcf.dim, fcf.volume) == ("unsymmetrised", "3d", 3, "sphere")
    assert (plain.tensor, plain.sigma1) == ("symmetric", "in-plane")


def test_pile_surface_of_a_hand_filled_channel():
    """Reason: a straight channel (psi = 90) 10 wide, 5 d_p bins of area 50: 50 grains of area
    pi/4 give phi = 0.785, 20 give 0.314.  Bins dense, dense, loose, dense: the pile ends at the
    top of the second bin, 10 above the outlet at y = 3."""
    funnel = scene.Funnel(outlet_y=3.0, psi_deg=90.0, opening=10.0, wall_top_y=100.0)
    counts = [50, 50, 20, 50]
    y = np.concatenate([3.0 + 5 * k + np.linspace(0.1, 4.9, c) for k, c in enumerate(counts)])
    radius = np.full(len(y), 0.5)
    assert scene.pile_surface(y, radius, funnel, 0.7, box_width=40.0) == pytest.approx(13.0)
    assert scene.pile_surface(y, radius, funnel, 0.3, box_width=40.0) == pytest.approx(23.0)
    assert scene.pile_surface(y, radius, funnel, 0.8, box_width=40.0) == pytest.approx(3.0)


def test_funnel_width_of_an_inclined_wall():
    """Reason: at psi = 45 the funnel widens by 2 per unit height; the box width caps it."""
    funnel = scene.Funnel(0.0, 45.0, 30.0, 90.0)
    np.testing.assert_allclose(
        funnel.width(np.array([1.0, 10.0, 60.0, -1.0, 95.0]), 120.0), [32.0, 50.0, 120.0, 120.0, 120.0]
    )


def test_shear_state_mean_pressure_and_inertial_number(tmp_path):
    """Reason: LAMMPS rows every 1000 steps from the start of the shear, transient 2000 steps:
    the rows ending at 3000 and 4000 are sampled (P = 100, 300 -> 200); I = gdot sqrt((4/pi)/P)."""
    rows = [
        (1000, 0, 0, 0, 0, 0, 10, 10),
        (2000, 0, 0, 0, 0, 0, 50, 50),
        (3000, 0, 0, 0, 0, 0, 90, 110),
        (4000, 0, 0, 0, 0, 0, 300, 300),
    ]
    (tmp_path / "stress.txt").write_text(
        "# step strain phi Pc_xx Pc_yy Pc_xy P_xx P_yy\n" + "\n".join(" ".join(map(str, r)) for r in rows) + "\n"
    )
    (tmp_path / "meta.json").write_text(
        json.dumps({"engine": "lammps", "variables": {"steps_transient": "2000"}, "deck_meta": {"gdot": 0.01}})
    )
    st = scene.shear_state(tmp_path)
    assert st["rows"] == 2 and st["pressure_2d"] == pytest.approx(200.0)
    assert st["inertial_number"] == pytest.approx(0.01 * math.sqrt(4 / math.pi / 200.0))


PEER = Path(os.environ.get("POSTPROC_PEER_DIR", Path(__file__).resolve().parent / "fixtures" / "peer"))


@pytest.mark.parametrize("rule", ["3d", "in-plane"])
@pytest.mark.parametrize("T", [500, 2000])
def test_sigma1_rules_match_the_tools_principal_stresses(rule, T):
    """Reason: the tool prints its three principal stresses and directions: '3d' must equal its
    largest, 'in-plane' the largest in-plane one other than the minor, for every chain member
    (6 printed digits: 2e-5 of the minor stress); minor stress and chains stay the tool's."""
    from postproc.peer import compare_with_fcf

    c = PEER / "compression_2d"
    r = compare_with_fcf(
        str(c / f"post/pair{T}.txt"),
        str(c / f"post/compress{T}.liggghts"),
        str(c / "alpha_pi_2" / f"forceChains_{T}.csv"),
        90.0,
        sigma1=rule,
    )
    assert r["jaccard"] == 1.0 and r["n_tool"] > 0
    assert r["max_rel_minor_stress"] <= 2e-5
    assert r["max_sigma1_error"] <= 2e-5 and r["sigma1_undefined_mismatch"] == 0


def chain_and_dimer_case():
    """A straight chain of 7 (5 inner grains with 2 contacts, 2 loaders with 1) and, far away, a
    dimer (two grains pressed together, one contact each): 9 grains, 7 contacts."""
    pos, _, pairs, force = cases.straight_chain(7)
    dimer = np.array([[0.0, 30.0, 0.0], [2 * R - 1e-3, 30.0, 0.0]])
    pos = np.vstack([pos, dimer])
    pairs = np.vstack([pairs, [[7, 8]]])
    force = np.vstack([force, [[-5.0, 0.0, 0.0]]])
    return pos, R, pairs, force


@pytest.mark.parametrize(
    "sample,min_contacts,n_A,n_alpha",
    [
        ("stressed", 2, 5, 4),  # the 5 inner grains; the 4 contacts between two of them
        ("stressed", 1, 9, 7),  # every loaded grain and every contact
        ("chains", 1, 7, 6),  # the chain of 7 and its 6 contacts; the dimer is a cluster of 2
        ("chains", 2, 5, 4),  # the 5 inner grains form the chain
    ],
)
def test_sample_chains_counts_the_chain_members(tmp_path, sample, min_contacts, n_A, n_alpha):
    """Reason: the statistics' sample under --sample and --min-contacts, counted by hand."""
    p, at = cases.write_case(tmp_path / "c", *chain_and_dimer_case())
    s = analyse(
        [p],
        [at],
        tmp_path / "out",
        Options(
            layout="liggghts",
            dim=2,
            sample=sample,
            min_contacts=min_contacts,
            tensor="unsymmetrised",
            sigma1="3d",
            n_boot=20,
        ),
    )
    assert s["quantities"]["A"]["n"] == n_A
    assert s["quantities"]["alpha"]["n"] == n_alpha
    assert s["conventions"]["sample"] == sample


def test_alpha_sample_split_by_the_fewest_contacts(tmp_path):
    """Reason: in the chain-and-dimer case under --sample stressed --min-contacts 1, the 7
    contacts split by the smaller contact count of their two grains: the dimer's and the two
    loaders' (1 contact) = 3, the inner ones (2 and 2) = 4 (2 or more), none with 3 or more."""
    p, at = cases.write_case(tmp_path / "c", *chain_and_dimer_case())
    s = analyse([p], [at], tmp_path / "out", Options(layout="liggghts", dim=2, min_contacts=1, n_boot=20))
    split = s["quantities"]["alpha"]["by_fewest_contacts"]
    assert {k: v["n"] for k, v in split.items()} == {"1": 3, "2+": 4, "3+": 0}
