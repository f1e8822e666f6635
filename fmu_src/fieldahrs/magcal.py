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
:math:`\frac1N\sum h h^T` above ``min_excitation`` (checked until it first holds; information
only grows) — and only while the quadric is an ellipsoid that is nearly a sphere (Q positive
definite, its largest over its smallest eigenvalue below ``max_ratio``²) — and only once it has
settled: from then on the fit's centre is compared, every ``warm_time`` seconds of samples, with
the one of ``warm_time`` earlier, and it is accepted (latched) the first time the two differ by at
most ``max_drift`` times the field's norm (1 %: about 0.4 µT in 44 µT, half a degree of heading).

* A laboratory's or a hull's field is not quite uniform, nor a magnetometer's norm quite constant
  while it turns fast, so the residuals are correlated over seconds: the RLS covariance then says
  the centre is known to 0.1 µT while it is 2 µT off, and still moving.  The centre's own drift
  is the measure of its uncertainty that does not assume white residuals; until it is small the
  §3.2 filter alone gives the hard iron.

* Turning about one body axis only traces a circle, which many quadrics fit: the prior then
  decides the centre, and it is wrong by a good part of the bias.  There the smallest eigenvalue
  stays at the noise's level, about :math:`\sigma^2/4` for a noise σ relative to the field's
  norm (1e-5 at 0.3 µT in 44 µT); the default 1e-3 refuses such data up to 2.8 µT of noise.
* Data that do not fit an ellipsoid (a magnet so close that the field is not uniform over the
  sensor) fail the near-sphere test.

