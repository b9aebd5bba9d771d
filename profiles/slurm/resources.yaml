# Config overlay for SLURM (merged over config.yaml):
#
#   snakemake --profile profiles/slurm --configfile profiles/slurm/resources.yaml --config preset=paper
#
# MPI launchers inside a SLURM job step, as tested on a loopback cluster (tests/test_slurm.py):
# * LAMMPS (PyPI wheel, MPICH): srun with PMI2;
# * LIGGGHTS (Debian, OpenMPI): srun cannot start it without PMIx, and the plugin's job step drops the
#   SLURM_* allocation variables OpenMPI reads, so OpenMPI's SLURM support is switched off and mpirun
#   starts the ranks on the job's node (one node per simulation).
# The plugin treats a job with an `mpi` resource as an MPI job and needs tasks >= 2.
# Adjust to your cluster's MPI (e.g. `srun --mpi=pmix` where SLURM has PMIx).
presets:
  paper: &cluster
    resources:
      lammps:   {tasks: 2, mpi: "srun --mpi=pmi2"}
      liggghts: {tasks: 2, mpi: "/usr/bin/mpirun --allow-run-as-root --oversubscribe --mca ras ^slurm --mca plm ^slurm"}
  quick: *cluster
  tiny: *cluster
