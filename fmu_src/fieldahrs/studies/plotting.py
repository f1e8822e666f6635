"""The one way the package makes and saves figures (headless, Agg backend)."""
from __future__ import annotations

__all__ = ["pyplot", "save", "break_wraps"]

import numpy as np


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend (no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save(fig, path, dpi=110):
    """Lay out, write and close ``fig``; returns ``path``."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    pyplot().close(fig)
    return path


def break_wraps(x, angle, period=360.0):
    """``x`` and a wrapped ``angle`` (e.g. degrees in (-180, 180]) with a NaN inserted between
    consecutive samples that differ by more than half a ``period``, so that a plotted line breaks
    at the wrap instead of crossing the panel; returns the two arrays (one longer per wrap)."""
    x = np.asarray(x, dtype=float)
    angle = np.asarray(angle, dtype=float)
    if x.shape != angle.shape or x.ndim != 1:
        raise ValueError(f"x and angle must be 1-D of one length, got {x.shape} and {angle.shape}")
    at = np.flatnonzero(np.abs(np.diff(angle)) > period / 2) + 1
    return np.insert(x, at, np.nan), np.insert(angle, at, np.nan)
