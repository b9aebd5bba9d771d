"""Pooled distributions of A, delta, alpha (and |beta|) over snapshots, with block
bootstrap bands, uniform-beta baselines, IFC model curves and KS distances.

Memory is bounded: each snapshot contributes a histogram on a fine fixed grid
(:data:`FINE_EDGES`), and everything (CDFs, bootstrap, KS, alpha50, peak of p(alpha)) is
computed from those counts.  The ECDF is exact at every fine-grid edge; KS distances are
evaluated on the fine grid (0.05 deg for angles, 0.005 for A).

Angles in degrees.  Uniform-beta baselines (beta_1, beta_2 ~ U[-90, 90]):
P(delta) = delta / 90, P(alpha) = (alpha / 90)^2, P(|beta|) = |beta| / 90.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import kernels, stats

QUANTITIES = ("A", "delta", "alpha", "beta")
FINE_EDGES = {
    "A": np.round(np.linspace(-5.0, 3.0, 1601), 10),
    "delta": np.round(np.linspace(0.0, 90.0, 1801), 10),
    "alpha": np.round(np.linspace(0.0, 90.0, 1801), 10),
    "beta": np.round(np.linspace(0.0, 90.0, 1801), 10),
    # log10 of the compressive normal force of the delta/alpha contacts [log10 force units],
    # for its median (0.005 in log10 = 1.2 % in force); summary.json only, not in cdfs.csv
    "log10_fn": np.round(np.linspace(-8.0, 8.0, 3201), 10),
}
OUTPUT_STRIDE = {"A": 10, "delta": 10, "alpha": 10, "beta": 10}  # 0.05 in A, 0.5 deg


def uniform_beta_cdf(quantity: str, x: np.ndarray) -> np.ndarray | None:
    """CDF of ``quantity`` if beta_1, beta_2 were uniform on [-90, 90]; None for A."""
    x = np.clip(np.asarray(x, float) / 90.0, 0.0, 1.0)
    if quantity == "delta" or quantity == "beta":
        return x
    if quantity == "alpha":
        return x**2
    return None


def _edge_index(v: np.ndarray, e: np.ndarray) -> np.ndarray:
    """``np.searchsorted(e, v, side='left')`` for an (almost) uniform grid ``e``, in O(1) per
    value: the index from the grid step, then one comparison with each neighbouring edge
    fixes any rounding (exactly equal to searchsorted, tested)."""
    n = len(e)
    h = (e[-1] - e[0]) / (n - 1)
    k = np.ceil((v - e[0]) * (1.0 / h))
    np.clip(k, 0, n, out=k)
    k = k.astype(np.intp)
    ext = np.concatenate([[-np.inf], e, [np.inf]])  # ext[k] = e[k-1], ext[k+1] = e[k]
    k -= ext[k] >= v  # e[k-1] >= v: one step left
    k += ext[k + 1] < v  # e[k] < v: one step right
    return k


def fine_counts(values: np.ndarray, quantity: str) -> np.ndarray:
    """Histogram of finite ``values`` on FINE_EDGES[quantity]: counts[k] = #{e_{k-1} < v <=
    e_k} (k = 0 underflow, k = len(edges) overflow).  Returns (len(edges)+1,) int64.  The
    compiled loop (:mod:`postproc.kernels`) bins the same way when it is built."""
    e = FINE_EDGES[quantity]
    if kernels.available():
        counts = np.zeros(len(e) + 1, np.int64)
        kernels.fine_counts(values, e, counts)
        return counts
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    idx = _edge_index(v, e)
    return np.bincount(idx, minlength=len(e) + 1).astype(np.int64)


class PooledCDF:
    """Accumulates per-snapshot histograms for one quantity."""

    def __init__(self, quantity: str):
        self.quantity = quantity
        self.blocks: list[np.ndarray] = []

    def add(self, values: np.ndarray) -> None:
        """One snapshot's values (any shape; non-finite ones are skipped) as one block."""
        self.blocks.append(fine_counts(values, self.quantity))

    def add_parts(self, parts) -> None:
        """One snapshot as one block from several masked arrays: ``parts`` is a sequence of
        ``(values, mask, take_abs)`` ((m,) arrays, mask (m,) bool or None); the same counts as
        :meth:`add` of the concatenation of ``|values|[mask]`` (or ``values[mask]``), without it."""
        e = FINE_EDGES[self.quantity]
        if not kernels.available():
            vals = [np.abs(v) if a else np.asarray(v) for v, _, a in parts]
            self.add(np.concatenate([v if m is None else v[m] for v, (_, m, _) in zip(vals, parts)]))
            return
        counts = np.zeros(len(e) + 1, np.int64)
        for values, mask, take_abs in parts:
            kernels.fine_counts(values, e, counts, mask, take_abs)
        self.blocks.append(counts)

    @property
    def counts(self) -> np.ndarray:
        e = FINE_EDGES[self.quantity]
        return np.sum(self.blocks, axis=0) if self.blocks else np.zeros(len(e) + 1, np.int64)

    @property
    def n(self) -> int:
        return int(self.counts.sum())

    def cdf_at_edges(self, counts: np.ndarray | None = None) -> np.ndarray:
        """ECDF at each fine edge, (len(edges),) (NaN when empty)."""
        return stats.cdf_from_counts(self.counts if counts is None else counts)

    def bootstrap_counts(self, n_boot: int = 200, seed: int = 0) -> np.ndarray:
        """(n_boot, len(edges) + 1) histograms from resampling snapshots (blocks) with
        replacement (:func:`stats.block_weights`)."""
        B = np.asarray(self.blocks, float)
        if len(B) == 0:
            return np.zeros((n_boot, len(FINE_EDGES[self.quantity]) + 1))
        return stats.block_weights(len(B), n_boot, seed) @ B

    def bootstrap(self, n_boot: int = 200, seed: int = 0) -> np.ndarray:
        """(n_boot, len(edges)) ECDFs from resampling snapshots (blocks) with replacement."""
        return self.cdf_at_edges(self.bootstrap_counts(n_boot, seed))

    def cdf_at(self, x: float, counts: np.ndarray | None = None):
        """ECDF at the fine edge ``x`` (must be an edge): P(v <= x), from ``counts`` (..., n + 1)
        or the pooled counts."""
        e = FINE_EDGES[self.quantity]
        k = int(np.argmin(np.abs(e - x)))
        if abs(e[k] - x) > 1e-9 * max(1.0, abs(x)):
            raise ValueError(f"{x} is not an edge of the {self.quantity} grid")
        return self.cdf_at_edges(counts)[..., k]

    def table(self, case: str, n_boot: int = 200, seed: int = 0) -> pd.DataFrame:
        """Rows ``case,quantity,x,cdf,lo,hi`` on the output grid (95 % block-bootstrap)."""
        e = FINE_EDGES[self.quantity]
        k = np.arange(0, len(e), OUTPUT_STRIDE[self.quantity])
        f = self.cdf_at_edges()[k]
        if self.n:
            bs = self.bootstrap(n_boot, seed)[:, k]
            bs = bs[np.isfinite(bs).all(axis=1)]
            lo, hi = np.percentile(bs, [2.5, 97.5], axis=0)
        else:
            lo = hi = f
        return pd.DataFrame({"case": case, "quantity": self.quantity, "x": e[k], "cdf": f, "lo": lo, "hi": hi})

    def quantile(self, p: float, cdf: np.ndarray | None = None) -> float:
        """x where the (linearly interpolated) ECDF reaches p (:func:`stats.quantile`)."""
        return stats.quantile(FINE_EDGES[self.quantity], self.cdf_at_edges() if cdf is None else cdf, p)

    def peak(self, width: float = stats.PEAK_BIN_DEG, counts: np.ndarray | None = None) -> float:
        """Centre of the most populated bin of ``width`` (same units as x) -- peak of the pdf."""
        return stats.peak(FINE_EDGES[self.quantity], self.counts if counts is None else counts, width)

    def ks(self, model_cdf) -> float:
        """sup |ECDF - F_model| over the fine grid.  ``model_cdf``: callable x -> F."""
        if self.n == 0 or model_cdf is None:
            return float("nan")
        e = FINE_EDGES[self.quantity]
        return stats.ks_distance(self.cdf_at_edges(), model_cdf(e))


