"""Helpers of the Snakemake workflow (kept out of the .smk files so they can be tested alone).

All functions take the resolved, validated preset ``C`` (see configcheck.resolve).
"""

import functools
import os
import sys
from pathlib import Path

from inputs import deckvars  # the decks' variables and their kinds
from inputs.physics import timestep_limits

# The decks' timestep guard reads allow_large_timestep and dt_max_frac.  The workflow passes
# DT_FRAC_LIMIT, raised to DT_FRAC_HARD_LIMIT with physics.allow_large_timestep; both are
# defined once, in inputs/common/physics.in (dt_max_frac, dt_max_frac_hard).
DT_FRAC_LIMIT = timestep_limits().guard
DT_FRAC_HARD_LIMIT = timestep_limits().hard
PHYSICS_DECK_KEYS = ("kn_hat", "gn_hat", "mu", "dt_frac")
# Config keys are the decks' variable names (both engines' decks declare the same names).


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


def levers(C):
    """The fidelity study's lever runs, {name: case definition} (may be empty)."""
    return (C.get("fidelity") or {}).get("levers") or {}


def case_def(C, case):
    """The definition of a case of the run matrix or of a lever run."""
    if case in C["cases"]:
        return C["cases"][case]
    return levers(C)[case]


def all_case_names(C):
    """Every case a simulation can be made for: the matrix, then the levers."""
    return list(C["cases"]) + [n for n in levers(C) if n not in C["cases"]]


def scene_of(C, case):
    """Deck name (hopper | shaken | shear) of one case."""
    return case_def(C, case)["scene"]


def case_params(C, case):
    """The scene's deck parameters with the case's overrides applied."""
    return {**C["scenes"][scene_of(C, case)], **(case_def(C, case).get("vars") or {})}


def case_physics(C, case):
    """The contact physics of one case: physics with the case's ``physics`` overrides."""
    return {**C["physics"], **(case_def(C, case).get("physics") or {})}


def case_engines(C, case):
    """The engines one case runs on: its ``engines`` (kept in the preset's order) or all."""
    wanted = case_def(C, case).get("engines")
    return [e for e in C["engines"] if wanted is None or e in wanted]


def deck_path(inputs_dir, engine, scene):
    return Path(inputs_dir) / engine / f"in.{scene}"


def deck_vars(C, engine, case, seed):
    """Every deck variable of one simulation, {deck variable: value}, in a fixed order: physics,
    timestep guard, scene + case parameters, engine-only extras, seed."""
    ph = case_physics(C, case)
    out = {k: ph[k] for k in PHYSICS_DECK_KEYS}
    out["allow_large_timestep"] = "true" if ph["allow_large_timestep"] else "false"
    out["dt_max_frac"] = DT_FRAC_HARD_LIMIT if ph["allow_large_timestep"] else DT_FRAC_LIMIT
    params = case_params(C, case)
    extras = params.pop("engine_vars", {}) or {}
    out.update(params)
    out.update(extras.get(engine) or {})
    out["seed"] = int(seed)
    return out


def config_key_of(C, engine, case, name):
    """The config key a deck variable came from (for error messages)."""
    if name in PHYSICS_DECK_KEYS:
        if name in (case_def(C, case).get("physics") or {}):
            where = "cases" if case in C["cases"] else "fidelity.levers"
            return f"{where}.{case}.physics.{name}"
        return f"physics.{name}"
    if name in ("allow_large_timestep", "dt_max_frac"):
        return f"physics.allow_large_timestep (timestep guard -var {name})"
    key = name
    scene = scene_of(C, case)
    if key in (case_def(C, case).get("vars") or {}):
        return f"{'cases' if case in C['cases'] else 'fidelity.levers'}.{case}.vars.{key}"
    if key in C["scenes"][scene]:
        return f"scenes.{scene}.{key}"
    if name in ((C["scenes"][scene].get("engine_vars") or {}).get(engine) or {}):
        return f"scenes.{scene}.engine_vars.{engine}.{name}"
    return f"(workflow) {name}"


def deck_declarations(deck, inputs_dir):
    """{name: deckvars.DeckVariable} of the `index` variables a deck declares, following its
    `include`s of repository files (empty when the deck does not exist; includes of files the deck
    writes at run time, e.g. `include geometry.in`, are skipped)."""
    return _declared(str(Path(deck).resolve()), str(Path(inputs_dir).resolve()), _mtimes(inputs_dir))


def _mtimes(inputs_dir):
    return tuple(p.stat().st_mtime_ns for p in sorted(Path(inputs_dir).rglob("*.in")))


