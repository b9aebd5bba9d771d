# Parameters and helpers of rules/speed_accuracy.smk (kept apart: snakemake --lint wants rules and
# functions in separate files).  Reads the optional top-level `speed_accuracy:` config section; its
# keys, units, bounds and defaults are the schema's $defs/speed_accuracy
# (rules/schemas/config.schema.yaml), which also gives benchmarks/speed_accuracy.py its defaults.
import os as _sa_os
import sys as _sa_sys

from rules.scripts.configcheck import ConfigError as _SAConfigError
from rules.scripts.configcheck import speed_accuracy_config as _sa_config

try:
    SA = _sa_config(config)
except _SAConfigError as exc:
    raise WorkflowError(str(exc)) from None
# the repository = the parent of this file's folder (rules/), whatever Snakefile includes it
_SA_ROOT = _sa_os.path.dirname(_sa_os.path.abspath(str(workflow.current_basedir)))
_SA_OUT = SA["out"].rstrip("/")


def _sa_list(values):
    return ",".join(str(v) for v in values)


def _sa_args(with_sweeps=True, reference=None):
    """Command-line arguments of benchmarks/speed_accuracy.py from the speed_accuracy section, as an
    argument list (the rules run it without a shell)."""
    reference = reference or SA["reference"]
    seeds = SA["reference_seeds"] if reference == "affordable" else SA["reference_seeds"][:1]
    args = [
        "--out",
        _SA_OUT,
        "--work",
        SA["work"],
        "--reference",
        reference,
        "--ref-n",
        SA["ref_n"],
        "--strain-transient",
        SA["strain_transient"],
        "--strain-sample",
        SA["strain_sample"],
        "--snapshots",
        SA["snapshots"],
        "--n-boot",
        SA["n_boot"],
        "--reference-seeds",
        _sa_list(seeds),
        "--np",
        SA["np"],
    ]
    if with_sweeps:
        args += [
            "--levers",
            _sa_list(SA["levers"]),
            "--dt-values",
            _sa_list(SA["dt_values"]),
            "--dt-values-fast",
            _sa_list(SA["dt_values_fast"]),
            "--particles",
            _sa_list(SA["particles"]),
            "--rates",
            _sa_list(SA["rates"]),
            "--particles-fast",
            _sa_list(SA["particles_fast"]),
            "--particles-rate",
            SA["particles_rate"],
            "--ifc-steps",
            _sa_list(SA["ifc_steps"]),
            "--seeds",
            _sa_list(SA["seeds"]),
            "--engine-rate",
            SA["engine_rate"],
        ]
    return [str(a) for a in args]


def _sa_fixture_args():
    """_sa_args of the fixture run plus its --quick-* settings."""
    q = SA["quick"]
    return _sa_args(with_sweeps=False, reference=SA["fixture_reference"]) + [
        "--quick-n",
        str(q["n"]),
        "--quick-dt",
        str(q["dt"]),
        "--quick-rate",
        str(q["rate"]),
        "--quick-strain-transient",
        str(q["strain_transient"]),
        "--quick-strain-sample",
        str(q["strain_sample"]),
        "--quick-snapshots",
        str(q["snapshots"]),
    ]


def _sa_run(args, log):
    """Run this Python with ``args`` (an argument list, never through a shell), its output into ``log``;
    a non-zero exit raises, naming the log."""
    import subprocess

    _sa_os.makedirs(_sa_os.path.dirname(log) or ".", exist_ok=True)
    with open(log, "w") as sink:
        rc = subprocess.call([_sa_sys.executable, *map(str, args)], stdout=sink, stderr=subprocess.STDOUT)
    if rc != 0:
        raise RuntimeError(f"{args[0]} failed with exit code {rc} (log: {log})")
