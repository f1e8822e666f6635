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
from .layout import REST_PARAM as _RPB, REST_STATE as _RSB, SIZES
from .linalg import lowpass3
from .magcal import state_vector

__all__ = ["RestDetector", "rest_reset", "rest_update", "REST_STATE_SIZE", "REST_PARAM_SIZE"]

# state vector (fieldahrs_layout.h's REST_STATE): has-low-pass flag, gyro low-pass (3), specific
# force low-pass (3), time (s) the thresholds have held, rest flag
_RHAS, _RG, _RA, _RTIME, _RREST = _RSB.offsets("HAS", "G", "A", "TIME", "REST")
REST_STATE_SIZE = SIZES["REST_STATE_SIZE"]
# parameter vector: tau, gyro_th², acc_th², min_time, bias_clip
_RTAU, _RGTH2, _RATH2, _RMINT, _RCLIP = _RPB.offsets("TAU", "GTH2", "ATH2", "MINT", "CLIP")
REST_PARAM_SIZE = SIZES["REST_PARAM_SIZE"]


def rest_reset(s):
    """Nothing seen: no low-pass, not at rest."""
    for i in range(REST_STATE_SIZE):
        s[i] = 0.0


def rest_update(s, p, has_gyro, gx, gy, gz, has_acc, ax, ay, az, dt):
    r"""One sample into the detector's state vector ``s``; returns whether the sensor is at rest.

    :math:`\bar x \leftarrow \bar x + \alpha(x - \bar x)`, :math:`\alpha = \Delta t/(\tau + \Delta t)`
    for the gyro and the specific force (initialised on the first sample); at rest once
    :math:`|\omega - \bar\omega|^2 <` ``gyro_th``², :math:`|a - \bar a|^2 <` ``acc_th``² and every
    :math:`|\bar\omega_i| \le` ``bias_clip`` have held for ``min_time``.  No gyro or accelerometer
    sample, or no valid ``dt``: not at rest, the clock restarts."""
    if not (has_acc and has_gyro) or not dt > 0.0:
        s[_RTIME] = 0.0
        s[_RREST] = 0.0
        return False
    if s[_RHAS] == 0.0:
        s[_RHAS] = 1.0
        s[_RG], s[_RG + 1], s[_RG + 2] = gx, gy, gz
        s[_RA], s[_RA + 1], s[_RA + 2] = ax, ay, az
    else:
        a = dt / (p[_RTAU] + dt)
        lowpass3(s, _RG, a, gx, gy, gz)
        lowpass3(s, _RA, a, ax, ay, az)
    d0, d1, d2 = gx - s[_RG], gy - s[_RG + 1], gz - s[_RG + 2]
    dg = d0 * d0 + d1 * d1 + d2 * d2
    d0, d1, d2 = ax - s[_RA], ay - s[_RA + 1], az - s[_RA + 2]
    da = d0 * d0 + d1 * d1 + d2 * d2
    clip = p[_RCLIP]
    if (dg >= p[_RGTH2] or da >= p[_RATH2]
            or abs(s[_RG]) > clip or abs(s[_RG + 1]) > clip or abs(s[_RG + 2]) > clip):
        s[_RTIME] = 0.0
        s[_RREST] = 0.0
    else:
        s[_RTIME] += dt
        s[_RREST] = 1.0 if s[_RTIME] >= p[_RMINT] else 0.0
    return s[_RREST] != 0.0


# the compiled path of RestDetector.update: the C kernel where it is built (the same floats)
from . import native as _native  # noqa: E402

_c_rest_update = _native.rest_update if _native.AVAILABLE else rest_update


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

    The state lives in one float vector (:data:`REST_STATE_SIZE`), the parameters in another
    (:meth:`_params`), on which :func:`rest_update` (and its C twin inside FMQ's step,
    ``fmu_src/native/rest.c``) work.
    """

    _PARAMS = frozenset(("tau", "gyro_th", "acc_th", "min_time", "bias_clip"))

    def __init__(self, tau: float = 0.5, gyro_th: float = math.radians(2.0), acc_th: float = 0.5,
                 min_time: float = 1.5, bias_clip: float = math.radians(2.0)):
        self._p = None
        self.tau = _positive("tau", tau)
        self.gyro_th = _positive("gyro_th", gyro_th)
        self.acc_th = _positive("acc_th", acc_th)
        self.min_time = _positive("min_time", min_time, allow_zero=True)
        self.bias_clip = _positive("bias_clip", bias_clip)
        self._s = state_vector([0.0] * REST_STATE_SIZE)
        self.reset()

    def __setattr__(self, name, value):
        object.__setattr__(self, name, value)
        if name in RestDetector._PARAMS:
            object.__setattr__(self, "_p", None)

    def _params(self):
        """The parameter vector of :func:`rest_update` (rebuilt after a parameter changed)."""
        p = self._p
        if p is None:
            p = state_vector([self.tau, self.gyro_th * self.gyro_th, self.acc_th * self.acc_th, self.min_time,
                        self.bias_clip])
            object.__setattr__(self, "_p", p)
        return p

    def reset(self):
        rest_reset(self._s)

    @property
    def rest(self) -> bool:
        return bool(self._s[_RREST] != 0.0)

    @property
    def time(self) -> float:
        return float(self._s[_RTIME])

    @property
    def gyro_lp(self):
        s = self._s
        return (float(s[_RG]), float(s[_RG + 1]), float(s[_RG + 2])) if s[_RHAS] != 0.0 else None

    @property
    def acc_lp(self):
        s = self._s
        return (float(s[_RA]), float(s[_RA + 1]), float(s[_RA + 2])) if s[_RHAS] != 0.0 else None

    def update(self, gyro, acc, dt) -> bool:
        """One sample (rad/s, m/s², s); ``acc`` may be None (no valid accelerometer: not rest)."""
        gx, gy, gz = (0.0, 0.0, 0.0) if gyro is None else (float(v) for v in gyro)
        ax, ay, az = (0.0, 0.0, 0.0) if acc is None else (float(v) for v in acc)
        return _c_rest_update(self._s, self._params(), gyro is not None, gx, gy, gz, acc is not None, ax, ay, az,
                           float(dt))

    def get_state(self) -> dict:
        return {"gyro_lp": None if self.gyro_lp is None else list(self.gyro_lp),
                "acc_lp": None if self.acc_lp is None else list(self.acc_lp), "time": self.time, "rest": self.rest}

    def set_state(self, st: dict):
        v = [0.0] * REST_STATE_SIZE
        if st["gyro_lp"] is not None:
            g = [float(x) for x in st["gyro_lp"]]
            a = [float(x) for x in st["acc_lp"]]
            if len(g) != 3 or len(a) != 3:
                raise ValueError("rest-detector low-passes must have 3 components")
            v[_RHAS] = 1.0
            v[_RG:_RG + 3] = g
            v[_RA:_RA + 3] = a
        v[_RTIME] = float(st["time"])
        v[_RREST] = 1.0 if st["rest"] else 0.0
        self._s[:] = v
