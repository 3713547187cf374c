"""One process per run directory: `runs/<name>/lock`, an advisory `flock` that `dvo fit | validate | test |
predict` holds while it writes the run, so that a second process on the same run (a sweep launched twice, the
same command in another terminal or on another node of a shared file system) stops at once with an error that
names the holder, instead of both writing the same checkpoints and `results.json`.

The kernel releases the lock when its process ends, however it ends (`kill -9`, out of memory, a node lost on a
file system that keeps locks per client), so a lock left behind never blocks a relaunch: the file stays, with
the last holder's pid, host and start time in it. Under DDP only the launching process (rank 0 of node 0) holds
it: the ranks it starts run the same command in the same run directory.
"""

from __future__ import annotations

import fcntl
import json
import os
import socket
import time
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from dvo.atomic import write_errors
from dvo.errors import RunInUseError

LOCK_NAME = "lock"
# Environment variables that give a process its rank in a distributed launch (torchrun, Lightning's launcher,
# srun); a process where any is other than 0 is not the one that launched the run.
RANK_VARIABLES = ("RANK", "LOCAL_RANK", "NODE_RANK", "GROUP_RANK", "SLURM_PROCID")


def launches_run() -> bool:
    """This process is rank 0 of node 0 (or no distributed launch at all): the one that holds the run's lock."""
    return all(os.environ.get(name, "0").strip() in ("", "0") for name in RANK_VARIABLES)


def _holder(fd: int) -> str:
    """Who holds the lock, from what it wrote into the file."""
    try:
        who = json.loads(os.pread(fd, 4096, 0).decode())
        return f"pid {who['pid']} on {who['host']} (`dvo {who['command']}`, since {who['since']})"
    except (ValueError, KeyError, TypeError):  # taken a moment ago, not yet written
        return "another process"


def _take(fd: int, root: Path) -> bool:
    """Lock `fd`, the lock file of run `root`: True once held, False (with a warning) where the file system has no
    locks. Raises `RunInUseError` naming the holder."""
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise RunInUseError(f"{root}: the run is in use by {_holder(fd)}; wait for it to end or stop it (SIGTERM "
                            "saves and stops a `dvo fit`, the same command then resumes), or give this one "
                            "another --name") from None
    except OSError as err:  # ENOLCK: run, and say what is not guarded
        warnings.warn(f"{root / LOCK_NAME}: the file system does not lock files ({err.strerror}); nothing stops "
                      "a second process on this run", stacklevel=3)
        return False
    return True


@contextmanager
def run_lock(root: Path, command: str) -> Iterator[None]:
    """Inside, this process holds run directory `root` (created if need be) for `dvo <command>`.

    Raises:
        RunInUseError: another process holds it; the message names that process.
    """
    path = root / LOCK_NAME
    with write_errors(path):  # the lock file is rewritten in place: its lock is on the file, not on a name
        root.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        if _take(fd, root):
            who = {"pid": os.getpid(), "host": socket.gethostname(), "command": command,
                   "since": time.strftime("%Y-%m-%d %H:%M:%S %Z")}
            with write_errors(path):
                os.ftruncate(fd, 0)
                os.pwrite(fd, json.dumps(who).encode() + b"\n", 0)
        yield
    finally:
        os.close(fd)  # releases the lock
