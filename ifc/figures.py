"""The paper's Fig. 2 (beta and A maps) and Fig. 3 (the four distributions) from model output.

Both functions write a PNG atomically (temporary name in the same directory, then os.replace).
The figures are built on :class:`matplotlib.figure.Figure` with the Agg renderer, without
pyplot; labels are plain Unicode text (no mathtext parsing).
"""

from __future__ import annotations

import os
import tempfile

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullLocator

from . import equilibrium as eq

SET_STYLE = {
    "none": ("tab:blue", "none"),
    "angles": ("tab:green", "angles"),
    "forces": ("tab:red", "forces"),
    "both": ("c", "both"),
}
HEXAGON = np.array([(60, 180), (60, 240), (120, 300), (180, 300), (180, 240), (120, 180), (60, 180)])
QUANTITY_LABEL = {"beta": "|β| (deg)", "A": "A", "delta": "δ (deg)", "alpha": "α (deg)"}
_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def _log_label(x, _pos=None):
    """Tick label m×10ⁿ (10ⁿ when m = 1) in Unicode superscripts, without mathtext."""
    if x <= 0:
        return ""
    n = int(np.floor(np.log10(x) + 1e-9))
    m = x / 10.0**n
    power = "10" + str(n).translate(_SUPERSCRIPT)
    return power if abs(m - 1) < 1e-6 else f"{m:.0f}×{power}"


def _log_inset(ax, y_range):
    """Log-log inset ticks: labelled decades, or 1-2-5 steps on a y axis spanning less than 1.5
    decades; no minor ticks (each tick is a costly artist).  y_range: (min, max) of the data."""
    for axis, span in ((ax.xaxis, None), (ax.yaxis, y_range)):
        narrow = span is not None and np.log10(span[1] / span[0]) < 1.5
        axis.set_major_locator(LogLocator(10.0, subs=(1.0, 2.0, 5.0) if narrow else (1.0,)))
        axis.set_major_formatter(FuncFormatter(_log_label))
        axis.set_minor_locator(NullLocator())
    ax.tick_params(labelsize=7)


def save_figure(fig, path, dpi=130):
    """Write ``fig`` to ``path`` atomically (temporary file + os.replace) and release it.

    ``fig`` is a :class:`~matplotlib.figure.Figure`; one made by pyplot is closed afterwards.
    """
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp_", suffix=".png", dir=d)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=dpi)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if getattr(fig.canvas, "manager", None) is not None:  # a pyplot figure
            import matplotlib.pyplot as plt  # noqa: PLC0415

            plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)


_save = save_figure


def _maps(step, conf=None):
    """beta and A (c = +1) on the cell-centred grid of ``step`` over the triangle theta3 > theta2.

    Returns (t, beta, A): t the grid, shape (n,); beta and A shape (n, n), indexed
    [theta2, theta3], NaN outside the triangle and where undefined (A stays 0 at isotropic
    points).  ``conf`` (:class:`ifc.constraints.Configurations`) is reused when it is the same
    cell-centred grid, instead of solving the disk again.
    """
    n = int(round(360 / step))
    t = (np.arange(n) + 0.5) * step
    beta = np.full((n, n), np.nan)
    A = np.full((n, n), np.nan)
    if conf is not None and conf.sampling == "centred" and conf.grid.size == n and np.array_equal(conf.grid, t):
        i2, i3, st = conf.i2, conf.i3, conf.state
    else:
        i2, i3 = np.triu_indices(n)
        st = eq.solve_disk(t[i2], t[i3])
    tri = i3 > i2
    ok = tri & (st.status == eq.OK)
    beta[i2[ok], i3[ok]] = st.beta[ok]
    a_ok = tri & ((st.status == eq.OK) | (st.status == eq.ISOTROPIC))
    A[i2[a_ok], i3[a_ok]] = st.A[a_ok]
    return t, beta, A


def _regions(ax, s=60.0):
    ax.plot([0, 360, 0, 0], [0, 360, 360, 0], color="tab:blue", lw=1.0)  # equilibrium
    ax.plot([s, s, 360 - 2 * s, s], [2 * s, 360 - s, 360 - s, 2 * s], color="tab:green", lw=1.2)
    ax.plot([0, 180, 180, 0], [180, 180, 360, 180], color="tab:red", lw=1.2)  # inward forces
    ax.plot(HEXAGON[:, 0], HEXAGON[:, 1], color="k", lw=1.5)
    ax.plot([0, 180], [360, 180], color="k", ls="-.", lw=0.8)  # theta2+theta3=360


