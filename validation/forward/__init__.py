"""Forward tracking experiment (docs/forward.md): candidate controllers on the same draws of a campaign spec.

- :mod:`.candidates`: the candidates, each a CasADi step from symbolic.law.controller_step;
- :mod:`.harness`: validation/sim/csrc/campaign_loop.c compiled against a shim API over a candidate;
- :mod:`.compare`: the paired runs and the tables; :mod:`.plots`: the basin figure;
- ``python -m validation.forward``: the command (see its ``--help``).
"""
