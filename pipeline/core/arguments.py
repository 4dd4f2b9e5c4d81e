"""Command-line options: argparse with a bad option as one line (docs/bad-input.md).

argparse prints its usage and then ``<prog>: error: <message>``; every command's contract is one line
``error: ...`` on stderr and exit 2. The argparse commands build their parser from
:class:`ArgumentParser`; the Hydra commands check Hydra's own options (``--cfg nope``) with one too,
built on Hydra's parser as its parent (:func:`parse_as_ours`, ``pipeline.cli.common.hydra_command``).
Only argparse is imported.
"""
from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

#: the name a command was started under, ``pendulum-repro <command>`` (set by ``pipeline.cli.main``):
#: its usage line shows that rather than the ``python -m`` form the parser is built with
INVOKED_AS: list[str] = []


def plain(text: str | None) -> str | None:
    """A docstring's reST markup as plain text for a terminal: ``x`` and :func:`x` as x."""
    if text is None:
        return None
    text = re.sub(r":[a-z]+:`~?([^`]*)`", r"\1", text).replace("``", "")
    # a docstring that opens with its usage (``python -m pipeline.x [args]: what it does``): the usage
    # line above it says that already
    return re.sub(r"^python -m pipeline\.\S+[^:]*:\s*", "", text)


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser whose usage errors are one line, ``error: <message> (see <prog> --help)``, exit 2;
    its usage names the command as it was started, its help is plain text."""

    def __init__(self, *args, prog: str | None = None, description: str | None = None, **kwargs):
        super().__init__(*args, prog=INVOKED_AS[-1] if INVOKED_AS else prog, description=plain(description), **kwargs)

    def add_argument(self, *args, **kwargs):
        if isinstance(kwargs.get("help"), str):
            kwargs["help"] = plain(kwargs["help"])
        return super().add_argument(*args, **kwargs)

    def error(self, message: str):
        self.exit(2, f"error: {message} (see {self.prog} --help)\n")


def parse_as_ours(parent: argparse.ArgumentParser, argv: list[str]) -> argparse.Namespace:
    """``argv`` parsed with ``parent``'s options (argparse's ``parents=``) by an :class:`ArgumentParser`:
    a usage error of a parser the command does not build (Hydra's) is one line, exit 2, before that
    parser sees it."""
    return ArgumentParser(parents=[parent], add_help=False).parse_args(argv)


def path_arg(text: str) -> Path:
    """An argparse ``type`` for a path option: ``--out ''`` is refused (``Path('')`` is the working
    directory: a report into the repository's root), not taken as ``.``."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path names no directory (give one; '.' for the working directory)")
    return Path(text)


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the OS tells, else all)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def capped_jobs(n: int, key: str = "--jobs") -> int:
    """``n`` worker processes, at most :func:`usable_cores`: more processes than cores only share
    them (each a forked copy of the command, its memory and its compiled engines) and a number
    such as 10**20 cannot be forked at all. A cut is said in one line on stderr, not silent."""
    cores = usable_cores()
    if n > cores:
        shown = f"{n}" if len(str(n)) <= 20 else f"{str(n)[:12]}... ({len(str(n))} digits)"
        print(f"note: {key} {shown} is more than the {cores} usable core(s); {cores} used", file=sys.stderr)
        return cores
    return n
