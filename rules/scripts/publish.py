"""Run a command that writes into a scratch folder, then publish the named files atomically.

    python rules/scripts/publish.py --scratch DIR.tmp --put NAME DEST [--put NAME DEST ...] -- CMD ARGS...

``{scratch}`` inside CMD ARGS is replaced by the scratch folder.  The scratch folder is emptied
first; after CMD exits 0, every ``NAME`` must exist in it and is moved to ``DEST`` with
``os.replace`` (atomic on one file system), so a killed or failed run never leaves an output that
looks complete.  On failure the scratch folder is kept for inspection and the exit code is non-zero.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--" not in argv:
        print("publish.py: missing '--' before the command", file=sys.stderr)
        return 2
    cut = argv.index("--")
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scratch", required=True, type=Path)
    ap.add_argument("--put", nargs=2, action="append", default=[], metavar=("NAME", "DEST"))
    args = ap.parse_args(argv[:cut])
    cmd = [a.replace("{scratch}", str(args.scratch)) for a in argv[cut + 1:]]
    shutil.rmtree(args.scratch, ignore_errors=True)
    args.scratch.mkdir(parents=True)
    rc = subprocess.call(cmd)
    if rc != 0:
        print(f"publish.py: command failed with exit code {rc}: {' '.join(cmd)} "
              f"(partial outputs kept in {args.scratch})", file=sys.stderr)
        return rc
    missing = [name for name, _ in args.put if not (args.scratch / name).is_file()]
    if missing:
        print(f"publish.py: command succeeded but did not write {', '.join(missing)} in {args.scratch}",
              file=sys.stderr)
        return 1
    for name, dest in args.put:
        Path(dest).parent.mkdir(parents=True, exist_ok=True)
        os.replace(args.scratch / name, dest)
    shutil.rmtree(args.scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
