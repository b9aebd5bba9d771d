#!/usr/bin/env python3
"""CPU and wall time of the scene picture (postproc.pictures.scene_picture) of N random grains with 2 N chain
contacts (postproc.pictures.synthetic_scene), median of --repeat runs after one warm-up.

    .venv/bin/python benchmarks/picture_bench.py [--n 5000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from postproc import pictures

ROOT = Path(__file__).resolve().parent.parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=5000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        sim, ana = pictures.synthetic_scene(Path(tmp), args.n)
        pictures.scene_picture(sim, ana, Path(tmp) / "scene.png")  # warm-up (imports, font cache)
        cpu, wall = [], []
        for _ in range(args.repeat):
            c0, w0 = time.process_time(), time.perf_counter()
            pictures.scene_picture(sim, ana, Path(tmp) / "scene.png")
            cpu.append(time.process_time() - c0)
            wall.append(time.perf_counter() - w0)
    print(
        f"scene picture of {args.n} grains, {2 * args.n} chain contacts: CPU {statistics.median(cpu):.2f} s, "
        f"wall {statistics.median(wall):.2f} s (median of {args.repeat})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
