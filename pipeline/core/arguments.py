"""Command-line options: argparse with a bad option as one line (docs/bad-input.md).

argparse prints its usage and then ``<prog>: error: <message>``; every command's contract is one line
``error: ...`` on stderr and exit 2. The argparse commands build their parser from
:class:`ArgumentParser`; the Hydra commands get the same for Hydra's own parser (``--cfg nope``)
through :func:`one_line_errors` (``pipeline.cli.common.hydra_command``). Only argparse is imported.
"""
from __future__ import annotations

import argparse
import contextlib

from pipeline.core.patching import replaced


def _error(parser: argparse.ArgumentParser, message: str):
    parser.exit(2, f"error: {message} (see {parser.prog} --help)\n")


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser whose usage errors are one line, ``error: <message> (see <prog> --help)``, exit 2."""

    def error(self, message: str):
        _error(self, message)


@contextlib.contextmanager
def one_line_errors():
    """Within the block every argparse parser (Hydra's own, which a command does not build) reports
    a usage error as :class:`ArgumentParser` does."""
    with replaced("argparse", "ArgumentParser", "error", lambda original: _error):
        yield
