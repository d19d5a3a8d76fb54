"""`python -m validation.delay`: see :mod:`validation.delay.cli`."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
