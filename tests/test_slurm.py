"""The workflow on a real (single-node, loopback) SLURM cluster through snakemake-executor-plugin-slurm.

Starts munged, slurmctld and slurmd (profiles/slurm/loopback.py), runs a subset of the `tiny`
preset with `--profile profiles/slurm` -- the IFC model and the shear case on both engines, each
simulation on 2 MPI ranks (LAMMPS through `srun --mpi=pmi2`, LIGGGHTS through OpenMPI's mpirun on the
job's node) -- and stops the daemons by their PID files.  Skipped, with the reason, when not
root or when slurm-wlm / munge are not installed (`make test-deps` installs them).
"""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "profiles" / "slurm"))
import loopback  # noqa: E402

# the SLURM jobs run both engines; make validate runs this on the shear's worker, beside the hoppers' one
pytestmark = [pytest.mark.slurm, pytest.mark.engine, pytest.mark.xdist_group("shear_and_cluster")]
# the plugin polls with squeue (no accounting here) after 2 s instead of its 40 s default
LOOPBACK_FLAGS = ["--slurm-status-command", "squeue", "--slurm-init-seconds-before-status-checks", "2"]
# the shipped overlay: MPI launchers that work inside the plugin's job steps, 2 ranks per simulation
CLUSTER_OVERLAY = ROOT / "profiles" / "slurm" / "resources.yaml"


@pytest.fixture
def tmp_path():
    """A private scratch folder (pytest's rotating basetemp may be pruned by a concurrent session)."""
    d = Path(tempfile.mkdtemp(prefix="test_slurm-"))
    yield d
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture(scope="module")
def cluster():
    reason = loopback.available()
    if reason:
        pytest.skip(f"no loopback SLURM: {reason}")
    d = Path(tempfile.mkdtemp(prefix="loopback_slurm-"))
    try:
        env = loopback.start(d)
    except loopback.LoopbackError as exc:
        loopback.stop(d)
        pytest.fail(f"could not start the loopback SLURM cluster: {exc}")
    yield dict(os.environ, **env), d
    loopback.stop(d)
    shutil.rmtree(d, ignore_errors=True)


def test_tiny_subset_runs_through_the_slurm_executor(cluster, tmp_path):
    env, d = cluster
    workdir = tmp_path / "wd"
    res = "results/tiny"
    targets = [f"{res}/ifc/summary.json"] + [
        f"{res}/analysis/{e}/shear/seed1/summary.json" for e in ("lammps", "liggghts")
    ]
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        "-s",
        str(ROOT / "Snakefile"),
        "-d",
        str(workdir),
        "--profile",
        str(ROOT / "profiles" / "slurm"),
        "--jobs",
        "2",
        *LOOPBACK_FLAGS,
        "--config",
        "preset=tiny",
        "--configfile",
        str(CLUSTER_OVERLAY),
        "--",
        *targets,
    ]
    t0 = time.time()
    proc = subprocess.Popen(
        cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True
    )
    try:
        out, _ = proc.communicate(timeout=420)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        subprocess.run(["scancel", "--user", "root"], env=env, check=False)
        pytest.fail(f"SLURM workflow timed out:\n{out[-5000:]}")
    seconds = time.time() - t0
    print(f"SLURM subset: rc {proc.returncode} in {seconds:.1f} s")
    assert proc.returncode == 0, out[-8000:] + "\n" + (d / "slurmctld.log").read_text(errors="replace")[-2000:]
    # every job went through sbatch
    submitted = re.findall(r"Job \d+ has been submitted with SLURM jobid (\d+)", out)
    assert len(submitted) == 5, out[-4000:]  # ifc, 2 simulations, 2 analyses
    for target in targets:
        assert (workdir / target).is_file(), target
    for engine in ("lammps", "liggghts"):
        sim = workdir / res / "sim" / engine / "shear" / "seed1"
        meta = json.loads((sim / "meta.json").read_text())
        assert meta["ok"] and meta["ntasks"] == 2, meta
        assert "2 by 1 by 1 MPI processor grid" in (sim / "log.engine").read_text(errors="replace"), engine
    assert "srun --mpi=pmi2" in " ".join(
        json.loads((workdir / res / "sim" / "lammps" / "shear" / "seed1" / "meta.json").read_text())["command"]
    )
