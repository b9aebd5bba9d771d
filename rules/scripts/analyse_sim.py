"""Run ``python -m postproc analyse`` on one simulation folder written by inputs/run.py.

    python rules/scripts/analyse_sim.py SIM_DIR [postproc analyse options...]

Adds what the folder itself says: ``--pairs``/``--atoms`` (every ``pairs.<step>.dump`` and
``atoms.<step>.dump``, in step order), the pair-dump layout the deck declared through
``DECK_META`` (``pair_keywords`` for LIGGGHTS, ``pair_columns`` for LAMMPS; run.py stores them under
``deck_meta`` in ``meta.json``) and ``--y-window`` (``analysis_window``): the region where no
artificial force acts (a hopper's funnel; the LIGGGHTS shear without its rough-wall grains).  Fails with a clear message when the folder has no dumps
or the pair and atom snapshots do not match.
"""
import json
import math
import re
import subprocess
import sys
from pathlib import Path

_STEP = re.compile(r"\.(\d+)\.dump$")


def dumps(sim: Path, kind: str) -> list[Path]:
    """``<kind>.<step>.dump`` files of a run folder, sorted by step."""
    files = [p for p in sim.glob(f"{kind}.*.dump") if _STEP.search(p.name)]
    return sorted(files, key=lambda p: int(_STEP.search(p.name).group(1)))


def read_meta(sim: Path) -> dict:
    """The run's meta.json (written by inputs/run.py), {} when absent."""
    meta_path = sim / "meta.json"
    return json.loads(meta_path.read_text()) if meta_path.exists() else {}


def layout_args(meta: dict) -> list[str]:
    deck = meta.get("deck_meta", {}) or {}
    args = []
    for key, flag in (("pair_keywords", "--pair-keywords"), ("pair_columns", "--pair-columns")):
        value = deck.get(key, meta.get(key))
        if isinstance(value, str):
            value = json.loads(value)
        if value:
            args += [flag, json.dumps(value)]
    return args


def analysis_window(deck: dict) -> tuple[float, float] | None:
    """(lo, hi) in y of the region a run is analysed in, from its DECK_META facts: a hopper's funnel,
    the bulk between the rough walls of the LIGGGHTS shear (|y| <= wall_inner_y); None for the LAMMPS
    (Lees-Edwards) shear.

    Below lo (the outlet at its lowest, y_out - |u_y|max) is the outlet stream with the spreader or
    speed cap; above hi is the re-entry zone: LAMMPS' calm zone (from calm_lo up, which brakes), or
    LIGGGHTS' head zone (from the highest wall top + 1 d_p up, speed caps and in.shaken's lid).
    Only particles in [lo, hi] and contacts between two of them are analysed."""
    geometry = deck.get("scene_geometry")
    if isinstance(geometry, dict) and "calm_zone" in geometry:                     # LAMMPS hoppers
        shaking = deck.get("shaking") or {}
        uy = abs(float(shaking.get("amplitude", 0.0)) * math.sin(math.radians(float(shaking.get("angle_deg", 90.0)))))
        return float(geometry["outlet_y"]) - uy, float(geometry["calm_zone"][0])
    if "wall_inner_y" in deck:                                                      # LIGGGHTS shear
        wall = float(deck["wall_inner_y"])            # grains beyond are the two rigid rough walls
        return -wall, wall
    if "wall_top_y" in deck and "outlet_y" in deck:                                 # LIGGGHTS hoppers
        amplitude = abs(float(deck.get("amplitude", 0.0)))         # the deck's zones use the full amplitude
        return float(deck["outlet_y"]) - amplitude, float(deck["wall_top_y"]) + amplitude + 1.0
    return None


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv:
        print(__doc__, file=sys.stderr)
        return 2
    sim, rest = Path(argv[0]), argv[1:]
    pairs, atoms = dumps(sim, "pairs"), dumps(sim, "atoms")
    if not pairs or not atoms:
        print(f"analyse_sim.py: {sim} has no pairs.<step>.dump / atoms.<step>.dump files", file=sys.stderr)
        return 1
    steps = lambda files: [int(_STEP.search(p.name).group(1)) for p in files]  # noqa: E731
    if steps(pairs) != steps(atoms):
        print(f"analyse_sim.py: {sim}: pair dumps at steps {steps(pairs)} but atom dumps at {steps(atoms)}",
              file=sys.stderr)
        return 1
    meta = read_meta(sim)
    window = analysis_window(meta.get("deck_meta") or {})
    window_args = [] if window is None or "--y-window" in rest else ["--y-window", repr(window[0]), repr(window[1])]
    cmd = [sys.executable, "-m", "postproc", "analyse", "--pairs", *map(str, pairs), "--atoms", *map(str, atoms),
           *layout_args(meta), *window_args, *rest]
    return subprocess.call(cmd)


if __name__ == "__main__":
    sys.exit(main())
