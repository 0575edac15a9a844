"""A one-node SLURM cluster on this machine, for the test of the workflow's SLURM profile.

:func:`one_node_cluster` starts ``munged`` (unless one already answers), ``slurmctld`` and
``slurmd`` on localhost, with a ``slurm.conf`` of their own in a temporary directory (free
ports, their own state, spool, log and PID files, no accounting database), waits until the
node is idle, yields the environment in which SLURM's commands reach this cluster
(``SLURM_CONF``), and stops every daemon it started, by the PID it started, afterwards.
Several such clusters can run at once (each test run its own ports and files).

Needs Debian's ``slurm-wlm`` and ``munge`` (``.ci/run`` installs them) and root (the
daemons run as root, as ``SlurmUser=root`` says). Set up by hand, the same steps are in
docs/workflow.md, "Try it on one machine".
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import signal
import socket
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

from ports import free_ports

CONF = Path("/etc/slurm/slurm.conf")
MARK = "# darepro's one-node test cluster (tests/slurm_cluster.py); removed when it stops"
DAEMONS = ("munged", "slurmctld", "slurmd")
CLIENTS = ("sbatch", "squeue", "scontrol", "sinfo")


class ClusterError(RuntimeError):
    """The one-node cluster could not be started."""


def missing() -> str | None:
    """What this machine lacks to run the cluster, or None."""
    need = [d for d in DAEMONS if shutil.which(d, path="/usr/sbin:/usr/bin:/sbin:/bin") is None]
    need += [c for c in CLIENTS if shutil.which(c) is None]
    if need:
        return (
            f"{', '.join(need)} not found: install Debian's slurm-wlm and munge "
            "(apt-get install slurm-wlm munge, as .ci/run does)"
        )
    if os.geteuid() != 0:
        return "the one-node SLURM cluster's daemons run as root (SlurmUser=root)"
    return None


def _memory_mb() -> int:
    for line in Path("/proc/meminfo").read_text().splitlines():
        if line.startswith("MemTotal:"):
            return int(line.split()[1]) // 1024
    return 4000


def _munge_ok() -> bool:
    try:
        cred = subprocess.run(["munge", "-n"], capture_output=True, timeout=10, check=True)
        subprocess.run(["unmunge"], input=cred.stdout, capture_output=True, timeout=10, check=True)
    except (subprocess.SubprocessError, OSError):
        return False
    return True


def _start_munged() -> int | None:
    """Start munged as the munge user unless one answers; return its PID if started here."""
    if _munge_ok():
        return None
    for d in ("/run/munge", "/var/lib/munge", "/var/log/munge"):
        Path(d).mkdir(parents=True, exist_ok=True)
    if not Path("/etc/munge/munge.key").exists():
        subprocess.run(["mungekey", "-c"], check=True, capture_output=True)
    subprocess.run(
        [
            "chown",
            "-R",
            "munge:munge",
            "/etc/munge",
            "/run/munge",
            "/var/lib/munge",
            "/var/log/munge",
        ],
        check=True,
    )
    subprocess.run(["su", "-s", "/bin/sh", "munge", "-c", "/usr/sbin/munged"], check=True)
    for _ in range(50):
        if _munge_ok():
            pid = Path("/run/munge/munged.pid")
            return int(pid.read_text().split()[0]) if pid.exists() else None
        time.sleep(0.1)
    raise ClusterError("munged did not answer within 5 s")


def slurm_conf(work: Path, host: str, cpus: int, memory_mb: int, ports: list[int]) -> str:
    """The ``slurm.conf`` of a one-node cluster whose files all live under ``work``."""
    return "\n".join(
        [
            MARK,
            f"ClusterName=darepro{ports[0]}",
            f"SlurmctldHost={host}",
            f"SlurmctldPort={ports[0]}",
            f"SlurmdPort={ports[1]}",
            "AuthType=auth/munge",
            "ProctrackType=proctrack/linuxproc",
            "TaskPlugin=task/none",
            "SelectType=select/cons_tres",
            "SelectTypeParameters=CR_Core_Memory",
            "SlurmUser=root",
            "SlurmdUser=root",
            f"StateSaveLocation={work}/state",
            f"SlurmdSpoolDir={work}/spool",
            f"SlurmctldPidFile={work}/slurmctld.pid",
            f"SlurmdPidFile={work}/slurmd.pid",
            f"SlurmctldLogFile={work}/slurmctld.log",
            f"SlurmdLogFile={work}/slurmd.log",
            "JobAcctGatherType=jobacct_gather/none",
            "AccountingStorageType=accounting_storage/none",
            "ReturnToService=2",
            "SchedulerType=sched/backfill",
            f"NodeName={host} CPUs={cpus} RealMemory={memory_mb} State=UNKNOWN",
            f"PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP",
            "",
        ]
    )


def _pid(path: Path) -> int | None:
    try:
        return int(path.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, exited but not yet reaped, does not)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rpartition(")")[2].split()[0] != "Z"


def _stop(pid: int | None) -> None:
    if pid is None:
        return
    with contextlib.suppress(ProcessLookupError):
        os.kill(pid, signal.SIGTERM)
    for _ in range(100):
        if not _alive(pid):
            return
        time.sleep(0.05)
    with contextlib.suppress(ProcessLookupError):
        os.kill(pid, signal.SIGKILL)


@contextlib.contextmanager
def _conf_lock(timeout_s: float = 900.0) -> Iterator[None]:
    CONF.parent.mkdir(parents=True, exist_ok=True)
    with open(CONF.parent / ".darepro-one-node.lock", "w") as fh:
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() > deadline:
                    raise ClusterError(
                        f"another one-node cluster held {CONF} for {timeout_s} s"
                    ) from None
                time.sleep(1.0)
        yield


@contextlib.contextmanager
def one_node_cluster(work: Path) -> Iterator[dict[str, str]]:
    """Start the cluster under ``work``; yield the environment that reaches it; stop it."""
    why = missing()
    if why is not None:
        raise ClusterError(why)
    work.mkdir(parents=True, exist_ok=True)
    for d in ("state", "spool"):
        (work / d).mkdir(exist_ok=True)
    host = socket.gethostname()
    env = dict(os.environ)
    for k in [k for k in env if k.startswith(("SLURM_", "SBATCH_", "SRUN_"))]:
        del env[k]
    with _conf_lock():
        if CONF.exists() and not CONF.read_text(errors="replace").startswith(MARK):
            raise ClusterError(f"{CONF} exists and was not written by this test; not replaced")
        CONF.write_text(
            slurm_conf(work, host, os.cpu_count() or 1, _memory_mb() * 8 // 10, free_ports(2))
        )
        munged = _start_munged()
        started: list[Path] = []
        try:
            for daemon, pidfile in (("slurmctld", "slurmctld.pid"), ("slurmd", "slurmd.pid")):
                subprocess.run([f"/usr/sbin/{daemon}"], env=env, check=True, capture_output=True)
                started.append(work / pidfile)
            _wait_idle(work, env)
            yield env
        finally:
            for pidfile in reversed(started):
                for _ in range(50):  # a daemon writes its PID file just after forking
                    if pidfile.exists():
                        break
                    time.sleep(0.1)
                _stop(_pid(pidfile))
            _stop(munged)
            CONF.unlink(missing_ok=True)


def _wait_idle(work: Path, env: dict[str, str], timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    state = ""
    while time.monotonic() < deadline:
        r = subprocess.run(["sinfo", "-h", "-o", "%T"], env=env, capture_output=True, text=True)
        state = r.stdout.strip()
        if state == "idle":
            return
        time.sleep(0.5)
    log = (work / "slurmctld.log").read_text(errors="replace")[-2000:]
    raise ClusterError(f"the node is {state!r}, not idle, after {timeout_s:g} s:\n{log}")