In both cases the fit reports no centre (the degraded mode: FMQ then relies on the §3.2 filter
alone).  Once the fit has a centre, samples far off its ellipsoid (``residual_gate``; the
residual :math:`1 - h^Tx` is about twice the relative departure of the norm) are left out, so a
magnet passing by does not move the centre for good; a hard iron that changes for good (a
magnet fixed to the vehicle later) is then left to the §3.2 filter, which FMQ lets override the
centre.
"""
from __future__ import annotations

import math

from . import _numpy_on_demand
from .layout import ELLIPSOID_PARAM as _EPB, ELLIPSOID_STATE as _ESB, SIZES
from .base import _positive
from .linalg import ldlt_pd, ldlt_solve, sym3_eigvals
from .native import vector as state_vector

np = _numpy_on_demand(globals())   # numpy at its first use (fieldahrs._NumpyOnDemand)

__all__ = ["EllipsoidFit", "quadric_row", "rls_update", "quadric_centre", "ellipsoid_reset", "ellipsoid_update",
           "ELLIPSOID_STATE_SIZE", "ELLIPSOID_PARAM_SIZE"]


_SPHERE = (1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

# state vector (fieldahrs_layout.h's ELLIPSOID_STATE): x (9), P (9x9 row major), has-scale flag, scale,
# time, centre-accepted flag, the fit's centre (µT, 3), S (9x9 row major), n, excited flag, rejected
# count, the fit's own centre flag, its centre at the last drift check (µT, 3), that check's time (0: none yet; a
# sample's time is > 0), settled flag (latched)
(_EX, _EP, _EHAS_SCALE, _ESCALE, _ETIME, _EHAS_C, _EC, _ES, _EN, _EEXC, _EREJ, _EFIT, _ECK, _ETCK,
 _ESETTLED) = _ESB.offsets("X", "P", "HAS_SCALE", "SCALE", "TIME", "HAS_C", "C", "S", "N", "EXC", "REJ", "FIT", "CK",
                           "TCK", "SETTLED")
ELLIPSOID_STATE_SIZE = SIZES["ELLIPSOID_STATE_SIZE"]
# parameter vector: prior², min_rate, warm_time, max_ratio², min_excitation, residual_gate, max_drift²
_EPRIOR2, _EMINRATE, _EWARM, _ERATIO2, _EMINEXC, _ERESGATE, _EDRIFT2 = _EPB.offsets(
    "PRIOR2", "MINRATE", "WARM", "RATIO2", "MINEXC", "RESGATE", "DRIFT2")
ELLIPSOID_PARAM_SIZE = SIZES["ELLIPSOID_PARAM_SIZE"]


def quadric_row(ux, uy, uz):
    """h(u): the regressor of the quadric :math:`h(u)^T x = 1` at a normalised sample u (9 floats)."""
    return (ux * ux, uy * uy, uz * uz, 2.0 * ux * uy, 2.0 * ux * uz, 2.0 * uy * uz, 2.0 * ux, 2.0 * uy, 2.0 * uz)


def _rls_row(s, h, y):
    r"""One RLS step on the state vector ``s`` in place (x at ``_EX``, P at ``_EP``):
    :math:`u = Ph`, :math:`k = u/(1 + h^Tu)`, :math:`x \leftarrow x + k(y - h^Tx)`,
    :math:`P \leftarrow P - ku^T`, then :math:`P \leftarrow (P + P^T)/2`; every sum in index order."""
    u = [0.0] * 9
    for i in range(9):
        acc = 0.0
        for j in range(9):
            acc += s[_EP + 9 * i + j] * h[j]
        u[i] = acc
    hu = 0.0
    hx = 0.0
    for i in range(9):
        hu += h[i] * u[i]
        hx += h[i] * s[_EX + i]
    den = 1.0 + hu
    e = y - hx
    k = [0.0] * 9
    for i in range(9):
        k[i] = u[i] / den
        s[_EX + i] = s[_EX + i] + k[i] * e
    # P - k u^T and its symmetrisation in one pass: v_ij = ((P_ij - k_i u_j) + (P_ji - k_j u_i))/2
    for i in range(9):
        s[_EP + 10 * i] = s[_EP + 10 * i] - k[i] * u[i]
        for j in range(i + 1, 9):
            v = 0.5 * ((s[_EP + 9 * i + j] - k[i] * u[j]) + (s[_EP + 9 * j + i] - k[j] * u[i]))
            s[_EP + 9 * i + j] = v
            s[_EP + 9 * j + i] = v


def rls_update(x, P, h, y=1.0):
    """One recursive-least-squares step for :math:`h^T x = y` (unit noise, no forgetting), on arrays
    (:func:`_rls_row`, the kernel's step).  Returns the new (x, P) as arrays; the inputs are not changed."""
    s = [0.0] * ELLIPSOID_STATE_SIZE
    s[_EX:_EX + 9] = [float(v) for v in np.ravel(x)]
    s[_EP:_EP + 81] = [float(v) for v in np.ravel(P)]
    _rls_row(s, [float(v) for v in np.ravel(h)], float(y))
    return np.array(s[_EX:_EX + 9]), np.array(s[_EP:_EP + 81]).reshape(9, 9)


def _near_sphere(q00, q01, q02, q11, q12, q22, ratio2):
    r"""Whether the symmetric Q (upper triangle) is positive definite with
    :math:`\lambda_{max} < \lambda_{min}\,` ``ratio2``.  Decided by Gershgorin's discs where they
    suffice (every eigenvalue lies in some :math:`[q_{ii} - R_i, q_{ii} + R_i]`,
    :math:`R_i = \sum_{j \ne i}|q_{ij}|`: with lo the smallest left end and hi the largest right
    end, lo > 0 and hi < lo ratio2 prove it; a near-sphere's Q is nearly diagonal, so this is the
    common case), by the eigenvalues (:func:`~fieldahrs.linalg.sym3_eigvals`) otherwise."""
    a01, a02, a12 = abs(q01), abs(q02), abs(q12)
    l0, l1, l2 = q00 - (a01 + a02), q11 - (a01 + a12), q22 - (a02 + a12)
    h0, h1, h2 = q00 + (a01 + a02), q11 + (a01 + a12), q22 + (a02 + a12)
    lo = l0 if l0 < l1 else l1
    lo = lo if lo < l2 else l2
    hi = h0 if h0 > h1 else h1
    hi = hi if hi > h2 else h2
    if lo > 0.0 and hi < lo * ratio2:
        return True
    w = sym3_eigvals(q00, q01, q02, q11, q12, q22)
    return w[0] > 0.0 and w[2] < w[0] * ratio2


def _centre(x0, x1, x2, x3, x4, x5, x6, x7, x8, ratio2):
    """:func:`quadric_centre` on the nine coefficients; ``(ok, cx, cy, cz)``."""
    if not _near_sphere(x0, x3, x4, x1, x5, x2, ratio2):
        return False, 0.0, 0.0, 0.0
    c = ldlt_solve([x0, x3, x4, x3, x1, x5, x4, x5, x2], 3, [x6, x7, x8])
    if c is None:
        return False, 0.0, 0.0, 0.0
    return True, -c[0], -c[1], -c[2]


def quadric_centre(x, max_ratio):
    r"""Centre (normalised units) of the quadric x if it is an ellipsoid whose axes differ by less
    than ``max_ratio``; otherwise None.

    The 3x3 matrix Q of the quadratic coefficients must be positive definite with its eigenvalues
    within ``max_ratio``² of each other (:func:`_near_sphere`: Gershgorin's discs, else Jacobi); the
    centre is :math:`-Q^{-1}(x_7, x_8, x_9)` (:func:`~fieldahrs.linalg.ldlt_solve`)."""
    ok, cx, cy, cz = _centre(*(float(v) for v in x[:9]), max_ratio * max_ratio)
    return np.array((cx, cy, cz)) if ok else None


def ellipsoid_reset(s, p):
    """The prior: a sphere of radius ``scale`` at the origin, :math:`P = \\sigma_0^2 I`, nothing seen."""
    for i in range(ELLIPSOID_STATE_SIZE):
        s[i] = 0.0
    for i in range(9):
        s[_EX + i] = _SPHERE[i]
        s[_EP + 10 * i] = p[_EPRIOR2]


def ellipsoid_update(s, p, gx, gy, gz, mx, my, mz, dt):
    r"""Take one sample (rad/s, µT, s) into the fit's state vector ``s``; returns whether a centre
    is accepted (``s[_EC:_EC + 3]``, µT).

    Non-finite or zero vectors, and samples taken while the sensor does not turn (
    :math:`|\omega| \le` ``min_rate``), are left out; once the fit has a centre (settled or not),
    so is a sample whose residual :math:`|1 - h^Tx|` exceeds ``residual_gate`` (counted).  The
    centre is accepted while the fit has one and it has settled (:func:`ellipsoid_settle`).  Until ``excited``
    latches, :math:`S \mathrel{+}= hh^T` and, after ``warm_time``, the excitation test: the smallest
    eigenvalue of S/n above ``min_excitation``, decided exactly by the :math:`LDL^T` of
    :math:`S/n - t I` (:func:`~fieldahrs.linalg.ldlt_pd`)."""
    n = math.sqrt(mx * mx + my * my + mz * mz)
    w = math.sqrt(gx * gx + gy * gy + gz * gz)
    if not (math.isfinite(n) and n > 0.0 and math.isfinite(w) and w > p[_EMINRATE]
            and math.isfinite(dt) and dt > 0.0):
        return s[_EHAS_C] != 0.0
    if s[_EHAS_SCALE] == 0.0:
        s[_EHAS_SCALE], s[_ESCALE] = 1.0, n
    sc = s[_ESCALE]
    h = quadric_row(mx / sc, my / sc, mz / sc)
    if s[_EFIT] != 0.0:
        hx = 0.0
        for i in range(9):
            hx += h[i] * s[_EX + i]
        if abs(1.0 - hx) > p[_ERESGATE]:
            s[_EREJ] += 1.0          # off the fitted ellipsoid: a disturbance, not shape
            return s[_EHAS_C] != 0.0
    _rls_row(s, h, 1.0)
    s[_ETIME] += dt
    if s[_EEXC] == 0.0:              # S is needed only until the test first holds
        for i in range(9):
            for j in range(9):
                s[_ES + 9 * i + j] = s[_ES + 9 * i + j] + h[i] * h[j]
        s[_EN] += 1.0
        if s[_ETIME] >= p[_EWARM]:
            cnt = s[_EN]
            A = [s[_ES + i] / cnt for i in range(81)]
            s[_EEXC] = 1.0 if ldlt_pd(A, 9, p[_EMINEXC]) else 0.0
    if s[_EEXC] != 0.0:
        x = _EX
        ok, cx, cy, cz = _centre(s[x], s[x + 1], s[x + 2], s[x + 3], s[x + 4], s[x + 5], s[x + 6], s[x + 7], s[x + 8],
                                 p[_ERATIO2])
        cx, cy, cz = cx * sc, cy * sc, cz * sc
        if ok and math.isfinite(cx) and math.isfinite(cy) and math.isfinite(cz):
            s[_EFIT], s[_EC], s[_EC + 1], s[_EC + 2] = 1.0, cx, cy, cz
            ellipsoid_settle(s, p, cx, cy, cz)
        else:
            s[_EFIT] = 0.0
        s[_EHAS_C] = s[_EFIT] if s[_ESETTLED] != 0.0 else 0.0
    return s[_EHAS_C] != 0.0


def ellipsoid_settle(s, p, cx, cy, cz):
    r"""The drift test on the fit's centre c (µT): the first centre is the first checkpoint; once
    ``warm_time`` seconds of samples have passed since the last one, c is compared with it and
    becomes the next; a drift :math:`|c - c_k| \le` ``max_drift``·scale latches "settled"
    (``s[_ESETTLED]``).  ``max_drift`` = inf settles at the first centre (no test)."""
    if s[_ESETTLED] != 0.0:
        return
    if s[_ETCK] == 0.0:
        s[_ECK], s[_ECK + 1], s[_ECK + 2], s[_ETCK] = cx, cy, cz, s[_ETIME]
        if p[_EDRIFT2] == math.inf:      # no drift test: the first centre is accepted
            s[_ESETTLED] = 1.0
        return
    if s[_ETIME] - s[_ETCK] < p[_EWARM]:
        return
    dx, dy, dz = cx - s[_ECK], cy - s[_ECK + 1], cz - s[_ECK + 2]
    sc = s[_ESCALE]
    if dx * dx + dy * dy + dz * dz <= p[_EDRIFT2] * (sc * sc):
        s[_ESETTLED] = 1.0
    s[_ECK], s[_ECK + 1], s[_ECK + 2], s[_ETCK] = cx, cy, cz, s[_ETIME]


# the compiled path of EllipsoidFit.update: the C kernel where it is built (the same floats)
from . import native as _native  # noqa: E402

_c_ellipsoid_update = _native.ellipsoid_update if _native.AVAILABLE else ellipsoid_update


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
        The smallest eigenvalue of the samples' mean information :math:`\frac1N\sum hh^T` must
        exceed this.
    residual_gate : float
        Once a centre is accepted, a sample whose residual :math:`|1 - h^Tx|` exceeds this is left
        out (0.1: the field's norm about 5 % off the ellipsoid, as a magnet passing by makes it).
        It assumes a near-sphere: with ``max_ratio`` raised for a sensor far from one, the early,
        prior-pulled fit would refuse good data; ``math.inf`` switches it off.
    max_drift : float
        The centre is accepted once it moved by at most this times the field's norm over
        ``warm_time`` seconds of samples (0.01), so not before twice ``warm_time``; ``math.inf``
        accepts the first centre (after ``warm_time``, without the test).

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
    fitted : tuple or None
        The fit's centre (µT), settled or not; None while the quadric is no near-sphere.
    settled : bool
        Whether the centre's drift test has held (latched).

    The state lives in one float vector (:data:`ELLIPSOID_STATE_SIZE`, layout in
    ``fieldahrs_kernel.h``), the parameters in another (:meth:`_params`), on which
    :func:`ellipsoid_update` (and its C twin inside FMQ's step, ``fmu_src/native/magcal.c``) work.
    """

    #: each parameter and what :func:`~fieldahrs.checks._positive` allows of it (zero, infinity)
    _CHECKS = {"prior": {}, "min_rate": {"allow_zero": True}, "warm_time": {"allow_zero": True},
               "max_ratio": {}, "min_excitation": {"allow_zero": True}, "residual_gate": {"allow_inf": True},
               "max_drift": {"allow_inf": True}}
    _PARAMS = frozenset(_CHECKS)

    def __init__(self, prior: float = 0.1, min_rate: float = 0.05, warm_time: float = 10.0,
                 max_ratio: float = 1.2, min_excitation: float = 1e-3, residual_gate: float = 0.1,
                 max_drift: float = 0.01):
        self._p = None
        self.prior, self.min_rate, self.warm_time, self.max_ratio = prior, min_rate, warm_time, max_ratio
        self.min_excitation, self.residual_gate, self.max_drift = min_excitation, residual_gate, max_drift
        self._s = state_vector([0.0] * ELLIPSOID_STATE_SIZE)
        self.reset()

    def __setattr__(self, name, value):
        """A parameter is checked whenever it is set (a refused value is a ValueError and the one in
        use is kept); the parameter vector is rebuilt at its next use."""
        if name in EllipsoidFit._CHECKS:
            value = _positive(name, value, **EllipsoidFit._CHECKS[name])
            if name == "max_ratio" and value < 1.0:
                raise ValueError(f"max_ratio must be >= 1, got {value!r}")
            if name == "max_drift" and not value * value > 0.0:
                raise ValueError(f"max_drift is too small to square, got {value!r}")
        object.__setattr__(self, name, value)
        if name in EllipsoidFit._PARAMS:
            object.__setattr__(self, "_p", None)

    def _params(self):
        """The parameter vector of :func:`ellipsoid_update` (rebuilt after a parameter changed)."""
        p = self._p
        if p is None:
            p = state_vector([self.prior * self.prior, self.min_rate, self.warm_time, self.max_ratio * self.max_ratio,
                        self.min_excitation, self.residual_gate, self.max_drift * self.max_drift])
            object.__setattr__(self, "_p", p)
        return p

    def reset(self):
        ellipsoid_reset(self._s, self._params())

    # ------------------------------------------------------------ views of the state vector
    @property
    def x(self) -> np.ndarray:
        return np.array(self._s[_EX:_EX + 9], dtype=float)

    @property
    def P(self) -> np.ndarray:
        return np.array(self._s[_EP:_EP + 81], dtype=float).reshape(9, 9)

    @property
    def S(self) -> np.ndarray:
        return np.array(self._s[_ES:_ES + 81], dtype=float).reshape(9, 9)

    @property
    def n(self) -> int:
        return int(self._s[_EN])

    @property
    def scale(self):
        return float(self._s[_ESCALE]) if self._s[_EHAS_SCALE] != 0.0 else None

    @property
    def time(self) -> float:
        return float(self._s[_ETIME])

    @property
    def excited(self) -> bool:
        return bool(self._s[_EEXC] != 0.0)

    @property
    def rejected(self) -> int:
        return int(self._s[_EREJ])

    @property
    def fitted(self):
        s = self._s
        return (float(s[_EC]), float(s[_EC + 1]), float(s[_EC + 2])) if s[_EFIT] != 0.0 else None

    @property
    def settled(self) -> bool:
        return bool(self._s[_ESETTLED] != 0.0)

    @property
    def _c(self):
        s = self._s
        return (float(s[_EC]), float(s[_EC + 1]), float(s[_EC + 2])) if s[_EHAS_C] != 0.0 else None

    @property
    def centre(self):
        """Hard-iron estimate (µT, body frame) once accepted, else None."""
        c = self._c
        return None if c is None else np.array(c)

    def update(self, gyro, mag, dt):
        """Take one sample (rad/s, µT, s) (:func:`ellipsoid_update`).  Non-finite or zero vectors, and
        samples taken while the sensor does not turn, are left out.  Returns the accepted centre
        (tuple, µT) or None."""
        gx, gy, gz = gyro
        mx, my, mz = mag
        _c_ellipsoid_update(self._s, self._params(), float(gx), float(gy), float(gz), float(mx), float(my), float(mz),
                         float(dt))
        return self._c

    # ------------------------------------------------------------ state I/O
    def get_state(self) -> dict:
        return {"x": self.x.tolist(), "P": self.P.tolist(), "scale": self.scale, "time": self.time,
                "c": None if self._c is None else list(self._c), "S": self.S.tolist(), "n": self.n,
                "excited": self.excited, "rejected": self.rejected,
                "fitted": None if self.fitted is None else list(self.fitted),
                "checkpoint": list(self._s[_ECK:_ECK + 3]), "checkpoint_time": float(self._s[_ETCK]),
                "settled": self.settled}

    def set_state(self, st: dict):
        x = np.array(st["x"], dtype=float)
        P = np.array(st["P"], dtype=float)
        S = np.array(st["S"], dtype=float)
        if x.shape != (9,) or P.shape != (9, 9) or S.shape != (9, 9):
            raise ValueError("ellipsoid-fit state has the wrong shape")
        c = None if st["c"] is None else tuple(float(v) for v in st["c"])
        f = None if st["fitted"] is None else tuple(float(v) for v in st["fitted"])
        ck = tuple(float(v) for v in st["checkpoint"])
        if (c is not None and len(c) != 3) or (f is not None and len(f) != 3) or len(ck) != 3:
            raise ValueError("ellipsoid-fit centre must have 3 components")
        if c is not None and (f is None or f != c or not st["settled"]):
            raise ValueError("ellipsoid-fit state: an accepted centre is the settled fit's centre")
        v = [0.0] * ELLIPSOID_STATE_SIZE
        v[_EX:_EX + 9] = x.tolist()
        v[_EP:_EP + 81] = P.ravel().tolist()
        v[_ES:_ES + 81] = S.ravel().tolist()
        v[_EN] = float(int(st["n"]))
        v[_EEXC] = 1.0 if st["excited"] else 0.0
        v[_EREJ] = float(int(st["rejected"]))
        if st["scale"] is not None:
            v[_EHAS_SCALE], v[_ESCALE] = 1.0, float(st["scale"])
        v[_ETIME] = float(st["time"])
        if f is not None:
            v[_EFIT], v[_EC], v[_EC + 1], v[_EC + 2] = 1.0, f[0], f[1], f[2]
        v[_EHAS_C] = 1.0 if c is not None else 0.0
        v[_ECK:_ECK + 3] = list(ck)
        v[_ETCK] = float(st["checkpoint_time"])
        v[_ESETTLED] = 1.0 if st["settled"] else 0.0
        self._s[:] = v
