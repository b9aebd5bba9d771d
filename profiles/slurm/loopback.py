"""A throw-away single-node SLURM cluster on loopback, to try the SLURM profile on one machine.

    python profiles/slurm/loopback.py start DIR     # prints `export SLURM_CONF=DIR/slurm.conf`
    python profiles/slurm/loopback.py stop DIR

Needs root and the Debian packages ``slurm-wlm`` and ``munge`` (``make test-deps``).  What it does
(found by trying it on Debian bookworm, SLURM 22.05):

* starts ``munged`` as the munge user (``/run/munge`` owned by munge) unless one already answers;
* writes ``DIR/slurm.conf``: one node (this host at 127.0.0.1, all its CPUs, ``RealMemory`` set,
  because the snakemake plugin always asks ``--mem``), ``ProctrackType=proctrack/linuxproc`` and
  ``TaskPlugin=task/none`` (no cgroups needed), no accounting (so the plugin must query
  ``squeue``: keep ``MinJobAge`` well above the plugin's first status check), state, spool, logs
  and PID files inside DIR;
* links ``/etc/slurm/slurm.conf`` to it (when no such file exists): the plugin's job steps drop
  every ``SLURM_*`` variable, ``SLURM_CONF`` included, so ``srun`` inside a job only finds the
  default path -- an existing slurm.conf (a real cluster's) is never touched;
* starts ``slurmctld`` and ``slurmd`` directly (no systemd) and waits until the node is idle.

``stop`` ends exactly the daemons it started, by the PID files in DIR, and removes its link.
"""

import argparse
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

DAEMONS = ("slurmd", "slurmctld")
DEFAULT_CONF = Path("/etc/slurm/slurm.conf")


class LoopbackError(RuntimeError):
    """The loopback cluster could not be brought up."""


def _run(cmd, env=None, check=True, timeout=30):
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
    if check and proc.returncode != 0:
        raise LoopbackError(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip() or proc.stdout.strip()}")
    return proc


def available() -> str | None:
    """None when a loopback cluster can be started here, else the reason why not."""
    if os.geteuid() != 0:
        return "needs root (munged, slurmctld and slurmd are started directly)"
    missing = [
        exe
        for exe in ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo")
        if shutil.which(exe) is None and not Path("/usr/sbin", exe).exists()
    ]
    if missing:
        return f"missing {', '.join(missing)} (install Debian slurm-wlm and munge: make test-deps)"
    return None


def _munge_answers() -> bool:
    try:
        cred = subprocess.run(["munge", "-n"], capture_output=True, timeout=5)
        if cred.returncode != 0:
            return False
        return subprocess.run(["unmunge"], input=cred.stdout, capture_output=True, timeout=5).returncode == 0
    except (OSError, subprocess.SubprocessError):
        return False


def _start_munge(state: dict) -> None:
    if _munge_answers():
        state["munged_pid"] = None  # someone else's: leave it alone
        return
    for d in ("/run/munge", "/var/lib/munge", "/var/log/munge"):
        Path(d).mkdir(parents=True, exist_ok=True)
        shutil.chown(d, "munge", "munge")
    pidfile = Path("/run/munge/munged.pid")
    _run(["runuser", "-u", "munge", "--", "/usr/sbin/munged"])
    for _ in range(50):
        if _munge_answers():
            break
        time.sleep(0.1)
    else:
        raise LoopbackError("munged started but does not answer (see /var/log/munge/munged.log)")
    state["munged_pid"] = int(pidfile.read_text().split()[0]) if pidfile.exists() else None


def _mem_mb() -> int:
    for line in Path("/proc/meminfo").read_text().splitlines():
        if line.startswith("MemTotal:"):
            return int(int(line.split()[1]) / 1024 * 0.8)
    return 1024


def write_conf(d: Path, cpus: int | None = None, min_job_age: int = 300) -> Path:
    host = socket.gethostname().split(".")[0]
    cpus = cpus or os.cpu_count() or 1
    for sub in ("state", "spool"):
        (d / sub).mkdir(parents=True, exist_ok=True)
    conf = d / "slurm.conf"
    conf.write_text(
        "\n".join(
            [
                "ClusterName=loopback",
                f"SlurmctldHost={host}(127.0.0.1)",
                "SlurmUser=root",
                "SlurmdUser=root",
                "AuthType=auth/munge",
                "CredType=cred/munge",
                f"StateSaveLocation={d}/state",
                f"SlurmdSpoolDir={d}/spool",
                f"SlurmctldPidFile={d}/slurmctld.pid",
                f"SlurmdPidFile={d}/slurmd.pid",
                f"SlurmctldLogFile={d}/slurmctld.log",
                f"SlurmdLogFile={d}/slurmd.log",
                "ProctrackType=proctrack/linuxproc",
                "TaskPlugin=task/none",
                "JobAcctGatherType=jobacct_gather/none",
                "AccountingStorageType=accounting_storage/none",
                "SchedulerType=sched/backfill",
                "SelectType=select/cons_tres",
                "SelectTypeParameters=CR_Core_Memory",
                "MpiDefault=none",
                "ReturnToService=2",
                f"MinJobAge={min_job_age}",
                "KillWait=5",
                "SlurmctldTimeout=30",
                "SlurmdTimeout=30",
                "InactiveLimit=0",
                f"NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={_mem_mb()} State=UNKNOWN",
                f"PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP",
                "",
            ]
        )
    )
    return conf


