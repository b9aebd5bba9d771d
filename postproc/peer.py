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


def analyse_fcf_files(pair_file: str, atoms_file: str, alpha_max_deg: float, sigma1: str = "auto"):
    """(particles DataFrame, contacts DataFrame) of the first snapshot, FCF conventions (the
    tool's sigma1 = the largest of its three principal stresses unless ``sigma1`` says otherwise)."""
    opts = Options(layout="fcf", alpha_max=alpha_max_deg, sigma1=sigma1).resolved()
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


def tool_sigma1(tool: pd.DataFrame, rule: str) -> np.ndarray:
    """sigma1 of each chain member from the tool's three principal stresses and directions:
    ``3d`` = the largest; ``in-plane`` = the largest whose direction has |z| <= 1/sqrt(2), other
    than the minor stress (NaN if none)."""
    values = tool[["PrincipleStress0", "PrincipleStress1", "PrincipleStress2"]].to_numpy(float)
    if rule == "3d":
        return values.max(axis=1)
    dirs = np.stack(
        [tool[[f"StressDir0{k}", f"StressDir1{k}", f"StressDir2{k}"]].to_numpy(float) for k in range(3)], axis=1
    )  # (n, eigenvalue k, xyz)
    tilt = np.abs(dirs[:, :, 2]) / np.linalg.norm(dirs, axis=2)
    minor = np.argmin(values, axis=1)
    ok = tilt <= np.sqrt(0.5)
    ok[np.arange(len(values)), minor] = False
    best = np.where(ok, values, -np.inf).max(axis=1)
    # two (numerically) equal eigenvalues besides the minor: any direction of their plane is an
    # eigenvector and the plane meets the xy plane, so sigma1 is their common value; "equal"
    # at the 6 printed digits of the minor stress
    others = np.where(np.arange(3)[None, :] == minor[:, None], np.nan, values)
    spread = np.nanmax(others, axis=1) - np.nanmin(others, axis=1)
    equal = spread <= 1e-6 * np.abs(values[np.arange(len(values)), minor])
    best = np.where(equal, np.nanmax(others, axis=1), best)
    return np.where(np.isfinite(best), best, np.nan)


def compare_with_fcf(pair_file: str, atoms_file: str, csv_file: str, alpha_max_deg: float, sigma1: str = "3d") -> dict:
    """Chain membership, minor stress and axis and sigma1 (under the rule ``sigma1``) against the
    tool's CSV for its chain members."""
    part, _ = analyse_fcf_files(pair_file, atoms_file, alpha_max_deg, sigma1)
    tool = read_fcf_csv(csv_file)
    mine_members = set(part.loc[part["chain_id"] >= 0, "id"].astype(int))
    tool_members = set(tool["LiggghtsId"].astype(int)) if len(tool) else set()
    union = mine_members | tool_members
    jac = len(mine_members & tool_members) / len(union) if union else 1.0
    out = {
        "jaccard": jac,
        "n_mine": len(mine_members),
        "n_tool": len(tool_members),
        "only_mine": sorted(mine_members - tool_members),
        "only_tool": sorted(tool_members - mine_members),
        "n_chains_mine": int(part.loc[part.chain_id >= 0, "chain_id"].nunique()),
        "n_chains_tool": int(tool["chainId"].nunique()) if len(tool) else 0,
    }
    if len(tool):
        m = part.set_index("id").loc[tool["LiggghtsId"].astype(int)]
        ts = tool["minorStress"].to_numpy(float)
        rel = np.abs(m["minor_stress"].to_numpy() - ts) / np.abs(ts)
        ax_t = tool[["minorDirX", "minorDirY", "minorDirZ"]].to_numpy(float)
        ax_t /= np.linalg.norm(ax_t, axis=1, keepdims=True)
        ax_m = m[["minor_x", "minor_y", "minor_z"]].to_numpy()
        cosd = 1 - np.abs(np.einsum("ij,ij->i", ax_t, ax_m))
        s1_tool = tool_sigma1(tool, sigma1)
        scale = np.abs(ts)  # the tool prints 6 digits of each value
        s1_err = np.abs(m["sigma1"].to_numpy() - s1_tool) / scale
        out.update(
            {
                "max_sigma1_error": float(np.nanmax(s1_err)),
                "sigma1_undefined_mismatch": int(
                    np.count_nonzero(np.isnan(s1_tool) != np.isnan(m["sigma1"].to_numpy()))
                ),
                "max_rel_minor_stress": float(np.nanmax(rel)),
                "max_axis_1_minus_cos": float(np.nanmax(cosd)),
                "rel_minor_stress": dict(zip(tool["LiggghtsId"].astype(int), rel)),
                "axis_1_minus_cos": dict(zip(tool["LiggghtsId"].astype(int), cosd)),
            }
        )
    return out
