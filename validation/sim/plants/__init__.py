"""External plants in the campaign loop: a Python plant (:mod:`.protocol`) or a plant FMU (:mod:`.fmu`).

``--plant`` of the campaign, the tuner and ``validation.reproduce`` names one
(:func:`.ref.parse_plant`: checked on the client, one line and exit 2 if
unusable); the resulting :class:`.ref.PlantRef` travels with every run, and a
worker binds it (:func:`.bind.bind_plant`) to the C loop's plant interface
(:class:`validation.sim.campaign_loop.PlantInterface`). The built-in plant,
model (1) in the compiled loop, stays the default and the fast path.
docs/plants.md describes the protocol, the FMU contract and the test vehicle.
"""
