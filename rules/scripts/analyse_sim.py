"""Run ``python -m postproc analyse`` on one simulation folder written by inputs/run.py.

    python rules/scripts/analyse_sim.py SIM_DIR [postproc analyse options...]

Adds what the folder itself says: ``--pairs``/``--atoms`` (every ``pairs.<step>.dump`` and
``atoms.<step>.dump``, in step order), the pair-dump layout the deck declared through
``DECK_META`` (``pair_keywords`` for LIGGGHTS, ``pair_columns`` for LAMMPS; run.py stores them under
``deck_meta`` in ``meta.json``), ``--y-window`` (:func:`postproc.scene.analysis_window`): the region
where no artificial force acts (a hopper's funnel; the LIGGGHTS shear without its rough-wall grains),
and a static hopper's ``--funnel`` (:func:`postproc.scene.funnel_of`, used by ``--pile-phi``).  Fails with a clear message when the folder has no dumps
or the pair and atom snapshots do not match.
"""

import json
import subprocess
import sys
from pathlib import Path

from postproc import scene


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


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv:
        print(__doc__, file=sys.stderr)
        return 2
    sim, rest = Path(argv[0]), argv[1:]
    pairs, atoms = scene.run_dumps(sim, "pairs"), scene.run_dumps(sim, "atoms")
    if not pairs or not atoms:
        print(f"analyse_sim.py: {sim} has no pairs.<step>.dump / atoms.<step>.dump files", file=sys.stderr)
        return 1
    steps = lambda files: [scene.dump_step(p) for p in files]  # noqa: E731
    if steps(pairs) != steps(atoms):
        print(
            f"analyse_sim.py: {sim}: pair dumps at steps {steps(pairs)} but atom dumps at {steps(atoms)}",
            file=sys.stderr,
        )
        return 1
    try:
        meta = scene.read_run_meta(sim)
    except ValueError as exc:
        print(f"analyse_sim.py: {exc}", file=sys.stderr)
        return 1
    try:
        layout = layout_args(meta)
    except (json.JSONDecodeError, TypeError) as exc:
        print(
            f"analyse_sim.py: {sim / 'meta.json'}: pair_keywords / pair_columns are not JSON lists ({exc})",
            file=sys.stderr,
        )
        return 1
    window = scene.analysis_window(meta.get("deck_meta") or {})
    window_args = [] if window is None or "--y-window" in rest else ["--y-window", repr(window[0]), repr(window[1])]
    funnel = scene.funnel_of(meta)
    funnel_args = (
        []
        if funnel is None or "--funnel" in rest
        else ["--funnel", *(repr(v) for v in (funnel.outlet_y, funnel.psi_deg, funnel.opening, funnel.wall_top_y))]
    )
    cmd = [
        sys.executable,
        "-m",
        "postproc",
        "analyse",
        "--pairs",
        *map(str, pairs),
        "--atoms",
        *map(str, atoms),
        *layout,
        *window_args,
        *funnel_args,
        *rest,
    ]
    return subprocess.call(cmd)


if __name__ == "__main__":
    sys.exit(main())
