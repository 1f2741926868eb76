"""``python -m househelper.sweep CONFIG.toml``: the sweep's command line (``main``).

A module of its own, so that running it does not load ``househelper.sweep`` a second
time as ``__main__`` (which the package ``househelper`` has already imported)."""

import sys

from . import main

if __name__ == "__main__":
    sys.exit(main())
