"""Shared by the quick-preset tests (tests/test_quick_preset*.py): the workflow's own resolution of a
preset, the comparison of its deck settings with a validated run, the stored reference of an engine
(a failure when it is missing), and a fresh run of either engine analysed the way the
workflow does."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent

ENGINES = ("lammps", "liggghts")


def resolved_preset(name: str) -> dict:
    """config.yaml's preset ``name`` as the workflow resolves it (configcheck.resolve: the preset merged
    onto the paper preset, schema defaults filled in)."""
    import yaml

    from rules.scripts.configcheck import resolve

    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    cfg["preset"] = name
    return resolve(cfg)


def tiny_scene(scene: str, engine: str) -> dict:
    """The deck variables config.yaml's ``tiny`` preset writes for ``scene`` (its own keys, not the schema's
    defaults) with ``engine``'s engine_vars: what the tiny workflow passes to that deck."""
    import yaml

    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    own = dict(cfg["presets"]["tiny"]["scenes"][scene])
    return {**{k: v for k, v in own.items() if k != "engine_vars"}, **(own.get("engine_vars") or {}).get(engine, {})}


def tiny_scenes(engine: str) -> tuple[dict, dict]:
    """(hopper, shear) deck variables of the tiny preset for ``engine`` (:func:`tiny_scene`), after checking the
    values the steady-state tests' hand-worked steps assume (transients 4000 and 2000 steps, shear compression
    20000 and relaxation 1000 steps)."""
    hopper, shear = tiny_scene("hopper", engine), tiny_scene("shear", engine)
    got = (hopper["steps_transient"], shear["steps_transient"], shear["steps_compress"], shear["steps_relax"])
    assert got == (4000, 2000, 20000, 1000), f"config.yaml's tiny preset changed: {got}; redo the hand-worked steps"
    return hopper, shear


def settings_mismatch(got: dict, validated: dict) -> dict:
    """{key: (config, validated)} for every config key of ``got`` whose value differs (rtol 1e-9) from
    the validated run's deck variables (config keys are the decks' variable names)."""
    want = {k: float(validated[k]) for k in got}
    return {k: (got[k], want[k]) for k in got if not np.isclose(got[k], want[k], rtol=1e-9)}


def stored_case(fixture: Path, engine: str, what: str, pick) -> dict:
    """``pick(fixture JSON)`` for ``engine``; a failure naming the fixture when that engine's reference is not
    stored (every engine's references are stored: a fixture that lost one must not pass)."""
    data = json.loads(fixture.read_text()) if fixture.is_file() else None
    entry = pick(data) if data is not None else None
    if entry is None:
        pytest.fail(f"{fixture}: the {engine} paper-scale reference for {what} is missing")
    return entry


def deck_vars(run: dict, engine: str) -> dict:
    """The deck variables a stored run was made with (preset_check stores them as ``<engine>_deck_vars``,
    speed_accuracy as ``lammps_deck_vars`` next to its settings' engine)."""
    if f"{engine}_deck_vars" in run:
        return run[f"{engine}_deck_vars"]
    if run.get("settings", {}).get("engine", "lammps") == engine and "lammps_deck_vars" in run:
        return run["lammps_deck_vars"]
    raise KeyError(f"stored run has no deck variables for {engine}")


def analysis_options(analysis: dict | None) -> dict:
    """postproc Options of a stored record's ``analysis`` (benchmarks/preset_check.py: the conventions both
    runs were analysed with); a record without one was analysed with postproc's default conventions."""
    if not analysis:
        return {}
    if analysis.get("pile_phi") is not None:
        raise ValueError("a fresh run cannot be analysed with --pile-phi here (needs the funnel geometry)")
    keys = ("volume", "lever", "tensor", "sigma1", "min_contacts", "sample")
    return {
        "alpha_max": float(analysis["alpha_max"]),
        "above_mean": bool(analysis["above_mean_filter"]),
        **{k: analysis[k] for k in keys},
    }


def run_and_analyse(
    scene: str, variables: dict, tmp: Path, engine: str = "lammps", analysis: dict | None = None
) -> Path:
    """Run ``scene`` in ``engine`` on 1 rank with the deck variables ``variables`` and analyse its dumps with
    postproc (2D, 10 bootstrap replicas, the workflow's layout and window; the conventions of ``analysis``,
    a stored record's, see :func:`analysis_options`); returns the analysis directory."""
    from inputs.run import run_deck
    from postproc.pipeline import Options, analyse
    from postproc.scene import analysis_window  # the workflow's window (hoppers: the funnel)

    out = tmp / "quick"
    meta = run_deck(engine, scene, out, {k: str(x) for k, x in variables.items()}, ntasks=1, quiet=True)
    key = lambda f: int(f.name.split(".")[1])  # noqa: E731
    pairs = [str(f) for f in sorted(out.glob("pairs.*.dump"), key=key)]
    atoms = [str(f) for f in sorted(out.glob("atoms.*.dump"), key=key)]
    deck = meta["deck_meta"]
    analyse(
        pairs,
        atoms,
        str(tmp / "an"),
        Options(
            layout=engine,
            dim=2,
            n_boot=10,
            pair_columns=deck.get("pair_columns"),
            pair_keywords=deck.get("pair_keywords"),
            y_window=analysis_window(deck),
            **analysis_options(analysis),
        ),
    )
    return tmp / "an"
