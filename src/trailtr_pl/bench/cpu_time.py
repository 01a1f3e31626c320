"""CPU seconds of this process and every live descendant (DataLoader workers), from /proc on Linux.

``os.times()`` counts children only once they have been waited for, and persistent loader workers live
until training ends, so a learning curve read mid-run would miss their share.
"""

from __future__ import annotations

import os
from pathlib import Path


def _stat(pid: int) -> tuple[int, float] | None:
    """(parent pid, user + system CPU seconds) of a live process, None if it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()  # after "pid (comm) "
    ticks = os.sysconf("SC_CLK_TCK")
    return int(fields[1]), (int(fields[11]) + int(fields[12])) / ticks


def cpu_seconds() -> float:
    """CPU seconds used by this process and its live descendants (this process alone off Linux)."""
    if not Path("/proc/self/stat").exists():
        times = os.times()
        return times.user + times.system
    table = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and (stat := _stat(int(entry.name))) is not None:
            table[int(entry.name)] = stat
    root = os.getpid()
    total, frontier = 0.0, [root]
    while frontier:
        pid = frontier.pop()
        if pid in table:
            total += table[pid][1]
        frontier.extend(child for child, (parent, _) in table.items() if parent == pid)
    return total
