r"""Online ellipsoid fit of the raw magnetometer: a hard-iron estimate from the field's norm.

The §3.2 bias filter (:mod:`fieldahrs.magbias`) finds the hard iron from the gyro: a constant
world field turns in the body frame with the measured rate, a constant bias does not.  A real
sensor also has soft iron (axis scales a few per cent apart), which that model cannot represent;
its estimate then wanders by 1–2 µT, and FMQ applies it only above a floor
(:class:`~fieldahrs.fmq.FMQ`'s ``bias_floor``, 5 % of the field).  The field's *norm* gives a
second, independent estimate: the raw samples lie on an ellipsoid

.. math:: (\tilde m - c)^T A\,(\tilde m - c) = 1,

whose centre c is the hard iron whatever the soft iron (A).  With :math:`u = \tilde m / s`
(s the first sample's norm, for conditioning) the ellipsoid is the quadric
:math:`h(u)^T x = 1`,

.. math:: h(u) = (u_x^2,\ u_y^2,\ u_z^2,\ 2u_xu_y,\ 2u_xu_z,\ 2u_yu_z,\ 2u_x,\ 2u_y,\ 2u_z),

linear in its nine coefficients x, which recursive least squares estimates sample by sample:

.. math:: k = \frac{P h}{1 + h^T P h},\qquad x \leftarrow x + k\,(1 - h^T x),\qquad
          P \leftarrow P - k\,(P h)^T,

from the prior "a sphere of radius s at the origin", :math:`x_0 = (1,1,1,0,0,0,0,0,0)`,
:math:`P_0 = \sigma_0^2 I`.  The centre is
:math:`c = -s\,Q^{-1} (x_7, x_8, x_9)` with Q the symmetric 3x3 matrix of the quadratic
coefficients.

Only samples taken while the sensor turns (|ω| above ``min_rate``, 0.05 rad/s = 3°/s, below a
vehicle's slow turn) enter: at rest every sample is the same point and adds no shape.  The
centre is used only after ``warm_time`` seconds of such samples, once the samples cover every
direction of the coefficients — the smallest eigenvalue of their mean information
:math:`\frac1N\sum h h^T` at least ``min_excitation`` (checked until it first holds; information
only grows) — and only while the quadric is an ellipsoid that is nearly a sphere (Q positive
definite, its largest over its smallest eigenvalue below ``max_ratio``²).

* Turning about one body axis only traces a circle, which many quadrics fit: the prior then
  decides the centre, and it is wrong by a good part of the bias.  There the smallest eigenvalue
  stays at the noise's level, about :math:`\sigma^2/4` for a noise σ relative to the field's
  norm (1e-5 at 0.3 µT in 44 µT); the default 1e-3 refuses such data up to 2.8 µT of noise.
* Data that do not fit an ellipsoid (a magnet so close that the field is not uniform over the
  sensor) fail the near-sphere test.

In both cases the fit reports no centre (the degraded mode: FMQ then relies on the §3.2 filter
alone).  Once a centre is accepted, samples far off its ellipsoid (``residual_gate``; the
residual :math:`1 - h^Tx` is about twice the relative departure of the norm) are left out, so a
magnet passing by does not move the centre for good; a hard iron that changes for good (a
magnet fixed to the vehicle later) is then left to the §3.2 filter, which FMQ lets override the
centre.
"""
from __future__ import annotations

import math

import numpy as np

from .base import _positive

__all__ = ["EllipsoidFit", "quadric_row", "rls_update", "quadric_centre"]

