"""Parameter checks shared by the estimators: clear errors that name the parameter."""
from __future__ import annotations

import math

__all__ = ["_vec3", "_positive", "_is_scalar"]


def _vec3(name, v):
    try:
        out = tuple(float(c) for c in v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be three numbers, got {v!r}") from None
    if len(out) != 3 or not all(math.isfinite(c) for c in out):
        raise ValueError(f"{name} must be three finite numbers, got {v!r}")
    return out


def _is_scalar(v) -> bool:
    """``numpy.ndim(v) == 0`` without numpy: a number (or numpy scalar, 0-d array, string), not a
    sequence."""
    ndim = getattr(v, "ndim", None)
    if ndim is not None:
        return ndim == 0
    return isinstance(v, (str, bytes)) or not hasattr(v, "__len__")


def _positive(name, v, allow_zero=False, allow_inf=False):
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {v!r}") from None
    if math.isnan(x) or x < 0 or (x == 0 and not allow_zero) or (math.isinf(x) and not allow_inf):
        raise ValueError(f"{name} must be a {'non-negative' if allow_zero else 'positive'}"
                         f"{' (or inf)' if allow_inf else ' finite'} number, got {v!r}")
    return x
