"""The shipped test vehicle (issue 25): a twin-thruster AUV that is not model (1), as a Python plant and a plant FMU.

:mod:`.twin` (the model, written once over a backend), :mod:`.twin_plant`
(``--plant validation.sim.vehicles.twin_plant:TwinPlant``), :mod:`.build`
(``python -m validation.vehicle_fmu``: the same model as a plant FMU through
:mod:`codegen.fmu_plant`). docs/plants.md has every constant and the results.
"""
