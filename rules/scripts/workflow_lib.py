"""Helpers of the Snakemake workflow (kept out of the .smk files so they can be tested alone).

All functions take the resolved, validated preset ``C`` (see configcheck.resolve).
"""
import functools
import os
import re
import shlex
import sys
from pathlib import Path

# The two MPI stacks are kept apart: LAMMPS (PyPI wheel) uses the venv's MPICH mpiexec (next to
# the python that runs snakemake), LIGGGHTS (Debian) uses OpenMPI's mpirun.
DEFAULT_LAUNCHER = {
    "lammps": os.path.join(os.path.dirname(sys.executable), "mpiexec"),
    "liggghts": "/usr/bin/mpirun --allow-run-as-root --oversubscribe",
}
# The decks' timestep guard: LAMMPS reads allow_large_timestep and dt_max_frac, LIGGGHTS
# dt_frac_max.  The workflow passes the schema's limit (DT_FRAC_LIMIT, = the `then` bound of
# physics.dt_frac in the schema), raised to DT_FRAC_HARD_LIMIT with physics.allow_large_timestep.
DT_FRAC_LIMIT = 0.05
DT_FRAC_HARD_LIMIT = 0.64
PHYSICS_DECK_KEYS = ("kn_hat", "gn_hat", "mu", "dt_frac")
# Config keys follow the LAMMPS decks.  Where a deck declares a parameter under another name (the
# LIGGGHTS decks did: natoms, ntransient, ...), the first name the deck declares is used, so config
# and decks stay joined while the decks converge on one set of names.
ALIASES = {
    "n_particles": ("natoms",),
    "steps_transient": ("ntransient",),
    "steps_sample": ("nsteps",),
    "steps_compress": ("ncompress",),
    "amplitude": ("shm_amplitude",),
    "period_tc": ("shm_period_tc",),
    "gdot_hat": ("shear_rate_hat",),
}
_VARIABLE = re.compile(r"^\s*variable\s+([A-Za-z_][A-Za-z0-9_]*)\s+index\b", re.MULTILINE)
_INCLUDE = re.compile(r"^\s*(?:if\s.*then\s+\")?include\s+(\S+?)\"?\s*$", re.MULTILINE)


def setup_job_environment(root):
    """Environment inherited by every job (local or SLURM): the venv of this python first on PATH
    (so shell commands' `python` is the venv's), and the repository on PYTHONPATH (so
    `python -m ifc` / `python -m postproc` work from any working directory)."""
    venv_bin = os.path.dirname(sys.executable)
    path = os.environ.get("PATH", "").split(os.pathsep)
    if not path or path[0] != venv_bin:
        os.environ["PATH"] = os.pathsep.join([venv_bin] + path)
    old = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p and p != root]
    os.environ["PYTHONPATH"] = os.pathsep.join([root] + old)


def scene_of(C, case):
    """Deck name (hopper | shaken | shear) of one case."""
    return C["cases"][case]["scene"]


def case_params(C, case):
    """The scene's deck parameters with the case's overrides applied."""
    return {**C["scenes"][scene_of(C, case)], **(C["cases"][case].get("vars") or {})}


def deck_path(inputs_dir, engine, scene):
    return Path(inputs_dir) / engine / f"in.{scene}"


def deck_name(key, declared):
    """The deck variable a config key goes to: the key itself or its first declared alias."""
    if key in declared:
        return key
    return next((a for a in ALIASES.get(key, ()) if a in declared), key)


def deck_vars(C, engine, case, seed, inputs_dir):
    """Every deck variable of one simulation, {deck variable: value}, in a fixed order: physics,
    timestep guard, scene + case parameters, engine-only extras, seed."""
    declared = declared_variables(deck_path(inputs_dir, engine, scene_of(C, case)), inputs_dir)
    ph = C["physics"]
    out = {k: ph[k] for k in PHYSICS_DECK_KEYS}
    limit = DT_FRAC_HARD_LIMIT if ph["allow_large_timestep"] else DT_FRAC_LIMIT
    if "dt_frac_max" in declared and "dt_max_frac" not in declared:
        out["dt_frac_max"] = limit  # older LIGGGHTS guard: a limit only
    else:
        out["allow_large_timestep"] = "true" if ph["allow_large_timestep"] else "false"
        out["dt_max_frac"] = limit
    params = case_params(C, case)
    extras = params.pop("engine_vars", {}) or {}
    out.update({deck_name(k, declared): v for k, v in params.items()})
    out.update(extras.get(engine) or {})
    out["seed"] = int(seed)
    return out


