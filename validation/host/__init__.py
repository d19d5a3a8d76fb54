"""The generated C on the host: compile it (:mod:`.build`), load and call the CasADi functions
(:mod:`.sil`) and the C API (:mod:`.api`) through ctypes, the one column-scaled comparison rule
(:mod:`.compare`) and random controller inputs (:mod:`.sampling`).

Bottom layer of :mod:`validation`: imports :mod:`symbolic` and :mod:`codegen` only, nothing
else of :mod:`validation`.
"""
