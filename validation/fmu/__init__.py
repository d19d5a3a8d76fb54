"""The FMU of ``python -m codegen.fmu`` checked by fmpy: validation, input tables, the closed loop, roll-back.

``python -m validation.fmu [--plot DIR]`` runs every check and prints its numbers.
"""
