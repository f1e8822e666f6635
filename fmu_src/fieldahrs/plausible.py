r"""Start-up plausibility: units and wiring that the filters cannot see.

A magnetometer in Gauss or nT, a gyro in deg/s or a magnetometer axis of the wrong sign do not make
a sample invalid, and the filters run on them: FM normalises the field, so a field 100 times too
small changes nothing but the hard iron it learns. The first ``PLAUSIBLE_TIME`` seconds of samples
with usable inputs and step are therefore checked once against what the sensors must agree on,
and the likely cause is named:

1. **Gauss** — the mean raw field norm is 1/300 to 1/30 of the reference's :math:`|m_g|`
   (1 G = 100 µT);
2. **nT** — it is 300 to 3000 times :math:`|m_g|` (the magnetometer's range saturates it too);
3. **deg/s** — the gyro turns the accelerometer's direction more than 20° away from where it is
   measured at the window's end, while the same rate in deg/s turns it to within 5° of it.  A
   world-fixed vector v is seen in the body as :math:`\dot v = -\omega \times v`; the
   accelerometer is used because the magnetometer's hard iron turns with the body;
4. **gyro scale** — the gyro turns the accelerometer's direction more than 20° away while the
   measured direction stays within 5° of where it began (neither in rad/s nor in deg/s);
5. **dip sign** — the mean dip :math:`\hat m \cdot \hat d` of the raw field, with
   :math:`\hat d = -\hat a` down in the body, has the other sign than the reference's (both beyond
   0.3 in sine): one magnetometer axis is inverted or the frame is left-handed.

The outcome is kept for the whole run: ``IMPLAUSIBLE`` on every later sample when a cause was found
(:func:`plausible_cause` names it; the FMU logs it).  Nothing else changes: the filters still run on
the inputs as given.  The test is off without a reference norm (``p[_MGN] = 0``, a gate-less
filter: the paper's).  State after the guard's in the bias filter's state vector (from
:data:`PLAUSIBLE_BASE`), the reference dip's sine after the guard's parameter (at
:data:`PLAUSIBLE_PARAM_BASE`).  C twin: ``plausible.c``.
"""
from __future__ import annotations

import math

from .guard import _MGN
from .layout import PLAUSIBLE_PARAM as _PP, PLAUSIBLE_STATE as _PS
from .stale import _apart, turn_seen

__all__ = ["PLAUSIBLE_BASE", "PLAUSIBLE_STATE_SIZE", "PLAUSIBLE_PARAM_BASE", "PLAUSIBLE_PARAM_SIZE",
           "PLAUSIBLE_TIME", "CAUSES", "plausible", "plausible_params", "plausible_cause"]

#: s of usable samples looked at (at least ``PLAUSIBLE_SAMPLES`` of them)
PLAUSIBLE_TIME = 2.0
PLAUSIBLE_SAMPLES = 20
#: the likely causes, by code (0: none found)
CAUSES = ("", "magnetometer in Gauss? its field is about 1/100 of mag_ref's norm (1 G = 100 uT)",
          "magnetometer in nT? its field is about 1000 times mag_ref's norm",
          "gyro in deg/s? in rad/s it turns the accelerometer far from where it is measured, in deg/s it fits",
          "gyro scale or wiring? it turns the accelerometer by more than 20 deg while it stays put",
          "magnetometer axis of the wrong sign? the field's dip has the other sign than mag_ref's")
#: status bit (fieldahrs.base.Status)
from .status import IMPLAUSIBLE as _IMPLAUSIBLE  # noqa: E402

#: where the test's state starts in the bias filter's state vector (after the guard's)
PLAUSIBLE_BASE = _PS.base
# state (fieldahrs_layout.h's PLAUSIBLE_STATE): the time (s) and samples counted, the sums of |m̃|
# and of the dip's sine, the accelerometer's direction predicted with the rate in rad/s and in
# deg/s (3 each), its first direction (3), done (1.0), the cause found
_PT, _PN, _PM, _PD, _UA, _UD, _A0, _DONE, _CAUSE = _PS.T, _PS.N, _PS.M, _PS.D, _PS.UA, _PS.UD, _PS.A0, _PS.DONE, _PS.CAUSE
PLAUSIBLE_STATE_SIZE = _PS.size
#: where its parameter starts in the bias filter's parameter vector: the sine of the reference's dip
PLAUSIBLE_PARAM_BASE = _PP.base
_PSD = _PP.PSD
PLAUSIBLE_PARAM_SIZE = _PP.size

_DEG = math.pi / 180.0
_COS2_20 = 0.8830222215594891    # cos²(20°)
_COS2_5 = 0.9924038765061041     # cos²(5°)


def plausible_params(p, sin_dip):
    """Write the sine of the reference field's dip (its down component over its norm) into ``p``."""
    p[_PSD] = sin_dip


def plausible_cause(a) -> str:
    """The likely cause found (:data:`CAUSES`), "" if none or not decided yet."""
    return CAUSES[int(a[_CAUSE])]


def plausible(a, p, gx, gy, gz, ax, ay, az, mx, my, mz, dt, dt_max) -> int:
    """One sample (the rate as the prediction uses it, the raw fields): ``IMPLAUSIBLE`` once a cause
    was found, else 0.  Samples with a non-finite or zero vector, or a step that is not in
    (0, dt_max], are not counted."""
    if not p[_MGN] > 0.0:
        return 0
    if a[_DONE] != 0.0:
        return _IMPLAUSIBLE if a[_CAUSE] != 0.0 else 0
    na2, nm2 = ax * ax + ay * ay + az * az, mx * mx + my * my + mz * mz
    w2 = gx * gx + gy * gy + gz * gz
    if not (dt > 0.0 and dt <= dt_max and math.isfinite(w2) and na2 > 0.0 and math.isfinite(na2) and nm2 > 0.0
            and math.isfinite(nm2)):
        return 0
    na, nm = math.sqrt(na2), math.sqrt(nm2)
    if a[_PN] == 0.0:
        for k in (_UA, _UD, _A0):
            a[k], a[k + 1], a[k + 2] = ax / na, ay / na, az / na
    else:
        turn_seen(a, _UA, gx, gy, gz, dt)
        turn_seen(a, _UD, gx * _DEG, gy * _DEG, gz * _DEG, dt)
        a[_PT] += dt
    a[_PN] += 1.0
    a[_PM] += nm
    a[_PD] -= (ax * mx + ay * my + az * mz) / (na * nm)
    if a[_PT] < PLAUSIBLE_TIME or a[_PN] < PLAUSIBLE_SAMPLES:
        return 0
    a[_DONE] = 1.0
    r = a[_PM] / a[_PN] / p[_MGN]
    sd = a[_PD] / a[_PN]
    far = _apart(a[_UA], a[_UA + 1], a[_UA + 2], ax, ay, az, _COS2_20)
    if 1.0 / 300.0 <= r <= 1.0 / 30.0:
        cause = 1
    elif 300.0 <= r <= 3000.0:
        cause = 2
    elif far and not _apart(a[_UD], a[_UD + 1], a[_UD + 2], ax, ay, az, _COS2_5):
        cause = 3
    elif far and not _apart(a[_A0], a[_A0 + 1], a[_A0 + 2], ax, ay, az, _COS2_5):
        cause = 4
    elif abs(p[_PSD]) > 0.3 and abs(sd) > 0.3 and (sd > 0.0) != (p[_PSD] > 0.0):
        cause = 5
    else:
        cause = 0
    a[_CAUSE] = float(cause)
    return _IMPLAUSIBLE if cause else 0
