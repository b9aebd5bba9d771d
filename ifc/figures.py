"""The paper's Fig. 2 (beta and A maps) and Fig. 3 (the four distributions) from model output.

Both functions write a PNG atomically (temporary name in the same directory, then os.replace).
"""
from __future__ import annotations

import os
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from . import equilibrium as eq  # noqa: E402

SET_STYLE = {"none": ("tab:blue", "none"), "angles": ("tab:green", "angles"),
             "forces": ("tab:red", "forces"), "both": ("c", "both")}
HEXAGON = np.array([(60, 180), (60, 240), (120, 300), (180, 300), (180, 240), (120, 180), (60, 180)])


def save_figure(fig, path, dpi=130):
    """Write ``fig`` to ``path`` atomically (temporary file + os.replace) and close it."""
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp_", suffix=".png", dir=d)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=dpi)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)


_save = save_figure


def _maps(step):
    t = (np.arange(int(round(360 / step))) + 0.5) * step
    T2, T3 = np.meshgrid(t, t, indexing="ij")
    st = eq.solve_disk(T2, T3)
    tri = T3 > T2
    beta = np.where(tri & (st.status == eq.OK), st.beta, np.nan)
    A = np.where(tri & ((st.status == eq.OK) | (st.status == eq.ISOTROPIC)), st.A, np.nan)
    return t, beta, A


def _regions(ax, s=60.0):
    ax.plot([0, 360, 0, 0], [0, 360, 360, 0], color="tab:blue", lw=1.0)          # equilibrium
    ax.plot([s, s, 360 - 2 * s, s], [2 * s, 360 - s, 360 - s, 2 * s], color="tab:green", lw=1.2)
    ax.plot([0, 180, 180, 0], [180, 180, 360, 180], color="tab:red", lw=1.2)      # inward forces
    ax.plot(HEXAGON[:, 0], HEXAGON[:, 1], color="k", lw=1.5)
    ax.plot([0, 180], [360, 180], color="k", ls="-.", lw=0.8)                      # theta2+theta3=360


def figure2(path, map_step: float = 0.5, min_separation: float = 60.0):
    """beta and A over the theta2-theta3 triangle, constraint regions, hexagon magnified."""
    t, beta, A = _maps(map_step)
    fig, axes = plt.subplots(2, 2, figsize=(10, 9), gridspec_kw={"width_ratios": [1.6, 1]})
    panels = [(beta, "twilight", (-90, 90), r"$\beta$ (deg)"), (A, "RdBu_r", (-3, 3), r"$A$")]
    for r, (Z, cmap, lim, label) in enumerate(panels):
        for c, (xl, yl) in enumerate((((0, 360), (0, 360)), ((55, 185), (175, 305)))):
            ax = axes[r, c]
            Zp = Z
            if c == 1 and r == 1:
                # inside the hexagon A is in [-1, 0]; magnify its colour range as well
                lim = (-1, 0)
            im = ax.imshow(Zp.T, origin="lower", extent=(0, 360, 0, 360), cmap=cmap,
                           vmin=lim[0], vmax=lim[1], interpolation="nearest")
            _regions(ax, min_separation)
            ax.set_xlim(*xl)
            ax.set_ylim(*yl)
            ax.set_aspect("equal")
            ax.set_xlabel(r"$\theta_2$ (deg)")
            ax.set_ylabel(r"$\theta_3$ (deg)")
            ax.set_title(f"({'ab'[r]})[{'i' * (c + 1)}] {label}" + (" hexagon" if c else ""))
            fig.colorbar(im, ax=ax, shrink=0.8)
    fig.suptitle("IFC single disk, c > 0: blue equilibrium, green angles, red forces, black hexagon")
    fig.subplots_adjust(left=0.07, right=0.97, bottom=0.06, top=0.93, wspace=0.25, hspace=0.25)
    _save(fig, path)


def figure3(path, table: pd.DataFrame, insets: dict | None = None):
    """p(beta), p(A), p(delta), p(alpha) for the four sets; log-log insets for beta and delta.

    table  : tidy distributions (constraint, quantity, bin_lo, bin_hi, pdf, cdf)
    insets : optional {quantity: {set: (x, pdf)}} finer data for the log-log insets; default
             uses the table itself
    """
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5))
    for ax, q, xl in zip(axes.flat, ("beta", "A", "delta", "alpha"),
                         (r"$|\beta|$ (deg)", r"$A$", r"$\delta$ (deg)", r"$\alpha$ (deg)")):
        for name, (color, label) in SET_STYLE.items():
            d = table[(table.constraint == name) & (table.quantity == q)]
            if d.empty:
                continue
            x = 0.5 * (d.bin_lo + d.bin_hi)
            ax.plot(x, d.pdf, color=color, label=label, lw=1.3)
        ax.set_xlabel(xl)
        ax.set_ylabel(f"p({q})")
        ax.set_title(f"({'abcd'[('beta', 'A', 'delta', 'alpha').index(q)]}) p({q})")
        if q != "A":
            ax.set_xlim(0, 90)
        else:
            ax.set_xlim(-3, 3)
        if q in ("beta", "delta"):
            ins = ax.inset_axes([0.45, 0.42, 0.5, 0.5])
            for name, (color, _) in SET_STYLE.items():
                if insets and q in insets and name in insets[q]:
                    x, p = insets[q][name]
                else:
                    d = table[(table.constraint == name) & (table.quantity == q)]
                    x, p = 0.5 * (d.bin_lo + d.bin_hi).to_numpy(), d.pdf.to_numpy()
                m = p > 0
                ins.loglog(np.asarray(x)[m], np.asarray(p)[m], color=color, lw=1)
            ins.tick_params(labelsize=7)
    axes[0, 0].legend(loc="upper left", fontsize=8)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.07, top=0.95, wspace=0.25, hspace=0.3)
    _save(fig, path)
