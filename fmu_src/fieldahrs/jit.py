"""What is left of the numba hooks (issue 15): pass-throughs, and the state vectors' type.

The compiled path of the package is the C kernel (:mod:`fieldahrs.native`, ``fmu_src/native/``),
bit-identical to the interpreted Python kernels.  numba is no longer a dependency: the decorators
below return their function unchanged and remain only until their uses are removed from the
kernel modules.  Without the C kernel everything runs interpreted — same floats, slower — and
:mod:`fieldahrs.native` says so once (an :class:`~fieldahrs.native.InterpretedWarning`).
"""
from __future__ import annotations

__all__ = ["ENABLED", "REASON", "compiled", "inline", "vector", "borrowed"]

#: numba is gone: nothing is ever compiled by it
ENABLED = False
REASON = "numba is not used any more (the compiled path is the C kernel, fieldahrs.native)"


def inline(fn):
    """Pass-through (it marked functions numba inlined)."""
    return fn


def compiled(fn, error_model="python"):
    """Pass-through (it returned numba's twin of ``fn``)."""
    return fn


def borrowed(a):
    """Pass-through (it dropped numba's reference counting of an array argument)."""
    return a


def vector(values):
    """A state or parameter vector of the kernels: a float64 numpy array when the C kernel is
    loaded (its entries take buffers), a list of Python floats when everything runs interpreted
    (about 3x faster there than numpy scalars)."""
    from . import native
    if not native.AVAILABLE:
        return [float(v) for v in values]
    import numpy as np
    return np.array(values, dtype=float)
