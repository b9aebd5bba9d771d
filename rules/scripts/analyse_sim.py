"""Run ``python -m postproc analyse`` on one simulation folder written by inputs/run.py.

    python rules/scripts/analyse_sim.py SIM_DIR [postproc analyse options...]

Adds what the folder itself says: ``--pairs``/``--atoms`` (every ``pairs.<step>.dump`` and
``atoms.<step>.dump``, in step order) and the pair-dump layout the deck declared through
``DECK_META`` (``pair_keywords`` for LIGGGHTS, ``pair_columns`` for LAMMPS; run.py stores them under
``deck_meta`` in ``meta.json``).  Fails with a clear message when the folder has no dumps or the
pair and atom snapshots do not match.
"""
import json
import re
import subprocess
import sys
from pathlib import Path

_STEP = re.compile(r"\.(\d+)\.dump$")


def dumps(sim: Path, kind: str) -> list[Path]:
    """``<kind>.<step>.dump`` files of a run folder, sorted by step."""
    files = [p for p in sim.glob(f"{kind}.*.dump") if _STEP.search(p.name)]
    return sorted(files, key=lambda p: int(_STEP.search(p.name).group(1)))


def layout_args(sim: Path) -> list[str]:
    meta_path = sim / "meta.json"
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    deck = meta.get("deck_meta", {}) or {}
    args = []
    for key, flag in (("pair_keywords", "--pair-keywords"), ("pair_columns", "--pair-columns")):
        value = deck.get(key, meta.get(key))
        if isinstance(value, str):
            value = json.loads(value)
        if value:
            args += [flag, json.dumps(value)]
    return args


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
    cmd = [sys.executable, "-m", "postproc", "analyse", "--pairs", *map(str, pairs), "--atoms", *map(str, atoms),
           *layout_args(sim), *rest]
    return subprocess.call(cmd)


if __name__ == "__main__":
    sys.exit(main())
