"""Force chains by the Peters et al. (2005) forward-backward criterion.

A contact (i, j) *qualifies* when both particles carry a compressive minor stress and the
branch vector lies within ``alpha_max`` (degrees) of the minor axis of i (forward check)
and of j (backward check), i.e. ``alpha = max(|beta_i|, |beta_j|) < alpha_max``; with
``alpha_max >= 90`` every contact between such particles qualifies.  Optionally both
particles must also have |sigma2| above the mean |sigma2| of the stressed particles.
Chains are the connected components (scipy.sparse.csgraph) of the graph of qualifying
contacts; components of fewer than ``min_size`` (3) particles are dropped.  The result
depends only on the contact set, not on any visiting order: chain ids are assigned in
increasing order of each chain's smallest particle id.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


@dataclass
class Chains:
    """``chain_id``: (n,) int, -1 outside chains; ``sizes``: (k,) particles per chain;
    ``qualifies``: (m,) bool per contact."""

    chain_id: np.ndarray
    sizes: np.ndarray
    qualifies: np.ndarray

    @property
    def count(self) -> int:
        return int(len(self.sizes))

    @property
    def n_members(self) -> int:
        return int(self.sizes.sum())


def qualifying_contacts(
    idx_i, idx_j, alpha_deg, stressed, alpha_max_deg: float, minor_stress=None, above_mean: bool = False
) -> np.ndarray:
    """(m,) bool: contacts passing the forward-backward test (see module docstring)."""
    ok = stressed[idx_i] & stressed[idx_j]
    if alpha_max_deg < 90.0:
        ok &= np.nan_to_num(alpha_deg, nan=180.0) < alpha_max_deg
    if above_mean:
        mag = np.abs(np.asarray(minor_stress, float))
        mean = mag[stressed].mean() if stressed.any() else np.inf
        strong = stressed & (mag > mean)
        ok &= strong[idx_i] & strong[idx_j]
    return ok


def _increasing(a: np.ndarray) -> bool:
    a = np.asarray(a)
    return bool(len(a) < 2 or (a[1:] > a[:-1]).all())


def _first_occurrence_order(label: np.ndarray) -> bool:
    """True when component labels first appear in the order 0, 1, 2, ... along the nodes."""
    if not len(label):
        return True
    running_max = np.maximum.accumulate(label)
    return bool(label[0] == 0 and (label[1:] <= running_max[:-1] + 1).all())


def find_chains(
    n_particles: int,
    idx_i: np.ndarray,
    idx_j: np.ndarray,
    qualifies: np.ndarray,
    particle_ids: np.ndarray | None = None,
    min_size: int = 3,
) -> Chains:
    """Connected components of qualifying contacts.  ``idx_i, idx_j``: (m,) particle
    indices; ``particle_ids``: (n,) ids used to order chain labels (default: index)."""
    qi, qj = idx_i[qualifies], idx_j[qualifies]
    g = coo_matrix((np.ones(len(qi), np.int8), (qi, qj)), shape=(n_particles, n_particles)).tocsr()
    n_comp, label = connected_components(g, directed=True, connection="weak")
    size = np.bincount(label, minlength=n_comp)
    keep = size >= min_size
    new = np.full(len(size), -1, np.int64)
    if _first_occurrence_order(label) and (particle_ids is None or _increasing(particle_ids)):
        # each component's smallest index is its first occurrence, so label order is the order of
        # the smallest index, and (ids increasing with index) of the smallest id
        kept = np.flatnonzero(keep)
    else:
        member = keep[label]
        order_key = np.arange(n_particles) if particle_ids is None else np.asarray(particle_ids)
        # smallest id per kept component -> deterministic chain numbering
        comp_min = np.full(len(size), np.iinfo(np.int64).max)
        if member.any():
            np.minimum.at(comp_min, label[member], order_key[member])
        kept = np.nonzero(keep)[0]
        kept = kept[np.argsort(comp_min[kept], kind="stable")]
    new[kept] = np.arange(len(kept))
    chain_id = new[label]
    return Chains(chain_id, size[kept], qualifies)
