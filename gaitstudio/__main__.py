"""``python -m gaitstudio``: the command line (see :mod:`gaitstudio.cli`)."""

from __future__ import annotations

import sys

from gaitstudio.cli import main

if __name__ == "__main__":
    sys.exit(main())