@functools.lru_cache(maxsize=64)
def _declared(deck, inputs_dir, _stamp):
    if not Path(deck).is_file():
        return {}
    return deckvars.declared(deck, inputs_dir)


def deck_variable_problems(C, inputs_dir):
    """(config key, problem) of every deck variable the workflow would pass that its deck does not
    declare (the deck would silently run with its own default) or whose value is not of the
    variable's kind (deckvars: integer, number, boolean, word).  Empty when all is well."""
    problems = []
    for engine, case, seed in runs(C) + lever_runs(C):
        deck = deck_path(inputs_dir, engine, scene_of(C, case))
        if not deck.is_file():
            continue  # reported by snakemake as a missing input of the simulate job
        declared = deck_declarations(deck, inputs_dir)
        for name, value in deck_vars(C, engine, case, seed).items():
            key = config_key_of(C, engine, case, name)
            if name not in declared:
                problems.append(
                    (key, f"reaches deck {deck} as -var {name}, but the deck declares no `variable {name} index ...`")
                )
                continue
            why = deckvars.problem(name, format_value(value), declared, deck)
            if why:
                problems.append((key, f"= {value!r}: {why}"))
            elif engine == "liggghts" and format_value(value).startswith("-"):
                problems.append((key, f"= {value!r}: LIGGGHTS cannot take a -var value starting with '-'"))
    return list(dict.fromkeys(problems))


def check_deck_variables(C, inputs_dir):
    """:func:`deck_variable_problems` as messages ``config key KEY ...`` (empty when all is well)."""
    return [f"config key {key} {problem}" for key, problem in deck_variable_problems(C, inputs_dir)]


