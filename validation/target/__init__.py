"""The controller on its target: the Cortex-M4F toolchain and QEMU (:mod:`.m4f`), the
processor-in-the-loop run (:mod:`.pil`, ``python -m validation.pil``) with its harness, inputs
and float32 error model, and the sanitizer fuzz loop of the C API (:mod:`.fuzz`).

May import :mod:`validation.host` and :mod:`validation.sim`; never :mod:`validation.bench`.
"""
