"""Which process wrote a record, and whether it still runs (tuning workers, race locks)."""

from __future__ import annotations

import contextlib
import os
import socket
from collections.abc import Mapping
from pathlib import Path
from typing import Any


def _proc_stat(pid: int) -> list[str] | None:
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as f:
            return f.read().rpartition(")")[2].split()
    except OSError:
        return None


def this_machine() -> str:
    """This machine (and pid namespace): pids are only comparable within one."""
    parts = [socket.gethostname()]
    with contextlib.suppress(OSError):
        parts.append(Path("/proc/sys/kernel/random/boot_id").read_text().strip())
    with contextlib.suppress(OSError):
        parts.append(os.readlink("/proc/self/ns/pid"))
    return "|".join(parts)


def worker_identity() -> dict[str, Any]:
    """This process: host, machine, pid and start time (which tells a reused pid apart)."""
    stat = _proc_stat(os.getpid())
    return {
        "host": socket.gethostname(),
        "machine": this_machine(),
        "pid": os.getpid(),
        "start": stat[19] if stat else None,
    }


def process_alive(worker: Mapping[str, Any]) -> bool:
    """Whether the process recorded by :func:`worker_identity` (same machine) still runs."""
    pid = int(worker["pid"])
    if pid == os.getpid():
        return False  # we run no trial while we look, so it is a leftover of a reused pid
    stat = _proc_stat(pid)
    if stat is not None:
        start = worker.get("start")
        return stat[0] != "Z" and (start is None or stat[19] == start)
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
