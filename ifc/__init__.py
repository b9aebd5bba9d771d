"""Isolated Frictionless Cluster (IFC) model of Gupta, Ness & Haeri.

Modules: :mod:`ifc.equilibrium` (single disk), :mod:`ifc.constraints` (grid, constraint sets,
pair bounds), :mod:`ifc.pairs` (delta, alpha: exact and brute force), :mod:`ifc.model` (the four
distributions), :mod:`ifc.gravity` (body-force extension), :mod:`ifc.figures` (Fig. 2, 3).

Public API used by the post-processing::

    ifc.distributions(step=1.0, sampling="centred") -> pandas.DataFrame
        columns constraint, quantity, bin_lo, bin_hi, pdf, cdf
    ifc.uniform_beta_baseline() -> same layout, constraint "uniform_beta", delta and alpha
"""

from .equilibrium import solve_disk, swap_for_negative_c  # noqa: F401
from .model import distributions, run_model, uniform_beta_baseline  # noqa: F401

__all__ = ["solve_disk", "swap_for_negative_c", "distributions", "run_model", "uniform_beta_baseline"]
