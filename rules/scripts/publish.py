"""Run a command that writes into a scratch folder, then publish the named files as one set.

    python rules/scripts/publish.py --scratch DIR.tmp --put NAME DEST [--put NAME DEST ...] -- CMD ARGS...

``{scratch}`` inside CMD ARGS is replaced by the scratch folder.  The scratch folder is emptied
first; after CMD exits 0, every ``NAME`` must exist in it.  Every ``DEST`` must lie in one folder,
which is then replaced as a whole (``postproc.atomic.publish_files``: a sibling folder holding the
folder's other entries and the new files is swapped in), so a reader sees all the old outputs or
all the new ones, never a mix, and a killed or failed run never removes the previous good set.
On failure the scratch folder is kept for inspection and the exit code is non-zero.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

from postproc import atomic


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
    folders = {Path(dest).resolve().parent for _, dest in args.put}
    if len(folders) > 1:
        print(
            f"publish.py: the outputs lie in {len(folders)} folders ({', '.join(sorted(map(str, folders)))}); "
            f"one set is published into one folder",
            file=sys.stderr,
        )
        return 2
    names = [Path(dest).name for _, dest in args.put]
    if len(set(names)) != len(names):
        print(f"publish.py: two outputs share a file name: {names}", file=sys.stderr)
        return 2
    cmd = [a.replace("{scratch}", str(args.scratch)) for a in argv[cut + 1 :]]
    shutil.rmtree(args.scratch, ignore_errors=True)
    args.scratch.mkdir(parents=True)
    rc = subprocess.call(cmd)
    if rc != 0:
        print(
            f"publish.py: command failed with exit code {rc}: {' '.join(cmd)} (partial outputs kept in {args.scratch})",
            file=sys.stderr,
        )
        return rc
    missing = [name for name, _ in args.put if not (args.scratch / name).is_file()]
    if missing:
        print(
            f"publish.py: command succeeded but did not write {', '.join(missing)} in {args.scratch}", file=sys.stderr
        )
        return 1
    if args.put:
        try:
            atomic.publish_files(
                {Path(dest).name: args.scratch / name for name, dest in args.put},
                folders.pop(),
                skip=(args.scratch.name,),
            )
        except (atomic.PublishError, OSError) as exc:
            print(f"publish.py: {exc} (outputs kept in {args.scratch})", file=sys.stderr)
            return 1
    shutil.rmtree(args.scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
