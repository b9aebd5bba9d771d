"""Flow diagnostics of a hopper run over its atoms trajectory, with MDAnalysis.

The ``atoms.<step>.dump`` files of a run folder are read as one trajectory by MDAnalysis' LAMMPS
dump reader (:func:`universe`: ``additional_columns=["radius"]``, one frame per file, atoms
sorted by id).  :class:`HopperFlow` is an :class:`MDAnalysis.analysis.base.AnalysisBase`:
prepare (height bins, funnel areas) -> per frame (grains, disk area, velocities and contacts per
bin; grains in the funnel; outflow) -> conclude (profiles averaged over frames, pile surface,
discharge, steadiness).

Units are the decks': lengths in d_p, velocities in sqrt(g d_p), times in sqrt(d_p/g).  Heights
h are measured from the outlet (h = y - outlet_y).  MDAnalysis stores positions as float32 shifted
to the box origin; the origin is added back here, so y is the dump's y to ~1e-6 d_p, enough for
bins of several d_p (the contact check, which needs float64, reads the dumps itself:
postproc/contact_check.py).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from . import readers, scene

PROFILE_BIN = scene.PILE_BIN  # height bin [d_p]
OUTFLOW_SLAB = 2.0  # thickness of the slab around the outlet the outflow is measured in [d_p]
STEADY_DRIFT = 0.05  # |fitted change of the funnel count over the window| / its mean, at most [-]


def _quiet_mda():
    """Import MDAnalysis without its warnings about guessed masses and unit-less times (the dumps
    carry neither; neither is used here)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import MDAnalysis
        from MDAnalysis.analysis.base import AnalysisBase
    return MDAnalysis, AnalysisBase


MDAnalysis, AnalysisBase = _quiet_mda()


