"""`python -m validation.campaign`: see :mod:`validation.campaign.cli`."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
