"""Ctrl-C (SIGINT) on a command: one line on stderr and exit 130, never a traceback.

Every command's ``main`` runs inside :func:`one_line`. While it runs, SIGINT raises
:class:`Interrupted` and is remembered in :data:`SIGNALLED`: a signal that lands inside an import
or C code can come out as another exception (a ``KeyboardInterrupt`` in an extension's init
becomes an ``ImportError``), and is still the interrupt.
"""
from __future__ import annotations

import contextlib
import functools
import signal
import sys
import threading
from collections.abc import Iterator

#: the signals received since the last :func:`one_line` (or run, pipeline.cli.common) began
SIGNALLED: list[int] = []


class Interrupted(KeyboardInterrupt):
    """What SIGINT raises: a ``KeyboardInterrupt`` (caught as one), of its own type because CPython
    remembers a plain ``KeyboardInterrupt`` that escapes code run by ``exec`` of a string
    (``dataclasses``, ``namedtuple`` and numpy generate code so, e.g. inside a lazy import) and, under
    ``python -m``, ends the process by SIGINT after ``sys.exit(130)`` -- it compares the type exactly."""


def raise_interrupted(signum, frame):
    SIGNALLED.append(signum)
    raise Interrupted


def check() -> None:
    """Raise :class:`Interrupted` if SIGINT arrived since the block began: an interrupt that came out
    of C code or another package as an ordinary error, caught and recorded as a failure on the way
    (a report item, a pool job), must still end the command rather than let it finish with failures."""
    if signal.SIGINT in SIGNALLED:
        raise Interrupted


def ours_to_set() -> bool:
    """Whether SIGINT can be handled here: the main thread, and SIGINT not ignored or taken by
    someone else (Python's default handler, or already ours)."""
    return (threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) in (signal.default_int_handler, raise_interrupted))


def exit_interrupted(what: str) -> None:
    """The one line, then exit 130 (128 + SIGINT, as a shell reports it)."""
    print(f"error: interrupted; {what}", file=sys.stderr)
    sys.exit(130)


@contextlib.contextmanager
def one_line(what: str) -> Iterator[None]:
    """Within the block SIGINT raises :class:`Interrupted`; an interrupt that ends the block (as
    itself, or turned into another exception on its way) prints ``error: interrupted; <what>`` and
    exits 130. ``what`` says what is left behind. Other exceptions pass unchanged."""
    if not ours_to_set():
        yield
        return
    SIGNALLED.clear()
    saved = signal.signal(signal.SIGINT, raise_interrupted)
    try:
        yield
        check()
    except KeyboardInterrupt:
        exit_interrupted(what)
    except Exception:
        if signal.SIGINT in SIGNALLED:
            exit_interrupted(what)
        raise
    finally:
        signal.signal(signal.SIGINT, saved)


def command(what: str):
    """A command's ``main`` run inside :func:`one_line` (``what``: what an interrupt leaves behind)."""
    def wrap(main):
        @functools.wraps(main)
        def wrapped(*args, **kwargs):
            with one_line(what):
                return main(*args, **kwargs)
        return wrapped
    return wrap
