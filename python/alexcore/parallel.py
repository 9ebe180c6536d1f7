"""Where parallel work runs: the cores this process may use, and the optional Dask cluster
(the `dask` extra: pip install 'alexcore[dask]')."""
from __future__ import annotations

import argparse
import os


class MissingDependency(RuntimeError):
    """An optional dependency a chosen feature needs is not installed."""


def available_cores() -> int:
    """The cores this process may run on: its CPU affinity (narrowed by taskset, cgroups'
    cpusets, a batch scheduler), not the machine's count; os.cpu_count where the platform
    has no affinity (macOS)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def worker_processes(requested: int | None, n_tasks: int) -> int:
    """How many workers to run n_tasks on: as requested (None: one per available core), at
    most one per task, at least one."""
    return max(1, min(requested or available_cores(), n_tasks))


def worker_count(text: str) -> int:
    """argparse type of --workers: a positive integer."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return n


def require_dask():
    """The dask.distributed module, or MissingDependency with the one line that installs it."""
    try:
        import dask.distributed
    except ImportError as e:
        raise MissingDependency(f"--scheduler needs Dask, which is not installed ({e}): "
                                "pip install 'alexcore[dask]'") from None
    return dask.distributed
