r"""Rest detection: the sensor is at rest when its gyro and accelerometer stay close to their own
low-passed values for a while (the test of vqf and of x-io's Fusion).

vqf 2.1 (Laidig & Seel, *VQF: Highly accurate IMU orientation estimation with bias estimation
and magnetic disturbance rejection*, Information Fusion 91, 2023; ``VQFParams`` defaults):
rest is detected when, for ``restMinT`` = 1.5 s, the deviation of the gyro from its low-pass
(``restFilterTau`` = 0.5 s, second-order Butterworth) stays below ``restThGyr`` = 2 °/s, the
accelerometer's below ``restThAcc`` = 0.5 m/s², and every component of the low-passed rate below
``biasClip`` = 2 °/s (a large but constant rate is a turn, not a bias).  Fusion
(``FusionOffset``): every gyro component below 3 °/s for 5 s.  The defaults here are vqf's;
the low-pass is first order (a time constant τ, :math:`\alpha = \Delta t/(\tau+\Delta t)`).

At rest the true rate is zero, so the low-passed gyro *is* the gyro bias; a filter that estimates
the bias can then take the raw gyro as a direct measurement of it (FMQ does, see
:class:`~fieldahrs.fmq.FMQ`'s ``rest`` argument).
"""
from __future__ import annotations

import math

from .checks import _positive

__all__ = ["RestDetector"]


class RestDetector:
    r"""Rest detector on gyro and accelerometer deviations from their low-pass (vqf's test).

    Parameters
    ----------
    tau : float
        Time constant of the reference low-pass, s (vqf ``restFilterTau`` 0.5).
    gyro_th : float
        Largest norm of gyro minus its low-pass, rad/s (vqf ``restThGyr`` 2 °/s).
    acc_th : float
        Largest norm of specific force minus its low-pass, m/s² (vqf ``restThAcc`` 0.5).
    min_time : float
        Seconds the deviations must stay below the thresholds, s (vqf ``restMinT`` 1.5).
    bias_clip : float
        Largest expected gyro bias, rad/s: a low-passed rate component above it is motion
        (vqf ``biasClip`` 2 °/s).

    Attributes
    ----------
    rest : bool
        The last sample's verdict.
    gyro_lp : tuple or None
        Low-passed gyro (rad/s): at rest, the bias.
    time : float
        Seconds the thresholds have held.
    """

    def __init__(self, tau: float = 0.5, gyro_th: float = math.radians(2.0), acc_th: float = 0.5,
                 min_time: float = 1.5, bias_clip: float = math.radians(2.0)):
        self.tau = _positive("tau", tau)
        self.gyro_th = _positive("gyro_th", gyro_th)
        self.acc_th = _positive("acc_th", acc_th)
        self.min_time = _positive("min_time", min_time, allow_zero=True)
        self.bias_clip = _positive("bias_clip", bias_clip)
        self.reset()

    def reset(self):
        self.gyro_lp = None
        self.acc_lp = None
        self.time = 0.0
        self.rest = False

    def update(self, gyro, acc, dt) -> bool:
        """One sample (rad/s, m/s², s); ``acc`` may be None (no valid accelerometer: not rest)."""
        if acc is None or gyro is None or not dt > 0.0:
            self.time = 0.0
            self.rest = False
            return False
        if self.gyro_lp is None:
            self.gyro_lp = tuple(gyro)
            self.acc_lp = tuple(acc)
        else:
            a = dt / (self.tau + dt)
            self.gyro_lp = tuple(o + a * (v - o) for o, v in zip(self.gyro_lp, gyro))
            self.acc_lp = tuple(o + a * (v - o) for o, v in zip(self.acc_lp, acc))
        dg = sum((v - o) ** 2 for v, o in zip(gyro, self.gyro_lp))
        da = sum((v - o) ** 2 for v, o in zip(acc, self.acc_lp))
        if (dg >= self.gyro_th ** 2 or da >= self.acc_th ** 2
                or max(abs(c) for c in self.gyro_lp) > self.bias_clip):
            self.time = 0.0
            self.rest = False
        else:
            self.time += dt
            self.rest = self.time >= self.min_time
        return self.rest

    def get_state(self) -> dict:
        return {"gyro_lp": None if self.gyro_lp is None else list(self.gyro_lp),
                "acc_lp": None if self.acc_lp is None else list(self.acc_lp), "time": self.time, "rest": self.rest}

    def set_state(self, st: dict):
        self.gyro_lp = None if st["gyro_lp"] is None else tuple(float(v) for v in st["gyro_lp"])
        self.acc_lp = None if st["acc_lp"] is None else tuple(float(v) for v in st["acc_lp"])
        self.time = float(st["time"])
        self.rest = bool(st["rest"])
