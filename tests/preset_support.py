"""Shared by the quick-preset tests (tests/test_quick_preset*.py): the workflow's own resolution of a
preset, the comparison of its deck settings with a validated run, and a fresh LAMMPS run analysed the
way the workflow does."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "rules" / "scripts"))
sys.path.insert(0, str(ROOT / "inputs"))
sys.path.insert(0, str(ROOT))


def resolved_preset(name: str) -> dict:
    """config.yaml's preset ``name`` as the workflow resolves it (configcheck.resolve: the preset merged
    onto the paper preset, schema defaults filled in)."""
    import yaml
    from configcheck import resolve
    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    cfg["preset"] = name
    return resolve(cfg)


def settings_mismatch(got: dict, validated: dict) -> dict:
    """{key: (config, validated)} for every key of ``got`` whose value differs (rtol 1e-9)."""
    want = {k: float(validated[k]) for k in got}
    return {k: (got[k], want[k]) for k in got if not np.isclose(got[k], want[k], rtol=1e-9)}


def run_and_analyse(scene: str, deck_vars: dict, tmp: Path) -> Path:
    """Run ``scene`` in LAMMPS on 1 rank with ``deck_vars`` and analyse its dumps with postproc (2D,
    10 bootstrap replicas); returns the analysis directory."""
    from postproc.pipeline import Options, analyse
    from run import run_deck
    out = tmp / "quick"
    meta = run_deck("lammps", scene, out, {k: str(x) for k, x in deck_vars.items()}, ntasks=1, quiet=True)
    key = lambda f: int(f.name.split(".")[1])  # noqa: E731
    pairs = [str(f) for f in sorted(out.glob("pairs.*.dump"), key=key)]
    atoms = [str(f) for f in sorted(out.glob("atoms.*.dump"), key=key)]
    from postproc.scene import analysis_window              # the workflow's window (hoppers: the funnel)
    analyse(pairs, atoms, str(tmp / "an"), Options(layout="lammps", dim=2, n_boot=10,
                                                   pair_columns=meta["deck_meta"].get("pair_columns"),
                                                   y_window=analysis_window(meta["deck_meta"])))
    return tmp / "an"
