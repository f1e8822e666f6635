"""``python -m fieldahrs <command> ...``: the ``fieldahrs`` command (:func:`fieldahrs.cli.main`)."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
