# Configuration: resolve the chosen preset and validate it before any job is built; helpers that
# turn it into wildcards, deck variables and resources (the logic lives in scripts/workflow_lib.py).
import os

from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

import rules.scripts.workflow_lib as wl
from rules.scripts.configcheck import ConfigError, resolve

try:
    # the preset, validated; every deck variable checked against its deck's declaration and kind
    C = resolve(config, inputs_dir=os.path.join(workflow.basedir, "inputs"))
except ConfigError as exc:
    raise WorkflowError(str(exc)) from None
# snakemake's own jsonschema validation of the resolved preset (resolve() has filled the schema's
# defaults already, outside the case overrides, where a missing key means "the scene's value")
validate(C, "schemas/config.schema.yaml", set_default=False)

PRESET = config.get("preset", "paper")
ROOT = workflow.basedir  # the repository; outputs go below the working directory
R = C["results_dir"].rstrip("/")
ENGINES = C["engines"]
CASES = C["cases"]
SOFTWARE = "envs/pipeline.yaml"  # documents the software; the Makefile's venv is what runs here

# Jobs run `python` and `python -m ifc|postproc` from the venv that runs snakemake, with the
# repository importable, whatever the working directory (also inside SLURM jobs).
wl.setup_job_environment(ROOT)


wildcard_constraints:
    engine="|".join(ENGINES),
    case="|".join(wl.all_case_names(C)),
    seed=r"\d+",
    convention="|".join(C["analysis"]["conventions"]),


def repo_file(*parts):
    """Absolute path of a file of the repository (decks, launcher, scripts)."""
    return os.path.join(ROOT, *parts)


def sim_dir(engine, case, seed):
    return f"{R}/sim/{engine}/{case}/seed{seed}"


def analysis_file(name, engine, case, seed):
    return f"{R}/analysis/{engine}/{case}/seed{seed}/{name}"


def all_analyses(name):
    return [analysis_file(name, e, c, s) for e, c, s in wl.runs(C)]


def all_sims():
    return [sim_dir(e, c, s) for e, c, s in wl.runs(C)]


def fidelity_file(name, convention, engine, case, seed):
    return f"{R}/fidelity/analysis/{convention}/{engine}/{case}/seed{seed}/{name}"
