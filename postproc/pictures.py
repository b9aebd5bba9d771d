"""Pictures of a simulated scene (the paper's Fig. 4(a) and more) and a hopper's height profile.

* :func:`scene_picture`: one snapshot, grains as disks to scale (one
  :class:`matplotlib.collections.EllipseCollection`), coloured by |sigma_2| (the minor principal
  stress of particles.parquet, log scale; grains outside the analysis window grey, rattlers
  white), walls as solid lines, periodic boundaries dashed, force-chain contacts
  (contacts.parquet ``in_chain``) as lines of width proportional to f_n (one
  :class:`matplotlib.collections.LineCollection`).  5000 grains render in about a second.
* :func:`profile_picture`: a hopper's height profile from :class:`postproc.flow.HopperFlow`:
  area fraction, speed, contacts per grain against the height above the outlet, with the
  analysis window, the wall tops and the pile surface marked, and the grains in the funnel and
  the outflow over time.

Walls: LAMMPS from DECK_META ``scene_geometry`` (outlet_y, wall_top_y, psi_deg, opening) and
``side_walls``, displaced by the shaking u(t) = A sin(2 pi t / T) (cos a, sin a) of ``shaking``;
LIGGGHTS from the wall mesh of the snapshot (``wallmesh.<step>.stl``), else from DECK_META
(outlet_y, wall_top_y, psi, opening).  Lengths in d_p, stresses in m g / d_p^2 (2D) as
particles.parquet holds them.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.collections import EllipseCollection, LineCollection  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

from . import readers, scene  # noqa: E402
from .geometry import Box, minimum_image  # noqa: E402

CMAP = "viridis"
OUTSIDE = "0.82"  # grains outside the analysis window
RATTLER = "white"  # grains without a stress (fewer than min_contacts loaded contacts)
WALL_GRAIN = "0.35"  # the rough-wall grains of the LIGGGHTS shear
CHAIN_COLOUR = "crimson"
CHAIN_WIDTH = 2.5  # line width [pt] of the strongest chain contact


def _stl_segments(path: Path) -> list[np.ndarray]:
    """In-plane segments (2, 2) of a LIGGGHTS wall mesh in ASCII STL: a wall of the monolayer is a
    thin strip across z, so each facet's vertices project onto two (x, y) points, one segment."""
    v = np.array(re.findall(r"vertex\s+(\S+)\s+(\S+)\s+\S+", path.read_text()), float)
    segs = {}
    for tri in v[: len(v) // 3 * 3].reshape(-1, 3, 2):
        pts = np.unique(np.round(tri, 9), axis=0)
        if len(pts) == 2:
            segs[tuple(pts.ravel())] = pts
    return list(segs.values())


def wall_segments(meta: dict, step: int, sim: Path | None = None) -> list[np.ndarray]:
    """The inclined walls (and LAMMPS' side walls) of a hopper or shaken hopper at ``step``, as a
    list of (2, 2) arrays [[x0, y0], [x1, y1]] (inner faces); [] for other scenes."""
    if sim is not None:
        stl = Path(sim) / f"wallmesh.{step}.stl"
        if stl.exists():
            return _stl_segments(stl)
    funnel = scene.hopper_funnel(meta)
    if funnel is None:
        return []
    deck = meta.get("deck_meta") or {}
    shift = np.zeros(2)
    shaking = deck.get("shaking")
    if isinstance(shaking, dict) and float(shaking.get("amplitude", 0.0)):
        a = math.radians(float(shaking.get("angle_deg", 90.0)))
        u = float(shaking["amplitude"]) * math.sin(2.0 * math.pi * step * float(deck["dt"]) / float(shaking["period"]))
        shift = u * np.array([math.cos(a), math.sin(a)])
    h = funnel.wall_top_y - funnel.outlet_y
    x0, x1 = 0.5 * funnel.opening, 0.5 * funnel.opening + h / math.tan(math.radians(funnel.psi_deg))
    segs = [np.array([[s * x0, funnel.outlet_y], [s * x1, funnel.wall_top_y]]) + shift for s in (1, -1)]
    side = deck.get("side_walls")
    geometry = deck.get("scene_geometry")
    if isinstance(side, dict) and isinstance(geometry, dict) and "box_y" in geometry:
        y0, y1 = (float(v) for v in geometry["box_y"])
        segs += [
            np.array([[s * float(side["x"]) + shift[0], y0], [s * float(side["x"]) + shift[0], y1]]) for s in (1, -1)
        ]
    return segs


def _box_edges(box: Box) -> list[tuple[np.ndarray, bool]]:
    """The four in-plane edges of ``box`` (2, 2) with True where the edge is a periodic boundary."""
    lo = np.asarray(box.lo, float)[:2]
    a, b = np.array([box.lengths[0], 0.0]), np.array([box.xy, box.lengths[1]])
    c = [lo, lo + a, lo + a + b, lo + b]
    return [
        (np.array([c[0], c[1]]), bool(box.periodic[1])),
        (np.array([c[3], c[2]]), bool(box.periodic[1])),
        (np.array([c[0], c[3]]), bool(box.periodic[0])),
        (np.array([c[1], c[2]]), bool(box.periodic[0])),
    ]


def snapshot_step(sim: Path, step: int | None) -> int:
    """The step of the snapshot to draw: ``step``, or the last atoms dump's."""
    steps = [scene.dump_step(p) for p in scene.run_dumps(sim, "atoms")]
    if not steps:
        raise ValueError(f"{sim}: no atoms.<step>.dump files")
    if step is None:
        return steps[-1]
    if step not in steps:
        raise ValueError(f"{sim}: no atoms dump at step {step} (steps {steps})")
    return step


def scene_picture(sim, analysis, out, step: int | None = None, title: str | None = None, dpi: int = 150) -> dict:
    """Draw one snapshot of the run folder ``sim`` with the stresses and chains of its analysis
    folder ``analysis`` (particles.parquet, contacts.parquet) into the PNG ``out``; returns what
    was drawn (step, grains, coloured grains, chain contacts)."""
    sim, analysis = Path(sim), Path(analysis)
    meta = scene.read_run_meta(sim)
    deck = meta.get("deck_meta") or {}
    step = snapshot_step(sim, step)
    snap = next(readers.iter_snapshots(sim / f"atoms.{step}.dump", use=["id", "x", "y", "radius"]))
    ids = snap.col("id").astype(np.int64)
    xy = np.stack([snap.col("x"), snap.col("y")], axis=1)
    radius = snap.col("radius")
    box = snap.box

    parts = pd.read_parquet(
        analysis / "particles.parquet",
        columns=["snapshot", "id", "sigma2", "rattler"],
        filters=[("snapshot", "==", step)],
    )
    cons = pd.read_parquet(
        analysis / "contacts.parquet",
        columns=["snapshot", "i", "j", "fn", "in_chain"],
        filters=[("snapshot", "==", step)],
    )
    order = np.argsort(ids)
    k = order[np.searchsorted(ids[order], parts["id"].to_numpy(np.int64))]
    stress = np.full(len(ids), np.nan)
    stress[k] = np.abs(parts["sigma2"].to_numpy(float))
    rattler = np.zeros(len(ids), bool)
    rattler[k] = parts["rattler"].to_numpy(bool) | ~(stress[k] > 0)
    inside = np.zeros(len(ids), bool)
    inside[k] = True

    width = float(box.lengths[0] + abs(box.xy))
    height = float(box.lengths[1])
    fig_w = 7.0
    fig, ax = plt.subplots(figsize=(fig_w, min(12.0, max(3.5, fig_w * height / width * 0.9))))
    colours = np.empty((len(ids), 4))
    colours[:] = matplotlib.colors.to_rgba(OUTSIDE)
    colours[rattler] = matplotlib.colors.to_rgba(RATTLER)
    loaded = inside & ~rattler
    norm = None
    if loaded.any():
        vals = stress[loaded]
        norm = LogNorm(vmin=max(float(np.percentile(vals, 1)), float(vals.max()) * 1e-4), vmax=float(vals.max()))
        colours[loaded] = plt.get_cmap(CMAP)(norm(np.clip(vals, norm.vmin, None)))
    if "wall_inner_y" in deck:
        colours[np.abs(xy[:, 1]) > float(deck["wall_inner_y"])] = matplotlib.colors.to_rgba(WALL_GRAIN)
    disks = EllipseCollection(
        2 * radius,
        2 * radius,
        np.zeros(len(ids)),
        units="xy",
        offsets=xy,
        offset_transform=ax.transData,
        facecolors=colours,
        edgecolors="0.3",
        linewidths=0.2,
    )
    ax.add_collection(disks)

    chain = cons[cons["in_chain"].to_numpy(bool)]
    n_lines = 0
    if len(chain):
        ci = order[np.searchsorted(ids[order], chain["i"].to_numpy(np.int64))]
        cj = order[np.searchsorted(ids[order], chain["j"].to_numpy(np.int64))]
        p_i, p_j = np.c_[xy[ci], np.zeros(len(ci))], np.c_[xy[cj], np.zeros(len(cj))]
        branch = minimum_image(p_j - p_i, box)[:, :2]  # i -> j through the touching image
        fn = np.abs(chain["fn"].to_numpy(float))
        lw = 0.2 + CHAIN_WIDTH * fn / fn.max() if fn.max() > 0 else np.full(len(fn), 0.5)
        segs = [np.stack([xy[ci], xy[ci] + branch], axis=1)]
        wraps = np.any(np.abs(xy[cj] - xy[ci] - branch) > 1e-9, axis=1)  # across a periodic boundary:
        segs.append(np.stack([xy[cj][wraps], xy[cj][wraps] - branch[wraps]], axis=1))  # draw both halves
        ax.add_collection(
            LineCollection(
                np.concatenate(segs),
                linewidths=np.concatenate([lw, lw[wraps]]),
                colors=CHAIN_COLOUR,
                alpha=0.85,
                capstyle="round",
            )
        )
        n_lines = int(len(ci))

    for seg, periodic in _box_edges(box):
        ax.plot(seg[:, 0], seg[:, 1], color="k", lw=1.0, ls=(0, (5, 4)) if periodic else "-")
    for seg in wall_segments(meta, step, sim):
        ax.plot(seg[:, 0], seg[:, 1], color="k", lw=2.5, solid_capstyle="round")
    window = scene.analysis_window(deck)
    if window is not None:
        for y in window:
            ax.axhline(y, color="tab:blue", lw=0.8, ls=":")
    lo = np.asarray(box.lo, float)
    xs = [lo[0], lo[0] + box.lengths[0], lo[0] + box.xy, lo[0] + box.lengths[0] + box.xy]
    pad = 0.02 * max(width, height)
    ax.set_xlim(min(xs) - pad, max(xs) + pad)
    ax.set_ylim(lo[1] - pad, lo[1] + height + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [d_p]")
    ax.set_ylabel("y [d_p]")
    if norm is not None:
        sm = plt.cm.ScalarMappable(norm=norm, cmap=CMAP)
        fig.colorbar(sm, ax=ax, shrink=0.8, label="|σ₂| (minor principal stress) [m g / d_p²]")
    ax.set_title(
        title
        or f"{meta.get('engine', '?')} {meta.get('scene', '?')}, step {step}: {len(ids)} grains, "
        f"{n_lines} chain contacts",
        fontsize=9,
    )
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.08, top=0.94)  # no tight_layout: it draws once more
    fig.savefig(out, dpi=dpi, pil_kwargs={"compress_level": 3})
    plt.close(fig)
    return {"step": int(step), "grains": int(len(ids)), "coloured": int(loaded.sum()), "chain_contacts": n_lines}


def profile_picture(flow, meta: dict, out, title: str | None = None, dpi: int = 130) -> None:
    """Height profile of a finished :class:`postproc.flow.HopperFlow` into the PNG ``out``:
    area fraction, speed (mean |v| and -v_y), contacts per grain against h, the analysis window
    shaded, wall top and mean pile surface marked; grains in the funnel and the outflow over time."""
    r = flow.results
    prof = r.profile
    mid = 0.5 * (prof["h_lo"] + prof["h_hi"])
    f = flow.funnel
    deck = meta.get("deck_meta") or {}
    window = scene.analysis_window(deck)
    fig, axes = plt.subplots(1, 4, figsize=(12, 4.2), gridspec_kw={"width_ratios": [1, 1, 1, 1.3]})
    panels = [
        ("phi", "area fraction φ", None),
        ("speed", "speed [√(g d_p)]", "vy"),
        ("z", "contacts per grain Z", None),
    ]
    for ax, (key, label, extra) in zip(axes[:3], panels):
        ax.plot(prof[key], mid, "o-", ms=3, label="|v|" if key == "speed" else None)
        if extra:
            ax.plot(-prof[extra], mid, "s--", ms=3, label="−v_y")
            ax.legend(fontsize=7)
        ax.set_xlabel(label)
        if window is not None:
            ax.axhspan(window[0] - f.outlet_y, window[1] - f.outlet_y, color="tab:blue", alpha=0.08, label=None)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.axhline(f.wall_top_y - f.outlet_y, color="k", lw=0.8, ls="--")
        if len(r.pile_surface):
            ax.axhline(float(np.mean(r.pile_surface)), color="tab:red", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("height above the outlet h [d_p]")
    axes[0].text(
        0.02,
        0.01,
        f"shaded: analysis window; dashed: wall tops;\ndotted red: pile surface (φ ≥ {flow.pile_phi:g})",
        transform=axes[0].transAxes,
        fontsize=6,
        va="bottom",
    )
    ax = axes[3]
    ax.plot(r.times, r.n_funnel, "o-", ms=3, label="grains in the funnel")
    ax.set_xlabel("time [√(d_p/g)]")
    ax.set_ylabel("grains in the funnel")
    tw = ax.twinx()
    tw.plot(r.times, r.outflow, "s--", ms=3, color="tab:orange", label="outflow")
    tw.set_ylabel("outflow [grains / √(d_p/g)]", color="tab:orange")
    st = r.steadiness
    verdict = "n/a" if st["steady"] is None else ("steady" if st["steady"] else "drifting")
    ax.set_title(f"drift {st['drift']:+.1%} over the window: {verdict}; discharge {r.discharge:.3g}", fontsize=8)
    fig.suptitle(
        title
        or f"{meta.get('engine', '?')} {meta.get('scene', '?')}: height profile over "
        f"{len(r.steps)} snapshots ({flow.bin_height:g} d_p bins)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)


def profile_table(flow) -> pd.DataFrame:
    """The frame-averaged profile of a finished :class:`postproc.flow.HopperFlow` as a table."""
    p = flow.results.profile
    return pd.DataFrame({k: p[k] for k in ("h_lo", "h_hi", "count", "phi", "vy", "speed", "z", "stressed")})


def synthetic_scene(folder, n: int = 5000, seed: int = 1) -> tuple[Path, Path]:
    """A run folder with one atoms dump of ``n`` random grains in a sheared (xy = 5) periodic box of side
    sqrt(n) d_p and an analysis folder (particles.parquet, 2 n chain contacts) for timing and testing the
    scene picture; returns (sim, analysis)."""
    import json

    from .dumpwrite import format_snapshot

    folder = Path(folder)
    rng = np.random.default_rng(seed)
    side = math.sqrt(n)
    box = Box(np.array([0.0, 0.0, -0.5]), np.array([side, side, 0.5]), xy=5.0)
    xy = rng.uniform(0, side, (n, 2))
    rows = np.c_[np.arange(1, n + 1), np.ones(n), xy, np.zeros(n), rng.choice([0.475, 0.5, 0.525], n)]
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "atoms.100.dump").write_text(format_snapshot(100, box, ["id", "type", "x", "y", "z", "radius"], rows))
    (folder / "meta.json").write_text(json.dumps({"engine": "lammps", "scene": "shear", "deck_meta": {}}))
    ana = folder / "analysis"
    ana.mkdir(exist_ok=True)
    pd.DataFrame(
        {"snapshot": 100, "id": np.arange(1, n + 1), "sigma2": -rng.lognormal(5, 1, n), "rattler": rng.random(n) < 0.1}
    ).to_parquet(ana / "particles.parquet")
    i = rng.integers(1, n + 1, 2 * n)
    j = np.where(i < n, i + 1, i - 1)
    pd.DataFrame({"snapshot": 100, "i": i, "j": j, "fn": rng.lognormal(5, 1, 2 * n), "in_chain": True}).to_parquet(
        ana / "contacts.parquet"
    )
    return folder, ana