def format_value(v):
    """Deck-variable text of a config value (floats keep full precision; booleans as true/false)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v) if isinstance(v, float) else str(v)


def var_args(C, engine, case, seed):
    """`--var NAME VALUE ...` for inputs/run.py (an argument list), which passes each as `-var NAME VALUE`."""
    out = []
    for k, v in deck_vars(C, engine, case, seed).items():
        out += ["--var", k, format_value(v)]
    return out


def launcher(C, engine):
    """MPI launcher command of one engine as configured; ``auto`` leaves the choice to
    inputs/run.py (its engine's own launcher, none for one rank)."""
    return C["resources"][engine]["mpi"]


def read_benchmark(path):
    """{'wall_s', 'cpu_s'} of one snakemake ``benchmark:`` file (a header and one row; ``cpu_time`` is
    user + system seconds of the job's processes, None when absent), None if the file has no row."""
    lines = Path(path).read_text().splitlines()
    if len(lines) < 2:
        return None
    row = dict(zip(lines[0].split("\t"), lines[1].split("\t")))
    cpu = row.get("cpu_time")
    return {"wall_s": float(row["s"]), "cpu_s": float(cpu) if cpu not in (None, "", "NA") else None}


def runs(C):
    """(engine, case, seed) of the whole run matrix."""
    return [(e, c, s) for c in C["cases"] for e in case_engines(C, c) for s in C["seeds"]]


def pictures(C, results):
    """Every picture of the run matrix under ``results``: scene.png of each run, profile.png of
    each hopper and shaken-hopper run (rules/pictures.smk)."""
    out = []
    for e, c, s in runs(C):
        out.append(f"{results}/pictures/{e}/{c}/seed{s}/scene.png")
        if scene_of(C, c) in ("hopper", "shaken"):
            out.append(f"{results}/pictures/{e}/{c}/seed{s}/profile.png")
    return out


def lever_runs(C):
    """(engine, lever, seed) of the fidelity study's lever runs."""
    return [(e, c, s) for c in levers(C) for e in case_engines(C, c) for s in C["seeds"]]


def convention_applies(C, convention, case):
    """Whether an analysis convention is defined for a case's scene."""
    scenes = C["analysis"]["conventions"][convention].get("scenes")
    return scenes is None or scene_of(C, case) in scenes


def fidelity_analyses(C):
    """(convention, engine, case, seed) of every analysis the fidelity study reads: each default
    case under each of fidelity.conventions, each lever run under each of
    fidelity.lever_conventions (where the convention applies to the scene)."""
    fid = C.get("fidelity") or {}
    out = [(k, e, c, s) for k in fid.get("conventions", []) for e, c, s in runs(C) if convention_applies(C, k, c)]
    out += [
        (k, e, c, s)
        for k in fid.get("lever_conventions", [])
        for e, c, s in lever_runs(C)
        if convention_applies(C, k, c)
    ]
    return out


def convention_args(C, name):
    """postproc analyse options of one named analysis convention, as an argument list."""
    conv = C["analysis"]["conventions"][name]
    args = [
        "--tensor",
        conv["tensor"],
        "--sigma1",
        conv["sigma1"],
        "--lever",
        conv.get("lever", "auto"),
        "--min-contacts",
        str(int(conv.get("min_contacts", 2))),
        "--sample",
        conv.get("sample", "stressed"),
    ]
    if conv.get("pile_phi") is not None:
        args += ["--pile-phi", repr(float(conv["pile_phi"]))]
    return args


def report_settings(C):
    """The preset's value of every setting the paper states (for the report's table)."""
    ph = C["physics"]
    out = {k: ph[k] for k in PHYSICS_DECK_KEYS}
    out["alpha_max"] = C["analysis"]["alpha_max"]
    out["n_boot"] = C["analysis"]["n_boot"]
    out["ifc_step"] = C["ifc"]["step"]
    for key in ("n_particles", "psi", "wall_length", "opening", "amplitude", "period_tc", "gdot_hat", "phi"):
        vals = {
            c: case_params(C, c)[key]
            for c in C["cases"]
            if key in case_params(C, c) and not isinstance(case_params(C, c)[key], dict)
        }
        if not vals:
            continue
        if len(set(vals.values())) == 1:
            out[key] = format_value(next(iter(vals.values())))
        else:
            out[key] = ", ".join(f"{c} {format_value(v)}" for c, v in vals.items())
    return out


def run_logged(cmd, log, echo=False, env=None):
    """Run one command given as an argument list (never through a shell), its output into ``log``
    (and, with ``echo``, line by line to this process's stdout as well); ``env``: variables set
    for the command on top of this process's environment.  A non-zero exit raises, naming the
    command and the log."""
    import subprocess

    Path(log).parent.mkdir(parents=True, exist_ok=True)
    full_env = {**os.environ, **(env or {})}
    with open(log, "w") as sink:
        if echo:
            proc = subprocess.Popen(
                [str(c) for c in cmd],
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                env=full_env,
                text=True,
                errors="replace",
                bufsize=1,
            )
            for line in proc.stdout:
                sink.write(line)
                sink.flush()
                sys.stdout.write(line)
            rc = proc.wait()
        else:
            rc = subprocess.call([str(c) for c in cmd], stdout=sink, stderr=subprocess.STDOUT, env=full_env)
    if rc != 0:
        tail = Path(log).read_text(errors="replace").strip().splitlines()[-5:]
        raise RuntimeError(
            f"command failed with exit code {rc} (log: {log}): {' '.join(map(str, cmd))}\n" + "\n".join(tail)
        )


def report_beside(C):
    """The convention whose per-case table the report shows next to the main one: the first of
    fidelity.conventions that is not the main convention (None if there is none)."""
    main = C["analysis"]["convention"]
    return next((k for k in (C.get("fidelity") or {}).get("conventions", []) if k != main), None)


def simulate_command(inputs, outputs, params, threads):
    """Argument list of rule simulate: inputs/run.py for one (engine, case, seed) with the deck
    variables of ``params.deck_vars`` and ``threads`` MPI ranks (snakemake caps a job's threads at
    --cores, so `--cores 1` runs one rank)."""
    return [
        sys.executable,
        inputs.launcher,
        "--engine",
        params.engine,
        "--scene",
        params.scene,
        "--out",
        outputs.sim,
        *([] if params.launcher == "auto" else ["--launcher", params.launcher]),
        "--np",
        str(int(threads)),
        *params.deck_vars,
    ]


def scratch_of(path):
    """The scratch folder of a rule whose outputs lie in the folder of ``path``."""
    return os.path.join(os.path.dirname(path), ".scratch")


def analyse_options(C, wildcards):
    """postproc analyse options of rule analyse (the main convention) for one run, as an argument list."""
    an = C["analysis"]
    return [
        "--layout",
        wildcards.engine,
        "--dim",
        str(an["dim"]),
        "--alpha-max",
        repr(float(an["alpha_max"])),
        "--mu",
        repr(float(C["physics"]["mu"])),
        "--n-boot",
        str(an["n_boot"]),
        *convention_args(C, an["convention"]),
        "--case",
        f"{wildcards.case}-{wildcards.engine}-s{wildcards.seed}",
    ]


def analyse_command(inputs, outputs, params):
    """Argument list of rule analyse: publish.py around analyse_sim.py, publishing the four outputs
    of one run as one set."""
    return [
        sys.executable,
        inputs.publish,
        "--scratch",
        scratch_of(outputs.summary),
        "--put",
        "particles.parquet",
        outputs.particles,
        "--put",
        "contacts.parquet",
        outputs.contacts,
        "--put",
        "cdfs.csv",
        outputs.cdfs,
        "--put",
        "summary.json",
        outputs.summary,
        "--",
        sys.executable,
        inputs.runner,
        inputs.sim,
        *params.options,
        "--ifc",
        inputs.ifc,
        "--out",
        "{scratch}",
    ]


def compare_labels(C):
    """Legend labels of Fig. 4, one per run of the matrix: case/engine/s<seed>."""
    return [f"{c}/{e}/s{s}" for e, c, s in runs(C)]


def compare_command(inputs, outputs, params):
    """Argument list of rule compare: Fig. 4 and its table from every analysis of the matrix."""
    return [
        sys.executable,
        inputs.publish,
        "--scratch",
        scratch_of(outputs.fig4),
        "--put",
        "fig4.png",
        outputs.fig4,
        "--put",
        "table.csv",
        outputs.table,
        "--",
        sys.executable,
        "-m",
        "postproc",
        "compare",
        "--analyses",
        *[os.path.dirname(p) for p in inputs.cdfs],
        "--labels",
        *params.labels,
        "--ifc",
        inputs.ifc,
        "--out",
        "{scratch}/fig4.png",
        "--table",
        "{scratch}/table.csv",
    ]


def ifc_command(inputs, outputs, params):
    """Argument list of rule ifc: the IFC model on the preset's grid, its four outputs as one set."""
    return [
        sys.executable,
        inputs.publish,
        "--scratch",
        scratch_of(outputs.summary),
        "--put",
        "distributions.csv",
        outputs.distributions,
        "--put",
        "summary.json",
        outputs.summary,
        "--put",
        "fig2.png",
        outputs.fig2,
        "--put",
        "fig3.png",
        outputs.fig3,
        "--",
        sys.executable,
        "-m",
        "ifc",
        "--step",
        repr(float(params.step)),
        "--sampling",
        params.sampling,
        "--out",
        "{scratch}",
    ]


#: environment of the engine runs: one OpenMP thread per MPI rank
ENGINE_ENV = {"OMP_NUM_THREADS": "1"}


def fidelity_study(C):
    """What postproc.fidelity needs to know of the study, as plain data: the results folder, the
    main convention, every convention analysed (name -> options and why), the default cases and
    the levers (name -> scene, engines, physics and deck values, family, base, why)."""
    fid = C.get("fidelity") or {}

    def case_facts(name):
        d = case_def(C, name)
        params = case_params(C, name)
        return {
            "scene": d["scene"],
            "engines": case_engines(C, name),
            "mu": case_physics(C, name)["mu"],
            "phi": params.get("phi"),
            "n_particles": params.get("n_particles"),
            "psi": params.get("psi"),
            "family": d.get("family"),
            "base": d.get("base"),
            "why": d.get("why", ""),
        }

    used = list(dict.fromkeys(list(fid.get("conventions", [])) + list(fid.get("lever_conventions", []))))
    return {
        "results_dir": C["results_dir"],
        "main_convention": C["analysis"]["convention"],
        "conventions": {k: dict(C["analysis"]["conventions"][k]) for k in used},
        "cases": {c: case_facts(c) for c in C["cases"]},
        "levers": {c: case_facts(c) for c in levers(C)},
        "seeds": list(C["seeds"]),
    }


def convention_command(C, inputs, outputs, params, wildcards):
    """Argument list of rule analyse_convention: publish.py around analyse_sim.py, writing
    cdfs.csv and summary.json of one run under the convention ``wildcards.convention``."""
    scratch = scratch_of(outputs.summary)
    an = C["analysis"]
    return [
        sys.executable,
        inputs.publish,
        "--scratch",
        scratch,
        "--put",
        "cdfs.csv",
        outputs.cdfs,
        "--put",
        "summary.json",
        outputs.summary,
        "--",
        sys.executable,
        inputs.runner,
        inputs.sim,
        "--layout",
        wildcards.engine,
        "--dim",
        str(an["dim"]),
        "--alpha-max",
        repr(float(an["alpha_max"])),
        "--n-boot",
        str(an["n_boot"]),
        "--ifc",
        inputs.ifc,
        "--no-parquet",
        *params.options,
        "--case",
        f"{wildcards.case}-{wildcards.engine}-s{wildcards.seed}",
        "--out",
        "{scratch}",
    ]
