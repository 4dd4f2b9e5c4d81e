"""A worker process dies with the process that started it, even when that one is killed with
``kill -9`` and so cannot stop its workers: the report's pool (``pipeline.store.pool``) and a
multirun's launcher processes (joblib's loky workers, ``pipeline.cli.common``) both call
:func:`die_with_parent` when a worker starts.

* on Linux, ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` (through ``ctypes``): the kernel kills the worker
  when its parent dies -- strictly, when the parent's *thread* that forked it ends, so it is asked
  for only where the caller knows the worker was started from the parent's main thread;
* everywhere, a daemon thread polls ``os.getppid()`` and ends the worker when its parent is gone
  (the fallback, and the only mechanism otherwise).
"""
from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
#: seconds between two looks at the parent
POLL_S = 0.2

_WATCHED: dict[str, int] = {}


def _watch(parent: int, interval: float) -> None:
    while True:
        if os.getppid() != parent:
            os._exit(1)
        time.sleep(interval)


def die_with_parent(parent: int, pdeathsig: bool = True, interval: float = POLL_S) -> None:
    """From now on this process ends when ``parent`` (its parent's pid) does; once per process."""
    if _WATCHED.get("parent") == parent and _WATCHED.get("pid") == os.getpid():
        return
    if pdeathsig and sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)
    _WATCHED.update(parent=parent, pid=os.getpid())
    threading.Thread(target=_watch, args=(parent, interval), daemon=True, name="watch-parent").start()
