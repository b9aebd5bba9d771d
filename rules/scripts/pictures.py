"""Pictures and flow diagnostics of one simulation (the workflow's pictures rules).

    python rules/scripts/pictures.py scene   SIM_DIR ANALYSIS_DIR --out scene.png
    python rules/scripts/pictures.py profile SIM_DIR --out profile.png --table profile.csv --json flow.json

``scene``: the last snapshot with |sigma_2| and the force chains (postproc.pictures.scene_picture).
``profile`` (hoppers and the shaken hopper): postproc.flow.HopperFlow over every atoms dump, drawn by
postproc.pictures.profile_picture; the frame-averaged profile as CSV and the diagnostics (grains in the
funnel per frame, outflow, discharge, steadiness) as JSON.
"""

import argparse
import json
import sys
import time
from pathlib import Path

from postproc import flow, pictures, scene


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("what", choices=("scene", "profile"))
    ap.add_argument("sim", type=Path)
    ap.add_argument("analysis", type=Path, nargs="?")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--table", type=Path)
    ap.add_argument("--json", type=Path)
    ap.add_argument("--title")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    if args.what == "scene":
        if args.analysis is None:
            ap.error("scene needs ANALYSIS_DIR")
        drawn = pictures.scene_picture(args.sim, args.analysis, args.out, title=args.title)
        print(f"pictures.py: {args.out}: {drawn} in {time.perf_counter() - t0:.2f} s")
        return 0
    result = flow.run_flow(args.sim)
    if result is None:
        print(
            f"pictures.py: {args.sim} is not a hopper run (meta.json scene "
            f"{scene.read_run_meta(args.sim).get('scene')!r}): no height profile",
            file=sys.stderr,
        )
        return 1
    meta = scene.read_run_meta(args.sim)
    pictures.profile_picture(result, meta, args.out, title=args.title)
    if args.table:
        pictures.profile_table(result).to_csv(args.table, index=False)
    if args.json:
        args.json.write_text(json.dumps(flow.flow_summary(result), indent=1) + "\n")
    print(f"pictures.py: {args.out} ({len(result.results.steps)} frames) in {time.perf_counter() - t0:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
