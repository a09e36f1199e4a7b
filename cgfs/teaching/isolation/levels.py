"""The isolation levels, strongest first, and what holds a job at each on this machine, in words.

docs/sandbox.md describes each level and its threat model; :func:`confinement`
is the sentence a report or a result prints for the level a job ran at.
"""

from __future__ import annotations

import os

from . import cgroups, landlock

LEVELS = ("bubblewrap+uid", "bubblewrap", "rlimits+uid", "rlimits")
"""Isolation levels, strongest first."""



def confinement(level: str) -> str:
    """The mechanisms that hold a job at ``level`` on this machine, in words (reports and docs name them)."""
    parts = []
    if level.endswith("+uid"):
        parts.append("a uid leased machine-wide")
        found = cgroups.support()
        if found is not None:
            parts.append(found.describe())
        rlimits = ["CPU", "file size"]
        if not (found and found.memory):
            rlimits.insert(1, "memory")
        if not (found and found.pids):
            rlimits.insert(1, "processes")
        parts.append("rlimits (" + ", ".join(rlimits) + ")")
    else:
        parts.append("rlimits (CPU, memory, file size" + (", processes)" if os.geteuid() != 0 else ")"))
    if level.startswith("bubblewrap"):
        parts.insert(0, "namespaces (pid, network, ipc, mount)")
    elif landlock.abi():
        parts.insert(0, landlock.describe())
    return "; ".join(parts)
