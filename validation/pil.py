"""`python -m validation.pil`: the documented command, kept where users call it;
the code lives in :mod:`validation.target.pil`."""

import sys

from validation.target.pil import main

if __name__ == "__main__":
    sys.exit(main())
