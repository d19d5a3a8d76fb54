"""`python -m validation.reproduce`: the documented command, kept where users call it;
the code lives in :mod:`validation.sim.reproduce`."""

import sys

from validation.sim.reproduce import main

if __name__ == "__main__":
    sys.exit(main())
