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

* the launcher puts ``./make_geometry`` (an executable that runs ``inputs/make_geometry.py`` with
  this launcher's own Python) into the run directory; a deck that needs generated geometry runs
  ``shell ./make_geometry ...``.  No deck variable names an executable.

Before anything starts, every ``--var`` is checked against the deck (``inputs/deckvars.py``): the
name must be declared (a typo is refused, with the closest declared names) and the value must be
of the variable's kind (integer, number, boolean, word), so no value can carry a blank, a quote or
a substitution into the engine or a shell.  The launcher (``--launcher``, split like a shell would
but never run by one) must be plain tokens, its program must exist, ``--out`` must be a folder or
absent and its parent writable.

The run happens in ``<out>.tmp-<pid>``; only a run that exits 0, prints ``DECK_DONE``, prints no
``ERROR``/``DECK_FAILED`` and whose thermo output has no NaN/inf is published at ``<out>``
(``postproc.atomic.swap_in``: the previous ``<out>`` is removed only once the new one is in place, so
a kill at any moment leaves the old run or the new one, never neither).  A failed run is moved to
``<out>.failed`` (kept for inspection) and this script exits non-zero with the reason, so a failed run
never leaves outputs that look complete.  Scratch folders of launchers that were killed are removed
when the next run of the same ``<out>`` starts.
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

from inputs import deckvars
from postproc import atomic

INPUTS_DIR = Path(__file__).resolve().parent
ENGINES = ("lammps", "liggghts")
SCENES = ("hopper", "shaken", "shear", "collision")
_VAR_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_NONFINITE = re.compile(r"(?<![A-Za-z_])(nan|-?inf)(?![A-Za-z_])", re.IGNORECASE)
#: one token of a launcher command (no blank, quote, $, ;, |, &, <, >, (, ), *, ?, ~ or backquote)
LAUNCHER_TOKEN = re.compile(r"^[A-Za-z0-9_./=:,+@%^-]+$")
GEOMETRY_TOOL = "make_geometry"  # the executable the launcher puts into the run directory


class DeckError(RuntimeError):
    """A deck run failed or its outputs are not trustworthy."""


def launcher_prefix(launcher: str) -> list[str]:
    """The launcher command as an argument list: split like a shell would (``shlex``, never run by
    one), each token checked against :data:`LAUNCHER_TOKEN`.  Raises DeckError naming the token."""
    try:
        tokens = shlex.split(launcher)
    except ValueError as exc:
        raise DeckError(f"--launcher {launcher!r}: cannot be split into arguments ({exc})") from None
    if not tokens:
        raise DeckError("--launcher is empty")
    bad = [t for t in tokens if not LAUNCHER_TOKEN.match(t)]
    if bad:
        raise DeckError(
            f"--launcher {launcher!r}: token {bad[0]!r} is not a plain word (allowed: "
            f"letters, digits and _ . / = : , + @ % ^ -; the launcher is never run by a shell)"
        )
    if tokens[0].startswith("-"):
        raise DeckError(f"--launcher {launcher!r}: must start with a program, not an option")
    return tokens


def engine_command(engine: str, ntasks: int, launcher: str | None) -> list[str]:
    """Command prefix (launcher + executable) for one engine, every program resolved on the
    engine's PATH (DeckError when one is missing).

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
        # --bind-to none: OpenMPI binds the ranks of every job to the cores from core 0, so two jobs
        # side by side would share core 0
        default_launcher = ["/usr/bin/mpirun", "--allow-run-as-root", "--oversubscribe", "--bind-to", "none"]
    else:
        raise DeckError(f"unknown engine {engine!r}; known: {', '.join(ENGINES)}")
    if launcher is not None:
        prefix = launcher_prefix(launcher)
    elif ntasks == 1:
        prefix = []
    else:
        prefix = default_launcher
    if prefix:
        found = shutil.which(prefix[0], path=engine_env(engine)["PATH"])
        if found is None:
            raise DeckError(f"--launcher program {prefix[0]!r} not found on the PATH of the {engine} run")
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


def check_variables(engine: str, deck: Path, variables: dict, inputs_dir: Path = INPUTS_DIR) -> None:
    """Every ``--var`` against the deck's declarations (name declared, value of its kind), all
    problems in one DeckError."""
    problems = []
    try:
        declared = deckvars.declared(deck, inputs_dir)
    except ValueError as exc:
        raise DeckError(f"deck {deck}: {exc}") from None
    for name, value in variables.items():
        if not _VAR_NAME.match(name):
            problems.append(f"bad variable name {name!r} (must match {_VAR_NAME.pattern})")
            continue
        why = deckvars.problem(name, str(value), declared, deck)
        if why:
            problems.append(f"--var {why}")
        elif engine == "liggghts" and str(value).startswith("-"):
            # LIGGGHTS reads an argument starting with '-' as a new switch and aborts silently;
            # a leading blank would split equal-style expressions, so refuse clearly instead
            problems.append(
                f"LIGGGHTS cannot take a -var value starting with '-': {name}={value} "
                f"(give the deck a positive parameter, e.g. an angle in [0, 360))"
            )
    if problems:
        raise DeckError("bad --var before the run:\n  " + "\n  ".join(problems))


def check_out(out: Path) -> None:
    """``--out`` must be a folder or absent, in a folder this process can write."""
    if os.path.lexists(out) and not out.is_dir():
        raise DeckError(f"--out {out}: exists and is not a folder")
    parent = out.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise DeckError(f"--out {out}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise DeckError(f"--out {out}: cannot write into {parent} (permission denied)")


def remove_stale_scratch(out: Path) -> None:
    """Scratch folders ``<out>.tmp-<pid>`` of launchers no longer running (killed runs)."""
    atomic.remove_stale(out.parent, out.name + ".tmp-")


def write_geometry_tool(run_dir: Path, inputs_dir: Path = INPUTS_DIR) -> Path:
    """``run_dir/make_geometry``: runs ``inputs_dir``/make_geometry.py with this launcher's Python
    (both paths quoted, arguments passed through), so a deck never names an interpreter."""
    tool = run_dir / GEOMETRY_TOOL
    tool.write_text(
        "#!/bin/sh\n# written by inputs/run.py: the geometry generator with the launcher's Python\n"
        f'exec {shlex.quote(sys.executable)} {shlex.quote(str(inputs_dir / "make_geometry.py"))} "$@"\n'
    )
    tool.chmod(0o755)
    return tool


def run_deck(
    engine: str,
    scene: str,
    out: Path,
    variables: dict[str, str],
    ntasks: int = 1,
    launcher: str | None = None,
    deck: Path | None = None,
    quiet: bool = False,
    inputs_dir: Path | None = None,
) -> dict:
    """Run one deck; return the meta dict written to ``out/meta.json``.  Raises DeckError on failure
    (bad input before anything starts; a failed run after it is moved to ``<out>.failed``).
    ``inputs_dir``: the folder of decks, includes and geometry generator to run from (default this
    folder; benchmarks/speed_accuracy.py passes a frozen copy of it)."""
    if engine not in ENGINES:
        raise DeckError(f"unknown engine {engine!r}; known: {', '.join(ENGINES)}")
    inputs_dir = INPUTS_DIR if inputs_dir is None else Path(inputs_dir).resolve()
    deck = Path(deck) if deck else inputs_dir / engine / f"in.{scene}"
    if not deck.is_file():
        raise DeckError(f"deck not found: {deck} (engine={engine}, scene={scene})")
    check_variables(engine, deck, variables, inputs_dir)
    if isinstance(ntasks, bool) or not isinstance(ntasks, int) or ntasks < 1:
        raise DeckError(f"--np must be an integer >= 1, got {ntasks!r}")
    out = Path(out).resolve()
    check_out(out)
    cmd = engine_command(engine, ntasks, launcher) + [
        "-in",
        str(deck.resolve()),
        "-log",
        "log.engine",
        "-var",
        "inputs_dir",
        str(inputs_dir),
    ]
    for name, value in variables.items():
        cmd += ["-var", name, str(value)]
    tmp = out.with_name(out.name + f".tmp-{os.getpid()}")
    failed_dir = out.with_name(out.name + ".failed")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        atomic.recover(out)
        remove_stale_scratch(out)
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir()
        tool = write_geometry_tool(tmp, inputs_dir)
    except OSError as exc:
        raise DeckError(f"cannot prepare the run folder {tmp}: {exc.strerror or exc}") from None
    t0 = time.time()
    rc, start_error = None, None
    with open(tmp / "stdout.engine", "w") as sink:
        try:
            proc = subprocess.Popen(
                cmd,
                cwd=tmp,
                env=engine_env(engine),
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                text=True,
                errors="replace",
                bufsize=1,
            )
        except OSError as exc:
            start_error = f"could not start {cmd[0]}: {exc.strerror or exc}"
        else:
            assert proc.stdout is not None
            for line in proc.stdout:
                sink.write(line)
                if not quiet:
                    sys.stdout.write(line)
                    sys.stdout.flush()
            rc = proc.wait()
    tool.unlink(missing_ok=True)
    seconds = time.time() - t0
    log_path = tmp / "log.engine"
    text = log_path.read_text(errors="replace") if log_path.exists() else ""
    text += "\n" + (tmp / "stdout.engine").read_text(errors="replace")
    scan = parse_log(text)
    reasons = [start_error] if start_error else []
    if rc not in (0, None):
        reasons.append(f"engine exited with code {rc}")
    reasons += [f"deck reported: {r}" for r in scan["failed"]]
    reasons += [f"engine error: {e}" for e in scan["errors"][:3]]
    if scan["nonfinite"]:
        reasons.append(f"non-finite thermo output, e.g. {scan['nonfinite'][0]!r}")
    if not scan["done"] and not reasons:
        reasons.append("deck did not print DECK_DONE (incomplete run)")
    meta = {
        "engine": engine,
        "scene": scene,
        "deck": str(deck.resolve()),
        "ntasks": ntasks,
        "variables": {k: str(v) for k, v in variables.items()},
        "command": cmd,
        "seconds": round(seconds, 3),
        "deck_meta": scan["meta"],
        "ok": not reasons,
    }
    if reasons:
        meta["failure"] = reasons
        (tmp / "meta.json").write_text(json.dumps(meta, indent=2))
        shutil.rmtree(failed_dir, ignore_errors=True)
        os.replace(tmp, failed_dir)
        raise DeckError(
            f"{engine} {scene} run failed ({'; '.join(reasons)}); "
            f"outputs kept in {failed_dir} (log: {failed_dir / 'log.engine'})"
        )
    (tmp / "meta.json").write_text(json.dumps(meta, indent=2))
    atomic.swap_in(tmp, out)
    shutil.rmtree(failed_dir, ignore_errors=True)  # an earlier failed attempt, now superseded
    return meta


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--engine", required=True, choices=ENGINES)
    ap.add_argument("--scene", required=True, help=f"one of {', '.join(SCENES)} (deck in.<scene>)")
    ap.add_argument("--out", required=True, type=Path, help="output directory (published atomically)")
    ap.add_argument("--np", type=int, default=1, dest="ntasks", help="MPI ranks")
    ap.add_argument(
        "--launcher",
        default=None,
        help="MPI launcher command, plain words (default: engine's own mpiexec/mpirun; e.g. "
        "'srun --mpi=pmi2'); run as an argument list, never through a shell",
    )
    ap.add_argument("--deck", type=Path, default=None, help="explicit deck path (overrides --scene lookup)")
    ap.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"))
    ap.add_argument("--quiet", action="store_true", help="do not echo the engine's screen output")
    args = ap.parse_args(argv)
    names = [name for name, _ in args.var]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        print(f"run.py: --var {', '.join(twice)} given more than once (which value is meant?)", file=sys.stderr)
        return 1
    try:
        meta = run_deck(
            args.engine, args.scene, args.out, dict(args.var), args.ntasks, args.launcher, args.deck, args.quiet
        )
    except DeckError as exc:
        print(f"run.py: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # the file system refused (permissions, a full disk, ...)
        print(f"run.py: {exc.filename or args.out}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    print(f"run.py: {args.engine} {args.scene} done in {meta['seconds']:.1f} s -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
