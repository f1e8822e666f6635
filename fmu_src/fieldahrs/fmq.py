"""FMQ: the field-measurement idea as a multiplicative (error-state) quaternion EKF.

The paper's FM filter lives on Euler angles (singular at pitch ±90°) and has no gyro-bias state;
its conclusion names a quaternion form as the next step.  FMQ keeps FM's measurements — the
normalised specific force and the bias-compensated (§3.2, :class:`~fieldahrs.magbias.MagBiasKF`)
magnetometer vector, optionally only its horizontal part (eqs. 46-49) — and estimates a unit
quaternion q (body -> NED) with an optional gyro bias b.

Error state and prediction
--------------------------
:math:`q_{true} = q \\otimes \\exp(\\delta\\theta/2)` with δθ in the body frame; state
:math:`(\\delta\\theta, \\delta b)`.  With :math:`\\hat\\omega = \\omega - b`,
:math:`q \\leftarrow q \\otimes \\exp(\\hat\\omega\\Delta t)` (exact for a constant rate) and

.. math:: \\Phi = \\begin{pmatrix} e^{-[\\hat\\omega]_\\times\\Delta t} & -I\\Delta t\\\\ 0 & I\\end{pmatrix},
          \\qquad P \\leftarrow \\Phi P \\Phi^T + \\mathrm{diag}(\\sigma_g^2 I, \\sigma_b^2 I)\\Delta t .

Measurement
-----------
A reference direction r (world) is seen in the body as :math:`\\hat v = R(q)^T r`.  To first order
:math:`R(q\\otimes e^{\\delta\\theta})^T r = \\hat v + [\\hat v]_\\times\\delta\\theta`, so each vector
measurement has :math:`H = ([\\hat v]_\\times\\;\\; 0)` (tested against finite differences).  The rows are
applied as sequential scalar updates (diagonal R) and the correction is folded into q and b:
:math:`q \\leftarrow q\\otimes\\exp(\\delta\\theta/2)`, :math:`b \\leftarrow b + \\delta b`.

Robustness (what FM lacks)
--------------------------
* accelerometer: low-passed in an inertially fixed frame (``acc_lowpass``), used while
  :math:`||a| - g| \\le` ``acc_gate``·g, with its variance inflated by
  :math:`1 + (e/\\text{acc\\_soft})^2`, :math:`e = (|a|-g)/g`; beyond the gate it is skipped
  (``ACC_DISTURBED``), and for ``acc_hold`` low-pass time constants after;
* magnetometer: the compensated field's norm relative to the reference and its dip (against the
  estimated vertical) are checked; beyond ``mag_norm_gate`` or ``mag_dip_gate`` it is skipped
  (``MAG_DISTURBED``), below them its variance is inflated by the squared relative departures;
* magnetometer bias: the centre of an online ellipsoid fit of the raw field
  (:mod:`fieldahrs.magcal`, needs only the field's norm to be constant) once it is accepted,
  plus the §3.2 estimate's departure from it, subtracted only once confident and large enough
  (``bias_confidence``, ``bias_floor``).
"""
from __future__ import annotations

import math

import numpy as np

from .base import Estimator, _positive
from .fm import horizontal_component, horizontal_reference
from .magcal import EllipsoidFit
from .gating import _REANCHOR
from .rest import RestDetector
from .rotation import euler_to_quat, quat_from_rotvec, quat_multiply, quat_rotate_inv, quat_to_euler, rotvec_exp

__all__ = ["FMQ", "measurement_rows"]

_MAG_DISTURBED, _ACC_DISTURBED, _MAG_DEGENERATE, _COV_RESET, _ACC_NORM = 4096, 8192, 16, 512, 4


def measurement_rows(q, r):
    """Predicted body vector v̂ = R(q)^T r and the rows of H = [v̂]× (3x3, the δθ block)."""
    vx, vy, vz = quat_rotate_inv(q, r)
    return (vx, vy, vz), ((0.0, -vz, vy), (vz, 0.0, -vx), (-vy, vx, 0.0))


