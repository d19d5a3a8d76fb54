"""Validation of the generated C, one subpackage per concern.

Layers, bottom to top; a package imports only packages below it (checked by
``tests/test_layout.py`` from the import statements):

* :mod:`validation.host`: build the generated C with the host compiler and
  call it through ctypes (SIL); the comparison rule; controller input samples.
* :mod:`validation.sim`: plant, disturbances, references, the C and Python
  closed loops, analysis, metrics, plots, the paper's scenarios (reproduce).
* :mod:`validation.target`: the Cortex-M4F (toolchain, QEMU PIL, error model)
  and the sanitizer fuzz loop.
* :mod:`validation.campaign`: robustness campaigns of the compiled C API on Dask (over host, sim).
* :mod:`validation.tune`: robust gain tuning with CMA-ES over the campaign engine.
* :mod:`validation.formal`: Frama-C/Eva over the C API and its libFuzzer targets (over host).
* :mod:`validation.fmu`: the FMU of :mod:`codegen.fmu` checked through fmpy (over host, sim).
* :mod:`validation.bench`: the benchmark table (on top: may use target and campaign).

Entry points kept at their documented names: ``python -m validation`` (the
main job), ``validation.reproduce``, ``validation.pil``, ``validation.fuzz``,
``validation.bench``, and each subpackage's own ``python -m validation.<name>``.
"""