# ---------------------------------------------------------------- IFC model curves ----
IFC_COLUMNS = ["constraint", "quantity", "bin_lo", "bin_hi", "pdf", "cdf"]


def load_ifc(ifc_csv: str | None = None, **kwargs) -> pd.DataFrame | None:
    """IFC distributions: from ``ifc_csv`` (``python -m ifc --out DIR`` ->
    DIR/distributions.csv) or, when None, from ``ifc.distributions(**kwargs)`` imported
    lazily.  Returns None when neither is available.  Raises on a malformed table."""
    if ifc_csv:
        try:
            df = pd.read_csv(ifc_csv)
        except (OSError, ValueError, pd.errors.EmptyDataError) as e:  # ParserError is a ValueError
            why = f"{e.strerror}" if isinstance(e, OSError) and e.strerror else str(e).strip().splitlines()[-1]
            raise ValueError(f"{ifc_csv}: cannot read the IFC table ({why})") from None
        src = ifc_csv
    else:
        try:
            import ifc  # noqa: PLC0415  (lazy: the model package is optional here)
        except ImportError:
            return None
        fn = getattr(ifc, "distributions", None)
        if fn is None:
            try:
                from ifc.model import distributions as fn  # noqa: PLC0415
            except ImportError:
                return None
        df = fn(**kwargs)
        src = "ifc.distributions()"
    missing = [c for c in IFC_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"{src}: IFC table lacks columns {missing}")
    numeric = df[["bin_lo", "bin_hi", "pdf", "cdf"]].apply(pd.to_numeric, errors="coerce")
    bad = np.nonzero(~np.isfinite(numeric.to_numpy(float)).all(axis=1))[0]
    if len(bad):
        raise ValueError(
            f"{src}, line {int(bad[0]) + 2}: IFC table row with a missing or "
            f"non-numeric bin_lo/bin_hi/pdf/cdf (truncated or malformed file)"
        )
    both = set(df.loc[df["constraint"] == "both", "quantity"])
    lacking = [q for q in ("A", "delta", "alpha") if q not in both]
    if lacking:
        raise ValueError(f"{src}: IFC table has no rows for constraint 'both' and quantity {', '.join(lacking)}")
    return df


def ifc_cdf(df: pd.DataFrame | None, quantity: str, constraint: str = "both"):
    """Callable x -> IFC CDF (piecewise linear through bin edges), or None."""
    if df is None:
        return None
    d = df[(df["constraint"] == constraint) & (df["quantity"] == quantity)].sort_values("bin_lo")
    if d.empty:
        return None
    x = np.concatenate([[d["bin_lo"].iloc[0]], d["bin_hi"].to_numpy(float)])
    F = np.concatenate([[0.0], d["cdf"].to_numpy(float)])
    return lambda v: np.interp(v, x, F, left=0.0, right=1.0)
