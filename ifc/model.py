"""IFC distributions for the four constraint sets: p(beta), p(A), p(delta), p(alpha).

:func:`run_model` is the one entry point used by the CLI, the figures and the post-processing;
:func:`distributions` returns its tidy table.

Weights.  Every admissible single-disk configuration (grid point, sign of c) has weight 1 in
p(beta) and p(A); every admissible (P1, P2) pair of the same sign has weight 1 in p(delta) and
p(alpha).  Sets without a force constraint therefore average c > 0 and c < 0 equally, the
force-constrained sets use c > 0 only (see :mod:`ifc.constraints`).

Quantities and bins (tidy table columns constraint, quantity, bin_lo, bin_hi, pdf, cdf):

* beta  -- |beta| on [0, 90] (the full p(beta) is symmetric about 0; the paper plots beta >= 0)
* A     -- on [-3, 3] (|A| < 3 on every grid; A -> +-3 only at the triangle vertices)
* delta, alpha -- on [0, 90]
pdf integrates to 1 per (constraint, quantity); cdf is the cumulative probability at bin_hi.

Degenerate points are excluded and counted per reason in ``summary[set]['n_excluded']``
(reasons from :mod:`ifc.equilibrium`: singular, zero_stress, isotropic); see that module's
docstring for the rules.  Counting convention: a degenerate grid point is counted for a set when
it satisfies the set's angle constraint and, for force-constrained sets with no tensile
allowance, lies in the paper's closed red region 0 <= theta2 <= 180 <= theta3 <= theta2 + 180
(its forces are undefined there, so the force test itself cannot be applied); the count is per
sign of c that the set admits.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from postproc import stats

from . import constraints as cs
from . import equilibrium as eq
from .pairs import (
    DEFAULT_DELTA_RESOLUTION,
    PairSamples,
    angle_bin_index,
    pair_histograms_bruteforce,
    pair_histograms_exact,
    uniform_beta_samples,
)

QUANTITIES = ("beta", "A", "delta", "alpha")
A_RANGE = (-3.0, 3.0)
DEFAULT_A_BIN = 0.02
DEFAULT_ANGLE_BIN = 1.0


@dataclass
class SetSamples:
    """Admissible single-disk samples of one constraint set (all signs pooled).

    theta2, theta3, sign, beta, A : shape (N,) -- beta after the sign rule, NaN where undefined
    beta_ok                       : shape (N,) bool, False for isotropic points
    n_excluded                    : counts per reason
    """

    cset: cs.ConstraintSet
    theta2: np.ndarray
    theta3: np.ndarray
    sign: np.ndarray
    beta: np.ndarray
    A: np.ndarray
    beta_ok: np.ndarray
    grid: np.ndarray
    n_excluded: dict = field(default_factory=dict)

    def pair_samples(self, sign: int) -> PairSamples:
        """The sign-`sign` subset with defined beta, for the pair code."""
        sel = (self.sign == sign) & self.beta_ok
        return PairSamples(self.theta2[sel], self.theta3[sel], self.beta[sel], self.grid, region_rules=self.cset.angles)


def _red_region(t2, t3):
    tol = cs.TOL_DEG
    return (t2 >= -tol) & (t2 <= 180 + tol) & (t3 >= 180 - tol) & (t3 <= t2 + 180 + tol)


def set_samples(conf: cs.Configurations, cset: cs.ConstraintSet) -> SetSamples:
    """Select and sign-expand the admissible configurations of ``cset`` (vectorised)."""
    st = conf.state
    geo = cset.angle_mask(conf.theta2, conf.theta3)
    degenerate = (st.status == eq.SINGULAR) | (st.status == eq.ZERO_STRESS)
    count_zone = geo.copy()
    if cset.forces and cset.tensile_cap == 0.0:
        count_zone &= _red_region(conf.theta2, conf.theta3)
    parts = []
    n_exc = {name: 0 for name in eq.STATUS_NAMES.values()}
    for sign in cset.signs():
        for code, name in ((eq.SINGULAR, "singular"), (eq.ZERO_STRESS, "zero_stress")):
            n_exc[name] += int(np.count_nonzero(count_zone & (st.status == code)))
        keep = geo & ~degenerate & cset.force_mask(st.F2, st.F3, sign)
        beta, A = st.beta[keep], st.A[keep]
        if sign < 0:
            beta, A = eq.swap_for_negative_c(beta, A)
        ok = st.status[keep] == eq.OK
        n_exc["isotropic"] += int(np.count_nonzero(~ok))
        beta = np.where(ok, beta, np.nan)
        parts.append((conf.theta2[keep], conf.theta3[keep], np.full(ok.size, sign, np.int8), beta, A, ok))
    cat = [np.concatenate(p) for p in zip(*parts)]
    return SetSamples(cset, *cat, grid=conf.grid, n_excluded=n_exc)


#: columns of the tidy table, in order
TIDY_COLUMNS = ("constraint", "quantity", "bin_lo", "bin_hi", "pdf", "cdf")


def _tidy(constraint, quantity, edges, counts) -> dict:
    """One (constraint, quantity) block of the tidy table as columns {name: array (n,)}."""
    counts = np.asarray(counts, float)
    total = counts.sum()
    width = np.diff(edges)
    pdf = counts / (total * width) if total > 0 else np.zeros_like(counts)
    cdf = np.cumsum(counts) / total if total > 0 else np.zeros_like(counts)
    n = counts.size
    return {
        "constraint": np.full(n, constraint, dtype=object),
        "quantity": np.full(n, quantity, dtype=object),
        "bin_lo": edges[:-1],
        "bin_hi": edges[1:],
        "pdf": pdf,
        "cdf": cdf,
    }


def _concat(blocks) -> dict:
    """Tidy blocks (see :func:`_tidy`) stacked into one table of columns."""
    return {c: np.concatenate([b[c] for b in blocks]) for c in TIDY_COLUMNS}


def tidy_frame(columns: dict):
    """The tidy columns as a pandas.DataFrame (pandas is imported here, on first use)."""
    import pandas as pd  # noqa: PLC0415

    return pd.DataFrame({c: (list(columns[c]) if columns[c].dtype == object else columns[c]) for c in TIDY_COLUMNS})


def tidy_csv(columns: dict) -> str:
    """CSV text of the tidy columns, byte-identical to ``tidy_frame(columns).to_csv(index=False)``
    (floats in their shortest round-trip form, as pandas writes them; tested)."""
    rows = zip(*(columns[c].tolist() for c in TIDY_COLUMNS))
    return (
        ",".join(TIDY_COLUMNS) + "\n" + "".join(f"{c},{q},{lo!r},{hi!r},{p!r},{cd!r}\n" for c, q, lo, hi, p, cd in rows)
    )


def angle_edges(bin_width: float = DEFAULT_ANGLE_BIN) -> np.ndarray:
    n = int(round(90.0 / bin_width))
    return np.linspace(0.0, 90.0, n + 1)


def A_edges(bin_width: float = DEFAULT_A_BIN) -> np.ndarray:
    n = int(round((A_RANGE[1] - A_RANGE[0]) / bin_width))
    return np.linspace(A_RANGE[0], A_RANGE[1], n + 1)


def single_histograms(s: SetSamples, angle_bin=DEFAULT_ANGLE_BIN, A_bin=DEFAULT_A_BIN):
    """(beta_counts, A_counts): |beta| histogram on angle_edges, A histogram on A_edges."""
    nb = int(round(90.0 / angle_bin))
    b = np.abs(s.beta[s.beta_ok])
    beta_counts = np.bincount(angle_bin_index(b, angle_bin, nb), minlength=nb)
    ea = A_edges(A_bin)
    if np.any(np.abs(s.A) > A_RANGE[1]):
        raise RuntimeError("A outside [-3, 3]: the histogram range assumption is violated")
    A_counts = np.histogram(s.A, bins=ea)[0]
    return beta_counts, A_counts


def pair_counts(s: SetSamples, angle_bin=DEFAULT_ANGLE_BIN, method="exact", delta_resolution=DEFAULT_DELTA_RESOLUTION):
    """Pooled-over-signs (delta_counts, alpha_counts) for a set, shapes (90/angle_bin,).

    method: 'exact' (class prefix sums, exact), 'fft' (same alpha; delta by cloud-in-cell FFT,
    approximate) or 'bruteforce' (4D reference loop).

    c < 0 with the same configurations as c > 0 (every set without a force constraint): the
    swap rule moves beta1 and beta2 together, which changes beta1 + beta2 by 0 or +-180 and so
    leaves every pair's delta unchanged (exactly: beta is on the 2**-24 deg lattice, where
    beta -+ 90 and the sums are exact).  The exact method then reuses the c > 0 delta counts
    and computes only alpha for c < 0.  The tests check this against the direct count.
    """
    nb = int(round(90.0 / angle_bin))
    d = np.zeros(nb)
    a = np.zeros(nb, np.int64)
    positive = None  # (PairSamples, delta counts) of c > 0
    for sign in s.cset.signs():
        ps = s.pair_samples(sign)
        if method in ("exact", "fft"):
            mirror = (
                method == "exact"
                and sign < 0
                and positive is not None
                and np.array_equal(ps.theta2, positive[0].theta2)
                and np.array_equal(ps.theta3, positive[0].theta3)
            )
            dd, aa = pair_histograms_exact(ps, angle_bin, delta_resolution, delta_method=None if mirror else method)
            if mirror:
                dd = positive[1]
        elif method == "bruteforce":
            dd, aa = pair_histograms_bruteforce(ps, angle_bin)
        else:
            raise ValueError(f"method must be 'exact', 'fft' or 'bruteforce', got {method!r}")
        if sign > 0:
            positive = (ps, dd)
        d += dd
        a += aa
    return d, a


def crossing(edges, cdf, level=0.5) -> float:
    """x where the piecewise-linear CDF (0 at edges[0], cdf[i] at edges[i+1]) reaches level:
    :func:`postproc.stats.quantile` of that CDF on the bin edges."""
    return stats.quantile(np.asarray(edges, float), np.concatenate([[0.0], cdf]), level)


@dataclass
class ModelResult:
    """Output of :func:`run_model`: tidy table, summary dict and the per-set samples.

    columns : the tidy table as {column: array (n_rows,)} (see :data:`TIDY_COLUMNS`)
    table   : the same as a pandas.DataFrame, built on first access
    """

    columns: dict
    summary: dict
    samples: dict
    conf: cs.Configurations

    @cached_property
    def table(self):
        return tidy_frame(self.columns)


def run_model(
    step: float = 1.0,
    sampling: str = "centred",
    sets=None,
    angle_bin: float = DEFAULT_ANGLE_BIN,
    A_bin: float = DEFAULT_A_BIN,
    min_separation: float = 60.0,
    tensile_cap: float = 0.0,
    method: str = "exact",
    delta_resolution: float = DEFAULT_DELTA_RESOLUTION,
) -> ModelResult:
    """Compute all four distributions for the constraint sets (default: the paper's four).

    step, sampling : grid (see :func:`ifc.constraints.angle_grid`)
    sets           : iterable of set names or ConstraintSet objects (default none, angles,
                     forces, both)
    """
    t0 = time.perf_counter()
    conf = cs.configurations(step, sampling)
    std = cs.standard_sets(min_separation, tensile_cap)
    if sets is None:
        sets = list(std)
    sets = [std[x] if isinstance(x, str) else x for x in sets]
    tables, summary, samples = [], {}, {}
    ea, eang = A_edges(A_bin), angle_edges(angle_bin)
    for cset in sets:
        ts = time.perf_counter()
        s = set_samples(conf, cset)
        samples[cset.name] = s
        bc, ac = single_histograms(s, angle_bin, A_bin)
        dc, alc = pair_counts(s, angle_bin, method, delta_resolution)
        parts = {"beta": (eang, bc), "A": (ea, ac), "delta": (eang, dc), "alpha": (eang, alc)}
        for q in QUANTITIES:
            tables.append(_tidy(cset.name, q, *parts[q]))
        t_al = tables[-1]
        t_de = tables[-2]
        summary[cset.name] = {
            "A_min": float(np.min(s.A)) if s.A.size else None,
            "A_max": float(np.max(s.A)) if s.A.size else None,
            "alpha_peak_deg": float(0.5 * (eang[:-1] + eang[1:])[int(np.argmax(alc))]),
            "alpha50_deg": crossing(eang, t_al["cdf"]),
            "delta50_deg": crossing(eang, t_de["cdf"]),
            "n_configs": int(s.A.size),
            "n_configs_beta": int(np.count_nonzero(s.beta_ok)),
            "n_pairs": int(round(float(np.sum(alc)))),
            "n_excluded": dict(s.n_excluded),
            "signs_of_c": list(cset.signs()),
            "min_separation_deg": cset.min_separation,
            "tensile_cap": cset.tensile_cap,
            "seconds": time.perf_counter() - ts,
        }
    columns = _concat(tables)
    summary["step"] = step
    summary["sampling"] = sampling
    summary["method"] = method
    summary["delta_resolution_deg"] = delta_resolution
    summary["angle_bin_deg"] = angle_bin
    summary["A_bin"] = A_bin
    summary["seconds"] = time.perf_counter() - t0
    return ModelResult(columns, summary, samples, conf)


def distributions(step: float = 1.0, sampling: str = "centred", **kw):
    """Tidy table constraint, quantity, bin_lo, bin_hi, pdf, cdf (see module docstring)."""
    return run_model(step, sampling, **kw).table


def uniform_beta_baseline(n: int = 3600, angle_bin: float = DEFAULT_ANGLE_BIN):
    """P(delta), P(alpha) for beta1, beta2 ~ U(-90, 90] through the same exact pair code.

    Returns the tidy layout with constraint = "uniform_beta" and quantities delta, alpha; the
    analytic limits are P(delta) = delta/90 and P(alpha) = (alpha/90)^2.
    """
    d, a = pair_histograms_exact(uniform_beta_samples(n), angle_bin)
    e = angle_edges(angle_bin)
    return tidy_frame(_concat([_tidy("uniform_beta", "delta", e, d), _tidy("uniform_beta", "alpha", e, a)]))
