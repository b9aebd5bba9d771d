"""Body-force (gravity) extension of the single-disk model (paper, end of "Simulation").

With a body force m g on P1 (magnitude ``mg``, direction ``phi_g`` in degrees from n_1,
counter-clockwise) equilibrium reads c n_1 + F2 n2 + F3 n3 = m g, so beta and A now depend on the
force scale c of contact 1 relative to m g.  The paper's distribution

    p(beta, A) = (1/C_L) [ int_0^{k m g} p|_c dc + int_{k m g}^{C_L} p|_c dc ]

is the uniform average of p|_c over c in (0, C_L] (the split at k m g only names the two
regimes; the sum is one integral).  For sets that allow tension the average also runs over
c in [-C_L, 0) with equal weight, computed directly (the c -> -c swap rule is not exact with
gravity).  The integral is done with Gauss-Legendre nodes on geometric panels in c, so both the
small-c regime (c ~ mg) and the large-c tail are resolved.  :func:`gravity_free_limit` shows
that the result approaches the gravity-free distribution as C_L / (k m g) grows.

Degenerate configurations (singular, zero stress, isotropic) are excluded per c exactly as in
:mod:`ifc.equilibrium`.  Marginals only: p(|beta|) on [0, 90] and p(A) on [-3, 3]
(A values outside that range, which gravity can create at tiny c, are counted in
``n_outside_A_range``).
"""

from __future__ import annotations

import numpy as np

from . import constraints as cs
from . import equilibrium as eq
from .model import A_edges, angle_edges, set_samples, single_histograms


def _hist_at_c(t2, t3, cset, c, body, eb, ea):
    st = eq.solve_disk(t2, t3, c, body)
    ok_beta = st.status == eq.OK
    ok_A = ok_beta | (st.status == eq.ISOTROPIC)
    if cset.forces:
        cap = cset.tensile_cap * abs(c)
        with np.errstate(invalid="ignore"):
            adm = (st.F2 >= -cap - 1e-12) & (st.F3 >= -cap - 1e-12) & (c >= -cap)
    else:
        adm = np.ones(t2.shape, bool)
    hb = np.histogram(np.abs(st.beta[ok_beta & adm]), bins=eb)[0].astype(float)
    A = st.A[ok_A & adm]
    inside = np.abs(A) <= 3.0
    ha = np.histogram(A[inside], bins=ea)[0].astype(float)
    return hb, ha, int(np.count_nonzero(~inside))


def _c_nodes(C_L, c_min=1e-3, panels_per_decade=4, order=6):
    """Gauss-Legendre nodes and weights for int_0^{C_L} dc on geometric panels."""
    edges = [0.0] + list(np.geomspace(c_min, C_L, max(2, int(np.log10(C_L / c_min) * panels_per_decade) + 1)))
    x, w = np.polynomial.legendre.leggauss(order)
    nodes, weights = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        nodes.append(0.5 * (b - a) * x + 0.5 * (b + a))
        weights.append(0.5 * (b - a) * w)
    return np.concatenate(nodes), np.concatenate(weights)


def gravity_distributions(
    cset: cs.ConstraintSet,
    C_L: float,
    mg: float = 1.0,
    phi_g: float = -90.0,
    step: float = 2.0,
    sampling: str = "centred",
):
    """Gravity-averaged p(|beta|) and p(A) for one constraint set.

    C_L   : upper limit of the force scale c (same units as mg)
    mg    : body force magnitude; phi_g : its direction (degrees from n_1)
    Returns dict with 'beta' and 'A' pdf arrays (on model.angle_edges(), model.A_edges()),
    and 'n_outside_A_range'.
    """
    conf = cs.configurations(step, sampling)
    geo = cset.angle_mask(conf.theta2, conf.theta3)
    t2, t3 = conf.theta2[geo], conf.theta3[geo]
    body = (mg * np.cos(np.deg2rad(phi_g)), mg * np.sin(np.deg2rad(phi_g)))
    eb, ea = angle_edges(), A_edges()
    nodes, weights = _c_nodes(C_L)
    signs = cset.signs()
    pb = np.zeros(eb.size - 1)
    pa = np.zeros(ea.size - 1)
    n_out = 0
    for sgn in signs:
        for c, w in zip(nodes, weights):
            hb, ha, no = _hist_at_c(t2, t3, cset, sgn * c, body, eb, ea)
            n_out += no
            if hb.sum() > 0:
                pb += w * hb / (hb.sum() * np.diff(eb))
            if ha.sum() > 0:
                pa += w * ha / (ha.sum() * np.diff(ea))
    norm = C_L * len(signs)
    pb, pa = pb / norm, pa / norm
    # renormalise (configurations with no admissible solution at some c carry no weight)
    pb /= np.sum(pb * np.diff(eb))
    pa /= np.sum(pa * np.diff(ea))
    return {"beta": pb, "A": pa, "n_outside_A_range": n_out}


def gravity_free(cset: cs.ConstraintSet, step: float = 2.0, sampling: str = "centred"):
    """The gravity-free p(|beta|), p(A) on the same bins (from :mod:`ifc.model`)."""
    s = set_samples(cs.configurations(step, sampling), cset)
    hb, ha = single_histograms(s)
    eb, ea = angle_edges(), A_edges()
    return {"beta": hb / (hb.sum() * np.diff(eb)), "A": ha / (ha.sum() * np.diff(ea))}


def total_variation(p, q, edges) -> float:
    """TV distance 0.5 * sum |p - q| dx of two binned pdfs."""
    return float(0.5 * np.sum(np.abs(np.asarray(p) - np.asarray(q)) * np.diff(edges)))


def gravity_free_limit(cset: cs.ConstraintSet, C_L_values=(1.0, 10.0, 100.0, 1000.0), step: float = 2.0, **kw):
    """TV distance of the gravity-averaged from the gravity-free p(|beta|), p(A) vs C_L/mg.

    Returns list of dicts {C_L, tv_beta, tv_A}.
    """
    ref = gravity_free(cset, step)
    out = []
    for C_L in C_L_values:
        g = gravity_distributions(cset, C_L, step=step, **kw)
        out.append(
            {
                "C_L": C_L,
                "tv_beta": total_variation(g["beta"], ref["beta"], angle_edges()),
                "tv_A": total_variation(g["A"], ref["A"], A_edges()),
            }
        )
    return out
