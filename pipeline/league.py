"""``python -m pipeline.league``: the command lives in :mod:`pipeline.cli.league`."""
import sys

from pipeline.cli.league import main

if __name__ == "__main__":
    sys.exit(main())
