"""The controller on its target: the Cortex-M4F toolchain and QEMU (:mod:`.m4f`), the
processor-in-the-loop run (:mod:`.pil`, ``python -m validation.pil``) with its harness, inputs
and float32 error model, the sanitizer fuzz loop of the C API (:mod:`.fuzz`), and the cycle
estimate of the float32 ctl_step: its executed instruction stream from QEMU (:mod:`.trace`,
``python -m validation.target.trace``) priced with the Cortex-M4 TRM's timings (:mod:`.cycles`).

May import :mod:`validation.host` and :mod:`validation.sim`; never :mod:`validation.bench`.
"""