def _pid(d: Path, name: str) -> int | None:
    f = d / f"{name}.pid"
    try:
        return int(f.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def _alive(pid: int | None) -> bool:
    if not pid:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def start(d, timeout: float = 60.0) -> dict:
    """Bring the cluster up in folder ``d``; return the environment to use it ({'SLURM_CONF': ...})."""
    reason = available()
    if reason:
        raise LoopbackError(reason)
    d = Path(d).resolve()
    d.mkdir(parents=True, exist_ok=True)
    state = {}
    conf = write_conf(d)
    if DEFAULT_CONF.is_symlink() and not DEFAULT_CONF.exists():
        DEFAULT_CONF.unlink()  # a dangling link left by an earlier loopback run
    if DEFAULT_CONF.exists() or DEFAULT_CONF.is_symlink():
        if DEFAULT_CONF.resolve() != conf:
            raise LoopbackError(
                f"{DEFAULT_CONF} exists (a real SLURM configuration?): not starting a loopback cluster next to it"
            )
    else:
        DEFAULT_CONF.parent.mkdir(parents=True, exist_ok=True)
        DEFAULT_CONF.symlink_to(conf)
        state["linked_conf"] = str(DEFAULT_CONF)
    (d / "loopback.json").write_text(json.dumps(state))
    _start_munge(state)
    env = dict(os.environ, SLURM_CONF=str(conf))
    _run(["/usr/sbin/slurmctld", "-f", str(conf)], env=env)
    _run(["/usr/sbin/slurmd", "-f", str(conf)], env=env)
    state.update(slurmctld=_pid(d, "slurmctld"), slurmd=_pid(d, "slurmd"), conf=str(conf))
    (d / "loopback.json").write_text(json.dumps(state))
    host = socket.gethostname().split(".")[0]
    deadline = time.time() + timeout
    node_state = ""
    while time.time() < deadline:
        out = _run(["sinfo", "-h", "-n", host, "-o", "%t"], env=env, check=False)
        node_state = out.stdout.strip()
        if node_state.startswith("idle"):
            return {"SLURM_CONF": str(conf)}
        if node_state.startswith(("down", "drain")):
            _run(["scontrol", "update", f"nodename={host}", "state=resume"], env=env, check=False)
        time.sleep(0.5)
    logs = "".join((d / f"{n}.log").read_text(errors="replace")[-1500:] for n in DAEMONS if (d / f"{n}.log").exists())
    stop(d)
    raise LoopbackError(f"node {host} not idle after {timeout:.0f} s (state {node_state!r}); logs:\n{logs}")


def stop(d) -> None:
    """Stop the daemons started by :func:`start` in ``d`` (by their PID files), waiting for them."""
    d = Path(d).resolve()
    try:
        state = json.loads((d / "loopback.json").read_text())
    except (OSError, ValueError):
        state = {}
    pids = [_pid(d, n) or state.get(n) for n in DAEMONS] + [state.get("munged_pid")]
    for pid in pids:
        if _alive(pid):
            os.kill(pid, signal.SIGTERM)
    deadline = time.time() + 20
    for pid in pids:
        while _alive(pid) and time.time() < deadline:
            time.sleep(0.1)
        if _alive(pid):
            os.kill(pid, signal.SIGKILL)
    link = state.get("linked_conf")
    if link and Path(link).is_symlink() and Path(os.readlink(link)).resolve() == (d / "slurm.conf"):
        Path(link).unlink()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("action", choices=["start", "stop"])
    ap.add_argument("dir", type=Path)
    args = ap.parse_args(argv)
    try:
        if args.action == "start":
            env = start(args.dir)
            print(f"export SLURM_CONF={env['SLURM_CONF']}")
        else:
            stop(args.dir)
    except LoopbackError as exc:
        print(f"loopback.py: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
