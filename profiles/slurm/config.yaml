# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm):
#
#   snakemake --profile profiles/slurm --configfile profiles/slurm/resources.yaml --config preset=paper
#
# Every job becomes one sbatch job.  Simulations ask for `resources.<engine>.tasks` MPI ranks, one CPU
# each, `runtime` and `mem_mb` from config.yaml, and launch with `{resources.mpi} -n <the job's threads>`;
# resources.yaml sets launchers that work inside the plugin's job steps (srun for LAMMPS).  Add
# `slurm_partition` / `slurm_account` under default-resources if your cluster needs them.  Without
# SLURM accounting (no sacct) add `--slurm-status-command squeue`; on a small test cluster
# `--slurm-init-seconds-before-status-checks 2` saves ~40 s per job.  A one-machine cluster to try
# this: `python profiles/slurm/loopback.py start DIR` (see its docstring).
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
