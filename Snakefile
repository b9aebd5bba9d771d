# Reproduction of Gupta, Ness & Haeri, "Alignment and anisotropy of stresses in disordered granular media".
#
#   snakemake --cores 2                          # the paper preset  -> results/report.md
#   snakemake --cores 2 --config preset=tiny     # seconds-scale     -> results/tiny/report.md
#   snakemake --profile profiles/slurm ...       # on a SLURM cluster
#
# Parameters live in config.yaml (checked against rules/schemas/config.schema.yaml before any job);
# stages live in rules/*.smk.
import os

from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version

# the project's packages (inputs, rules.scripts, postproc, ifc): installed by `make setup`, and
# importable from this folder, which snakemake puts on sys.path
from rules.scripts.configcheck import ConfigError, load_config

min_version("9.0")

try:  # a YAML syntax error is reported with its file, line and column
    load_config(os.path.join(workflow.basedir, "config.yaml"))
except ConfigError as exc:
    raise WorkflowError(str(exc)) from None


configfile: os.path.join(workflow.basedir, "config.yaml")


report: "rules/report/workflow.rst"


include: "rules/common.smk"
include: "rules/ifc.smk"
include: "rules/simulate.smk"
include: "rules/analyse.smk"
include: "rules/fidelity.smk"
include: "rules/pictures.smk"
include: "rules/report.smk"
include: "rules/speed_accuracy_lib.smk"
include: "rules/speed_accuracy.smk"


rule all:
    """Everything: IFC figures, every simulation and analysis, Fig. 4 and the report."""
    default_target: True
    input:
        rules.report.output.report,


rule ifc_all:
    """Only the IFC model (Figs. 2-3, distributions, summary)."""
    input:
        rules.ifc.output,


rule simulations:
    """Every simulation of the run matrix."""
    input:
        all_sims(),


rule analyses:
    """Every analysis of the run matrix."""
    input:
        all_analyses("summary.json"),