def universe(files, dt: float = 1.0) -> MDAnalysis.Universe:
    """One MDAnalysis Universe over LAMMPS-style ``dump custom`` files (a path or a list, read in
    the given order as one trajectory).  Frame data: positions (n, 3) float32 relative to the box
    origin, velocities (n, 3) when the dump has vx vy vz, ``ts.data["radius"]`` (n,) float64,
    ``ts.data["step"]`` and ``ts.time`` = step * ``dt``; ``universe.atoms.ids`` in increasing order."""
    files = [str(f) for f in ([files] if isinstance(files, (str, Path)) else files)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return MDAnalysis.Universe(
            files[0],
            files if len(files) > 1 else files[0],
            format="LAMMPSDUMP",
            topology_format="LAMMPSDUMP",
            additional_columns=["radius"],
            dt=dt,
        )


def dump_origin(path) -> np.ndarray:
    """(3,) box origin lo of the first snapshot of a dump (what MDAnalysis subtracts) [d_p]."""
    snap = next(readers.iter_snapshots(path, use=["id"]))
    return np.asarray(snap.box.lo, float)


def contacts_per_grain(pairs_file, ids: np.ndarray, names) -> np.ndarray:
    """(n,) number of loaded contacts (a pair row with a non-zero normal force) of each grain
    ``ids`` (n,) in one pair dump read with column ``names``."""
    snap = next(readers.iter_snapshots(pairs_file, names=names, use=["id_i", "id_j", "fnx", "fny", "fnz"]))
    loaded = np.hypot(snap.col("fnx"), snap.col("fny")) > 0.0
    ends = np.concatenate([snap.col("id_i")[loaded], snap.col("id_j")[loaded]]).astype(np.int64)
    k = np.searchsorted(ids, ends)
    ok = (k < len(ids)) & (ids[np.minimum(k, len(ids) - 1)] == ends)
    return np.bincount(k[ok], minlength=len(ids))


class HopperFlow(AnalysisBase):
    """Height profiles and discharge of a hopper over the frames of ``universe``.

    ``funnel``: :class:`postproc.scene.Funnel` (outlet, psi, opening, wall top); ``origins``:
    (n_frames, 3) box origins of the frames (MDAnalysis positions are relative to them);
    ``pair_files``: one pair dump per frame (same steps) and ``pair_names`` its columns, for the
    contacts per grain (None: no contacts); ``dt``: timestep [sqrt(d_p/g)].

    Results (after :meth:`run`), with n_f frames and n_b bins of ``bin_height``:

    * ``edges`` (n_b + 1,) heights h of the bin edges; ``width`` (n_b,) funnel width at the bin centre;
    * ``count``, ``phi``, ``vy``, ``speed``, ``z``, ``stressed``, each (n_f, n_b): grains, area
      fraction (disk areas pi R^2 over the funnel area of the bin), mean v_y, mean |v|, mean
      contacts per grain, share of grains with >= 2 contacts (NaN where a bin is empty);
    * ``profile``: dict of the same quantities averaged over the frames (n_b,) (count-weighted
      for vy, speed, z and stressed);
    * ``steps``, ``times`` (n_f,); ``n_funnel`` (n_f,) grains with 0 < h < wall top;
      ``n_stream`` below the outlet, ``n_above`` above the wall tops; ``pile_surface`` (n_f,) h of
      the top of the dense pile (:func:`postproc.scene.pile_surface` at ``pile_phi``);
      ``n_pile``, ``z_pile``, ``stressed_pile`` (n_f,): grains below it (0 < h < surface), their
      mean contacts and share with >= 2 contacts;
    * ``outflow`` (n_f,): grains per unit time through the outlet, sum(-v_y) / s over the grains
      in the slab |h| < s/2 (s = ``OUTFLOW_SLAB``); ``discharge``: its mean over the frames;
    * ``steadiness``: the least-squares slope of n_funnel against time, the fitted change over the
      window relative to the mean (``drift``) and ``steady`` = |drift| <= ``STEADY_DRIFT``.
    """

    def __init__(
        self,
        universe,
        funnel: scene.Funnel,
        origins,
        pair_files=None,
        pair_names=None,
        dt: float = 1.0,
        bin_height: float = PROFILE_BIN,
        pile_phi: float = 0.7,
        **kwargs,
    ):
        super().__init__(universe.trajectory, **kwargs)
        self._u = universe
        self.funnel = funnel
        self.origins = np.asarray(origins, float).reshape(-1, 3)
        self.pair_files = list(pair_files) if pair_files is not None else None
        self.pair_names = pair_names
        self.dt = float(dt)
        self.bin_height = float(bin_height)
        self.pile_phi = float(pile_phi)
        if len(self.origins) != len(universe.trajectory):
            raise ValueError(f"{len(self.origins)} origins for {len(universe.trajectory)} frames")
        if self.pair_files is not None and len(self.pair_files) != len(universe.trajectory):
            raise ValueError(f"{len(self.pair_files)} pair dumps for {len(universe.trajectory)} frames")

    def _prepare(self):
        ts = self._trajectory[self.start if self.start is not None else 0]
        lo_y = float(self.origins[:, 1].min())
        hi_y = float((self.origins[:, 1] + float(ts.dimensions[1])).max())
        f, b = self.funnel, self.bin_height
        h_lo, h_hi = lo_y - f.outlet_y, hi_y - f.outlet_y
        self.edges = np.arange(math.floor(h_lo / b) * b, h_hi + b, b)
        mid = 0.5 * (self.edges[:-1] + self.edges[1:])
        self.box_width = float(ts.dimensions[0])
        self.width = f.width(mid, self.box_width)
        height = np.minimum(self.edges[1:], h_hi) - np.maximum(self.edges[:-1], h_lo)
        self.bin_area = self.width * np.clip(height, 0.0, None)
        n_b, n_f = len(mid), self.n_frames
        self._count = np.zeros((n_f, n_b))
        self._area = np.zeros((n_f, n_b))
        self._vy = np.zeros((n_f, n_b))
        self._speed = np.zeros((n_f, n_b))
        self._z = np.zeros((n_f, n_b))
        self._stressed = np.zeros((n_f, n_b))
        self._pile_stats = np.zeros((n_f, 3))  # grains, contacts, grains with >= 2 contacts in the pile
        self._n = np.zeros((n_f, 3))  # stream, funnel, above the wall tops
        self._outflow = np.zeros(n_f)
        self._pile = np.zeros(n_f)
        self._steps = np.zeros(n_f, np.int64)
        self._ids = np.asarray(self._u.atoms.ids, np.int64)

    def _single_frame(self):
        ts, k = self._ts, self._frame_index
        y = ts.positions[:, 1].astype(np.float64) + self.origins[ts.frame, 1]
        r = np.asarray(ts.data["radius"], float)
        v = ts.velocities.astype(np.float64) if ts.has_velocities else np.zeros((len(y), 3))
        h = y - self.funnel.outlet_y
        n_b = len(self.edges) - 1
        b = np.clip(np.floor((h - self.edges[0]) / self.bin_height).astype(np.int64), 0, n_b - 1)
        self._count[k] = np.bincount(b, minlength=n_b)
        self._area[k] = np.bincount(b, weights=np.pi * r * r, minlength=n_b)
        self._vy[k] = np.bincount(b, weights=v[:, 1], minlength=n_b)
        self._speed[k] = np.bincount(b, weights=np.linalg.norm(v, axis=1), minlength=n_b)
        if self.pair_files is not None:
            z = contacts_per_grain(self.pair_files[ts.frame], self._ids, self.pair_names)
            self._z[k] = np.bincount(b, weights=z, minlength=n_b)
            self._stressed[k] = np.bincount(b, weights=(z >= 2).astype(float), minlength=n_b)
        top = self.funnel.wall_top_y - self.funnel.outlet_y
        self._n[k] = (np.count_nonzero(h < 0), np.count_nonzero((h > 0) & (h < top)), np.count_nonzero(h > top))
        slab = np.abs(h) < 0.5 * OUTFLOW_SLAB
        self._outflow[k] = float(np.sum(-v[slab, 1])) / OUTFLOW_SLAB
        self._pile[k] = (
            scene.pile_surface(y, r, self.funnel, self.pile_phi, self.box_width, self.bin_height) - self.funnel.outlet_y
        )
        if self.pair_files is not None:
            in_pile = (h > 0) & (h < self._pile[k])
            self._pile_stats[k] = (np.count_nonzero(in_pile), z[in_pile].sum(), np.count_nonzero(z[in_pile] >= 2))
        self._steps[k] = int(ts.data.get("step", ts.frame))

    def _conclude(self):
        res = self.results
        with np.errstate(invalid="ignore", divide="ignore"):
            per = lambda s: np.where(self._count > 0, s / self._count, np.nan)  # noqa: E731
            res.edges, res.width = self.edges, self.width
            res.count = self._count
            res.phi = np.where(self.bin_area > 0, self._area / self.bin_area, np.nan)
            res.vy, res.speed = per(self._vy), per(self._speed)
            res.z = per(self._z) if self.pair_files is not None else np.full_like(self._count, np.nan)
            res.stressed = per(self._stressed) if self.pair_files is not None else np.full_like(self._count, np.nan)
            tot = self._count.sum(axis=0)
            mean_of = lambda s: np.where(tot > 0, s.sum(axis=0) / tot, np.nan)  # noqa: E731
            res.profile = {
                "h_lo": self.edges[:-1],
                "h_hi": self.edges[1:],
                "count": self._count.mean(axis=0),
                "phi": np.nanmean(res.phi, axis=0) if len(res.phi) else res.phi,
                "vy": mean_of(self._vy),
                "speed": mean_of(self._speed),
                "z": mean_of(self._z) if self.pair_files is not None else np.full(len(tot), np.nan),
                "stressed": mean_of(self._stressed) if self.pair_files is not None else np.full(len(tot), np.nan),
            }
            n_pile = self._pile_stats[:, 0]
            res.n_pile = n_pile
            res.z_pile = np.where(n_pile > 0, self._pile_stats[:, 1] / n_pile, np.nan)
            res.stressed_pile = np.where(n_pile > 0, self._pile_stats[:, 2] / n_pile, np.nan)
        res.steps = self._steps
        res.times = self._steps * self.dt
        res.n_stream, res.n_funnel, res.n_above = self._n[:, 0], self._n[:, 1], self._n[:, 2]
        res.outflow = self._outflow
        res.discharge = float(np.mean(self._outflow)) if len(self._outflow) else float("nan")
        res.pile_surface = self._pile
        res.steadiness = steadiness(res.times, res.n_funnel)


def steadiness(times: np.ndarray, n: np.ndarray, max_drift: float = STEADY_DRIFT) -> dict:
    """Least-squares trend of a count ``n`` (n_f,) against ``times`` (n_f,): ``slope`` [1/time],
    its standard error, ``drift`` = slope (t_last - t_first) / mean(n) and ``steady`` =
    |drift| <= ``max_drift`` (None with fewer than 3 frames: too few to fit a trend)."""
    t, n = np.asarray(times, float), np.asarray(n, float)
    out = {
        "frames": int(len(t)),
        "mean": float(np.mean(n)) if len(n) else float("nan"),
        "slope": float("nan"),
        "slope_se": float("nan"),
        "drift": float("nan"),
        "max_drift": max_drift,
        "steady": None,
    }
    if len(t) < 3 or np.ptp(t) == 0 or out["mean"] == 0:
        return out
    tc = t - t.mean()
    slope = float(np.sum(tc * (n - n.mean())) / np.sum(tc * tc))
    resid = n - n.mean() - slope * tc
    se = float(math.sqrt(np.sum(resid**2) / (len(t) - 2) / np.sum(tc * tc)))
    drift = slope * float(np.ptp(t)) / out["mean"]
    out.update(slope=slope, slope_se=se, drift=drift, steady=bool(abs(drift) <= max_drift))
    return out


def run_flow(sim, pile_phi: float = 0.7, bin_height: float = PROFILE_BIN, last: int | None = None) -> HopperFlow | None:
    """:class:`HopperFlow` run over the atoms dumps of a hopper or shaken-hopper run folder (every
    one, or the ``last`` ones; the shaken hopper's funnel at its mean position); None for other scenes."""
    sim = Path(sim)
    meta = scene.read_run_meta(sim)
    funnel = scene.hopper_funnel(meta)
    if funnel is None:
        return None
    atoms = scene.run_dumps(sim, "atoms")
    if not atoms:
        raise ValueError(f"{sim}: no atoms.<step>.dump files")
    pairs = scene.run_dumps(sim, "pairs")
    names = scene.pair_names(meta)
    if [scene.dump_step(p) for p in pairs] != [scene.dump_step(p) for p in atoms]:
        pairs = None
    deck = meta.get("deck_meta") or {}
    dt = float(deck.get("dt", 1.0))
    flow = HopperFlow(
        universe(atoms, dt),
        funnel,
        [dump_origin(p) for p in atoms],
        pairs,
        names,
        dt=dt,
        bin_height=bin_height,
        pile_phi=pile_phi,
    )
    return flow.run(start=max(0, len(atoms) - last) if last else None)


def flow_summary(flow: HopperFlow) -> dict:
    """JSON-ready numbers of a finished :class:`HopperFlow`."""
    r = flow.results
    mean = lambda a: float(np.mean(a)) if len(a) else float("nan")  # noqa: E731
    return {
        "frames": int(len(r.steps)),
        "steps": [int(s) for s in r.steps],
        "bin_height": flow.bin_height,
        "outlet_y": flow.funnel.outlet_y,
        "wall_top_h": flow.funnel.wall_top_y - flow.funnel.outlet_y,
        "n_funnel_mean": mean(r.n_funnel),
        "n_stream_mean": mean(r.n_stream),
        "n_above_mean": mean(r.n_above),
        "n_funnel": [int(v) for v in r.n_funnel],
        "pile_surface_h_mean": mean(r.pile_surface),
        "n_pile_mean": mean(r.n_pile),
        "z_pile_mean": float(np.nanmean(r.z_pile)) if np.isfinite(r.z_pile).any() else float("nan"),
        "discharge": r.discharge,
        "outflow": [float(v) for v in r.outflow],
        "steadiness": r.steadiness,
    }
