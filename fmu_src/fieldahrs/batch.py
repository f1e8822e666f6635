"""Batch engine: M independent FM filters (with the bias filter) advanced at once.

:class:`BatchFM` keeps the state vectors of M runs in one float array, in blocks of
:data:`~fieldahrs.fm.LANES` runs (``W[block, row, lane]``, rows: the FM state, the bias-filter state,
the sample's inputs), and advances them with :func:`fieldahrs.fm.fm_lanes`: a loop over the runs,
compiled by numba (:mod:`fieldahrs.jit`), whose body is the common path of the one FM step
function, :func:`fieldahrs.fm.fm_step`, written without branches so that it runs on 4 or 8 runs
per vector instruction.  A run whose sample leaves that path (an invalid or saturated sensor, a
gap, an uninitialised filter, a guard) is stepped by ``fm_step`` itself.  Each run therefore gives
exactly the numbers of a separate :class:`fieldahrs.fm.FM` run (tested bit for bit), including
the handling of bad samples, data gaps and sensor ranges.  Memory: 94 floats (752 bytes) per run.

Without numba (``FIELDAHRS_JIT=0``, or numba missing) every run goes through ``fm_step``,
interpreted: identical results, at interpreted speed (tens of µs per run and step instead of
0.1-0.2 µs; ``python -m fieldahrs.bench --batch 10000`` measures it).
"""
from __future__ import annotations

import numpy as np

from .base import MAG_REF_EXP1, as_dt
from .fm import _KEEP, _PP, BLOCK_ROWS, FM, FM_STATE_SIZE, LANES, fm_lanes
from .magbias import BIAS_STATE_SIZE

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
        nb = -(-self.M // LANES)
        W = np.zeros((nb, BLOCK_ROWS, LANES))
        W[:, :FM_STATE_SIZE, :] = np.asarray(p._xs, dtype=float)[None, :, None]
        W[:, FM_STATE_SIZE:FM_STATE_SIZE + BIAS_STATE_SIZE, :] = np.asarray(p.bias_filter._a, dtype=float)[None, :, None]
        self._W = W.reshape(-1)
        self._scratch = (np.zeros(FM_STATE_SIZE), np.zeros(BIAS_STATE_SIZE))
        self.status = np.full(self.M, p.status, dtype=np.int64)

    def _rows(self, a, b) -> np.ndarray:
        """Rows a:b of every run's block, as an (M, b - a) array (a copy)."""
        W = self._W.reshape(-1, BLOCK_ROWS, LANES)
        return W[:, a:b, :].transpose(0, 2, 1).reshape(-1, b - a)[:self.M].copy()

    # ------------------------------------------------------------------ outputs
    @property
    def x(self) -> np.ndarray:
        return self._rows(0, 3)

    @property
    def P(self) -> np.ndarray:
        p00, p01, p02, p11, p12, p22 = self._rows(_PP, _PP + 6).T
        return np.stack([np.stack([p00, p01, p02], -1), np.stack([p01, p11, p12], -1),
                         np.stack([p02, p12, p22], -1)], 1)

    @property
    def mag_bias(self) -> np.ndarray:
        if not self.proto.bias_compensation:
            return np.zeros((self.M, 3))
        return self._rows(FM_STATE_SIZE + 3, FM_STATE_SIZE + 6)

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
        fm_lanes(self._W, M, prm, bprm, arrs[0], arrs[1], arrs[2], dt, self.status, *self._scratch)
        return self.x
