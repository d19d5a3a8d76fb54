"""Numeric closed-loop simulation: the plant (1) with the paper's disturbances (45), the
references, the closed loop in C (:mod:`.closed_loop`, ``csrc/closed_loop.c``) and in Python
(:mod:`.simulate`), the analysis of a run, its metrics and plots, and the paper's three
scenarios (:mod:`.reproduce`, ``python -m validation.reproduce``).

May import :mod:`validation.host`, :mod:`symbolic` and :mod:`codegen`; never
:mod:`validation.target` or :mod:`validation.bench`.
"""
