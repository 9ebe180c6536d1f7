"""Ctrl-C and SIGTERM in the ``alexcore`` command.

Both become exceptions in the main process, so that every ``finally`` and ``with`` runs (the
temporary outputs of alexcore.atomic are removed) and the command ends with a one-line message.
The C++ core polls for them during long computations (cpp/include/alexcore/interrupt.hpp).
Worker processes (a study's or a diagnosis' pool) are ended first: a pool's exit would otherwise
wait for its running tasks, and workers left alive keep the resource tracker alive too.
"""
from __future__ import annotations

import signal
import sys
import threading
from contextlib import contextmanager


class Terminated(BaseException):
    """SIGTERM. Not an Exception, so that no ``except Exception`` swallows it."""


def end_workers(timeout_s: float = 1.0) -> None:
    """Terminate this process' multiprocessing children; kill those still alive after timeout_s."""
    mp = sys.modules.get("multiprocessing")   # not imported: no children
    if mp is None:
        return
    children = mp.active_children()
    for p in children:
        p.terminate()
    for p in children:
        p.join(timeout_s)
        if p.is_alive():
            p.kill()


def _raise(signum, frame):
    end_workers()
    raise KeyboardInterrupt if signum == signal.SIGINT else Terminated


@contextmanager
def signals_as_exceptions():
    """SIGINT raises KeyboardInterrupt and SIGTERM Terminated, after ending the worker processes.
    The previous handlers come back on exit. Outside the main thread (where Python cannot set
    handlers) a no-op."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _raise) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def ignore_sigint() -> None:
    """Initializer of a worker pool: Ctrl-C at a terminal reaches every process of its group;
    the parent ends the workers, which would otherwise each print a traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
