"""`python -m validation.fuzz`: the documented command, kept where users call it;
the code lives in :mod:`validation.target.fuzz`."""

import sys

from validation.target.fuzz import main

if __name__ == "__main__":
    sys.exit(main())
