"""The stiffness lever: its arithmetic by hand (inputs.physics.StiffnessLever, the restitution, the
stiffness number of benchmarks/stiffness.py) and the decks following k_n (the preparation's step
counts and the overlap guard, inputs/common/physics.in) on tiny engine runs."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from engines import marks

from inputs.deckvars import resolved_log
from inputs.physics import StiffnessLever, index_defaults, restitution
from inputs.run import DeckError, run_deck

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
import stiffness as bench  # noqa: E402

RHO = 6.0 / math.pi
# the quick preset's hopper and shear (config.yaml presets.quick), the lever's base runs
QUICK_HOPPER = {"steps_transient": 120000, "steps_sample": 200000, "dump_every": 10000, "period_tc": 640.0}
QUICK_SHEAR = {"steps_transient": 1014120, "steps_sample": 375600, "dump_every": 18780, "gdot_hat": 8.23e-6}
BASE_PHYSICS = {"kn_hat": 1.0e6, "gn_hat": 317.0, "mu": 0.5, "dt_frac": 0.02}


def tc_by_hand(kn: float, gn: float) -> float:
    """physics.in: t_c = pi (2 k_n/m - gamma_n^2/4m^2)^(-1/2), m = 1."""
    return math.pi / math.sqrt(2.0 * kn - gn**2 / 4.0)


def test_physics_in_gives_steps_and_guard_at_one_million():
    """Reason: the decks' step counts and overlap guard are given at kn_ref = 1e6 (the paper's k_n) and
    0.05 d_p, so at the default stiffness the decks run what they always ran."""
    d = index_defaults()
    assert d["kn_ref"] == 1.0e6 and d["kn_hat"] == 1.0e6
    assert d["overlap_max"] == 0.05


def test_same_restitution_at_every_stiffness_by_hand():
    """Reason: gamma_n = 317 sqrt(k_n/1e6) keeps e = exp(-gamma_n t_c/2) (physics.in's t_c) to 1e-12;
    e = 0.70164 (contact.in's banner) and t_c grows exactly as sqrt(1e6/k_n)."""
    tc6, tc4 = tc_by_hand(1.0e6, 317.0), tc_by_hand(1.0e4, 31.7)
    e6, e4 = math.exp(-317.0 * tc6 / 2.0), math.exp(-31.7 * tc4 / 2.0)
    assert e6 == pytest.approx(0.70164, abs=5e-6)
    assert abs(e4 - e6) < 1e-12
    assert tc4 / tc6 == pytest.approx(10.0, rel=1e-12)
    lever = StiffnessLever(kn_hat=1.0e4, kn_base=1.0e6)
    ph = lever.physics(BASE_PHYSICS)
    assert ph["gn_hat"] == pytest.approx(31.7, rel=1e-12)
    assert ph["kn_hat"] == 1.0e4 and ph["mu"] == 0.5 and ph["dt_frac"] == 0.02
    assert abs(restitution(1.0e4, ph["gn_hat"]) - e6) < 1e-12
    gn5 = StiffnessLever(kn_hat=1.0e5, kn_base=1.0e6).physics(BASE_PHYSICS)["gn_hat"]
    assert gn5 == pytest.approx(100.2442, rel=1e-6)  # 317 / sqrt(10) = 100.24420
    assert abs(math.exp(-gn5 * tc_by_hand(1.0e5, gn5) / 2.0) - e6) < 1e-12


def test_lever_steps_by_hand():
    """Reason: dt = dt_frac t_c grows as sqrt(1e6/k_n), so the same physical time takes steps x
    sqrt(k_n/1e6): 1e4 -> a tenth; 1e5 -> dump_every round(10000/sqrt(10)) = 3162 and the transient
    and window kept 12 and 20 dump intervals (the snapshot count stays 21)."""
    v4 = StiffnessLever(1.0e4, 1.0e6).scene_vars(QUICK_HOPPER)
    assert (v4["steps_transient"], v4["steps_sample"], v4["dump_every"]) == (12000, 20000, 1000)
    v5 = StiffnessLever(1.0e5, 1.0e6).scene_vars(QUICK_HOPPER)
    assert (v5["steps_transient"], v5["steps_sample"], v5["dump_every"]) == (37944, 63240, 3162)
    for v in (v4, v5):
        assert v["steps_sample"] // v["dump_every"] + 1 == 21
    # physical times: steps dt, dt = 0.02 t_c; t_c(1e5, 317/sqrt(10)) = sqrt(10) t_c(1e6, 317)
    tc6, tc5 = tc_by_hand(1.0e6, 317.0), tc_by_hand(1.0e5, 317.0 / math.sqrt(10.0))
    assert v5["steps_transient"] * tc5 == pytest.approx(120000 * tc6, rel=2e-4)
    # the shaking period is in t_c: 640 t_c(1e6) = 64 t_c(1e4)
    assert v4["period_tc"] == pytest.approx(64.0, rel=1e-12)
    assert v5["period_tc"] * tc5 == pytest.approx(640.0 * tc6, rel=1e-12)


def test_lever_keeps_the_physical_shear_rate_and_strain():
    """Reason: gdot_hat is gdot / sqrt(k_n/(rho d_p^3)) (config.yaml): the physical rate
    8.23e-6 sqrt(1e6 pi/6) = 5.955e-3 sqrt(g/d_p) stays when k_n drops, and the sheared strain
    gdot steps dt with it (54 + 20 dump intervals at k_n = 1e4: 101412 + 37560 steps)."""
    v = StiffnessLever(1.0e4, 1.0e6).scene_vars(QUICK_SHEAR)
    assert v["gdot_hat"] == pytest.approx(8.23e-5, rel=1e-12)
    gdot6 = 8.23e-6 * math.sqrt(1.0e6 / RHO)
    assert gdot6 == pytest.approx(5.955e-3, rel=1e-3)
    assert v["gdot_hat"] * math.sqrt(1.0e4 / RHO) == pytest.approx(gdot6, rel=1e-12)
    assert (v["steps_transient"], v["steps_sample"], v["dump_every"]) == (101412, 37560, 1878)
    strain6 = gdot6 * 1014120 * 0.02 * tc_by_hand(1.0e6, 317.0)
    strain4 = gdot6 * v["steps_transient"] * 0.02 * tc_by_hand(1.0e4, 31.7)
    assert strain6 == pytest.approx(0.27, abs=0.005)
    assert strain4 == pytest.approx(strain6, rel=1e-12)


def test_stiffness_number_of_a_shear_from_its_stress_series(tmp_path):
    """Reason: kappa = k_n / (P d_p) with P = (P_xx + P_yy)/2 averaged over the rows after the
    transient: rows (1000, 3000), (1500, 2500) after step 100 -> P = 2000, kappa(1e6) = 500."""
    rows = [
        # step strain phi Pc_xx Pc_yy Pc_xy P_xx P_yy P_xy Z ke
        [100, 0.1, 0.82, 9, 9, 0, 9000, 9000, 0, 4, 0],  # the transient's last row: left out
        [200, 0.2, 0.82, 1, 1, 0, 1000, 3000, 0, 4, 0],
        [300, 0.3, 0.82, 1, 1, 0, 1500, 2500, 0, 4, 0],
    ]
    np.savetxt(tmp_path / "stress.txt", np.array(rows, dtype=float), header="step strain ...")
    run = {"engine": "lammps", "vars": {"steps_transient": 100}}
    p = bench.sampled_pressure(tmp_path, run)
    assert p == pytest.approx(2000.0, rel=1e-12)
    assert 1.0e6 / p == pytest.approx(500.0, rel=1e-12)


def test_stiffness_runs_of_the_config():
    """Reason: config.yaml's speed_accuracy.stiffness gives every (case, engine) at 1e6, 1e5 and 1e4
    with the preset's run at 1e6 unchanged and the lever's values otherwise."""
    import yaml

    section, C, runs = bench.stiffness_runs(yaml.safe_load((ROOT / "config.yaml").read_text()))
    assert section["preset"] == "quick" and section["reference_kn_hat"] == 1.0e6
    got = {(r["engine"], r["case"], r["kn_hat"]): r["vars"] for r in runs}
    ref = got[("lammps", "hopper60", 1.0e6)]
    assert (ref["kn_hat"], ref["gn_hat"], ref["steps_transient"], ref["dump_every"]) == (1.0e6, 317.0, 120000, 10000)
    soft = got[("lammps", "hopper60", 1.0e4)]
    assert (soft["kn_hat"], soft["steps_transient"], soft["steps_sample"], soft["dump_every"]) == (
        1.0e4,
        12000,
        20000,
        1000,
    )
    assert soft["gn_hat"] == pytest.approx(31.7, rel=1e-12) and soft["dt_frac"] == 0.02
    shear = got[("lammps", "shear", 1.0e5)]
    assert shear["gdot_hat"] == pytest.approx(8.23e-6 * math.sqrt(10.0), rel=1e-12)
    assert shear["steps_compress"] == 25000  # the deck scales the preparation itself


# ---------------------------------------------------------------- engines
def _max_overlap(collision_txt: Path, radsum: float) -> float:
    """Largest overlap radsum - (x_2 - x_1) of the two grains of collision.txt [d_p]."""
    arr = np.loadtxt(collision_txt, comments="#", ndmin=2)
    return float(np.max(radsum - (arr[:, 3] - arr[:, 2])))


def _restitution(collision_txt: Path) -> float:
    arr = np.loadtxt(collision_txt, comments="#", ndmin=2)
    vrel = arr[:, 4] - arr[:, 5]
    return float(-vrel[-1] / vrel[0])


# every check at every step: the collision lasts ~50 steps
CHECK_EVERY = {"lammps": {"check_every": "1"}, "liggghts": {"series_every": "1"}}


@pytest.mark.parametrize("engine", [pytest.param(e, marks=marks(e)) for e in ("lammps", "liggghts")])
def test_guard_follows_the_stiffness_on_a_collision(engine, tmp_path):
    """Reason: at k_n = 1e4 (gamma_n 31.7) a head-on collision at 20 sqrt(g d_p) overlaps
    ~ v sqrt(m_eff/k_n) e^(-...) ~ 0.12 d_p, above the 0.05 written for k_n = 1e6: with the guard
    scaled to 0.05 x 1e6/1e4 = 5 d_p the run completes and keeps e = 0.7016 (1 %); with kn_ref = 1e4
    (guard not scaled) the same run stops on the overlap."""
    v = {"kn_hat": "1.0e4", "gn_hat": "31.7", "v_rel": "20.0", **CHECK_EVERY[engine]}
    run_deck(engine, "collision", tmp_path / "scaled", v, quiet=True)
    assert _max_overlap(tmp_path / "scaled" / "collision.txt", 1.0) > 0.08
    assert _restitution(tmp_path / "scaled" / "collision.txt") == pytest.approx(0.70164, rel=0.01)
    with pytest.raises(DeckError, match="overlap"):
        run_deck(engine, "collision", tmp_path / "unscaled", {**v, "kn_ref": "1.0e4"}, quiet=True)


@pytest.mark.parametrize("engine", [pytest.param(e, marks=marks(e)) for e in ("lammps", "liggghts")])
def test_shear_preparation_follows_the_stiffness(engine, tmp_path):
    """Reason: at k_n = 1e4 the deck runs steps_compress = 10000 and steps_relax = 2000 (given at
    kn_ref = 1e6) as 1000 and 200 steps (x sqrt(1e4/1e6)), in two compression stages of 500, and
    guards overlaps at 0.05 x 100 = 5 d_p."""
    lever = StiffnessLever(1.0e4, 1.0e6)
    base = {"steps_transient": 4000, "steps_sample": 2000, "dump_every": 2000, "gdot_hat": 8.23e-4}
    v = {
        "n_particles": 300,
        "steps_compress": 10000,
        "steps_relax": 2000,
        **lever.scene_vars(base),
        **{k: lever.physics({"kn_hat": 1.0e6, "gn_hat": 317.0})[k] for k in ("kn_hat", "gn_hat")},
    }
    run_deck(engine, "shear", tmp_path / "run", {k: str(x) for k, x in v.items()}, quiet=True)
    log = resolved_log((tmp_path / "run" / "log.engine").read_text(errors="replace"))
    runs = [c for c in log["commands"] if c.startswith("run ")]
    if engine == "lammps":
        assert runs[:4] == ["run 500", "run 500", "run 200", "run 600"]  # then the shear: 400 + 200
        assert "(v_overlap_est>5)" in log["variables"]["unstable"]
    else:  # run_checked.in: "run N upto start S stop E" per chunk of series_every (2000)
        stops = [int(c.split()[-1]) for c in runs]
        assert stops[:3] == [500, 1000, 1200]
        assert log["variables"]["ck_ovl_limit"].endswith("equal 5*1.0")
