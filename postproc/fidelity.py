"""The paper's statements about its simulations, each held against the reproduction.

Every statement of the paper's "Simulation" paragraph that a number can test is a
:class:`Statement`: its exact words, the quantity measured, a criterion with a stated
tolerance, and an evaluator.  The evaluator is applied to every *setting* of the study:

* each analysis convention (``analysis.conventions``: tensor, sigma1 rule, lever, stressed set,
  dense pile) applied to the default cases;
* each lever run (``fidelity.levers``: friction, shear packing, hopper fill), which replaces
  its base case, analysed under each lever convention.

The verdict of a statement: *reproduced* under the main convention; *reproduced under* the
settings that pass when the main one does not (with why each is defensible); *not reproduced
under any setting tried*; or *not testable* (with the reason).

Inputs are the analyses' ``summary.json`` and ``cdfs.csv`` (postproc analyse) and the runs'
folders (``meta.json``, ``stress.txt``); the IFC model's ``distributions.csv`` and
``summary.json``.  Units: d_p = m = g = 1, so forces are in m g; angles in degrees.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import combinations
from pathlib import Path

import numpy as np
import pandas as pd

from . import cdfs, scene, stats

GRAVITY_SCENES = ("hopper", "shaken")
# rows that explain the alpha peak rather than test it (not part of a statement's brief)
ORIGIN_QUANTITIES = ("alpha.one_contact_share", "alpha.one_contact_peak_deg", "alpha.two_plus_peak_deg")


# ------------------------------------------------------------------------------ data ----
@dataclass
class Run:
    """One simulation analysed under one convention."""

    convention: str
    engine: str
    case: str  # the case or lever name
    seed: int
    scene: str
    summary: dict
    cdf: pd.DataFrame  # this run's rows of cdfs.csv (quantity, x, cdf, lo, hi)
    sim: Path | None = None

    def q(self, quantity: str, key: str):
        return (self.summary.get("quantities", {}).get(quantity) or {}).get(key)

    def curve(self, quantity: str) -> pd.DataFrame:
        return self.cdf[self.cdf["quantity"] == quantity].sort_values("x")


@dataclass
class Setting:
    """A setting of the study: a convention, or a lever run in place of its base case."""

    name: str
    kind: str  # convention | lever
    convention: str
    why: str
    substitute: dict = field(default_factory=dict)  # base case -> lever case
    engines: list | None = None  # None: every engine
    family: str | None = None


@dataclass
class Outcome:
    """A statement under one setting: pass (True/False/None = not evaluable), a short text of
    the numbers, and the per-case rows of values.csv."""

    passes: bool | None
    text: str
    rows: list = field(default_factory=list)


@dataclass
class Statement:
    key: str
    words: str
    quantity: str
    criterion: str
    evaluate: Callable[[View], Outcome] | None
    not_testable: str | None = None
    families: tuple = ()  # lever families that bear on it (others are not listed)


class View:
    """The runs one setting puts in place of the default cases: ``rows`` = {(engine, seed):
    {case: Run}} for the default case names, with the setting's substitutions applied."""

    def __init__(self, study: Study, setting: Setting):
        self.study, self.setting = study, setting
        self.rows: dict = {}
        engines = setting.engines or study.engines
        for (conv, eng, case, seed), run in study.runs.items():
            if conv != setting.convention or eng not in engines or case not in study.cases:
                continue
            lever = setting.substitute.get(case)
            if lever is not None:
                run = study.runs.get((conv, eng, lever, seed))
                if run is None:
                    continue
            self.rows.setdefault((eng, seed), {})[case] = run

    def runs(self, scenes=None):
        """(engine, seed, case, Run) of the view, optionally only of some scenes."""
        for (eng, seed), by_case in sorted(self.rows.items()):
            for case, run in by_case.items():
                if scenes is None or run.scene in scenes:
                    yield eng, seed, case, run