class FMQ(Estimator):
    r"""Multiplicative quaternion EKF on the field measurements, with gyro-bias states and gating.

    Parameters
    ----------
    mag_ref : (3,)
        Reference field, NED µT.
    bias_compensation : bool
        Magnetometer bias filter (default on).
    horizontal_mag : bool
        Use only the horizontal magnetic component (eqs. 46-49).
    gyro_bias : bool
        Estimate a gyro bias (6-state filter) or not (3 states).
    gyro_noise : float
        Gyro noise density σ_g, rad/s/√Hz (attitude random walk).
    gyro_bias_noise : float
        Bias random-walk density σ_b, rad/s²/√Hz.  (vqf's ``biasForgettingTime``, 0.1 °/s in
        100 s, would be 1.75e-4; tried with ``rest``: BROAD 32 1.82 -> 1.28° but 04/15/21 worse,
        2.00/2.97/4.33°, and a magnet passing by in simulation 4.6 -> 5.7° of heading; kept 5e-5.)
    tau_acc, tau_mag : float
        Correction time constants (s) of the accelerometer and magnetometer.  The per-sample
        variance of each normalised component is :math:`r = \tau^2\sigma_g^2/\Delta t`, which gives
        a steady-state time constant of about τ whatever the sampling rate (a random walk of
        density σ_g observed with noise r: τ = sqrt(r Δt)/σ_g).
    acc_gate, acc_soft : float
        Accelerometer gate and inflation scale (fractions of g), applied to the norm of the
        low-passed specific force (to the raw sample when ``acc_lowpass`` is 0).
    mag_norm_gate, mag_dip_gate : float
        Magnetometer gates: relative norm departure and dip departure (rad).
    acc_lowpass : float
        Time constant (s) of a low-pass of the specific force held fixed in the inertial frame
        (its state is turned with the body by the gyro each step), where gravity is constant and
        oscillating accelerations average out — the idea vqf uses; its direction is the
        accelerometer measurement.  Every valid sample enters it (the front end's ``acc_tol``
        norm test is then off): dropping the strongly accelerated samples first would bias the
        average.  0 uses the raw sample, gated by ``acc_gate``.  With the average free of
        vehicle acceleration, the accelerometer correction can be fast: ``tau_acc`` 3 s (vqf's
        value).
    acc_hold : float
        After the low-passed specific force failed the gate, the accelerometer stays out for
        ``acc_hold`` × ``acc_lowpass`` seconds more: the low-pass still holds the disturbance
        (its norm returns to g before its direction does; after 2 time constants 14 % of it is
        left).  A 1 s burst of 3 g then costs 4° of attitude instead of 18°.
    bias_lock : float
        A sample with any scalar innovation larger than this (a unit-vector component, ~ rad)
        does not update the gyro bias: far from convergence the error is attitude, not bias.
    bias_confidence : float
        The magnetometer-bias estimate is applied only in the directions in which its standard
        deviation is below this (µT; the eigenvectors of its covariance), whole once it is below on
        every axis; before, the raw field is used (the bias is unobservable along the axis of
        rotation and its estimate wanders with any gyro error).
    bias_directions : bool
        Apply the confident directions before all of them are (default); False waits for all.
    horizontal_until_confident : bool
        Until the bias estimate is confident on every axis, use only the horizontal part of the
        compensated field (eqs. 46-49), gated and weighted by its intensity against the
        reference's horizontal intensity (``mag_norm_gate``, ``mag_norm_soft``): a vehicle turning
        on a level course observes the hard iron across its vertical axis long before along it,
        and the unresolved vertical part tilts the field's direction; its horizontal part, which
        gives the heading, is clean.
    bias_floor : float
        f, a fraction of the reference field's norm: a bias estimate shorter than
        :math:`f|m_g|` is not applied, one longer than :math:`2f|m_g|` is applied whole, and
        between the two the applied part ramps up linearly, :math:`\hat b\,(|\hat b|/(f|m_g|) - 1)`.
        A hard-iron-only model fitted to a real sensor absorbs its unmodelled errors: a few per
        cent of soft iron and the factory calibration's residue make the estimate wander by
        1-2 µT (|m_g| ≈ 43 µT) on an undisturbed sensor, and 1 µT across a horizontal field of
        15 µT is 4° of heading.  A magnet near the sensor gives tens of µT and is removed whole.
        0 applies the whole estimate.
    ellipsoid : bool, dict or EllipsoidFit
        The hard iron below that floor comes from the field's norm instead: an online ellipsoid
        fit of the raw magnetometer (:class:`~fieldahrs.magcal.EllipsoidFit`, default on; a dict
        gives its arguments).  Once it is accepted its centre c is subtracted, and the floor rule
        above applies to the §3.2 estimate's departure from c.  Its centre does not depend on
        the soft iron, so it resolves the sub-µT hard iron that the gyro-based filter cannot.
        Used only with ``bias_compensation``.
    rest : bool, dict or RestDetector
        Rest detection (:class:`~fieldahrs.rest.RestDetector`, vqf's thresholds; default on, a dict
        gives its arguments).  While at rest the true rate is zero, so each raw gyro sample is a
        direct measurement of the gyro bias, :math:`z = \omega = b + n`, :math:`H = (0\;\; I)`,
        with the white-noise variance of one sample, ``rest_gyro_noise``²/Δt (after T s at rest
        the bias std is about rest_gyro_noise/√T: 0.003 °/s after 10 s).  The hard iron applied stays what it was when the rest
        began (a resting sensor gives no information on it; the §3.2 estimate wanders meanwhile).
        Needs ``gyro_bias``.
    rest_gyro_noise : float
        White-noise density of the gyro at rest, rad/s/√Hz: the sensor's own rate noise, not
        ``gyro_noise`` (which also stands for the scale-factor, misalignment and vibration errors
        of a moving sensor).  Default 1.75e-4 = 0.01 °/s/√Hz, a consumer MEMS datasheet figure
        (InvenSense MPU-9250's rate noise spectral density); BROAD's IMU measures about 1e-4 at rest.
    mag_delay : float
        Latency of the magnetometer against the gyro, s (0: none).  The magnetometer then sees
        the field as it was ``mag_delay`` ago, so the §3.2 bias filter rotates its field state
        with the gyro rate of that many samples earlier (``round(mag_delay/dt)``), which is
        its exact model for a pure delay.
    """

    name = "FMQ"
    has_covariance = True

    def __init__(self, mag_ref=None, *, bias_compensation=True, horizontal_mag=False, gyro_bias=True,
                 gyro_noise=0.002, gyro_bias_noise=5e-5, tau_acc=3.0, tau_mag=6.0, acc_gate=0.3, acc_soft=0.05,
                 mag_norm_gate=0.25, mag_dip_gate=math.radians(12.0), mag_norm_soft=0.05,
                 mag_dip_soft=math.radians(3.0), P0=(0.05, 0.05, 0.5), bias_std0=0.02, bias_confidence=1.0,
                 acc_lowpass=1.0, bias_lock=0.05, bias_floor=0.05, acc_hold=2.0, ellipsoid=True,
                 bias_directions=True, horizontal_until_confident=True, rest=False, rest_gyro_noise=1.75e-4,
                 mag_delay=0.0, hard_iron_step=True, rest_bias_std=math.radians(0.03), rest_hold=True, **kw):
        self.horizontal_mag = bool(horizontal_mag)
        self.gyro_bias = bool(gyro_bias)
        self.gyro_noise = _positive("gyro_noise", gyro_noise)
        self.gyro_bias_noise = _positive("gyro_bias_noise", gyro_bias_noise, allow_zero=True)
        self.tau_acc = _positive("tau_acc", tau_acc)
        self.tau_mag = _positive("tau_mag", tau_mag)
        self._dt = 0.01
        self.acc_gate = _positive("acc_gate", acc_gate)
        self.acc_soft = _positive("acc_soft", acc_soft)
        self.mag_norm_gate = _positive("mag_norm_gate", mag_norm_gate)
        self.mag_dip_gate = _positive("mag_dip_gate", mag_dip_gate)
        self.mag_norm_soft = _positive("mag_norm_soft", mag_norm_soft)
        self.mag_dip_soft = _positive("mag_dip_soft", mag_dip_soft)
        self.P0 = tuple(_positive(f"P0[{i}]", v) for i, v in enumerate(P0))
        self.bias_std0 = _positive("bias_std0", bias_std0)
        self.bias_confidence = _positive("bias_confidence", bias_confidence)
        self.acc_lowpass = _positive("acc_lowpass", acc_lowpass, allow_zero=True)
        self.bias_lock = _positive("bias_lock", bias_lock)
        self.bias_floor = _positive("bias_floor", bias_floor, allow_zero=True)
        self.acc_hold = _positive("acc_hold", acc_hold, allow_zero=True)
        self.bias_directions = bool(bias_directions)
        self.horizontal_until_confident = bool(horizontal_until_confident)
        if isinstance(ellipsoid, EllipsoidFit):
            self.ellipsoid = ellipsoid
        elif isinstance(ellipsoid, dict):
            self.ellipsoid = EllipsoidFit(**ellipsoid)
        elif ellipsoid is True or ellipsoid is False or ellipsoid is None:
            self.ellipsoid = EllipsoidFit() if ellipsoid else None
        else:
            raise ValueError(f"ellipsoid must be a bool, a dict of EllipsoidFit arguments or an EllipsoidFit, "
                             f"got {ellipsoid!r}")
        if isinstance(rest, RestDetector):
            self.rest = rest
        elif isinstance(rest, dict):
            self.rest = RestDetector(**rest)
        elif rest is True or rest is False or rest is None:
            self.rest = RestDetector() if rest and self.gyro_bias else None
        else:
            raise ValueError(f"rest must be a bool, a dict of RestDetector arguments or a RestDetector, got {rest!r}")
        self.mag_delay = _positive("mag_delay", mag_delay, allow_zero=True)
        self.hard_iron_step = bool(hard_iron_step)
        self.rest_hold = bool(rest_hold)
        self.rest_bias_std = _positive("rest_bias_std", rest_bias_std, allow_zero=True)
        self.rest_gyro_noise = _positive("rest_gyro_noise", rest_gyro_noise)
        kw.setdefault("acc_tol", math.inf if self.acc_lowpass > 0 else self.acc_gate)
        kw.setdefault("bias_compensation", bias_compensation)
        if mag_ref is None:
            super().__init__(**kw)
        else:
            super().__init__(mag_ref, **kw)

    def _on_mag_ref(self):
        self._mg_h = horizontal_reference(self.mag_ref) if (self.horizontal_mag or self.horizontal_until_confident) \
            else None
        self._dip_ref = math.asin(max(-1.0, min(1.0, self._mgu[2])))
        self._mgh_norm = math.hypot(self.mag_ref[0], self.mag_ref[1])

    # ------------------------------------------------------------ state
    @property
    def _n(self):
        return 6 if self.gyro_bias else 3

    def _prior(self):
        d = list(self.P0) + ([self.bias_std0 ** 2] * 3 if self.gyro_bias else [])
        return np.diag(d)

    def _reset_state(self):
        self._q = (1.0, 0.0, 0.0, 0.0)
        self._e = (0.0, 0.0, 0.0)
        self._b = (0.0, 0.0, 0.0)
        self._P = self._prior()
        self._acc_norm = self.gravity
        self._fn = None          # low-passed specific force, body frame (acc_lowpass > 0)
        self._hold = 0.0         # s the accelerometer stays out after its low-pass was gated
        self._applied = (0.0, 0.0, 0.0)
        self._g_raw = None       # last gyro sample (rest detection)
        self._at_rest = False
        self._m_raw = None       # last raw field sample (hard-iron step test)
        self.hard_iron_steps = 0 # times the hard-iron step test re-opened the bias
        self._g_hist = []        # bias-corrected rates of the last samples (mag_delay)
        if self.ellipsoid is not None:
            self.ellipsoid.reset()
        if self.rest is not None:
            self.rest.reset()

    def _initialise(self, x):
        self._q = euler_to_quat(*x)
        self._e = quat_to_euler(self._q)
        self._P = self._prior()
        self.initialised = True

    @property
    def attitude(self):
        return self._e

    def _quat(self):
        return self._q

    def _std(self):
        d = np.diag(self._P)
        return tuple(math.sqrt(max(v, 0.0)) for v in d[:3])

    @property
    def P(self) -> np.ndarray:
        return self._P.copy()

    @property
    def gyro_bias_estimate(self) -> np.ndarray:
        return np.array(self._b)

    @property
    def applied_mag_bias(self) -> np.ndarray:
        """The hard iron subtracted at the last sample (µT): the ellipsoid fit's centre plus the
        part of the §3.2 estimate that passes the floor rule (:attr:`mag_bias` is the §3.2
        estimate itself)."""
        return np.array(self._applied)

    # ------------------------------------------------------------ prediction
    def _bias_usable(self):
        # the bias estimate wanders while rotation has not made it observable; use it only once
        # its standard deviation is below bias_confidence on every axis
        var = self.bias_filter.bias_variances()
        if var is None:
            return False
        v = self.bias_confidence ** 2
        return var[0] < v and var[1] < v and var[2] < v

    def _mag_sample(self, gx, gy, gz, mx, my, mz, dt):
        self._m_raw = (mx, my, mz)
        if self.ellipsoid is not None:
            self.ellipsoid.update((gx, gy, gz), (mx, my, mz), dt)

    def _hard_iron_step(self, bx, by, bz):
        # the §3.2 gate rejected every sample for gate_timeout and re-anchored the field state,
        # keeping the bias.  Right after a gyro glitch (the field state turned away) the raw
        # field less the bias still has the geomagnetic norm; if it has not, the bias itself
        # changed (a magnet attached or removed): the bias covariance goes back to its prior and
        # the ellipsoid fit, whose samples are of the old hard iron, starts afresh
        if not (self.hard_iron_step and self.bias_filter.gate_status & _REANCHOR) or self._m_raw is None:
            return False
        mx, my, mz = self._m_raw
        en = math.sqrt((mx - bx) ** 2 + (my - by) ** 2 + (mz - bz) ** 2) / self._mg_norm - 1.0
        if abs(en) <= self.mag_norm_gate:
            return False
        self.bias_filter.reopen(self._m_raw)
        if self.ellipsoid is not None:
            self.ellipsoid.reset()
        self.hard_iron_steps += 1
        return True

    def _bias_applied(self, bx, by, bz):
        self._hard_iron_step(bx, by, bz)
        if self._at_rest and self.initialised and self.rest_hold:
            return self._applied          # at rest: no information on the hard iron, keep it
        # the ellipsoid fit's centre c, once accepted, is the hard iron; the §3.2 estimate adds
        # to it what departs from c by more than the floor (a magnet brought onto the vehicle)
        c = None if self.ellipsoid is None else self.ellipsoid._c
        if c is None:
            self._applied = self._floor_ramp(bx, by, bz)
        else:
            dx, dy, dz = self._floor_ramp(bx - c[0], by - c[1], bz - c[2])
            self._applied = (c[0] + dx, c[1] + dy, c[2] + dz)
        return self._applied

    def _confident_part(self, bx, by, bz):
        # the estimate along the directions in which it is confident: the eigenvectors of its
        # covariance B whose standard deviation is below bias_confidence.  Rotation about one
        # axis (a vehicle turning on a level course) observes the bias across that axis long
        # before along it; the across part is what heading needs
        bf = self.bias_filter
        if bf.bias_variances() is None:
            return 0.0, 0.0, 0.0
        if self._bias_usable():
            return bx, by, bz
        if not self.bias_directions:
            return 0.0, 0.0, 0.0
        w, V = np.linalg.eigh(bf._blocks()[2])
        keep = w < self.bias_confidence ** 2
        if not keep.any():
            return 0.0, 0.0, 0.0
        Vk = V[:, keep]
        p = Vk @ (Vk.T @ np.array((bx, by, bz)))
        return float(p[0]), float(p[1]), float(p[2])

    def _floor_ramp(self, bx, by, bz):
        # only the part of the estimate that is confident (_confident_part); then nothing below
        # the floor that a hard-iron-only model cannot resolve (soft iron, calibration residue),
        # all of it above twice the floor, a linear ramp between (continuous in b)
        bx, by, bz = self._confident_part(bx, by, bz)
        fl = self.bias_floor * self._mg_norm
        n = math.sqrt(bx * bx + by * by + bz * bz)
        if n >= 2.0 * fl:
            return bx, by, bz
        if n <= fl:
            return 0.0, 0.0, 0.0
        k = n / fl - 1.0
        return bx * k, by * k, bz * k

    def _gyro_for_bias(self, gx, gy, gz):
        b = self._b
        w = (gx - b[0], gy - b[1], gz - b[2])
        if self.mag_delay <= 0.0:
            return w
        # the magnetometer sees the field of mag_delay ago: the field it measures turned, over
        # this step, with the rate of that many samples earlier
        lag = int(round(self.mag_delay / self._dt))
        h = self._g_hist
        h.append(w)
        if len(h) > lag + 1:
            del h[0]
        return h[0]

    def _predict(self, gx, gy, gz, dt):
        b = self._b
        self._g_raw = (gx, gy, gz)
        wx, wy, wz = gx - b[0], gy - b[1], gz - b[2]
        q = quat_multiply(self._q, quat_from_rotvec(wx * dt, wy * dt, wz * dt))
        n = 1.0 / math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        self._q = (q[0] * n, q[1] * n, q[2] * n, q[3] * n)
        self._dt = dt
        Phi = np.eye(self._n)
        Phi[:3, :3] = E = np.array(rotvec_exp(-wx * dt, -wy * dt, -wz * dt)).reshape(3, 3)
        if self._fn is not None:           # the accelerometer low-pass state turns with the body
            self._fn = tuple((E @ np.array(self._fn)).tolist())
        if self.gyro_bias:
            Phi[:3, 3:] = -np.eye(3) * dt
        P = Phi @ self._P @ Phi.T
        P[:3, :3] += np.eye(3) * (self.gyro_noise ** 2 * dt)
        if self.gyro_bias:
            P[3:, 3:] += np.eye(3) * (self.gyro_bias_noise ** 2 * dt)
        self._P = 0.5 * (P + P.T)

    def _predict_no_gyro(self, dt):
        self._P[:3, :3] += np.eye(3) * (0.01 * dt)

    def _gap(self):
        self._P = self._prior()

    # ------------------------------------------------------------ correction
    def _correct(self, au, m) -> int:
        st = 0
        if self.rest is not None:
            self._rest_update(au, self._acc_norm)
        q = self._q
        rows = []                      # (innovation, H row (3,), r)
        g2 = self.gyro_noise ** 2 / self._dt
        va, Ha = measurement_rows(q, (0.0, 0.0, -1.0))
        an = self._acc_norm
        if au is not None and self.acc_lowpass > 0:
            # low-pass of the specific force in a frame that turns with the body by the gyro
            # (held fixed in the inertial frame, see _predict): gravity passes, oscillating
            # vehicle accelerations average out; its direction is the measurement.  Every
            # valid sample enters (the front end's norm test is off for FMQ): gating single
            # samples first would keep only the low-acceleration part of a motion and bias the
            # average; the gate below tests the low-passed vector instead
            fb = (au[0] * an, au[1] * an, au[2] * an)
            if abs(an - self.gravity) > self.acc_gate * self.gravity:
                st |= _ACC_NORM           # reported; the sample is only averaged, not used alone
            if self._fn is None:
                self._fn = fb
            else:
                a = self._dt / (self.acc_lowpass + self._dt)
                self._fn = tuple(o + a * (v - o) for o, v in zip(self._fn, fb))
            lp = self._fn
            an = math.sqrt(lp[0] * lp[0] + lp[1] * lp[1] + lp[2] * lp[2])
            au = (lp[0] / an, lp[1] / an, lp[2] / an)
        if au is not None:
            e = (an - self.gravity) / self.gravity
            if abs(e) > self.acc_gate:
                st |= _ACC_DISTURBED
                if self._fn is not None:
                    self._hold = self.acc_hold * self.acc_lowpass
            elif self._hold > 0.0:
                # the low-pass still holds the disturbance: its norm returns to g before its
                # direction does, so it stays out a while longer
                self._hold -= self._dt
                st |= _ACC_DISTURBED
            else:
                r = self.tau_acc ** 2 * g2 * (1.0 + (e / self.acc_soft) ** 2)
                rows += [(au[i] - va[i], Ha[i], r) for i in range(3)]
        if m is not None:
            mn = math.sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2])
            en = mn / self._mg_norm - 1.0
            down = (-va[0], -va[1], -va[2])
            dip = math.asin(max(-1.0, min(1.0, (m[0] * down[0] + m[1] * down[1] + m[2] * down[2]) / mn)))
            ed = dip - self._dip_ref
            if abs(en) > self.mag_norm_gate or abs(ed) > self.mag_dip_gate:
                st |= _MAG_DISTURBED
            else:
                r = self.tau_mag ** 2 * g2 * (1.0 + (en / self.mag_norm_soft) ** 2 + (ed / self.mag_dip_soft) ** 2)
                hor = self.horizontal_mag or (self.horizontal_until_confident and self.bias_compensation
                                              and not self._bias_usable())
                if hor:
                    hx, hy, hz = horizontal_component(m, au if au is not None else va)
                    ref = self._mg_h
                else:
                    hx, hy, hz = m
                    ref = self._mgu
                hn = math.sqrt(hx * hx + hy * hy + hz * hz)
                eh = hn / self._mgh_norm - 1.0 if hor else 0.0
                if abs(eh) > self.mag_norm_gate:
                    # in horizontal mode the horizontal intensity is what must match the reference
                    st |= _MAG_DISTURBED
                elif hn > 1e-3 * mn:
                    r *= 1.0 + (eh / self.mag_norm_soft) ** 2
                    vm, Hm = measurement_rows(q, ref)
                    z = (hx / hn, hy / hn, hz / hn)
                    rows += [(z[i] - vm[i], Hm[i], r) for i in range(3)]
                else:
                    st |= _MAG_DEGENERATE
        if rows:
            n = self._n
            P = self._P
            dx = np.zeros(n)
            # far from converged, a large innovation is attitude error, not gyro bias: if any
            # row's innovation exceeds bias_lock, the whole sample leaves the bias out (one
            # attitude error makes every row's innovation; deciding row by row would let the
            # rows after the first large correction feed it into the bias)
            lock = n > 3 and max(abs(row[0]) for row in rows) > self.bias_lock
            for nu, h3, r in rows:
                h = np.zeros(n)
                h[:3] = h3
                u = P @ h
                s = float(h @ u) + r
                k = u / s
                v = nu - float(h @ dx)
                if lock:
                    # suboptimal gain (bias rows zero) -> Joseph form
                    k[3:] = 0.0
                    A = np.eye(n) - np.outer(k, h)
                    P = A @ P @ A.T + r * np.outer(k, k)
                else:
                    P = P - np.outer(k, u)
                dx += k * v
            P = 0.5 * (P + P.T)
            if not np.all(np.isfinite(P)) or np.any(np.diag(P) <= 0):
                P = self._prior()
                st |= _COV_RESET
            self._P = P
            qn = quat_multiply(self._q, quat_from_rotvec(*dx[:3]))
            nq = 1.0 / math.sqrt(sum(c * c for c in qn))
            qn = tuple(c * nq for c in qn)
            self._q = qn if qn[0] >= 0 else tuple(-c for c in qn)
            if self.gyro_bias:
                b = self._b
                self._b = (b[0] + dx[3], b[1] + dx[4], b[2] + dx[5])
        self._e = quat_to_euler(self._q)
        return st

    def _rest_update(self, au, an):
        g = self._g_raw
        self._g_raw = None
        acc = None if au is None else (au[0] * an, au[1] * an, au[2] * an)
        was = self._at_rest
        self._at_rest = self.rest.update(g, acc, self._dt)
        if not self._at_rest:
            if was and self.rest_bias_std > 0.0:
                # leaving rest: the bias at rest stands for the bias in motion only to within
                # rest_bias_std (scale-factor and g-sensitivity errors of a moving gyro act as a
                # bias that rest does not see); the pinned covariance is opened to it
                v = self.rest_bias_std ** 2
                for j in range(3, 6):
                    if self._P[j, j] < v:
                        self._P[j, j] = v
            return
        # at rest the true rate is zero: the raw gyro sample measures the bias directly,
        # z = b + n, H = (0 I), r = σ_g²/Δt (one sample's white noise); sequential scalar rows
        r = self.rest_gyro_noise ** 2 / self._dt
        P = self._P
        b = list(self._b)
        dx = np.zeros(self._n)
        for i in range(3):
            j = 3 + i
            u = P[:, j].copy()
            s = u[j] + r
            k = u / s
            dx += k * (g[i] - (b[i] + dx[j]))
            P = P - np.outer(k, u)
        self._P = 0.5 * (P + P.T)
        q = quat_multiply(self._q, quat_from_rotvec(*dx[:3]))
        nq = 1.0 / math.sqrt(sum(c * c for c in q))
        self._q = tuple(c * nq for c in q)
        self._b = (b[0] + dx[3], b[1] + dx[4], b[2] + dx[5])

    # ------------------------------------------------------------ state I/O
    def _get_core_state(self):
        return {"q": list(self._q), "b": list(self._b), "P": self._P.tolist(), "acc_norm": self._acc_norm,
                "dt": self._dt, "fn": None if self._fn is None else list(self._fn), "hold": self._hold,
                "ellipsoid": None if self.ellipsoid is None else self.ellipsoid.get_state(),
                "applied": list(self._applied),
                "rest": None if self.rest is None else self.rest.get_state(), "at_rest": self._at_rest,
                "g_raw": None if self._g_raw is None else list(self._g_raw), "g_hist": [list(w) for w in self._g_hist]}

    def _set_core_state(self, st):
        self._q = tuple(st["q"])
        self._e = quat_to_euler(self._q)
        self._b = tuple(st["b"])
        self._P = np.array(st["P"])
        self._acc_norm = float(st["acc_norm"])
        self._dt = float(st["dt"])
        self._fn = None if st["fn"] is None else tuple(st["fn"])
        self._hold = float(st.get("hold", 0.0))
        self._applied = tuple(float(v) for v in st.get("applied", (0.0, 0.0, 0.0)))
        self._at_rest = bool(st.get("at_rest", False))
        self._g_raw = None if st.get("g_raw") is None else tuple(st["g_raw"])
        self._g_hist = [tuple(w) for w in st.get("g_hist", [])]
        if self.rest is not None:
            if st.get("rest") is None:
                self.rest.reset()
            else:
                self.rest.set_state(st["rest"])
        if self.ellipsoid is not None:
            if st.get("ellipsoid") is None:       # a state saved without the fit: start it afresh
                self.ellipsoid.reset()
            else:
                self.ellipsoid.set_state(st["ellipsoid"])
