#!/usr/bin/env python3
"""Launch one DEM deck (LAMMPS or LIGGGHTS) and publish its outputs atomically.

    python inputs/run.py --engine lammps --scene hopper --out results/sim/x \
        [--np 2] [--launcher "mpiexec"] [--var psi 45 --var nsteps 20000 ...]

Contract with the decks (``inputs/<engine>/in.<scene>``):

* every parameter is an ``index`` variable; ``--var NAME VALUE`` becomes ``-var NAME VALUE``;
* the launcher always passes ``inputs_dir`` (absolute path of this folder, so decks can
  ``include ${inputs_dir}/common/physics.in``) and runs the engine inside a scratch directory;
  decks write every file relative to the working directory;
* a deck prints ``DECK_FAILED: <reason>`` (then quits) when it detects an unstable run, and
  ``DECK_DONE`` as its very last action;
* a deck may write ``deck_meta.json``-style facts by printing ``DECK_META key value`` lines;
  they are collected into ``meta.json``.

The run happens in ``<out>.tmp-<pid>``; only a run that exits 0, prints ``DECK_DONE``, prints no
``ERROR``/``DECK_FAILED`` and whose thermo output has no NaN/inf is renamed to ``<out>``.  A failed run is
moved to ``<out>.failed`` (kept for inspection) and this script exits non-zero with the reason, so a
failed run never leaves outputs that look complete.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

INPUTS_DIR = Path(__file__).resolve().parent
ENGINES = ("lammps", "liggghts")
SCENES = ("hopper", "shaken", "shear", "collision")
_VAR_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_NONFINITE = re.compile(r"(?<![A-Za-z_])(nan|-?inf)(?![A-Za-z_])", re.IGNORECASE)


class DeckError(RuntimeError):
    """A deck run failed or its outputs are not trustworthy."""


def engine_command(engine: str, ntasks: int, launcher: str | None) -> list[str]:
    """Command prefix (launcher + executable) for one engine.

    LAMMPS comes from the PyPI wheel (MPICH, its ``mpiexec`` lives next to ``lmp`` in the venv);
    LIGGGHTS from Debian (OpenMPI ``/usr/bin/mpirun``).  The two MPI stacks are never mixed.
    """
    if engine == "lammps":
        exe = shutil.which("lmp", path=str(Path(sys.executable).parent)) or shutil.which("lmp")
        if exe is None:
            raise DeckError("LAMMPS executable 'lmp' not found (pip install 'lammps[mpi]')")
        default_launcher = [str(Path(exe).parent / "mpiexec")]
    elif engine == "liggghts":
        exe = shutil.which("liggghts")
        if exe is None:
            raise DeckError("LIGGGHTS executable 'liggghts' not found (apt-get install liggghts)")
        default_launcher = ["/usr/bin/mpirun", "--allow-run-as-root", "--oversubscribe"]
    else:
        raise DeckError(f"unknown engine {engine!r}; known: {', '.join(ENGINES)}")
    if launcher is not None:
        prefix = shlex.split(launcher)
    elif ntasks == 1:
        prefix = []
    else:
        prefix = default_launcher
    return (prefix + ["-n", str(ntasks)] if prefix else []) + [exe]


def engine_env(engine: str) -> dict[str, str]:
    """Environment for the engine: keep the venv's MPICH away from Debian's OpenMPI and back."""
    env = dict(os.environ)
    venv_bin = str(Path(sys.executable).parent)
    if engine == "liggghts":
        env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep) if p != venv_bin)
        env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
        env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        env.pop("LD_LIBRARY_PATH", None)
    else:
        env["PATH"] = venv_bin + os.pathsep + env.get("PATH", "")
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


def parse_log(text: str) -> dict:
    """Scan an engine log: failure markers, completion marker, non-finite thermo, DECK_META facts."""
    failed = re.findall(r"^\s*DECK_FAILED:?\s*(.*)$", text, re.MULTILINE)
    errors = re.findall(r"^(?:ERROR|ERROR on proc \d+)[: ].*$", text, re.MULTILINE)
    done = re.search(r"^\s*DECK_DONE\s*$", text, re.MULTILINE) is not None
    meta = {}
    for key, value in re.findall(r"^\s*DECK_META\s+(\S+)\s+(.+?)\s*$", text, re.MULTILINE):
        try:
            meta[key] = json.loads(value)
        except json.JSONDecodeError:
            meta[key] = value
    nonfinite = []
    in_thermo = False
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("Step"):
            in_thermo = True
            continue
        if stripped.startswith("Loop time"):
            in_thermo = False
            continue
        if in_thermo and _NONFINITE.search(stripped):
            nonfinite.append(stripped)
    return {"failed": failed, "errors": errors, "done": done, "meta": meta, "nonfinite": nonfinite[:5]}


def run_deck(engine: str, scene: str, out: Path, variables: dict[str, str], ntasks: int = 1,
             launcher: str | None = None, deck: Path | None = None, quiet: bool = False) -> dict:
    """Run one deck; return the meta dict written to ``out/meta.json``.  Raises DeckError on failure."""
    if engine not in ENGINES:
        raise DeckError(f"unknown engine {engine!r}; known: {', '.join(ENGINES)}")
    deck = Path(deck) if deck else INPUTS_DIR / engine / f"in.{scene}"
    if not deck.is_file():
        raise DeckError(f"deck not found: {deck} (engine={engine}, scene={scene})")
    for name in variables:
        if not _VAR_NAME.match(name):
            raise DeckError(f"bad variable name {name!r} (must match {_VAR_NAME.pattern})")
        if engine == "liggghts" and str(variables[name]).startswith("-"):
            # LIGGGHTS reads an argument starting with '-' as a new switch and aborts silently;
            # a leading blank would split equal-style expressions, so refuse clearly instead
            raise DeckError(f"LIGGGHTS cannot take a -var value starting with '-': {name}={variables[name]} "
                            f"(give the deck a positive parameter, e.g. an angle in [0, 360))")
    if ntasks < 1:
        raise DeckError(f"--np must be >= 1, got {ntasks}")
    out = Path(out).resolve()
    tmp = out.with_name(out.name + f".tmp-{os.getpid()}")
    failed_dir = out.with_name(out.name + ".failed")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    cmd = engine_command(engine, ntasks, launcher) + ["-in", str(deck.resolve()), "-log", "log.engine",
                                                       "-var", "inputs_dir", str(INPUTS_DIR)]
    for name, value in variables.items():
        cmd += ["-var", name, str(value)]
    t0 = time.time()
    with open(tmp / "stdout.engine", "w") as sink:
        proc = subprocess.Popen(cmd, cwd=tmp, env=engine_env(engine), stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True, errors="replace", bufsize=1)
        assert proc.stdout is not None
        for line in proc.stdout:
            sink.write(line)
            if not quiet:
                sys.stdout.write(line)
        rc = proc.wait()
    seconds = time.time() - t0
    log_path = tmp / "log.engine"
    text = log_path.read_text(errors="replace") if log_path.exists() else ""
    text += "\n" + (tmp / "stdout.engine").read_text(errors="replace")
    scan = parse_log(text)
    reasons = []
    if rc != 0:
        reasons.append(f"engine exited with code {rc}")
    reasons += [f"deck reported: {r}" for r in scan["failed"]]
    reasons += [f"engine error: {e}" for e in scan["errors"][:3]]
    if scan["nonfinite"]:
        reasons.append(f"non-finite thermo output, e.g. {scan['nonfinite'][0]!r}")
    if not scan["done"] and not reasons:
        reasons.append("deck did not print DECK_DONE (incomplete run)")
    meta = {
        "engine": engine, "scene": scene, "deck": str(deck.resolve()), "ntasks": ntasks,
        "variables": {k: str(v) for k, v in variables.items()}, "command": cmd,
        "seconds": round(seconds, 3), "deck_meta": scan["meta"], "ok": not reasons,
    }
    if reasons:
        meta["failure"] = reasons
        (tmp / "meta.json").write_text(json.dumps(meta, indent=2))
        shutil.rmtree(failed_dir, ignore_errors=True)
        os.replace(tmp, failed_dir)
        raise DeckError(f"{engine} {scene} run failed ({'; '.join(reasons)}); "
                        f"outputs kept in {failed_dir} (log: {failed_dir / 'log.engine'})")
    (tmp / "meta.json").write_text(json.dumps(meta, indent=2))
    if out.exists():
        shutil.rmtree(out)
    os.replace(tmp, out)
    return meta


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--engine", required=True, choices=ENGINES)
    ap.add_argument("--scene", required=True, help=f"one of {', '.join(SCENES)} (deck in.<scene>)")
    ap.add_argument("--out", required=True, type=Path, help="output directory (published atomically)")
    ap.add_argument("--np", type=int, default=1, dest="ntasks", help="MPI ranks")
    ap.add_argument("--launcher", default=None,
                    help="MPI launcher command (default: engine's own mpiexec/mpirun; e.g. 'srun')")
    ap.add_argument("--deck", type=Path, default=None, help="explicit deck path (overrides --scene lookup)")
    ap.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"))
    ap.add_argument("--quiet", action="store_true", help="do not echo the engine's screen output")
    args = ap.parse_args(argv)
    try:
        meta = run_deck(args.engine, args.scene, args.out, dict(args.var), args.ntasks,
                        args.launcher, args.deck, args.quiet)
    except DeckError as exc:
        print(f"run.py: {exc}", file=sys.stderr)
        return 1
    print(f"run.py: {args.engine} {args.scene} done in {meta['seconds']:.1f} s -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