class Study:
    """Every analysed run, indexed by (convention, engine, case, seed), and the study's facts."""

    def __init__(self, facts: dict, runs: dict, ifc_summary: dict, ifc_table: pd.DataFrame | None):
        self.facts = facts
        self.runs = runs
        self.cases = facts["cases"]
        self.levers = facts.get("levers", {})
        self.engines = sorted({k[1] for k in runs})
        self.main = facts["main_convention"]
        self.ifc_summary = ifc_summary or {}
        self.ifc_table = ifc_table

    def settings(self) -> list[Setting]:
        out = [
            Setting(k, "convention", k, self.facts["conventions"][k].get("why", ""))
            for k in self.facts["conventions"]
            if any(key[0] == k for key in self.runs)
        ]
        lever_convs = sorted({key[0] for key in self.runs if key[2] in self.levers}, key=lambda k: (k != self.main, k))
        for name, lv in self.levers.items():
            for conv in lever_convs:
                if not any(key[0] == conv and key[2] == name for key in self.runs):
                    continue
                label = name if conv == self.main else f"{name} ({conv})"
                out.append(
                    Setting(
                        label, "lever", conv, lv.get("why", ""), {lv["base"]: name}, lv.get("engines"), lv.get("family")
                    )
                )
        return out

    def ifc_cdf(self, quantity: str):
        return cdfs.ifc_cdf(self.ifc_table, quantity, "both")


def load_study(facts: dict, analyses: list[tuple], sims: dict, ifc_summary_path, ifc_csv_path) -> Study:
    """``analyses``: (convention, engine, case, seed, summary.json path, cdfs.csv path);
    ``sims``: {(engine, case, seed): run folder}.  Every file must exist and parse: a missing or
    broken one is an error naming it."""
    runs = {}
    scenes = {
        **{c: f["scene"] for c, f in facts["cases"].items()},
        **{c: f["scene"] for c, f in facts.get("levers", {}).items()},
    }
    for conv, eng, case, seed, summary_path, cdfs_path in analyses:
        summary = _read_json(summary_path)
        table = pd.read_csv(cdfs_path)
        missing = {"case", "quantity", "x", "cdf", "lo", "hi"} - set(table.columns)
        if missing:
            raise ValueError(f"{cdfs_path}: cdfs table lacks columns {sorted(missing)}")
        table = table[table["case"] != "uniform_beta"]
        runs[(conv, eng, case, int(seed))] = Run(
            conv, eng, case, int(seed), scenes[case], summary, table, sims.get((eng, case, int(seed)))
        )
    ifc_table = cdfs.load_ifc(str(ifc_csv_path)) if ifc_csv_path else None
    return Study(facts, runs, _read_json(ifc_summary_path) if ifc_summary_path else {}, ifc_table)


def _read_json(path) -> dict:
    try:
        return json.loads(Path(path).read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc})") from None


