"""Stability where the methods fail: each failure is caught, with a clear message.

* DEM timestep: the velocity-Verlet amplification of one damped contact (exact analysis: the
  limit is dt = 2/omega_0 undamped, 0.566 t_c with the paper's damping), the decks' static guard
  (dt above dt_max_frac refused unless overridden), a tiny packing run beyond its measured limit
  stops with DECK_FAILED and leaves no output that looks complete, and the two-body collision,
  where no run-time check can fire, creates energy (restitution > 1) beyond ~0.5 t_c -- the reason
  the static guard exists.  Measured limits (benchmarks/speed_accuracy.py --levers stability):
  N=100 packings of both engines run at 0.40 t_c and are stopped at 0.45; the two-body collision
  gains energy (e > 1) from 0.5 t_c in LAMMPS and 0.3 t_c in LIGGGHTS, and no run-time check
  catches that.
* IFC near the singular lines: finite, documented results; histograms converge under refinement.
* Principal axes near isotropic stress: beta is undefined there; the IFC model flags it (status
  'isotropic'), postproc flags |sigma1 - sigma2| <= tol (|sigma1| + |sigma2|)
  (postproc.stress.near_isotropic; summary.json counts.fraction_near_isotropic).
* Corrupt dumps are rejected before any analysis.
Engine runs here are tiny (100 grains, a few thousand steps, ~1 s of CPU each).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from engines import marks, uses

ROOT = Path(__file__).resolve().parent.parent

KN, GN = 1.0e6, 317.0
TC = math.pi / math.sqrt(2 * KN - GN**2 / 4)  # collision time of two m = 1 grains
OMEGA0 = math.sqrt(2 * KN)  # undamped pair frequency (reduced mass 1/2)


# ------------------------------------------------------------------ velocity Verlet, exact ----
def verlet_amplification(omega_dt: float, zeta: float) -> np.ndarray:
    """One velocity-Verlet step (LAMMPS/LIGGGHTS nve: half kick, drift, force from x(t+dt) and the
    HALF-STEP velocity, half kick) of x'' = -omega^2 x - 2 zeta omega v, as the 3x3 linear map of
    (x, v, a) in units omega = 1, dt = omega_dt."""
    h = omega_dt
    M = np.zeros((3, 3))
    for k, e in enumerate(np.eye(3)):
        x, v, a = e
        v_half = v + 0.5 * h * a
        x1 = x + h * v_half
        a1 = -x1 - 2.0 * zeta * v_half
        v1 = v_half + 0.5 * h * a1
        M[:, k] = (x1, v1, a1)
    return M


def spectral_radius(omega_dt: float, zeta: float) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(verlet_amplification(omega_dt, zeta)))))


def stability_limit(zeta: float) -> float:
    """Largest omega dt with spectral radius <= 1 (bisection between 0.5 and 4)."""
    lo, hi = 0.5, 4.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if spectral_radius(mid, zeta) <= 1.0 + 1e-12 else (lo, mid)
    return lo


def test_undamped_verlet_limit_is_two_over_omega():
    """Exact case: undamped velocity Verlet is stable (|lambda| = 1) up to omega dt = 2, not beyond."""
    assert spectral_radius(1.99, 0.0) == pytest.approx(1.0, abs=1e-9)
    assert spectral_radius(2.01, 0.0) > 1.1
    assert stability_limit(0.0) == pytest.approx(2.0, abs=1e-6)


def test_paper_damping_lowers_the_limit_to_0p57_tc():
    """The paper's gamma_n (zeta = gamma_n / (2 omega_0) = 0.112 for a pair), applied with the
    half-step velocity as the engines do, LOWERS the limit from omega dt = 2 to 1.79 (about
    2 (1 - zeta)): dt = 0.566 t_c for two equal d_p grains (0.52 t_c for two 0.95 d_p grains)."""
    zeta = GN / (2 * OMEGA0)
    lim = stability_limit(zeta)
    assert 1.74 < lim < 1.84, lim
    assert lim == pytest.approx(2 * (1 - zeta), rel=0.02)
    limit_tc = lim / OMEGA0 / TC
    assert 0.55 < limit_tc < 0.58, limit_tc
    # more damping, lower limit (monotone)
    assert stability_limit(2 * zeta) < lim < stability_limit(0.5 * zeta)
    # inside the limit the damped map contracts
    assert spectral_radius(0.01 * OMEGA0 * TC, zeta) < 1.0


# ------------------------------------------------------------------------ engine runs ----
def _run(engine, scene, out, variables):
    from inputs.run import run_deck

    return run_deck(engine, scene, out, {k: str(v) for k, v in variables.items()}, ntasks=1, quiet=True)


def _tiny_shear(engine: str, dt_frac: float, override: bool) -> dict:
    """Tiny sheared packing: 100 grains over the same physical time at any dt (0.45 of
    compression, then a shear strain of 0.006 at the paper rate)."""
    from inputs.shear import ShearRun

    st = ShearRun(
        engine=engine, n_particles=100, dt_frac=dt_frac, strain_transient=0.004, strain_sample=0.002, n_snapshots=2
    )
    v = st.engine_vars()
    if not override:
        for k in ("allow_large_timestep", "dt_max_frac"):
            v.pop(k, None)
    return v


@pytest.mark.parametrize(
    "engine, name",
    [
        pytest.param("lammps", "dt_max_frac", marks=marks("lammps")),
        pytest.param("liggghts", "dt_max_frac", marks=marks("liggghts")),
    ],
)
def test_deck_refuses_large_timestep_without_override(tmp_path, engine, name):
    """dt = 0.06 t_c (above the 0.05 guard) without the override: refused, message names the limit."""
    from inputs.run import DeckError

    with pytest.raises(DeckError, match=name):
        _run(engine, "shear", tmp_path / "out", _tiny_shear(engine, 0.06, override=False))
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "engine, ok_dt, bad_dt, detector",
    [
        pytest.param("lammps", 0.3, 0.55, "unstable run halted", marks=marks("lammps")),
        pytest.param("liggghts", 0.3, 0.55, "overlap", marks=marks("liggghts")),
    ],
)
def test_packing_beyond_its_stability_limit_stops_with_clear_error(tmp_path, engine, ok_dt, bad_dt, detector):
    """Override on: below the measured limit the tiny packing runs; above it the deck's run-time
    check stops it (DECK_FAILED naming the check) and nothing is published under the output name."""
    from inputs.run import DeckError

    meta = _run(engine, "shear", tmp_path / "ok", _tiny_shear(engine, ok_dt, override=True))
    assert meta["ok"] and list((tmp_path / "ok").glob("pairs.*.dump"))
    with pytest.raises(DeckError, match=detector) as err:
        _run(engine, "shear", tmp_path / "bad", _tiny_shear(engine, bad_dt, override=True))
    assert "DECK_FAILED" in (tmp_path / "bad.failed" / "log.engine").read_text(
        errors="replace"
    ) or "deck reported" in str(err.value)
    assert not (tmp_path / "bad").exists(), "a failed run must not leave outputs under the final name"


@uses("lammps")
def test_two_body_collision_gains_energy_beyond_half_tc(tmp_path):
    """One contact is too short-lived for a run-time check: at dt = 0.6 t_c the pair leaves faster
    than it came (restitution > 1, measured 2.4), at 0.01 t_c e is the analytic 0.7016 within 1 %.
    This is why the decks refuse dt > 0.05 t_c statically."""
    e_theory = math.exp(-GN * TC / 2)
    out = {}
    for dt in (0.01, 0.6):
        _run(
            "lammps",
            "collision",
            tmp_path / f"c{dt}",
            {"dt_frac": dt, "allow_large_timestep": "true", "dt_max_frac": 10.0},
        )
        arr = np.loadtxt(tmp_path / f"c{dt}" / "collision.txt", comments="#", ndmin=2)
        vrel = arr[:, 4] - arr[:, 5]
        out[dt] = -vrel[-1] / vrel[0]
    assert out[0.01] == pytest.approx(e_theory, rel=0.01)
    assert out[0.6] > 1.0


def test_config_refuses_large_timestep_unless_overridden():
    """config.yaml validation (workflow's configcheck): dt/t_c = 0.2 refused naming the key,
    accepted with physics.allow_large_timestep."""
    yaml = pytest.importorskip("yaml")
    from rules.scripts import configcheck

    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    bad = {**cfg, "presets": {**cfg["presets"], "tiny": {**cfg["presets"]["tiny"], "physics": {"dt_frac": 0.2}}}}
    with pytest.raises(configcheck.ConfigError, match="dt_frac"):
        configcheck.resolve(bad, "tiny")
    good = {
        **cfg,
        "presets": {
            **cfg["presets"],
            "tiny": {**cfg["presets"]["tiny"], "physics": {"dt_frac": 0.2, "allow_large_timestep": True}},
        },
    }
    assert configcheck.resolve(good, "tiny")["physics"]["dt_frac"] == 0.2


# ---------------------------------------------------------------------------------- IFC ----
def test_ifc_near_singular_lines_is_finite_and_documented():
    """Approaching theta3 = theta2 + 180 (inside 'angles') and theta3 = theta2: forces grow like
    1/sin(theta3 - theta2) but A and beta stay finite and bounded (|A| <= 3); exactly on the line
    the state is flagged 'singular' (excluded and counted), never an unflagged NaN."""
    eq = pytest.importorskip("ifc.equilibrium")
    eps = np.logspace(-1, -7, 13)
    for t2, offset in ((100.0, 180.0), (150.0, 180.0), (100.0, 0.0)):
        for sign in (+1, -1) if offset else (+1,):
            st = eq.solve_disk(np.full_like(eps, t2), t2 + offset + sign * eps)
            ok = st.status == eq.OK
            assert ok.all(), (t2, offset, sign, st.status)
            assert np.isfinite(st.A).all() and np.isfinite(st.beta).all()
            assert (np.abs(st.A) <= 3.0 + 1e-9).all()
    on = eq.solve_disk(np.array([100.0, 100.0]), np.array([280.0, 100.0]))
    assert (on.status == eq.SINGULAR).all() and np.isnan(on.A).all()


def test_ifc_histograms_converge_under_refinement():
    """Total variation between the 'both' histograms on grids of 6, 3, 2 deg and a 1 deg grid
    falls with the step (convergence table printed; finer grids in benchmarks/ifc_bench.py)."""
    model = pytest.importorskip("ifc.model")
    steps = (6.0, 3.0, 2.0)
    tabs = {s: model.run_model(step=s, sets=["both"]).table for s in steps + (1.0,)}
    ref = tabs[1.0]
    rows = []
    for q in ("A", "delta", "alpha"):
        r = ref[ref.quantity == q]
        w = (r.bin_hi - r.bin_lo).to_numpy()
        tv = []
        for s in steps:
            t = tabs[s][tabs[s].quantity == q]
            tv.append(0.5 * float(np.sum(np.abs(t.pdf.to_numpy() - r.pdf.to_numpy()) * w)))
        rows.append((q, *tv))
        assert tv[2] < tv[0], (q, tv)
        assert tv[2] < 0.1, (q, tv)
    print("\nIFC 'both': TV distance to the 1 deg grid\nquantity  6deg    3deg    2deg")
    for q, a, b, c in rows:
        print(f"{q:8s} {a:.4f}  {b:.4f}  {c:.4f}")


# ------------------------------------------------------------------ isotropic stress ----
def test_beta_near_isotropic_stress_is_flagged_not_random():
    """IFC: at (120, 240) the state is 'isotropic' (A = 0 kept, beta excluded), and a point 1e-6 deg
    away has a definite beta.  postproc: its principal_symmetric returns an axis even for an
    exactly isotropic tensor; stress.near_isotropic flags |A| below a tolerance, and the axes of
    seeded near-isotropic tensors are indeed random (uniform), those of anisotropic ones are not."""
    eq = pytest.importorskip("ifc.equilibrium")
    st = eq.solve_disk(np.array([120.0]), np.array([240.0]))
    assert st.status[0] == eq.ISOTROPIC and st.A[0] == 0.0 and np.isnan(st.beta[0])
    from postproc import stress

    rng = np.random.default_rng(7)
    n = 4000
    noise = rng.normal(size=(n, 2, 2))
    noise = 0.5 * (noise + np.swapaxes(noise, 1, 2))
    base = -np.eye(2)[None] * 100.0
    for eps, expect_random in ((1e-9, True), (10.0, False)):
        aniso = np.zeros((n, 2, 2))
        aniso[:, 0, 0] = 20.0  # a definite axis along y for eps -> large
        sig = base + aniso * (not expect_random) + eps * noise * expect_random + 1e-3 * noise
        pr = stress.principal_symmetric(sig)
        axis = getattr(pr, "minor_axis", None)
        axis = pr.axis if axis is None else axis
        ang = np.degrees(np.arctan2(axis[:, 1], axis[:, 0])) % 180.0
        flagged = stress.near_isotropic(pr.sigma1, pr.sigma2)
        hist, _ = np.histogram(ang, bins=18, range=(0, 180))
        if expect_random:
            assert flagged.mean() == 1.0
            assert hist.min() > 0.6 * n / 18  # axes spread over every direction
        else:
            assert flagged.mean() == 0.0
            assert (np.abs(axis[:, 1]) > 0.999).mean() > 0.99  # one direction: the y axis
        # the flag the analysis computes with the axes (compiled kernel or numpy) is the same screen
        own = stress.principal_symmetric(sig, isotropic_tol=stress.ISOTROPIC_TOL)
        assert np.array_equal(own.near_isotropic, flagged)
        assert np.array_equal(pr.isotropic(stress.ISOTROPIC_TOL), flagged)


# --------------------------------------------------------------------------- corrupt dumps ----
def test_corrupt_dump_is_rejected(tmp_path):
    """A truncated LAMMPS pair dump: postproc raises DumpFormatError naming the file, before writing."""
    from postproc.pipeline import Options, analyse
    from postproc.readers import DumpFormatError

    box = "ITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n-0.5 0.5\n"
    atoms = tmp_path / "atoms.0.dump"
    atoms.write_text(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\n"
        + box
        + "ITEM: ATOMS id type x y z radius\n1 1 4.5 5 0 0.5\n2 1 5.49 5 0 0.5\n"
    )
    pairs = tmp_path / "pairs.0.dump"
    pairs.write_text(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n2\n"
        + box
        + "ITEM: ENTRIES id_i id_j dx dy dz fnx fny fnz ftx fty ftz\n"
        "1 2 -0.99 0 0 -10 0 0 0 0 0\n"
    )
    with pytest.raises(DumpFormatError, match="pairs.0.dump"):
        analyse([str(pairs)], [str(atoms)], str(tmp_path / "an"), Options(layout="lammps", dim=2, n_boot=5))
    assert not (tmp_path / "an" / "summary.json").exists()
