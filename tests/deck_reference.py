#!/usr/bin/env python3
"""Record what the decks of an older ``inputs/`` folder resolve to on the tiny scenes of the deck tests at the
default k_n, for tests/test_decks_lammps.py and tests/test_decks_liggghts.py to compare the current decks with.

    .venv/bin/python tests/deck_reference.py --out tests/fixtures/stiffness/default_decks.json --old-inputs DIR

Per engine and scene (hopper, shaken, shear: the TINY_* variables of the deck tests): every simulation command
and variable definition of the engine log (:func:`inputs.deckvars.resolved_log`) and the DECK_META facts, one rank.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import tempfile
import time
from pathlib import Path

import test_decks_lammps as tl
import test_decks_liggghts as tg

from inputs.deckvars import resolved_log
from inputs.run import run_deck


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True, help="the fixture to write (JSON)")
    ap.add_argument("--old-inputs", type=Path, required=True, help="inputs/ folder of the decks to record")
    a = ap.parse_args(argv)
    old_inputs = a.old_inputs.resolve()
    scenes = {
        "lammps": {"hopper": tl.TINY_HOPPER, "shaken": tl.TINY_SHAKEN, "shear": tl.TINY_SHEAR},
        "liggghts": {"hopper": tg.TINY_HOPPER, "shaken": tg.TINY_SHAKEN, "shear": tg.TINY_SHEAR},
    }
    args = sys.argv[1:] if argv is None else list(argv)
    doc = {
        "command": " ".join(["python tests/deck_reference.py", *map(shlex.quote, args)]),
        "generated_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "what": "the decks before the stiffness lever, tiny scenes of the deck tests at k_n = kn_ref = 1e6, one rank",
        "runs": {},
    }
    with tempfile.TemporaryDirectory() as tmp:
        for engine, by_scene in scenes.items():
            for scene_name, variables in by_scene.items():
                sim = Path(tmp) / f"{engine}_{scene_name}"
                v = {k: str(x) for k, x in variables.items()}
                meta = run_deck(engine, scene_name, sim, v, ntasks=1, quiet=True, inputs_dir=old_inputs)
                log = resolved_log((sim / "log.engine").read_text(errors="replace"), old_inputs)
                doc["runs"][f"{engine}/{scene_name}"] = {"variables_given": v, "deck_meta": meta["deck_meta"], **log}
                print(f"[deck_reference] {engine} {scene_name}: {len(log['commands'])} commands", flush=True)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    tmp_out = a.out.with_name(a.out.name + ".tmp")
    tmp_out.write_text(json.dumps(doc, indent=2) + "\n")
    os.replace(tmp_out, a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
