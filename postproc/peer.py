"""Comparison with the Force Chain Finder's own CSV output (``--layout fcf``).

:func:`compare_with_fcf` analyses one pair/particle file pair with the tool's conventions
and reports, for the particles listed in the tool's CSV (its chain members), the largest
relative minor-stress difference, the largest ``1 - |cos|`` between minor axes, and the
Jaccard index of the chain-member sets with the ids on each side.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from . import readers
from .pipeline import Options, analyse_snapshot, atoms_from_snapshot, contacts_from_snapshot


def analyse_fcf_files(pair_file: str, atoms_file: str, alpha_max_deg: float):
    """(particles DataFrame, contacts DataFrame) of the first snapshot, FCF conventions."""
    opts = Options(layout="fcf", alpha_max=alpha_max_deg).resolved()
    cols = readers.pair_columns("fcf")
    ps = next(readers.iter_snapshots(pair_file, trust_count=False, names=cols))
    at = next(readers.iter_snapshots(atoms_file, trust_count=False))
    atoms = atoms_from_snapshot(at)
    con = contacts_from_snapshot(ps, atoms, opts, cols)
    res = analyse_snapshot(atoms, con, opts, ps.timestep)
    return res.particles, res.contacts


def read_fcf_csv(path: str) -> pd.DataFrame:
    """The tool's CSV (one row per chain member); empty frame when it has no rows."""
    df = pd.read_csv(path, index_col=False)
    df = df.loc[:, [c for c in df.columns if not str(c).startswith("Unnamed")]]
    return df


def compare_with_fcf(pair_file: str, atoms_file: str, csv_file: str, alpha_max_deg: float) -> dict:
    part, _ = analyse_fcf_files(pair_file, atoms_file, alpha_max_deg)
    tool = read_fcf_csv(csv_file)
    mine_members = set(part.loc[part["chain_id"] >= 0, "id"].astype(int))
    tool_members = set(tool["LiggghtsId"].astype(int)) if len(tool) else set()
    union = mine_members | tool_members
    jac = len(mine_members & tool_members) / len(union) if union else 1.0
    out = {"jaccard": jac, "n_mine": len(mine_members), "n_tool": len(tool_members),
           "only_mine": sorted(mine_members - tool_members),
           "only_tool": sorted(tool_members - mine_members),
           "n_chains_mine": int(part.loc[part.chain_id >= 0, "chain_id"].nunique()),
           "n_chains_tool": int(tool["chainId"].nunique()) if len(tool) else 0}
    if len(tool):
        m = part.set_index("id").loc[tool["LiggghtsId"].astype(int)]
        ts = tool["minorStress"].to_numpy(float)
        rel = np.abs(m["minor_stress"].to_numpy() - ts) / np.abs(ts)
        ax_t = tool[["minorDirX", "minorDirY", "minorDirZ"]].to_numpy(float)
        ax_t /= np.linalg.norm(ax_t, axis=1, keepdims=True)
        ax_m = m[["minor_x", "minor_y", "minor_z"]].to_numpy()
        cosd = 1 - np.abs(np.einsum("ij,ij->i", ax_t, ax_m))
        out.update({"max_rel_minor_stress": float(np.nanmax(rel)),
                    "max_axis_1_minus_cos": float(np.nanmax(cosd)),
                    "rel_minor_stress": dict(zip(tool["LiggghtsId"].astype(int), rel)),
                    "axis_1_minus_cos": dict(zip(tool["LiggghtsId"].astype(int), cosd))})
    return out
