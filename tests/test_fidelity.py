"""The verdict logic of the fidelity study on hand-made analyses whose answers are known.

Each summary below is written by hand (only the keys the statements read); the expected
verdict follows from the criteria stated in postproc/fidelity.py and the numbers chosen."""

import math

import numpy as np
import pandas as pd
import pytest

from postproc import fidelity

GRID = np.linspace(0.0, 90.0, 181)


def curves(delta_shift=0.0):
    """cdfs.csv rows of one run: A uniform on [-1, 0], delta and alpha uniform on [0, 90] (shifted
    by ``delta_shift`` degrees for delta)."""
    a = np.linspace(-5.0, 3.0, 161)
    rows = [("A", x, float(np.clip(x + 1.0, 0.0, 1.0))) for x in a]
    rows += [("delta", x, float(np.clip((x - delta_shift) / 90.0, 0.0, 1.0))) for x in GRID]
    rows += [("alpha", x, float(np.clip(x / 90.0, 0.0, 1.0))) for x in GRID]
    return pd.DataFrame([{"case": "c", "quantity": q, "x": x, "cdf": f, "lo": f, "hi": f} for q, x, f in rows])


def summary(tensile=0.0, peak=26.5, mu=0.5, alpha50=40.0, jump=0.1, fn=30.0):
    return {
        "quantities": {
            "A": {
                "A50": -0.6,
                "P_A_below_m1.01": tensile,
                "P_A_below_m1.01_ci95": [tensile, tensile],
                "jump_at_m1": jump,
                "jump_at_m1_ci95": [jump, jump],
                "P_A_below_m3": 0.0,
                "P_A_below_m3_ci95": [0.0, 0.0],
            },
            "alpha": {
                "alpha50_deg": alpha50,
                "alpha50_ci95_deg": [alpha50 - 0.5, alpha50 + 0.5],
                "alpha_peak_deg": peak,
                "alpha_peak_ci95_deg": [peak, peak],
                "atan_mu_deg": math.degrees(math.atan(mu)),
                "ks_ifc_both": 0.05,
                "ks_uniform_beta": 0.3,
            },
            "delta": {
                "delta50_deg": 20.0,
                "delta50_ci95_deg": [19.0, 21.0],
                "ks_ifc_both": 0.05,
                "ks_uniform_beta": 0.3,
            },
        },
        "forces": {"fn_median": fn, "fn_median_ci95": [fn, fn], "sliding_fraction": 0.2},
    }


def study(runs: dict, levers: dict | None = None):
    """``runs``: {(convention, case): summary}; every run is LAMMPS seed 1; the hopper60 and shear
    cases are the defaults; conventions 'main' and 'other'."""
    facts = {
        "main_convention": "main",
        "seeds": [1],
        "conventions": {"main": {"why": "the main one"}, "other": {"why": "the other one"}},
        "cases": {"hopper60": {"scene": "hopper"}, "shear": {"scene": "shear"}},
        "levers": levers or {},
    }
    scenes = {"hopper60": "hopper", "shear": "shear", **{k: v["scene"] for k, v in (levers or {}).items()}}
    built = {}
    for (conv, case), s in runs.items():
        shift = s.pop("_delta_shift", 0.0)
        built[(conv, "lammps", case, 1)] = fidelity.Run(conv, "lammps", case, 1, scenes[case], s, curves(shift))
    return fidelity.Study(facts, built, {"both": {"A_min": -1.0, "A_max": 0.0}}, None)


def verdicts(st):
    table, values = fidelity.evaluate(st)
    return table.set_index("key"), values


def test_a_statement_passing_only_under_a_lever_names_it():
    """Reason: tensile sigma1 rare in the hopper (0.01 <= 0.05) but the jammed shear lower (0.005):
    'except in simple shear' fails under both conventions; the flowing shear lever (0.3) passes
    under 'other', so the verdict names that lever and convention."""
    lever = {"shear_phi080": {"scene": "shear", "base": "shear", "family": "packing", "why": "flowing"}}
    st = study(
        {
            ("main", "hopper60"): summary(tensile=0.18),
            ("main", "shear"): summary(tensile=0.008),
            ("other", "hopper60"): summary(tensile=0.01),
            ("other", "shear"): summary(tensile=0.005),
            ("other", "shear_phi080"): summary(tensile=0.3),
        },
        lever,
    )
    t, _ = verdicts(st)
    row = t.loc["tensile_rare"]
    assert row["verdict"] == "reproduced under other settings"
    assert row["reproduced_under"] == "shear_phi080 (other)"
    assert row["default_passes"] is False or row["default_passes"] == False  # noqa: E712


