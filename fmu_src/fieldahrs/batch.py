"""Batch engine: M independent FM filters (with the bias filter) advanced at once.

:class:`BatchFM` keeps the state vectors of M runs as the rows of two arrays, ``(M, 48)`` for
the FM filter and ``(M, 36)`` for the bias filter, and applies to every row the one FM step
function, :func:`fieldahrs.fm.fm_step` — the function :class:`fieldahrs.fm.FM` and the FMU
run, compiled by numba (:mod:`fieldahrs.jit`) into a loop over the runs.  Each run therefore
gives exactly the numbers of a separate ``FM`` run (tested bit for bit), including the handling
of bad samples, data gaps and sensor ranges.  Memory: 672 bytes of state per run.

Without numba (``FIELDAHRS_JIT=0``, or numba missing) the same loop runs interpreted: identical
results, at interpreted speed (tens of µs per run and step instead of 0.2-0.3 µs;
``python -m fieldahrs.bench --batch 10000`` measures it).
"""
from __future__ import annotations

import numpy as np

from .base import MAG_REF_EXP1, as_dt
from .fm import _KEEP, _PP, FM, _c_fm_step_many

__all__ = ["BatchFM"]


class BatchFM:
    """M FM filters in lock step.

    Parameters
    ----------
    M : int
        Number of runs.
    mag_ref, **kw
        As for :class:`fieldahrs.fm.FM` (the same validation applies); every run shares them.

    Attributes
    ----------
    x : ndarray (M, 3)
        Roll, pitch, yaw of every run.
    P : ndarray (M, 3, 3)
    status : ndarray (M,) int
    mag_bias : ndarray (M, 3)
    """

    def __init__(self, M: int, mag_ref=MAG_REF_EXP1, **kw):
        if not isinstance(M, (int, np.integer)) or M < 1:
            raise ValueError(f"M must be a positive integer, got {M!r}")
        self.proto = FM(mag_ref, **kw)     # validates the parameters, provides the initial state
        self.M = int(M)
        self.reset()

    def reset(self):
        """Every run back to the state right after construction."""
        p = self.proto
        p.reset()
        self._XS = np.tile(np.asarray(p._xs, dtype=float), (self.M, 1))
        self._BS = np.tile(np.asarray(p.bias_filter._a, dtype=float), (self.M, 1))
        self.status = np.full(self.M, p.status, dtype=np.int64)

    # ------------------------------------------------------------------ outputs
    @property
    def x(self) -> np.ndarray:
        return self._XS[:, 0:3].copy()

    @property
    def P(self) -> np.ndarray:
        p00, p01, p02, p11, p12, p22 = self._XS[:, _PP:_PP + 6].T
        return np.stack([np.stack([p00, p01, p02], -1), np.stack([p01, p11, p12], -1),
                         np.stack([p02, p12, p22], -1)], 1)

    @property
    def mag_bias(self) -> np.ndarray:
        if not self.proto.bias_compensation:
            return np.zeros((self.M, 3))
        return self._BS[:, 3:6].copy()

    # ------------------------------------------------------------------ step
    def _prm(self):
        """The proto's parameter vectors, without K bookkeeping (the runs' states are otherwise
        FM's, bit for bit); rebuilt only when a parameter of the proto changed."""
        p = self.proto
        src = p._prm if p._prm is not None else p._params()
        if getattr(self, "_prm_src", None) is not src:
            prm = np.array(src, dtype=float)
            prm[_KEEP] = 0.0
            self._prm_src, self._prm_vec = src, prm
        return self._prm_vec, np.asarray(p.bias_filter._p, dtype=float)

    def step(self, gyro, acc, mag, dt) -> np.ndarray:
        """One sample of every run: arrays (M, 3); dt a float (the same step for all runs).
        Returns (M, 3) Euler angles."""
        M = self.M
        arrs = []
        for name, v in (("gyro", gyro), ("acc", acc), ("mag", mag)):
            arr = np.ascontiguousarray(v, dtype=float)
            if arr.shape != (M, 3):
                raise ValueError(f"{name} must have shape ({M}, 3), got {arr.shape}")
            arrs.append(arr)
        dt = as_dt(dt)
        prm, bprm = self._prm()
        _c_fm_step_many(self._XS, self._BS, prm, bprm, arrs[0], arrs[1], arrs[2], dt, self.status)
        return self.x
