"""What a simulation folder of ``inputs/run.py`` says about its scene, for the analysis.

A run folder holds ``meta.json`` (the launcher's record, with the deck's ``DECK_META`` facts
under ``deck_meta``), ``pairs.<step>.dump`` / ``atoms.<step>.dump`` and a time series
(``discharge.txt`` for hoppers, ``stress.txt`` for the shear).  Units are the decks':
d_p = m = g = 1, lengths in d_p, forces in m g, times in sqrt(d_p/g).

* :func:`run_dumps`: the dumps of one kind in step order;
* :func:`analysis_window`: the y range where no artificial force acts (postproc ``--y-window``);
* :class:`Funnel`, :func:`funnel_of` and :func:`pile_surface`: a static hopper's funnel and
  the top of its dense pile in one snapshot (postproc ``--pile-phi``);
* :func:`hopper_funnel`: the funnel of a hopper or (at its mean position) a shaken hopper;
* :func:`pair_names`: the pair-dump columns a deck declared;
* :func:`shear_state`: the 2D pressure and inertial number (:func:`inertial_number`) of a
  sheared run's sampled window.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

_STEP = re.compile(r"\.(\d+)\.dump$")
PILE_BIN = 5.0  # height of the bins of the pile profile [d_p]
AREAL_DENSITY = 4.0 / math.pi  # mass per area of a d_p disk of mass m [m / d_p^2] (2D inertial number)


def run_dumps(sim: str | Path, kind: str) -> list[Path]:
    """``<kind>.<step>.dump`` files of a run folder (kind = pairs | atoms | walls), by step."""
    files = [p for p in Path(sim).glob(f"{kind}.*.dump") if _STEP.search(p.name)]
    return sorted(files, key=dump_step)


def dump_step(path: str | Path) -> int:
    """The step in a ``<kind>.<step>.dump`` file name."""
    m = _STEP.search(Path(path).name)
    if m is None:
        raise ValueError(f"{path}: not a <kind>.<step>.dump file name")
    return int(m.group(1))


def read_run_meta(sim: str | Path) -> dict:
    """The run's meta.json ({} when absent); a file that is not JSON is an error naming it."""
    path = Path(sim) / "meta.json"
    if not path.exists():
        return {}
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc})") from None


def analysis_window(deck: dict) -> tuple[float, float] | None:
    """(lo, hi) in y of the region a run is analysed in, from its DECK_META facts ``deck``: a
    hopper's funnel, the bulk between the rough walls of the LIGGGHTS shear (|y| <=
    wall_inner_y); None for the LAMMPS (Lees-Edwards) shear.

    Below lo (the outlet at its lowest, y_out - |u_y|max) is the outlet stream with the spreader
    or speed cap; above hi is the re-entry zone: LAMMPS' calm zone (from calm_lo up, which
    brakes), or LIGGGHTS' head zone (from the highest wall top + 1 d_p up, speed caps and
    in.shaken's lid)."""
    geometry = _geometry(deck)
    if geometry is not None and "calm_zone" in geometry:  # LAMMPS hoppers
        shaking = deck.get("shaking") or {}
        if isinstance(shaking, str):
            shaking = json.loads(shaking)
        uy = abs(float(shaking.get("amplitude", 0.0)) * math.sin(math.radians(float(shaking.get("angle_deg", 90.0)))))
        return float(geometry["outlet_y"]) - uy, float(geometry["calm_zone"][0])
    if "wall_inner_y" in deck:  # LIGGGHTS shear
        wall = float(deck["wall_inner_y"])  # grains beyond are the two rigid rough walls
        return -wall, wall
    if "wall_top_y" in deck and "outlet_y" in deck:  # LIGGGHTS hoppers
        amplitude = abs(float(deck.get("amplitude", 0.0)))  # the deck's zones use the full amplitude
        return float(deck["outlet_y"]) - amplitude, float(deck["wall_top_y"]) + amplitude + 1.0
    return None


def _geometry(deck: dict) -> dict | None:
    g = deck.get("scene_geometry")
    if isinstance(g, str):
        g = json.loads(g)
    return g if isinstance(g, dict) else None


@dataclass(frozen=True)
class Funnel:
    """A static hopper's funnel: outlet centre height ``outlet_y``, wall angle to the horizontal
    ``psi_deg`` [deg], outlet width ``opening`` and wall top height ``wall_top_y`` [d_p]."""

    outlet_y: float
    psi_deg: float
    opening: float
    wall_top_y: float

    def width(self, h: np.ndarray, box_width: float) -> np.ndarray:
        """Width of the funnel at heights ``h`` above the outlet (d_p); the box width below the
        outlet and above the wall tops, and wherever the funnel would be wider than the box."""
        h = np.asarray(h, float)
        inside = (h > 0) & (h < self.wall_top_y - self.outlet_y)
        w = self.opening + 2.0 * h / math.tan(math.radians(self.psi_deg))
        return np.where(inside, np.minimum(w, box_width), box_width)


def funnel_of(meta: dict) -> Funnel | None:
    """The funnel of a static hopper run (``meta``: its meta.json), None for other scenes (the
    shaken hopper's funnel moves, the shear has none)."""
    if meta.get("scene") != "hopper":
        return None
    return hopper_funnel(meta)