_SPHERE = (1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def quadric_row(ux, uy, uz) -> np.ndarray:
    """h(u): the regressor of the quadric :math:`h(u)^T x = 1` at a normalised sample u."""
    return np.array([ux * ux, uy * uy, uz * uz, 2.0 * ux * uy, 2.0 * ux * uz, 2.0 * uy * uz,
                     2.0 * ux, 2.0 * uy, 2.0 * uz])


def rls_update(x, P, h, y=1.0):
    """One recursive-least-squares step for :math:`h^T x = y` (unit noise, no forgetting).

    Returns the new (x, P); the inputs are not changed.
    """
    Ph = P @ h
    k = Ph / (1.0 + float(h @ Ph))
    x = x + k * (y - float(h @ x))
    P = P - np.outer(k, Ph)
    return x, 0.5 * (P + P.T)


def quadric_centre(x, max_ratio):
    """Centre (normalised units) of the quadric x if it is an ellipsoid whose axes differ by less
    than ``max_ratio``; otherwise None."""
    Q = np.array([[x[0], x[3], x[4]], [x[3], x[1], x[5]], [x[4], x[5], x[2]]])
    w = np.linalg.eigvalsh(Q)
    if not (w[0] > 0.0 and w[2] < w[0] * max_ratio ** 2):
        return None
    return -np.linalg.solve(Q, np.asarray(x[6:9]))


class EllipsoidFit:
    r"""Recursive least-squares ellipsoid fit of the raw magnetometer; its centre is the hard iron.

    Parameters
    ----------
    prior : float
        :math:`\sigma_0`, prior standard deviation of each normalised quadric coefficient
        (0.1: about 10 % of soft iron and a tenth of the field's norm of hard iron).
    min_rate : float
        Samples enter only while |ω| exceeds this (rad/s).
    warm_time : float
        Seconds of such samples before the centre is used.
    max_ratio : float
        Largest accepted ratio of the ellipsoid's longest to shortest axis.
    min_excitation : float
        Smallest accepted eigenvalue of the samples' mean information :math:`\frac1N\sum hh^T`.
    residual_gate : float
        Once a centre is accepted, a sample whose residual :math:`|1 - h^Tx|` exceeds this is left
        out (0.1: the field's norm about 5 % off the ellipsoid, as a magnet passing by makes it).
        It assumes a near-sphere: with ``max_ratio`` raised for a sensor far from one, the early,
        prior-pulled fit would refuse good data; ``math.inf`` switches it off.

    Attributes
    ----------
    x : ndarray (9,)
        Quadric coefficients (normalised by ``scale``).
    P : ndarray (9, 9)
        Their RLS covariance (in units of the fit's residual variance).
    scale : float or None
        Norm of the first sample (µT); None before it.
    S, n : ndarray (9, 9), int
        Sum of :math:`hh^T` over the n samples taken until ``excited``.
    excited : bool
        Whether the information has covered every direction (latched).
    rejected : int
        Samples left out by ``residual_gate``.
    """

    def __init__(self, prior: float = 0.1, min_rate: float = 0.05, warm_time: float = 10.0,
                 max_ratio: float = 1.2, min_excitation: float = 1e-3, residual_gate: float = 0.1):
        self.prior = _positive("prior", prior)
        self.min_rate = _positive("min_rate", min_rate, allow_zero=True)
        self.warm_time = _positive("warm_time", warm_time, allow_zero=True)
        self.max_ratio = _positive("max_ratio", max_ratio)
        self.min_excitation = _positive("min_excitation", min_excitation, allow_zero=True)
        self.residual_gate = _positive("residual_gate", residual_gate, allow_inf=True)
        if self.max_ratio < 1.0:
            raise ValueError(f"max_ratio must be >= 1, got {max_ratio!r}")
        self.reset()

    def reset(self):
        self.x = np.array(_SPHERE)
        self.P = np.eye(9) * self.prior ** 2
        self.scale = None
        self.time = 0.0          # s of samples taken while turning
        self._c = None           # accepted centre, µT
        self.S = np.zeros((9, 9))   # sum of h h^T (the data's information)
        self.n = 0
        self.excited = False     # latched once the data's information covers every direction
        self.rejected = 0        # samples left out by the residual gate

    @property
    def centre(self):
        """Hard-iron estimate (µT, body frame) once accepted, else None."""
        return None if self._c is None else np.array(self._c)

    def update(self, gyro, mag, dt):
        """Take one sample (rad/s, µT, s).  Non-finite or zero vectors, and samples taken while the
        sensor does not turn, are left out.  Returns the accepted centre (tuple, µT) or None."""
        gx, gy, gz = gyro
        mx, my, mz = mag
        n = math.sqrt(mx * mx + my * my + mz * mz)
        w = math.sqrt(gx * gx + gy * gy + gz * gz)
        if not (math.isfinite(n) and n > 0.0 and math.isfinite(w) and w > self.min_rate
                and math.isfinite(dt) and dt > 0.0):
            return self._c
        if self.scale is None:
            self.scale = n
        s = self.scale
        h = quadric_row(mx / s, my / s, mz / s)
        if self._c is not None and abs(1.0 - float(h @ self.x)) > self.residual_gate:
            self.rejected += 1           # off the accepted ellipsoid: a disturbance, not shape
            return self._c
        self.x, self.P = rls_update(self.x, self.P, h)
        self.time += dt
        if not self.excited:             # S is needed only until the test first holds
            self.S += np.outer(h, h)
            self.n += 1
            if self.time >= self.warm_time:
                self.excited = bool(np.linalg.eigvalsh(self.S / self.n)[0] >= self.min_excitation)
        if self.excited:
            c = quadric_centre(self.x, self.max_ratio)
            self._c = None if c is None or not np.all(np.isfinite(c)) else tuple((c * s).tolist())
        return self._c

    # ------------------------------------------------------------ state I/O
    def get_state(self) -> dict:
        return {"x": self.x.tolist(), "P": self.P.tolist(), "scale": self.scale, "time": self.time,
                "c": None if self._c is None else list(self._c), "S": self.S.tolist(), "n": self.n,
                "excited": self.excited, "rejected": self.rejected}

    def set_state(self, st: dict):
        x = np.array(st["x"], dtype=float)
        P = np.array(st["P"], dtype=float)
        S = np.array(st["S"], dtype=float)
        if x.shape != (9,) or P.shape != (9, 9) or S.shape != (9, 9):
            raise ValueError("ellipsoid-fit state has the wrong shape")
        c = None if st["c"] is None else tuple(float(v) for v in st["c"])
        if c is not None and len(c) != 3:
            raise ValueError("ellipsoid-fit centre must have 3 components")
        self.x, self.P, self.S = x, P, S
        self.n = int(st["n"])
        self.excited = bool(st["excited"])
        self.rejected = int(st["rejected"])
        self.scale = None if st["scale"] is None else float(st["scale"])
        self.time = float(st["time"])
        self._c = c
