"""The decks' steady-state test (``inputs/common/steady.in``), re-derived from a run's time series.

A deck runs its transient in blocks of ``block_steps`` steps and ends it at the first block end where
every watched quantity is level over the last :data:`WINDOW` blocks, or at the cap ``steps_transient``;
it records what it did as ``deck_meta.steady_state`` in ``meta.json`` and one row per block in
``steady.txt``.  This module applies the same test to the time series the deck writes anyway
(``discharge.txt`` for the hoppers, ``stress.txt`` for the shear), over the WHOLE run -- transient and
sample -- so that a run says when its flow became level by the test even when the deck's cap came first,
and how much of the sample lies before that.

The test, for block values y_1..y_4 (the last four blocks) of one quantity::

    drift = 3 (-3 y_1 - y_2 + y_3 + 3 y_4) / 10        (the change across the window of the LSQ line)
    level  <=>  |drift| <= tol |mean(y_1..y_4)|

Block values: hoppers ``fill`` = the mean funnel count over the series rows of the block (steps in
(block start, block end]) and ``discharge`` = the grains discharged in the block (the cumulative count at
the block end minus at its start); shear ``pressure`` = the block mean of (P_xx + P_yy)/2 and ``contacts``
= the block mean of the contact number Z.  Units: counts [-], pressure [m g / d_p] (2D), steps [-].
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

WINDOW = 4  # blocks in the test's window (fixed: inputs/common/steady_test.in writes the four-point slope out)
#: the watched quantities of each series kind, in the deck record's order
QUANTITIES = {"hopper": ("fill", "discharge"), "shear": ("pressure", "contacts")}
#: series file of each kind, and the columns read from it (first name found of each tuple)
SERIES = {
    "hopper": (
        "discharge.txt",
        {"step": ("step",), "count": ("n_out", "n_discharged"), "fill": ("n_in", "n_in_hopper")},
    ),
    "shear": (
        "stress.txt",
        {"step": ("step",), "pxx": ("P_xx", "pxx"), "pyy": ("P_yy", "pyy"), "contacts": ("Z_mean", "Z", "z_mean")},
    ),
}


def window_drift(values: np.ndarray) -> np.ndarray:
    """|drift| / |mean| of every four-block window; ``values`` shape (n_blocks,) -> (n_blocks,), the entry
    at block b for the window ending there (NaN for b < 3: fewer than four blocks)."""
    y = np.asarray(values, dtype=float)
    out = np.full(y.shape, np.nan)
    if len(y) >= WINDOW:
        w = np.lib.stride_tricks.sliding_window_view(y, WINDOW)
        drift = 3.0 * (w @ np.array([-3.0, -1.0, 1.0, 3.0])) / 10.0
        mean = np.abs(w.mean(axis=1))
        # a window without drift is level whatever its mean (a hopper that discharges nothing: 0 / 0 -> 0),
        # as the decks' |drift| / (|mean| + 1e-300)
        with np.errstate(divide="ignore", invalid="ignore"):
            out[WINDOW - 1 :] = np.where(drift == 0.0, 0.0, np.abs(drift) / mean)
    return out


def level_blocks(blocks: Mapping[str, np.ndarray], tolerances: Mapping[str, float]) -> np.ndarray:
    """Boolean (n_blocks,): True at block b when every quantity of ``blocks`` is level over the window ending
    at b (``window_drift`` <= its tolerance); False for the first three blocks."""
    level = None
    for name, values in blocks.items():
        ok = window_drift(values) <= float(tolerances[name])  # NaN compares False
        level = ok if level is None else level & ok
    return level


def _block_index(step: np.ndarray, start: int, block_steps: int) -> np.ndarray:
    """Block of each row: rows with step in (start + k n, start + (k+1) n] are block k; -1 before."""
    return np.where(step > start, (step - start - 1) // block_steps, -1).astype(int)


def hopper_blocks(step, count, fill, start: int, block_steps: int) -> dict[str, np.ndarray]:
    """Block values of a hopper series over the complete blocks after ``start``: ``fill`` (mean funnel
    count of the rows in the block), ``discharge`` (cumulative ``count`` at the block end minus at its start:
    the last row at or before each edge; 0 before the first row) and ``end`` (the block end steps); shape
    (n_blocks,) each."""
    step, count, fill = (np.asarray(a, dtype=float) for a in (step, count, fill))
    n = int((step.max() - start) // block_steps) if len(step) else 0
    edges = start + block_steps * np.arange(n + 1)
    at = np.searchsorted(step, edges, side="right") - 1  # last row at or before each edge
    # both engines count the discharge from the transient's start (LAMMPS n_out from step 0 of the discharge,
    # LIGGGHTS n_discharged from the end of the fill), so a series whose first row is written after the
    # first chunk starts from 0 there
    at_count = np.where(at >= 0, count[np.maximum(at, 0)], 0.0)
    k = _block_index(step, start, block_steps)
    keep = (k >= 0) & (k < n)
    rows = np.bincount(k[keep], minlength=n)
    if n and rows.min() == 0:
        raise ValueError(f"a block of {block_steps} steps holds no series row")
    return {
        "fill": np.bincount(k[keep], weights=fill[keep], minlength=n) / np.maximum(rows, 1),
        "discharge": np.diff(at_count) if n else np.zeros(0),
        "end": edges[1:],
    }


def shear_blocks(step, pressure, contacts, start: int, block_steps: int) -> dict[str, np.ndarray]:
    """Block values of a shear series: block means of ``pressure`` and ``contacts`` over the rows in each
    complete block after ``start``, and ``end``; shape (n_blocks,) each."""
    step, pressure, contacts = (np.asarray(a, dtype=float) for a in (step, pressure, contacts))
    n = int((step.max() - start) // block_steps) if len(step) else 0
    k = _block_index(step, start, block_steps)
    keep = (k >= 0) & (k < n)
    rows = np.bincount(k[keep], minlength=n)
    if n and rows.min() == 0:
        raise ValueError(f"a block of {block_steps} steps holds no series row")
    mean = lambda v: np.bincount(k[keep], weights=v[keep], minlength=n) / np.maximum(rows, 1)  # noqa: E731
    return {"pressure": mean(pressure), "contacts": mean(contacts), "end": start + block_steps * np.arange(1, n + 1)}


def read_series(path: Path, kind: str) -> dict[str, np.ndarray]:
    """The columns of a deck's series file by name (its last ``# step ...`` comment line names them);
    ValueError naming the file when a column is missing."""
    return _columns(Path(path), SERIES[kind][1])


def _columns(path: Path, options: Mapping[str, tuple[str, ...]], optional=()) -> dict[str, np.ndarray]:
    """The columns ``options`` names (key -> accepted header names) of a series file; a key in ``optional`` is
    left out when the header lacks it, any other raises ValueError naming the file."""
    names = None
    for line in path.read_text().splitlines():
        if line.startswith("#") and line[1:].split()[:1] == ["step"]:
            names = line[1:].split()
    if names is None:
        raise ValueError(f"{path}: no '# step ...' header line naming the columns")
    data = np.loadtxt(path, comments="#", ndmin=2)
    out = {}
    for key, names_of in options.items():
        col = next((names.index(o) for o in names_of if o in names), None)
        if col is None and key in optional:
            continue
        if col is None:
            raise ValueError(f"{path}: no column {' or '.join(names_of)} in the header {names}")
        out[key] = data[:, col]
    _, first = np.unique(out["step"], return_index=True)  # a row repeated at a run boundary counts once
    return {k: v[np.sort(first)] for k, v in out.items()}


def _shear_series(sim_dir: Path) -> dict[str, np.ndarray] | None:
    """stress.txt's pressure columns with the contact number: stress.txt's own Z column (LAMMPS), or else
    contacts.txt (``# step Z``: LIGGGHTS, written at the stress.txt rows of the test's blocks only), joined on
    the step; None when the run has neither (a LIGGGHTS shear whose test did not run)."""
    cols = _columns(Path(sim_dir) / "stress.txt", SERIES["shear"][1], optional=("contacts",))
    if "contacts" in cols:
        return cols
    if not (Path(sim_dir) / "contacts.txt").exists():
        return None
    z = _columns(Path(sim_dir) / "contacts.txt", {"step": ("step",), "contacts": ("Z",)})
    _, i, j = np.intersect1d(cols["step"], z["step"], return_indices=True)
    return {**{k: v[i] for k, v in cols.items()}, "contacts": z["contacts"][j]}


def onset(
    cols: Mapping[str, np.ndarray], kind: str, start: int, block_steps: int, tolerances, sample_start: int
) -> dict:
    """The test over every complete block of a series read by :func:`read_series` (``kind`` 'hopper' or
    'shear'), blocks of ``block_steps`` from ``start``, ``tolerances`` in :data:`QUANTITIES` order; the sample
    starts at ``sample_start``.  Returns ``onset_step`` (the end of the first level window; None if none),
    ``sample_before_onset`` (the share of the sample's steps before the onset; 1 when never level), the block
    values and each window's |drift|/|mean|."""
    if kind == "hopper":
        blocks = hopper_blocks(cols["step"], cols["count"], cols["fill"], start, block_steps)
    else:
        blocks = shear_blocks(cols["step"], 0.5 * (cols["pxx"] + cols["pyy"]), cols["contacts"], start, block_steps)
    names = QUANTITIES[kind]
    tol = dict(zip(names, (float(t) for t in tolerances)))
    level = level_blocks({q: blocks[q] for q in names}, tol)
    first = int(blocks["end"][np.argmax(level)]) if level.any() else None
    last = int(cols["step"].max())
    sample = max(last - sample_start, 0)
    before = 1.0 if first is None else (min(max(first - sample_start, 0), sample) / sample if sample else math.nan)
    nan_none = lambda v: None if math.isnan(v) else float(v)  # noqa: E731
    return {
        "kind": kind,
        "start_step": int(start),
        "block_steps": int(block_steps),
        "tolerances": dict(tol),
        "blocks": int(len(level)),
        "onset_step": first,
        "sample_start_step": int(sample_start),
        "sample_end_step": last,
        "sample_before_onset": before,
        "values": {q: blocks[q].tolist() for q in names},
        "drift": {q: [nan_none(v) for v in window_drift(blocks[q])] for q in names},
    }


def series_onset(sim_dir: Path) -> dict | None:
    """:func:`onset` over the whole run of ``sim_dir`` with the parameters of its deck record (``meta.json``
    ``deck_meta.steady_state``: the transient's start and end, block length, tolerances), plus that record
    under ``deck``; None when the run has no deck record."""
    sim_dir = Path(sim_dir)
    meta = json.loads((sim_dir / "meta.json").read_text())
    deck = (meta.get("deck_meta") or {}).get("steady_state")
    if not isinstance(deck, dict):
        return None
    kind = "hopper" if list(deck["quantities"]) == list(QUANTITIES["hopper"]) else "shear"
    end = int(deck["step"])  # where the transient ended; the sample starts there or at the next snapshot step
    cols = _shear_series(sim_dir) if kind == "shear" else read_series(sim_dir / SERIES[kind][0], kind)
    if cols is None:
        # LIGGGHTS writes Z (contacts.txt) only while its test runs: a run whose cap came before four blocks
        # has no contact-number series, so the test cannot be applied again
        return {
            "kind": kind,
            "deck": deck,
            "start_step": end - int(deck["transient_steps"]),
            "block_steps": int(deck["block_steps"]),
            "onset_step": None,
            "sample_start_step": int(deck.get("sample_start", end)),
            "sample_before_onset": None,
            "missing": "no contact-number series (stress.txt has no Z column and there is no contacts.txt)",
        }
    sample_start = int(deck.get("sample_start", end))
    rec = onset(
        cols, kind, end - int(deck["transient_steps"]), int(deck["block_steps"]), deck["tolerances"], sample_start
    )
    return {**rec, "deck": deck}