def hopper_funnel(meta: dict) -> Funnel | None:
    """The funnel of a hopper run, or of a shaken hopper at the walls' mean position (from the
    deck's DECK_META facts in ``meta``); None when the deck declares no hopper geometry."""
    if meta.get("scene") not in ("hopper", "shaken"):
        return None
    deck = meta.get("deck_meta") or {}
    g = _geometry(deck)
    if g is not None:  # LAMMPS
        return Funnel(float(g["outlet_y"]), float(g["psi_deg"]), float(g["opening"]), float(g["wall_top_y"]))
    if {"outlet_y", "wall_top_y", "psi", "opening"} <= set(deck):  # LIGGGHTS
        return Funnel(float(deck["outlet_y"]), float(deck["psi"]), float(deck["opening"]), float(deck["wall_top_y"]))
    return None


def pair_names(meta: dict) -> list[str]:
    """Column names of the run's pair dumps, from its DECK_META ``pair_columns`` (LAMMPS) or
    ``pair_keywords`` (LIGGGHTS, engine order: :func:`postproc.readers.pair_columns`)."""
    from . import readers

    deck = meta.get("deck_meta") or {}
    keywords, columns = deck.get("pair_keywords"), deck.get("pair_columns")
    keywords = json.loads(keywords) if isinstance(keywords, str) else keywords
    columns = json.loads(columns) if isinstance(columns, str) else columns
    return readers.pair_columns("lammps" if columns else "liggghts", keywords=keywords, columns=columns)


def pile_surface(
    y: np.ndarray, radius: np.ndarray, funnel: Funnel, phi_min: float, box_width: float, bin_height: float = PILE_BIN
) -> float:
    """Height y of the top of the dense pile in one snapshot: the top of the highest bin of
    ``bin_height`` counted from the outlet up below which every bin has an area fraction
    >= ``phi_min`` (disk areas pi R^2 of the grains whose centre is in the bin, over the
    funnel area of the bin); the outlet height when the lowest bin is already looser.
    ``y``, ``radius``: (n,) [d_p]."""
    h = np.asarray(y, float) - funnel.outlet_y
    top = max(float(np.max(h)) if len(h) else 0.0, bin_height)
    n_bins = int(math.ceil(top / bin_height))
    edges = np.arange(n_bins + 1) * bin_height
    k = np.floor(h / bin_height).astype(np.int64)
    ok = (h >= 0) & (k < n_bins)
    area = np.bincount(k[ok], weights=np.pi * np.asarray(radius, float)[ok] ** 2, minlength=n_bins)
    mid = 0.5 * (edges[:-1] + edges[1:])
    phi = area / (bin_height * funnel.width(mid, box_width))
    loose = np.flatnonzero(phi < phi_min)
    n_dense = int(loose[0]) if len(loose) else n_bins
    return funnel.outlet_y + n_dense * bin_height


def inertial_number(gdot: float, pressure_2d: float) -> float:
    """I = gdot d_p sqrt(rho_2D / P) of a 2D flow: P force per length [m g / d_p^0], rho_2D = 4/pi
    m/d_p^2 (:data:`AREAL_DENSITY`); NaN unless P > 0."""
    return gdot * math.sqrt(AREAL_DENSITY / pressure_2d) if pressure_2d > 0 else float("nan")


def shear_state(sim: str | Path) -> dict:
    """2D pressure P (force per length, compression positive [m g / d_p^0]) averaged over the
    sampled window of a sheared run, and the inertial number I = gdot d_p sqrt(rho_2D / P)
    (rho_2D = 4/pi m/d_p^2), from its stress.txt and meta.json.  LAMMPS rows: step (from the
    start of the shear) strain phi Pc_xx Pc_yy Pc_xy P_xx P_yy ...; the window is step >
    steps_transient.  LIGGGHTS rows: step (from the deck's start) time strain pxx pyy ...; the
    window starts steps_transient after the first row.  NaN values without a stress.txt."""
    sim = Path(sim)
    meta = read_run_meta(sim)
    out = {"pressure_2d": float("nan"), "inertial_number": float("nan"), "gdot": float("nan"), "rows": 0}
    path = sim / "stress.txt"
    if not path.exists() or not meta:
        return out
    rows = np.loadtxt(path, comments="#", ndmin=2)
    if not len(rows):
        return out
    transient = float((meta.get("variables") or {}).get("steps_transient", 0))
    # each row averages the interval that ends at its step: keep the rows whose interval's middle
    # lies after the transient
    if meta.get("engine") == "lammps":
        steps = rows[:, 0]
        start = transient
        cols = (6, 7)
    else:
        steps = rows[:, 0] - rows[0, 0]
        spacing0 = rows[1, 0] - rows[0, 0] if len(rows) > 1 else 0.0
        start = transient - spacing0  # the first row ends one interval after the start
        cols = (3, 4)
    spacing = np.diff(steps, prepend=steps[0] - (steps[1] - steps[0] if len(steps) > 1 else 0.0))
    sel = rows[steps - 0.5 * spacing > start]
    pressure = 0.5 * (sel[:, cols[0]] + sel[:, cols[1]])
    gdot = float((meta.get("deck_meta") or {}).get("gdot", "nan"))
    P = float(np.mean(pressure)) if len(pressure) else float("nan")
    out.update(pressure_2d=P, gdot=gdot, rows=int(len(pressure)), inertial_number=inertial_number(gdot, P))
    return out
