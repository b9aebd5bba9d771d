# Parameters and helpers of rules/speed_accuracy.smk (kept apart: snakemake --lint wants rules and
# functions in separate files).  Reads the optional top-level `speed_accuracy:` config section.
import os as _sa_os
import sys as _sa_sys

_SA_DEFAULTS = {
    "levers": ["timestep", "timestep_x10", "particles", "particles_x3", "window", "rate", "engine", "seed", "ifc", "stability"],
    "reference": "affordable",      # affordable | paper (N=5000, 2e6+2e6 steps: hours on 2 cores)
    "ref_n": 400,                   # particles of the affordable reference [-]
    "reference_seeds": [1, 2],      # packings pooled into the reference (first = lever base) [-]
    "strain_transient": 0.25,       # shear strain before sampling [-] (paper: 0.266)
    "strain_sample": 0.1,            # sampled shear strain [-] (paper: 0.266)
    "snapshots": 20,                # snapshots in the sampled window [-]
    "dt_values": [0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6],   # dt / t_c at the paper rate
    "dt_values_fast": [0.005, 0.01, 0.02, 0.05],   # dt / t_c at engine_rate (0.005 t_c affordable there)
    "particles": [200, 400, 1000],  # particle counts of the particles lever (paper rate) [-]
    "particles_fast": [400, 1000],  # particle counts of the particles_x3 lever [-]
    "particles_rate": 3,            # gdot / gdot_paper of the particles_x3 lever [-]
    "rates": [1, 3, 10, 30],        # gdot / gdot_paper [-]
    "seeds": [1, 2],                # packings of the seed lever (1 = the reference) [-]
    "engine_rate": 10,              # gdot / gdot_paper of the engine lever (both engines) [-]
    "ifc_steps": [5, 2, 1, 0.5],    # IFC grid steps [deg]
    "n_boot": 200,                  # bootstrap replicates of the noise floor [-]
    "np": 1,                        # MPI ranks per simulation (2 for the paper-scale reference) [-]
    "quick": {                      # the quick setting (shear, LAMMPS) behind the fixture, checked at paper scale
        "n": 5000, "dt": 0.02, "rate": 1, "strain_transient": 0.266, "strain_sample": 0.1, "snapshots": 20,
    },
    "fixture_reference": "paper",   # the fixture compares quick with the paper-scale reference (one packing)
    "out": "results/speed_accuracy",
    "work": "work/speed_accuracy",
}
SA = {**_SA_DEFAULTS, **(config.get("speed_accuracy") or {})}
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
    args = ["--out", _SA_OUT, "--work", SA["work"], "--reference", reference, "--ref-n", SA["ref_n"],
            "--strain-transient", SA["strain_transient"], "--strain-sample", SA["strain_sample"],
            "--snapshots", SA["snapshots"], "--n-boot", SA["n_boot"],
            "--reference-seeds", _sa_list(seeds), "--np", SA["np"]]
    if with_sweeps:
        args += ["--levers", _sa_list(SA["levers"]), "--dt-values", _sa_list(SA["dt_values"]),
                 "--dt-values-fast", _sa_list(SA["dt_values_fast"]),
                 "--particles", _sa_list(SA["particles"]), "--rates", _sa_list(SA["rates"]),
                 "--particles-fast", _sa_list(SA["particles_fast"]), "--particles-rate", SA["particles_rate"],
                 "--ifc-steps", _sa_list(SA["ifc_steps"]), "--seeds", _sa_list(SA["seeds"]),
                 "--engine-rate", SA["engine_rate"]]
    return [str(a) for a in args]


def _sa_fixture_args():
    """_sa_args of the fixture run plus its --quick-* settings."""
    q = SA["quick"]
    return _sa_args(with_sweeps=False, reference=SA["fixture_reference"]) + [
        "--quick-n", str(q["n"]), "--quick-dt", str(q["dt"]), "--quick-rate", str(q["rate"]),
        "--quick-strain-transient", str(q["strain_transient"]), "--quick-strain-sample", str(q["strain_sample"]),
        "--quick-snapshots", str(q["snapshots"])]


def _sa_run(args, log):
    """Run this Python with ``args`` (an argument list, never through a shell), its output into ``log``;
    a non-zero exit raises, naming the log."""
    import subprocess

    _sa_os.makedirs(_sa_os.path.dirname(log) or ".", exist_ok=True)
    with open(log, "w") as sink:
        rc = subprocess.call([_sa_sys.executable, *map(str, args)], stdout=sink, stderr=subprocess.STDOUT)
    if rc != 0:
        raise RuntimeError(f"{args[0]} failed with exit code {rc} (log: {log})")
