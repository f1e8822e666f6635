"""Batch engine: M independent FM filters (with the bias filter) advanced at once.

:class:`BatchFM` keeps the state vectors of M runs in one float64 array ``_B`` of blocks of
:data:`~fieldahrs.native.LANE_BLOCK` (16) runs, shape (ceil(M / 16),
:data:`~fieldahrs.native.LANE_ROW`, 16), struct of arrays: run j's state, FM's state vector then
its bias-filter state vector (the very vectors an :class:`fieldahrs.fm.FM` holds), is the column
``_B[j // 16, :, j % 16]``; the last block's columns beyond M are padding (stepped on the last
run's samples, never read).  One :meth:`BatchFM.step` advances every run by one sample with the
C kernel's lanes (``fa_fm_lanes``, ``fmu_src/native/lanes.c``: :func:`fieldahrs.fm.fm_step`'s
common path vectorised over each block's 16 runs, in place in ``_B``, and ``fa_fm_step``, its C
twin, on the runs off that path; one call for all runs, the GIL released), so each run gives
exactly the numbers of a separate FM run (tested bit for bit), including the handling of bad
samples, data gaps and sensor ranges.  Memory: 91 floats (728 bytes) per run (M rounded up to a
multiple of 16).  The outputs (:attr:`~BatchFM.x`, :attr:`~BatchFM.P`, :attr:`~BatchFM.mag_bias`,
``_W``: the states as rows, (M, 91)) are copies.

Without the C kernel every run goes through the interpreted :func:`~fieldahrs.fm.fm_step` on its
own list vectors: identical results, at interpreted speed (orders of magnitude slower; ``python -m
fieldahrs.studies.bench --batch 10000`` measures it).
"""
from __future__ import annotations

import numpy as np

from . import native
from .base import MAG_REF_EXP1
from .fm import FM, FM_STATE_SIZE, fm_step
from .front import _KEEP, _PP, as_dt
from .magbias import BIAS_STATE_SIZE

__all__ = ["BatchFM", "ROW"]

#: doubles per run: the FM state vector, then the bias filter's
ROW = FM_STATE_SIZE + BIAS_STATE_SIZE
#: runs per block of the state array (the C kernel's FA_LANE_BLOCK)
BLOCK = native.LANE_BLOCK


def _aligned_empty(shape, align=64) -> np.ndarray:
    """np.empty(shape) of float64 whose data starts at a multiple of ``align`` bytes: a block's
    rows (LANE_BLOCK doubles, 128 bytes) then fill whole cache lines, and the lanes' vector loads
    and stores of them never straddle two (numpy's large arrays start 16 bytes past a page)."""
    n = int(np.prod(shape))
    buf = np.empty(n + align // 8)
    off = (-buf.__array_interface__["data"][0] % align) // 8
    return buf[off:off + n].reshape(shape)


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

    Examples
    --------
    Two runs in lock step, the second on the opposite rotation; the first gives exactly the floats
    of a separate :class:`~fieldahrs.fm.FM`:

    >>> import numpy as np, fieldahrs as fa
    >>> from fieldahrs.batch import BatchFM
    >>> from fieldahrs.sim.synthetic import tumbling
    >>> m = tumbling(duration=5.0)
    >>> batch, one = BatchFM(2, bias_compensation=True), fa.FM(bias_compensation=True)
    >>> for k in range(len(m.t)):
    ...     _ = batch.step(np.stack([m.gyro[k], -m.gyro[k]]), np.stack([m.acc[k]] * 2),
    ...                    np.stack([m.mag[k]] * 2), m.dt)
    ...     _ = one.step(m.gyro[k], m.acc[k], m.mag[k], m.dt)
    >>> batch.x.shape, bool((batch.x[0] == one.x).all())
    ((2, 3), True)
    """

    def __init__(self, M: int, mag_ref=MAG_REF_EXP1, **kw):
        if not isinstance(M, (int, np.integer)) or M < 1:
            raise ValueError(f"M must be a positive integer, got {M!r}")
        self.proto = FM(mag_ref, **kw)     # validates the parameters, provides the initial state
        self.M = int(M)
        self.reset()

    def reset(self):
        """Every run back to the state right after construction (the padding too)."""
        p = self.proto
        p.reset()
        row = np.concatenate([np.asarray(p._xs, dtype=float), np.asarray(p.bias_filter._a, dtype=float)])
        self._B = _aligned_empty((native.lane_blocks(self.M), ROW, BLOCK))
        self._B[...] = row[None, :, None]
        self.status = np.full(self.M, p.status, dtype=np.int64)

    def _rows(self, a, b) -> np.ndarray:
        """Numbers a:b of every run's state, as an (M, b - a) array (a copy)."""
        B = self._B
        out = np.empty((B.shape[0] * BLOCK, b - a))
        o = out.reshape(B.shape[0], BLOCK, b - a)
        if b - a <= 8:
            # a few numbers (x, P, the bias: step's return, the outputs): one copy per number,
            # whose inner loop runs over a block's row (16 contiguous doubles), not over the 3 or
            # 6 numbers of a run (the faster order)
            for k in range(a, b):
                o[:, :, k - a] = B[:, k, :]
        else:
            o[...] = B[:, a:b, :].transpose(0, 2, 1)
        return out[:self.M]

    @property
    def _W(self) -> np.ndarray:
        """Every run's state as a row (FM's state vector, then the bias filter's): (M, ROW), a copy."""
        return self._rows(0, ROW)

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
        if native.AVAILABLE:
            native.fm_lanes(self._B, prm, bprm, arrs[0], arrs[1], arrs[2], dt, self.status)
        else:
            self._step_interpreted(prm.tolist(), bprm.tolist(), arrs, dt)
        return self.x

    def _step_interpreted(self, prm, bprm, arrs, dt):
        """:func:`~fieldahrs.fm.fm_step` on each run's state, as lists of Python floats."""
        B, status = self._B, self.status
        g, a, m = (x.tolist() for x in arrs)
        for j in range(self.M):
            col = B[j // BLOCK, :, j % BLOCK]        # (a view)
            row = col.tolist()
            xs, bs = row[:FM_STATE_SIZE], row[FM_STATE_SIZE:]
            (gx, gy, gz), (ax, ay, az), (mx, my, mz) = g[j], a[j], m[j]
            status[j] = fm_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt)
            col[:FM_STATE_SIZE], col[FM_STATE_SIZE:] = xs, bs
