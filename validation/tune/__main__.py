"""`python -m validation.tune`: see :mod:`validation.tune.cli`."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
