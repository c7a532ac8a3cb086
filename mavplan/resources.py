"""How much memory this machine can give a run: what planner settings are checked against.

A setting whose estimated memory (see ``Planner.memory_estimate``) exceeds the share of the
available memory mavplan allows itself is refused before it is built, with the estimate, so
that no parameter can drive the machine into swap or the kernel's out-of-memory killer.
"""

from __future__ import annotations

import os
from pathlib import Path

# The part of the available memory one run may plan to use: the rest is headroom for the
# world model, the interpreter and estimates that run a little low.
MEMORY_SHARE = 0.8
_CGROUP = Path("/sys/fs/cgroup")


def available_memory() -> int:
    """Bytes this process can still allocate without swapping: Linux's MemAvailable, lowered
    to a cgroup (container) memory limit and an address-space rlimit when there are any;
    the physical memory where /proc is missing."""
    candidates = [_meminfo_available() or _physical_memory()]
    candidates.append(_cgroup_room())
    candidates.append(_rlimit_room())
    return min(c for c in candidates if c is not None and c > 0) if any(candidates) else 1 << 30


def memory_budget() -> int:
    """The bytes one planner build may use: MEMORY_SHARE of the available memory."""
    return int(MEMORY_SHARE * available_memory())


def _meminfo_available() -> int | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def _physical_memory() -> int | None:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def _cgroup_room() -> int | None:
    """Limit minus usage of this process's memory cgroup (v2, or v1 as seen from inside a
    container), if it has a limit."""
    try:
        lines = Path("/proc/self/cgroup").read_text().splitlines()
    except OSError:
        return None
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        if parts[0] == "0" and parts[1] == "":
            room = _room(_CGROUP / parts[2].lstrip("/"), "memory.max", "memory.current")
        elif "memory" in parts[1].split(","):
            room = _room(_CGROUP / "memory", "memory.limit_in_bytes", "memory.usage_in_bytes")
        else:
            continue
        if room is not None:
            return room
    return None


def _room(base: Path, limit_file: str, usage_file: str) -> int | None:
    try:
        limit = (base / limit_file).read_text().strip()
        if limit == "max" or int(limit) >= 1 << 60:  # no limit (v1 writes a huge number)
            return None
        return int(limit) - int((base / usage_file).read_text().strip())
    except (OSError, ValueError):
        return None


def _rlimit_room() -> int | None:
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    except (ImportError, OSError, ValueError):
        return None
    return None if soft == resource.RLIM_INFINITY else soft


__all__ = ["available_memory", "memory_budget", "MEMORY_SHARE"]