def config_key_of(C, engine, case, name):
    """The config key a deck variable came from (for error messages)."""
    if name in PHYSICS_DECK_KEYS:
        return f"physics.{name}"
    if name in ("allow_large_timestep", "dt_max_frac", "dt_frac_max"):
        return f"physics.allow_large_timestep (timestep guard -var {name})"
    key = next((k for k, aliases in ALIASES.items() if name in aliases), name)
    scene = scene_of(C, case)
    if key in (C["cases"][case].get("vars") or {}):
        return f"cases.{case}.vars.{key}"
    if key in C["scenes"][scene]:
        return f"scenes.{scene}.{key}"
    if name in ((C["scenes"][scene].get("engine_vars") or {}).get(engine) or {}):
        return f"scenes.{scene}.engine_vars.{engine}.{name}"
    return f"(workflow) {name}"


def declared_variables(deck, inputs_dir):
    """Names of the `index` variables a deck declares, following its `include`s of repository files
    (a frozenset; empty when the deck does not exist).

    Includes of files the deck writes at run time (e.g. `include geometry.in`) are skipped.
    """
    return _declared(str(Path(deck).resolve()), str(Path(inputs_dir).resolve()), _mtimes(inputs_dir))


def _mtimes(inputs_dir):
    return tuple(p.stat().st_mtime_ns for p in sorted(Path(inputs_dir).rglob("*.in")))


@functools.lru_cache(maxsize=64)
def _declared(deck, inputs_dir, _stamp):
    inputs_dir = Path(inputs_dir)
    seen, names, todo = set(), set(), [Path(deck).resolve()]
    while todo:
        path = todo.pop()
        if path in seen or not path.is_file():
            continue
        seen.add(path)
        text = path.read_text(errors="replace")
        names.update(_VARIABLE.findall(text))
        for target in _INCLUDE.findall(text):
            target = target.replace("${inputs_dir}", str(inputs_dir))
            if os.path.isabs(target):
                todo.append(Path(target))
    return frozenset(names)


def check_deck_variables(C, inputs_dir):
    """Every variable the workflow passes must be declared by its deck (else the deck would silently
    run with its own default).  Returns a list of problems (empty when all is well)."""
    problems = []
    for engine, case, seed in runs(C):
        deck = deck_path(inputs_dir, engine, scene_of(C, case))
        if not deck.is_file():
            continue  # reported by snakemake as a missing input of the simulate job
        declared = declared_variables(deck, inputs_dir)
        for name in deck_vars(C, engine, case, seed, inputs_dir):
            if name not in declared:
                problems.append(f"config key {config_key_of(C, engine, case, name)} reaches deck {deck} as "
                                f"-var {name}, but the deck declares no `variable {name} index ...`")
    return list(dict.fromkeys(problems))


def format_value(v):
    """Deck-variable text of a config value (floats keep full precision)."""
    return repr(v) if isinstance(v, float) else str(v)


def var_args(C, engine, case, seed, inputs_dir):
    """`--var NAME VALUE ...` for inputs/run.py, which passes each as `-var NAME VALUE`."""
    return " ".join(f"--var {k} {shlex.quote(format_value(v))}"
                    for k, v in deck_vars(C, engine, case, seed, inputs_dir).items())


def launcher(C, engine):
    """MPI launcher command of one engine (`auto` = the engine's own)."""
    value = C["resources"][engine]["mpi"]
    return DEFAULT_LAUNCHER[engine] if value == "auto" else value


def runs(C):
    """(engine, case, seed) of the whole run matrix."""
    return [(e, c, s) for c in C["cases"] for e in C["engines"] for s in C["seeds"]]


def report_settings(C):
    """The preset's value of every setting the paper states (for the report's table)."""
    ph = C["physics"]
    out = {k: ph[k] for k in PHYSICS_DECK_KEYS}
    out["alpha_max"] = C["analysis"]["alpha_max"]
    out["ifc_step"] = C["ifc"]["step"]
    for key in ("n_particles", "psi", "wall_length", "opening", "amplitude", "period_tc", "gdot_hat", "phi"):
        vals = {c: case_params(C, c)[key] for c in C["cases"] if key in case_params(C, c)
                and not isinstance(case_params(C, c)[key], dict)}
        if not vals:
            continue
        if len(set(vals.values())) == 1:
            out[key] = format_value(next(iter(vals.values())))
        else:
            out[key] = ", ".join(f"{c} {format_value(v)}" for c, v in vals.items())
    return out