# -------------------------------------------------------------------------- helpers ----
def _fmt(v, digits=3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    return f"{v:.{digits}g}" if abs(v) < 1000 else f"{v:.0f}"


def _with_ci(v, ci, digits=3) -> str:
    if ci and ci[0] is not None and ci[1] is not None:
        return f"{_fmt(v, digits)} [{_fmt(ci[0], digits)}, {_fmt(ci[1], digits)}]"
    return _fmt(v, digits)


def _row(view: View, eng, seed, case, run: Run, quantity: str, value, ci=(None, None)) -> dict:
    return {
        "setting": view.setting.name,
        "convention": run.convention,
        "engine": eng,
        "seed": seed,
        "case": case,
        "run": run.case,
        "scene": run.scene,
        "quantity": quantity,
        "value": value,
        "lo": ci[0] if ci else None,
        "hi": ci[1] if ci else None,
    }


def _case_texts(rows, digits=3) -> str:
    """'engine case value [lo, hi]' for each row, joined."""
    return "; ".join(f"{r['engine']} {r['run']} {_with_ci(r['value'], (r['lo'], r['hi']), digits)}" for r in rows)


def _per_case(view: View, quantity: str, key: str, ci_key: str | None, scenes=None, reference=None):
    """One row per run of the view: summary value ``quantities.<quantity>.<key>`` (or
    ``forces.<key>``) with its interval ``ci_key``; ``reference(run)`` fills a reference column."""
    rows = []
    for eng, seed, case, run in view.runs(scenes):
        block = (
            run.summary.get("forces") or {}
            if quantity == "forces"
            else run.summary.get("quantities", {}).get(quantity) or {}
        )
        ci = (block.get(ci_key) if ci_key else None) or [None, None]
        row = _row(view, eng, seed, case, run, f"{quantity}.{key}", block.get(key), ci)
        if reference is not None:
            row["reference"] = reference(run)
        rows.append(row)
    return rows


def _all(rows, test) -> bool | None:
    vals = [r for r in rows if r["value"] is not None]
    if not vals or len(vals) < len(rows):
        return None
    return all(test(r) for r in vals)


def pairwise_ks(view: View, quantity: str):
    """The largest KS distance of P(quantity) between two cases of one engine and seed, over the
    output grid of cdfs.csv, with the pair; one row per (engine, seed)."""
    rows = []
    for (eng, seed), by_case in sorted(view.rows.items()):
        best = (-1.0, None)
        for a, b in combinations(sorted(by_case), 2):
            ca, cb = by_case[a].curve(quantity), by_case[b].curve(quantity)
            if len(ca) != len(cb) or not np.allclose(ca["x"].to_numpy(), cb["x"].to_numpy()):
                continue
            d = stats.ks_distance(ca["cdf"].to_numpy(), cb["cdf"].to_numpy())
            if d > best[0]:
                best = (d, f"{by_case[a].case}-{by_case[b].case}")
        if best[1] is not None:
            rows.append(
                {
                    "setting": view.setting.name,
                    "convention": view.setting.convention,
                    "engine": eng,
                    "seed": seed,
                    "case": "all",
                    "run": best[1],
                    "quantity": f"max_pairwise_ks.{quantity}",
                    "value": best[0],
                    "lo": None,
                    "hi": None,
                }
            )
    return rows


# ---------------------------------------------------------------------- evaluators ----
FORCE_FACTOR = 10.0  # "exceed mg by an order of magnitude"
JUMP_MIN = 0.05  # a step of P(A) at -1 a reader sees in Fig. 4(b)
TENSILE_RARE = 0.05  # "rarely": at most one stressed grain in 20
SHM_TENSILE_MAX = 0.01  # "A > -1" for (nearly) every grain
PURE_SHEAR_MAX = 0.01  # "A -> -infinity ... doesn't occur"
DELTA50_MAX = 30.0  # "decays rapidly": half the contacts within the first third of [0, 90]
COLLAPSE_KS = 0.05  # curves within 5 % of P everywhere read as one
PEAK_TOL = 5.0  # "alpha ~ atan(mu)" within 5 deg (five 1-deg bins)
SLOPE_RANGE = (0.5, 1.5)  # the peak moves with atan(mu)
ALPHA50_RANGE = (33.0, 46.0)
UNIFORM_KS_MIN = 0.10  # "discrepancy": 5x the two-sample floors (~0.02) of these runs


def _forces(view: View) -> Outcome:
    rows = _per_case(view, "forces", "fn_median", "fn_median_ci95")
    judged = [r for r in rows if r["scene"] in GRAVITY_SCENES]
    ok = _all(judged, lambda r: r["value"] >= FORCE_FACTOR)
    return Outcome(ok, "median f_n / mg: " + _case_texts(rows), rows)


def _jump(view: View) -> Outcome:
    rows = _per_case(view, "A", "jump_at_m1", "jump_at_m1_ci95")
    return Outcome(_all(rows, lambda r: r["value"] >= JUMP_MIN), "P(-1.01 < A <= -0.99): " + _case_texts(rows), rows)


def _tensile(view: View) -> Outcome:
    rows = _per_case(view, "A", "P_A_below_m1.01", "P_A_below_m1.01_ci95")
    grav = [r for r in rows if r["scene"] in GRAVITY_SCENES]
    shear = [r for r in rows if r["scene"] == "shear"]
    rare = _all(grav, lambda r: r["value"] <= TENSILE_RARE)
    if not shear or rare is None:
        return Outcome(None, "P(A < -1.01): " + _case_texts(rows), rows)
    top = {e: max((r["value"] for r in grav if r["engine"] == e), default=-1.0) for e in {r["engine"] for r in rows}}
    except_shear = all(r["value"] is not None and r["value"] > top[r["engine"]] for r in shear)
    return Outcome(rare and except_shear, "P(A < -1.01): " + _case_texts(rows), rows)


def _shm(view: View) -> Outcome:
    rows = _per_case(view, "A", "P_A_below_m1.01", "P_A_below_m1.01_ci95", scenes=("shaken",))
    return Outcome(_all(rows, lambda r: r["value"] <= SHM_TENSILE_MAX), "P(A < -1.01): " + _case_texts(rows), rows)


def _pure_shear(view: View) -> Outcome:
    rows = _per_case(view, "A", "P_A_below_m3", "P_A_below_m3_ci95")
    return Outcome(_all(rows, lambda r: r["value"] <= PURE_SHEAR_MAX), "P(A <= -3): " + _case_texts(rows), rows)


def _delta_decay(view: View) -> Outcome:
    rows = _per_case(view, "delta", "delta50_deg", "delta50_ci95_deg")
    return Outcome(_all(rows, lambda r: r["value"] <= DELTA50_MAX), "delta50 [deg]: " + _case_texts(rows), rows)


def _delta_collapse(view: View) -> Outcome:
    rows = pairwise_ks(view, "delta")
    ok = _all(rows, lambda r: r["value"] <= COLLAPSE_KS) if rows else None
    return Outcome(
        ok,
        "largest KS of P(delta) between two cases: "
        + "; ".join(f"{r['engine']} {r['value']:.3f} ({r['run']})" for r in rows),
        rows,
    )


def _alpha_peak(view: View) -> Outcome:
    rows = _per_case(
        view, "alpha", "alpha_peak_deg", "alpha_peak_ci95_deg", reference=lambda run: run.q("alpha", "atan_mu_deg")
    )
    ok = _all(rows, lambda r: r.get("reference") is not None and abs(r["value"] - r["reference"]) <= PEAK_TOL)
    # where the peak comes from: the contacts of which one grain has a single loaded contact
    # (its stress is that one force) against the rest
    origin = []
    for eng, seed, case, run in view.runs():
        split = run.q("alpha", "by_fewest_contacts") or {}
        one, rest = split.get("1") or {}, split.get("2+") or {}
        total = one.get("n", 0) + rest.get("n", 0)
        if total:
            origin.append(_row(view, eng, seed, case, run, "alpha.one_contact_share", one.get("n", 0) / total))
            origin.append(_row(view, eng, seed, case, run, "alpha.one_contact_peak_deg", one.get("alpha_peak_deg")))
            origin.append(_row(view, eng, seed, case, run, "alpha.two_plus_peak_deg", rest.get("alpha_peak_deg")))
    return Outcome(
        ok,
        "peak of p(alpha) [deg] (atan mu): "
        + "; ".join(
            f"{r['engine']} {r['run']} {_with_ci(r['value'], (r['lo'], r['hi']))} ({_fmt(r.get('reference'))})"
            for r in rows
        ),
        rows + origin,
    )


def _alpha50(view: View) -> Outcome:
    rows = _per_case(view, "alpha", "alpha50_deg", "alpha50_ci95_deg")
    lo, hi = ALPHA50_RANGE
    ok = _all(
        rows,
        lambda r: (
            (r["hi"] if r["hi"] is not None else r["value"]) >= lo
            and (r["lo"] if r["lo"] is not None else r["value"]) <= hi
        ),
    )
    return Outcome(ok, "alpha50 [deg]: " + _case_texts(rows), rows)


def _uniform(view: View) -> Outcome:
    rows = _per_case(view, "delta", "ks_uniform_beta", None) + _per_case(view, "alpha", "ks_uniform_beta", None)
    return Outcome(
        _all(rows, lambda r: r["value"] >= UNIFORM_KS_MIN),
        "KS to uniform beta (delta; alpha): " + _case_texts(rows),
        rows,
    )


def _ifc(view: View) -> Outcome:
    rows, ok = [], True
    for q in ("delta", "alpha"):
        model = _per_case(view, q, "ks_ifc_both", None)
        uniform = _per_case(view, q, "ks_uniform_beta", None)
        for m, u in zip(model, uniform):
            m["reference"] = u["value"]
            rows.append(m)
            if m["value"] is None or u["value"] is None:
                ok = None if ok is not False else ok
            elif not m["value"] < u["value"]:
                ok = False
    return Outcome(
        ok if rows else None,
        "KS to IFC 'both' (to uniform beta): "
        + "; ".join(
            f"{r['engine']} {r['run']} {r['quantity'].split('.')[0]} {_fmt(r['value'])} ({_fmt(r.get('reference'))})"
            for r in rows
        ),
        rows,
    )


def _a_varies(view: View) -> Outcome:
    rows = pairwise_ks(view, "A") + pairwise_ks(view, "delta") + pairwise_ks(view, "alpha")
    ok = None
    for eng_seed in {(r["engine"], r["seed"]) for r in rows}:
        ks = {r["quantity"].split(".")[1]: r["value"] for r in rows if (r["engine"], r["seed"]) == eng_seed}
        if len(ks) < 3:
            continue
        this = ks["A"] > ks["delta"] and ks["A"] > ks["alpha"]
        ok = this if ok is None else (ok and this)
    return Outcome(
        ok,
        "largest KS between cases, A / delta / alpha: "
        + "; ".join(
            f"{e} " + " / ".join(f"{r['value']:.3f}" for r in rows if r["engine"] == e)
            for e in sorted({r["engine"] for r in rows})
        ),
        rows,
    )


def _ifc_homogeneity(view: View) -> Outcome:
    model = view.study.ifc_cdf("A")
    if model is None:
        return Outcome(None, "IFC curves unavailable", [])
    grid = cdfs.FINE_EDGES["A"]
    a50_ifc = stats.quantile(grid, model(grid), 0.5)
    rows = _per_case(view, "A", "A50", None, reference=lambda run: a50_ifc)
    ok = _all(rows, lambda r: abs(a50_ifc) < abs(r["value"]))
    return Outcome(ok, f"median A (IFC 'both' {a50_ifc:.3f}): " + _case_texts(rows), rows)


def _ifc_frictionless(study: Study) -> Outcome:
    both = study.ifc_summary.get("both") or {}
    lo, hi = both.get("A_min"), both.get("A_max")
    if lo is None or hi is None:
        return Outcome(None, "IFC summary unavailable", [])
    ok = lo >= -1.0 - 1e-9 and hi <= 1e-9
    row = {
        "setting": "IFC",
        "convention": "",
        "engine": "",
        "seed": "",
        "case": "IFC both",
        "run": "IFC both",
        "quantity": "A_range",
        "value": lo,
        "lo": lo,
        "hi": hi,
    }
    return Outcome(ok, f"IFC 'both': A in [{lo:.3f}, {hi:.3f}] (sigma1/sigma2 >= 0 iff A in [-1, 0])", [row])


STATEMENTS = [
    Statement(
        "contact_forces",
        "for which contact forces typically exceed $mg$ by an order of magnitude",
        "median normal force of the contacts of Fig. 4, in m g",
        f"median f_n >= {FORCE_FACTOR:g} mg in every gravity-driven case (the shear has no gravity: reported, not judged)",
        _forces,
        families=("fill", "friction"),
    ),
    Statement(
        "jump_at_minus1",
        "The jump at $A=-1$ ($\\sigma_1$=0) indicates a single dominant stress transmission direction, "
        "and its presence even in shear implies gravity is not solely responsible.",
        "P(-1.01 < A <= -0.99), the step of P(A) at -1",
        f"a step >= {JUMP_MIN} in every case, shear included (a visible step of Fig. 4(b))",
        _jump,
        families=("packing", "fill", "friction"),
    ),
    Statement(
        "tensile_rare",
        "the combined effect might nonetheless produce a tensile $\\sigma_1$. This occurs rarely, however, "
        "as demonstrated by the low $P(A)$ when $A<-1$, except in simple shear where tangential and normal "
        "forces are comparable.",
        "P(A < -1.01), the share of stressed grains with a tensile sigma1",
        f"<= {TENSILE_RARE} in every hopper and shaken case, and larger in the shear than in any of them",
        _tensile,
        families=("packing", "fill", "friction"),
    ),
    Statement(
        "shm_above_minus1",
        "For the SHM case, $A>-1$ due to the dominance of compressive forces as a result of heavy oscillation.",
        "P(A < -1.01) in the shaken hopper",
        f"<= {SHM_TENSILE_MAX} (allows the grid step and rounding)",
        _shm,
    ),
    Statement(
        "no_pure_shear",
        "A local pure shear would produce compressive and extensive stresses of equal magnitude, giving "
        "$\\sigma_1/\\sigma_2=-1$ and $A\\to-\\infty$. This doesn't occur in simulations",
        "P(A <= -3)",
        f"<= {PURE_SHEAR_MAX} in every case",
        _pure_shear,
        families=("packing", "friction"),
    ),
    Statement(
        "frictionless_compressive",
        "For noncohesive frictionless particles both principal stresses are compressive, so "
        "$\\sigma_1/\\sigma_2>0$ as for the IFC model.",
        "range of A in the IFC model under 'both' (every simulation here is frictional)",
        "A within [-1, 0] for every IFC configuration (sigma1/sigma2 >= 0)",
        None,
    ),
    Statement(
        "delta_decays",
        "The distribution $p(\\delta)$ decays rapidly with $\\delta$",
        "delta50, where P(delta) = 0.5 (uniform beta: 45 deg)",
        f"delta50 <= {DELTA50_MAX:g} deg in every case (half the contacts within the first third of [0, 90])",
        _delta_decay,
        families=("packing", "fill", "friction"),
    ),
    Statement(
        "delta_collapse",
        "collapsing across all cases Fig.~\\ref{fig_4}(c)",
        "largest KS distance of P(delta) between two cases of one engine",
        f"<= {COLLAPSE_KS} (curves within 5 % of P everywhere read as one)",
        _delta_collapse,
        families=("packing", "fill", "friction"),
    ),
    Statement(
        "alpha_peak_atan_mu",
        "$p(\\alpha)$ exhibiting peaks at $\\alpha \\approx \\tan^{-1}(\\mu)$ due to the full mobilization "
        "of friction at sliding contacts",
        "peak of p(alpha) (1 deg bins, 95 % bootstrap interval) against atan(mu) of the run",
        f"|peak - atan mu| <= {PEAK_TOL:g} deg in every case",
        _alpha_peak,
        families=("friction", "fill", "packing"),
    ),
    Statement(
        "alpha50_range",
        "prescribing $\\alpha_\\mathrm{max}\\approx 33-46$ (where $P(\\alpha)=0.5$, Fig.~\\ref{fig_4}(f))",
        "alpha50, where P(alpha) = 0.5, with its 95 % bootstrap interval",
        "every case's interval meets [33, 46] deg",
        _alpha50,
        families=("friction", "fill", "packing"),
    ),
    Statement(
        "uniform_discrepancy",
        "The discrepancy between the uniform-$\\beta$ distributions and those from the model and simulation "
        "demonstrates the non-triviality of the results",
        "KS of P(delta) and P(alpha) to the uniform-beta curves delta/90, (alpha/90)^2",
        f">= {UNIFORM_KS_MIN} in every case (5x the two-sample floors of these runs)",
        _uniform,
        families=("friction", "packing"),
    ),
    Statement(
        "ifc_agreement",
        "the broad agreement across our results highlights universality in $\\delta$ and $\\alpha$ that is "
        "captured by the primitive components of our model",
        "KS of P(delta), P(alpha) to the IFC model under 'both', against KS to uniform beta",
        "closer to the IFC model than to uniform beta, for delta and alpha, in every case",
        _ifc,
        families=("friction", "packing", "fill"),
    ),
    Statement(
        "a_varies_angles_robust",
        "while the distribution of $A$ varies with experimental details, the angles are sufficiently robust",
        "largest KS distance between two cases of one engine, for P(A), P(delta), P(alpha)",
        "larger for A than for delta and for alpha",
        _a_varies,
    ),
    Statement(
        "ifc_more_homogeneous",
        "whereas the IFC model permits greater homogeneity in the distribution of stress",
        "median A of each case against the IFC model's ('both'); A = 0 is an isotropic stress",
        "|median A| of the IFC model below every case's",
        _ifc_homogeneity,
        families=("packing", "fill"),
    ),
    Statement(
        "dominant_axis",
        "It likely relates to a dominant compressive axis of load transmission under dense conditions",
        "-",
        "-",
        None,
        not_testable="a hypothesis about the mechanism; the paper gives no measurable form of it",
    ),
    Statement(
        "gravity_integral",
        "When $C_L\\gg kmg$, the latter integrand is $c$-invariant and approximates the gravity-free distribution.",
        "-",
        "-",
        None,
        not_testable="k and C_L are not given; the forces' own statement (contact_forces) is tested instead",
    ),
]


# ------------------------------------------------------------------ friction slope ----
def friction_slopes(study: Study) -> Outcome:
    """Peak of p(alpha) against atan(mu) over the friction levers and their base case, per
    scene, engine and seed (main convention): the least-squares slope and its standard error."""
    rows, passes = [], []
    bases = {lv["base"] for lv in study.levers.values() if lv.get("family") == "friction"}
    for base in sorted(bases):
        names = [base] + [n for n, lv in study.levers.items() if lv.get("family") == "friction" and lv["base"] == base]
        for eng in study.engines:
            for seed in study.facts.get("seeds", [1]):
                pts = []
                for n in names:
                    run = study.runs.get((study.main, eng, n, int(seed)))
                    if run is not None and run.q("alpha", "alpha_peak_deg") is not None:
                        pts.append(
                            (
                                run.q("alpha", "atan_mu_deg"),
                                run.q("alpha", "alpha_peak_deg"),
                                (run.summary.get("forces") or {}).get("sliding_fraction"),
                                n,
                            )
                        )
                if len(pts) < 2:
                    continue
                slope, se = stats.fit_slope([p[0] for p in pts], [p[1] for p in pts])
                passes.append(SLOPE_RANGE[0] <= slope <= SLOPE_RANGE[1])
                rows.append(
                    {
                        "setting": "friction levers",
                        "convention": study.main,
                        "engine": eng,
                        "seed": seed,
                        "case": base,
                        "run": ",".join(p[3] for p in pts),
                        "quantity": "alpha_peak_slope_on_atan_mu",
                        "value": slope,
                        "lo": slope - 1.96 * se if math.isfinite(se) else None,
                        "hi": slope + 1.96 * se if math.isfinite(se) else None,
                        "points": "; ".join(
                            f"mu={math.tan(math.radians(p[0])):.2g}: peak {_fmt(p[1])} "
                            f"(atan {p[0]:.1f}), sliding {_fmt(p[2])}"
                            for p in pts
                        ),
                    }
                )
    text = "; ".join(
        f"{r['engine']} {r['case']}: slope {_with_ci(r['value'], (r['lo'], r['hi']))} [{r['points']}]" for r in rows
    )
    return Outcome(all(passes) if passes else None, text or "no friction levers analysed", rows)


# ----------------------------------------------------------------------- the study ----
def evaluate(study: Study) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(statements, values): one row per statement with its verdict; every number behind them."""
    settings = study.settings()
    main = next((s for s in settings if s.kind == "convention" and s.convention == study.main), None)
    statements, values = [], []
    for st in STATEMENTS:
        rec = {"key": st.key, "statement": st.words, "quantity": st.quantity, "criterion": st.criterion}
        if st.not_testable:
            rec.update(
                default="",
                default_passes="",
                settings="",
                verdict="not testable",
                reproduced_under="",
                why=st.not_testable,
            )
            statements.append(rec)
            continue
        if st.evaluate is None:  # the IFC model's own statement
            out = _ifc_frictionless(study)
            values += [{**r, "statement": st.key} for r in out.rows]
            rec.update(
                default=out.text,
                default_brief=f"IFC A in [{_fmt(out.rows[0]['lo'])}, {_fmt(out.rows[0]['hi'])}]" if out.rows else "n/a",
                default_passes=out.passes,
                settings="",
                verdict=("reproduced" if out.passes else "not reproduced")
                if out.passes is not None
                else "not testable",
                reproduced_under="IFC model" if out.passes else "",
                why="holds in the model; not testable in the simulations, whose grains are all frictional",
            )
            statements.append(rec)
            continue
        outcomes = {}
        for s in settings:
            if s.kind == "lever" and st.families and s.family not in st.families:
                continue
            if s.kind == "lever" and not st.families:
                continue
            out = st.evaluate(View(study, s))
            outcomes[s.name] = (s, out)
            values += [{**r, "statement": st.key} for r in out.rows]
        if st.key == "alpha_peak_atan_mu":
            slope = friction_slopes(study)
            values += [{**r, "statement": st.key} for r in slope.rows]
            rec["friction_slope"] = slope.text
            rec["friction_slope_passes"] = slope.passes
        base = outcomes.get(main.name)[1] if main is not None and main.name in outcomes else Outcome(None, "")
        passing = [name for name, (s, out) in outcomes.items() if out.passes and name != (main.name if main else None)]
        rec["default"] = base.text
        rec["default_brief"] = brief(base.rows)
        rec["default_passes"] = base.passes
        rec["settings"] = " | ".join(
            f"{name}: {_mark(out.passes)}"
            for name, (s, out) in outcomes.items()
            if name != (main.name if main else None)
        )
        for name, (_, out) in outcomes.items():
            rec[f"setting:{name}"] = f"{_mark(out.passes)}: {out.text}"
        if base.passes:
            rec.update(verdict="reproduced", reproduced_under=main.name, why=main.why)
        elif passing:
            rec.update(
                verdict="reproduced under other settings",
                reproduced_under=", ".join(passing),
                why=" / ".join(f"{n}: {outcomes[n][0].why}" for n in passing),
                under_brief=brief(outcomes[passing[0]][1].rows),
            )
        elif base.passes is None and not any(out.passes is not None for _, out in outcomes.values()):
            rec.update(
                verdict="not testable",
                reproduced_under="",
                why="no run of the study has the quantity (a scene or engine missing)",
            )
        else:
            rec.update(verdict="not reproduced under any setting tried", reproduced_under="", why="")
        statements.append(rec)
    front = [
        "key",
        "statement",
        "quantity",
        "criterion",
        "verdict",
        "reproduced_under",
        "why",
        "default_brief",
        "under_brief",
        "default",
        "default_passes",
        "settings",
        "friction_slope",
        "friction_slope_passes",
    ]
    table = pd.DataFrame(statements)
    table = table[[c for c in front if c in table.columns] + [c for c in table.columns if c not in front]]
    cols = [
        "statement",
        "setting",
        "convention",
        "engine",
        "seed",
        "case",
        "run",
        "scene",
        "quantity",
        "value",
        "lo",
        "hi",
        "reference",
        "points",
    ]
    vals = pd.DataFrame(values)
    for c in cols:
        if c not in vals.columns:
            vals[c] = None
    return table, vals[cols]


def brief(rows: list) -> str:
    """A short text of an outcome's numbers: per scene the range over its cases and engines
    (pairwise rows: the largest), in scene order hopper, shaken, shear."""
    main = [r for r in rows if r.get("value") is not None and r.get("quantity") not in ORIGIN_QUANTITIES]
    if not main:
        return "n/a"
    if all(r.get("case") == "all" for r in main):
        by_q = {}
        for r in main:
            by_q.setdefault(r["quantity"].split(".")[-1], []).append(r["value"])
        return "; ".join(f"{q} max {_fmt(max(v))}" for q, v in by_q.items())
    parts = []
    for sc in ("hopper", "shaken", "shear", ""):
        v = [r["value"] for r in main if (r.get("scene") or "") == sc]
        if not v:
            continue
        label = sc or "IFC"
        parts.append(f"{label} {_fmt(min(v))}" if min(v) == max(v) else f"{label} {_fmt(min(v))}–{_fmt(max(v))}")
    return "; ".join(parts)


def _mark(passes) -> str:
    return "pass" if passes else ("n/a" if passes is None else "fail")


def shear_states(study: Study) -> pd.DataFrame:
    """2D pressure and inertial number of every shear run of the study (one row per run)."""
    rows = []
    seen = set()
    for (_, eng, case, seed), run in study.runs.items():
        if run.scene != "shear" or run.sim is None or (eng, case, seed) in seen:
            continue
        seen.add((eng, case, seed))
        st = scene.shear_state(run.sim)
        facts = study.cases.get(case) or study.levers.get(case) or {}
        rows.append(
            {
                "engine": eng,
                "case": case,
                "seed": seed,
                "phi": facts.get("phi"),
                "mu": facts.get("mu"),
                "pressure_2d": st["pressure_2d"],
                "inertial_number": st["inertial_number"],
            }
        )
    return pd.DataFrame(rows)


def _cell(v, limit=None) -> str:
    text = "" if v is None or (isinstance(v, float) and not math.isfinite(v)) else str(v)
    text = text.replace("|", "/").replace("\n", " ")
    return text if limit is None or len(text) <= limit else text[: limit - 3] + "..."


def markdown(statements: pd.DataFrame, shear: pd.DataFrame | None = None, main: str = "") -> str:
    """The report's section: one line per statement (verdict first), then the friction slopes and
    the shear states."""
    lines = [
        "## The paper's statements against this reproduction",
        "",
        f"Main convention: `{main}`. Generated by `snakemake fidelity` (`postproc/fidelity.py`): the criterion "
        "of each statement is in `fidelity/statements.csv`, every number with its 95 % block-bootstrap "
        "interval in `fidelity/values.csv`.",
        "",
        "| statement (the paper's words) | main convention | verdict | reproduced under |",
        "|---|---|---|---|",
    ]
    for _, r in statements.iterrows():
        under = _cell(r.get("reproduced_under"), 160)
        if _cell(r.get("under_brief")):
            under += f" ({_cell(r.get('under_brief'))})"
        lines.append(
            f"| `{r['key']}`: {_cell(r['statement'], 120)} | {_cell(r.get('default_brief'))} | "
            f"**{r['verdict']}** | {under} |"
        )
    slopes = [r for _, r in statements.iterrows() if _cell(r.get("friction_slope"))]
    for r in slopes:
        lines += ["", f"Peak of p(α) against atan μ over the friction levers: {_cell(r['friction_slope'])}."]
    if shear is not None and len(shear):
        lines += [
            "",
            "Shear runs (sampled window): 2D pressure P [m g/d_p] and inertial number I.",
            "",
            "| engine | run | phi | mu | P | I |",
            "|---|---|---|---|---|---|",
        ]
        for _, r in shear.iterrows():
            lines.append(
                f"| {r['engine']} | {r['case']} | {_fmt(r['phi'])} | {_fmt(r['mu'])} | "
                f"{_fmt(r['pressure_2d'], 4)} | {_fmt(r['inertial_number'], 2)} |"
            )
    return "\n".join(lines) + "\n"