def figure2(path, map_step: float = 0.5, min_separation: float = 60.0, conf=None):
    """beta and A over the theta2-theta3 triangle, constraint regions, hexagon magnified.

    map_step : cell-centred grid step (deg) of the maps
    conf     : optional model configurations, reused when they are that same grid
    """
    t, beta, A = _maps(map_step, conf)
    fig = Figure(figsize=(10, 9))
    axes = fig.subplots(2, 2, gridspec_kw={"width_ratios": [1.6, 1]})
    panels = [(beta, "twilight", (-90, 90), "β (deg)"), (A, "RdBu_r", (-3, 3), "A")]
    for r, (Z, cmap, lim, label) in enumerate(panels):
        for c, (xl, yl) in enumerate((((0, 360), (0, 360)), ((55, 185), (175, 305)))):
            ax = axes[r, c]
            if c == 1 and r == 1:
                # inside the hexagon A is in [-1, 0]; magnify its colour range as well
                lim = (-1, 0)
            im = ax.imshow(
                Z.T,
                origin="lower",
                extent=(0, 360, 0, 360),
                cmap=cmap,
                vmin=lim[0],
                vmax=lim[1],
                interpolation="nearest",
            )
            _regions(ax, min_separation)
            ax.set_xlim(*xl)
            ax.set_ylim(*yl)
            ax.set_aspect("equal")
            ax.set_xlabel("θ₂ (deg)")
            ax.set_ylabel("θ₃ (deg)")
            ax.set_title(
                f"({'ab'[r]})[{'i' * (c + 1)}] {label}" + (" hexagon" if c else ""), y=1.0
            )  # fixed: no tick-label layout pass
            fig.colorbar(im, ax=ax, shrink=0.8)
    fig.suptitle("IFC single disk, c > 0: blue equilibrium, green angles, red forces, black hexagon")
    fig.subplots_adjust(left=0.07, right=0.97, bottom=0.06, top=0.93, wspace=0.25, hspace=0.25)
    _save(fig, path)


def figure3(path, table, insets: dict | None = None):
    """p(beta), p(A), p(delta), p(alpha) for the four sets; log-log insets for beta and delta.

    table  : tidy distributions with columns constraint, quantity, bin_lo, bin_hi, pdf (a
             pandas.DataFrame or the {column: array} mapping of ModelResult.columns)
    insets : optional {quantity: {set: (x, pdf)}} finer data for the log-log insets; default
             uses the table itself
    """
    col = {c: np.asarray(table[c]) for c in ("constraint", "quantity", "bin_lo", "bin_hi", "pdf")}
    centre = 0.5 * (col["bin_lo"] + col["bin_hi"])
    curves = {}
    for name in SET_STYLE:
        for q in QUANTITY_LABEL:
            m = (col["constraint"] == name) & (col["quantity"] == q)
            if m.any():
                curves[name, q] = (centre[m], col["pdf"][m])
    fig = Figure(figsize=(11, 8.5))
    axes = fig.subplots(2, 2)
    for ax, q, panel in zip(axes.flat, ("beta", "A", "delta", "alpha"), "abcd"):
        for name, (color, label) in SET_STYLE.items():
            if (name, q) in curves:
                ax.plot(*curves[name, q], color=color, label=label, lw=1.3)
        ax.set_xlabel(QUANTITY_LABEL[q])
        ax.set_ylabel(f"p({q})")
        ax.set_title(f"({panel}) p({q})", y=1.0)
        ax.set_xlim(*((-3, 3) if q == "A" else (0, 90)))
        if q in ("beta", "delta"):
            ins = ax.inset_axes([0.45, 0.42, 0.5, 0.5])
            y_range = [np.inf, 0.0]
            for name, (color, _) in SET_STYLE.items():
                if insets and q in insets and name in insets[q]:
                    x, p = insets[q][name]
                elif (name, q) in curves:
                    x, p = curves[name, q]
                else:
                    continue
                x, p = np.asarray(x), np.asarray(p)
                m = p > 0
                ins.loglog(x[m], p[m], color=color, lw=1)
                if m.any():
                    y_range = [min(y_range[0], p[m].min()), max(y_range[1], p[m].max())]
            _log_inset(ins, y_range if y_range[1] > 0 else None)
    axes[0, 0].legend(loc="upper left", fontsize=8)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.07, top=0.95, wspace=0.25, hspace=0.3)
    _save(fig, path)
