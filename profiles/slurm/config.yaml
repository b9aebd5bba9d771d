# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm):
#
#   snakemake --profile profiles/slurm --config preset=paper
#
# Every job becomes one sbatch job.  Simulations ask for `resources.<engine>.tasks` MPI ranks
# (config.yaml), one CPU each, and launch with `{resources.mpi} -n {resources.tasks}`: the default
# `mpi: auto` is the engine's own launcher, which starts its ranks through SLURM inside the
# allocation (MPICH's hydra and OpenMPI's mpirun both detect it); set `mpi: "srun --mpi=pmi2"` for
# LAMMPS' MPICH where srun is preferred.  Add `slurm_partition` / `slurm_account` under
# default-resources if your cluster needs them.  Without SLURM accounting (no sacct), add
# `--slurm-status-command squeue`.
executor: slurm
jobs: 50
latency-wait: 60
rerun-incomplete: true
keep-going: true
printshellcmds: true
default-resources:
  runtime: 60
  mem_mb: 2000
set-resources:
  simulate:
    cpus_per_task: 1
