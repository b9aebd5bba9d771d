"""The samples of an analysed run, for comparing one run with another.

A run's samples are its fine-grid histogram counts (:data:`postproc.cdfs.FINE_EDGES`) of A, delta
and alpha, one row per snapshot: A over the non-rattler particles, delta and alpha over the
contacts, read from the analysis' ``particles.parquet`` and ``contacts.parquet``.  Two runs are
compared by the KS distance of their pooled ECDFs against the two-sample noise floor
sqrt(q95_a^2 + q95_b^2), q95 being a run's block-bootstrap floor (:func:`postproc.stats.bootstrap_ks`,
snapshots resampled as blocks).  Used by ``benchmarks/speed_accuracy.py``, ``preset_check.py``,
``engine_check.py`` and the quick-preset tests; the statistics themselves are :mod:`postproc.stats`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from . import cdfs, stats

QUANTITIES = ("A", "delta", "alpha")


@dataclass
class Samples:
    """Per-snapshot fine-grid histogram counts of A, delta and alpha of one run."""

    snapshots: np.ndarray  # (S,) timesteps
    counts: dict = field(default_factory=dict)  # quantity -> (S, G + 1) histogram counts

    def subset(self, idx) -> Samples:
        """The snapshots ``idx`` (indices into :attr:`snapshots`) only."""
        idx = np.asarray(idx)
        return Samples(self.snapshots[idx], {q: c[idx] for q, c in self.counts.items()})

    def n(self, q: str) -> int:
        """Number of values of quantity ``q`` over every snapshot."""
        return int(self.counts[q].sum())

    def cdf(self, q: str) -> np.ndarray:
        """Pooled ECDF of ``q`` at each fine edge (NaN when there is no value)."""
        return stats.cdf_from_counts(self.counts[q].sum(axis=0))

    def boot_q95(self, q: str, n_boot: int, seed: int = 0) -> float:
        """The run's noise floor of ``q``: 95th percentile of KS(bootstrap replicate, pooled ECDF)."""
        return stats.bootstrap_ks(self.counts[q], n_boot, seed)

    def quantile(self, q: str, p: float) -> float:
        """x where the pooled ECDF of ``q`` reaches ``p`` (linear between fine edges)."""
        return stats.quantile(cdfs.FINE_EDGES[q], self.cdf(q), p)


def pool(runs: list[Samples]) -> Samples:
    """The snapshots of several runs as one sample (e.g. two packings of one setting)."""
    return Samples(
        np.concatenate([r.snapshots for r in runs]),
        {q: np.concatenate([r.counts[q] for r in runs]) for q in runs[0].counts},
    )


def ks(a: Samples, b: Samples, q: str) -> float:
    """KS distance sup |F_a - F_b| of the pooled ECDFs of ``q`` on the fine grid."""
    return stats.ks_distance(a.cdf(q), b.cdf(q))


def load_samples(adir: Path, window: tuple[float, float] | None = None) -> Samples:
    """Fine-grid counts per snapshot from ``adir``/particles.parquet and contacts.parquet.
    ``window`` (lo, hi), from :func:`postproc.scene.analysis_window`: particles with y outside it
    (e.g. the LIGGGHTS shear's rough-wall grains) and every contact touching one are dropped, as
    postproc's ``--y-window`` does, so analyses made without that option give the same samples."""
    adir = Path(adir)
    P = pd.read_parquet(adir / "particles.parquet", columns=["snapshot", "id", "y", "A", "rattler"])
    Cn = pd.read_parquet(adir / "contacts.parquet", columns=["snapshot", "i", "j", "delta", "alpha"])
    if window is not None:
        out_of = (P["y"] < window[0]) | (P["y"] > window[1])
        wall = P.loc[out_of, ["snapshot", "id"]]
        P = P[~out_of]
        for col in ("i", "j"):
            m = (
                Cn.merge(wall, left_on=["snapshot", col], right_on=["snapshot", "id"], how="left", indicator=True)[
                    "_merge"
                ].to_numpy()
                == "both"
            )
            Cn = Cn[~m]
    P = P[~P["rattler"].astype(bool)]
    snaps = np.unique(np.concatenate([P["snapshot"].unique(), Cn["snapshot"].unique()]))
    out = Samples(snaps)
    for q, df in (("A", P), ("delta", Cn), ("alpha", Cn)):
        g = {s: v[q].to_numpy() for s, v in df.groupby("snapshot")}
        out.counts[q] = np.stack([cdfs.fine_counts(g.get(s, np.zeros(0)), q) for s in snaps])
    return out


def compare(a: Samples, b: Samples, q: str, q95_a: float, q95_b: float) -> dict:
    """KS distance of ``q`` between two runs, its two-sample floor from the runs' floors
    ``q95_a``, ``q95_b`` and whether the distance lies inside it: {ks, floor, inside}."""
    k = ks(a, b, q)
    floor = stats.two_sample_floor(q95_a, q95_b)
    return {"ks": k, "floor": floor, "inside": bool(k <= floor)}