def test_alpha_peak_against_atan_mu_and_the_friction_slope():
    """Reason: peaks 11.5 / 26.5 / 44.5 deg at mu = 0.2 / 0.5 / 1 (atan 11.3 / 26.6 / 45): within 5 deg of
    atan mu in the hopper, the shear's 60.5 is not; the least-squares slope of the three hopper
    peaks on atan mu is 557.5 / 569.2 = 0.9794 (by hand: x = 11.31, 26.57, 45.00; y = 11.5, 26.5, 44.5)."""
    lever = {
        "hopper60_mu02": {"scene": "hopper", "base": "hopper60", "family": "friction", "why": ""},
        "hopper60_mu10": {"scene": "hopper", "base": "hopper60", "family": "friction", "why": ""},
    }
    st = study(
        {
            ("main", "hopper60"): summary(peak=26.5),
            ("main", "shear"): summary(peak=60.5),
            ("main", "hopper60_mu02"): summary(peak=11.5, mu=0.2),
            ("main", "hopper60_mu10"): summary(peak=44.5, mu=1.0),
        },
        lever,
    )
    t, values = verdicts(st)
    assert t.loc["alpha_peak_atan_mu", "verdict"] == "not reproduced under any setting tried"
    slope = values[values.quantity == "alpha_peak_slope_on_atan_mu"]["value"].iloc[0]
    x = np.degrees(np.arctan([0.2, 0.5, 1.0]))
    y = np.array([11.5, 26.5, 44.5])
    by_hand = ((x - x.mean()) * (y - y.mean())).sum() / ((x - x.mean()) ** 2).sum()
    assert slope == pytest.approx(by_hand, rel=1e-12) and slope == pytest.approx(0.9794, abs=1e-4)
    assert t.loc["alpha_peak_atan_mu", "friction_slope_passes"] == True  # noqa: E712


def test_delta_collapse_from_the_curves():
    """Reason: two cases with the same P(delta) collapse (KS 0); shifting one by 9 deg puts them
    0.1 apart (9/90) everywhere on the ramp, above the 0.05 tolerance."""
    same = study({("main", "hopper60"): summary(), ("main", "shear"): summary()})
    assert verdicts(same)[0].loc["delta_collapse", "verdict"] == "reproduced"
    shifted = summary()
    shifted["_delta_shift"] = 9.0
    apart = study({("main", "hopper60"): summary(), ("main", "shear"): shifted})
    t, values = verdicts(apart)
    assert t.loc["delta_collapse", "verdict"] == "not reproduced under any setting tried"
    ks = values[(values.statement == "delta_collapse") & (values.quantity == "max_pairwise_ks.delta")]["value"]
    assert ks.iloc[0] == pytest.approx(0.1, abs=1e-12)


def test_alpha50_range_uses_the_interval_and_forces_skip_the_shear():
    """Reason: alpha50 32.6 [32.1, 33.1] meets [33, 46] by its interval, 47.0 [46.5, 47.5] does not;
    the median force criterion (>= 10 mg) judges the hopper only (the shear has no gravity)."""
    st = study({("main", "hopper60"): summary(alpha50=32.6, fn=12.0), ("main", "shear"): summary(alpha50=47.0, fn=1.0)})
    t, _ = verdicts(st)
    assert t.loc["alpha50_range", "verdict"] == "not reproduced under any setting tried"
    assert t.loc["contact_forces", "verdict"] == "reproduced"
    st2 = study({("main", "hopper60"): summary(alpha50=32.6), ("main", "shear"): summary(alpha50=45.9)})
    assert verdicts(st2)[0].loc["alpha50_range", "verdict"] == "reproduced"


def test_every_statement_gets_a_verdict_and_untestable_ones_say_why():
    """Reason: the table has one row per statement in order; the not-testable rows carry a reason."""
    t, _ = verdicts(study({("main", "hopper60"): summary(), ("main", "shear"): summary()}))
    assert list(t.index) == [s.key for s in fidelity.STATEMENTS]
    for s in fidelity.STATEMENTS:
        if s.not_testable:
            assert t.loc[s.key, "verdict"] == "not testable" and t.loc[s.key, "why"]
    assert t.loc["frictionless_compressive", "verdict"] == "reproduced"
