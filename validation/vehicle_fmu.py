"""`python -m validation.vehicle_fmu`: the shipped test vehicle as a plant FMU;
the code lives in :mod:`validation.sim.vehicles.build`."""

import sys

from validation.sim.vehicles.build import main

if __name__ == "__main__":
    sys.exit(main())
