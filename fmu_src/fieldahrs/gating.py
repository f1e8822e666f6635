r"""Innovation gating: the chi-square test of a measurement against the filter's own prediction.

A Kalman filter predicts not only a measurement but how far from it the measurement may fall:
with the innovation :math:`\nu = z - h(\hat x^-)` and its covariance :math:`S = HP^-H^T + R`,
the normalised innovation squared

.. math:: \epsilon = \nu^T S^{-1} \nu

of a consistent filter is :math:`\chi^2` distributed with as many degrees of freedom as z has
components (Bar-Shalom, Li & Kirubarajan, *Estimation with Applications to Tracking and
Navigation*, 2001, §5.4).  A sample with :math:`\epsilon` above the quantile of probability
:math:`1 - \alpha` is one the filter finds implausible at level α: a spike, a magnetometer far off
its field, the field of a stuck sensor drifting away from the rotating prediction, or — after a
gyro glitch — a filter that is itself wrong.  Such a sample is not used (``ACC_GATED``,
``MAG_GATED``).  Because the last case is the filter's fault and not the sensor's, a gate that
keeps rejecting one sensor for longer than ``gate_timeout`` seconds re-anchors the filter on the
measurement (``GATE_REANCHOR``): the Euler filters reset P to its prior and take the sample, the
§3.2 bias filter re-anchors its field state on it, keeping the bias.

The default level is :data:`GATE_ALPHA` = 1e-6 per sample for the 3-component vector
measurements, :math:`\chi^2_3(1 - 10^{-6}) = 30.66`: at 100 Hz a consistent filter would reject one
clean sample in about three hours, while a gyro glitch of 0.2 rad against an attitude known to
0.01 rad gives :math:`\epsilon \approx 400`.  The filters' R are design values, not the sensors' true
noise (larger, for margin), so on clean data :math:`\epsilon` stays far below the bound: on the
paper's simulated missions the gate never fires (``tests/test_gating.py``).

Most samples are decided without S: its eigenvalues are at least the measurement variance r, so
:math:`\epsilon \le |\nu|^2/r`, and an innovation with :math:`|\nu|^2 \le` bound·r is inside the
gate (:func:`gate_clear`); S and its inverse are formed only for the longer ones.

Two errors the filters' models leave out are added to the gates' S (not to the updates, which
stay the paper's): the §3.2 bias filter's own uncertainty, tr(B)/|m_g|² (rad²), in the Euler filters'
gates — the compensated field is that uncertain, and a state corrected with it carries such an
error, while the bias filter converges — and the magnetometer's timing: a field sample taken
``gate_sync`` seconds (:data:`GATE_SYNC`, 20 ms: one period of a 50 Hz magnetometer, whose sample is
up to that old against the gyro's) before or after the gyro's has turned by |ω|·τ, a variance
(|ω|τ)² of its direction and (|ω|τ|m̃|)² µT² of the raw field, counted only as far as the raw field
did change since the previous sample (:func:`sync_variance`).  Without it, real recordings with
fast rotation (BROAD trial 06, up to 16 rad/s; its magnetometer lags the gyro by 10-14 ms) had 18 %
of their samples rejected.
"""
from __future__ import annotations

import math

from .trig import erfc, exp


__all__ = ["GATE_ALPHA", "GATE_TIMEOUT", "GATE_SYNC", "sync_variance", "rows_nis", "chi2_cdf", "chi2_sf", "chi2_quantile", "inverse_sym3", "nis3", "innovation_cov3",
           "gate_bound", "gate_clear", "gate_rejects3", "INNOV_TAU", "innovation_alpha", "innovation_variance"]

# status bits (fieldahrs.base.Status)
from .status import ACC_GATED as _ACC_GATED, GATE_REANCHOR as _REANCHOR, MAG_GATED as _MAG_GATED  # noqa: E402

#: default false-alarm probability per sample of the chi-square gates
GATE_ALPHA = 1e-6
#: default time (s) a gate may keep rejecting one sensor before the filter re-anchors on it
GATE_TIMEOUT = 2.0
#: default uncertainty (s) of the magnetometer's sample time against the gyro's
GATE_SYNC = 0.02
#: time constant (s) of the low-pass of the innovations whose size the reported std adds
INNOV_TAU = 2.0


def innovation_alpha(dt):
    r"""The gain :math:`\alpha = \Delta t/(\tau + \Delta t)`, τ = :data:`INNOV_TAU`, of the
    innovations' low-pass: a filter low-passes each sensor's innovation ν (unit-vector components
    or angles, ~ rad) with :func:`~fieldahrs.linalg.lowpass3` on the samples that sensor corrects
    it with, and keeps it on the others."""
    return dt / (INNOV_TAU + dt)


def innovation_variance(xs, o, h2):
    r"""e², the larger of the squared norms of the two low-passed innovations, ``xs[o:o+3]`` (the
    accelerometer's) and ``xs[o+3:o+6]`` (the field's) divided by ``h2``: what the filters add to
    P's diagonal in the std they report, :math:`\sqrt{P_{ii} + e^2}`.

    Each is an angle: a tilt error δ turns the unit specific force by δ, but a heading error δ
    turns the unit field only by :math:`\delta\,|m_{g,h}|/|m_g|`, its horizontal part (0.62 δ in
    the paper's field, 0.45 δ at a dip of 63°), so ``h2`` is :math:`(|m_{g,h}|/|m_g|)^2` for
    rows of the whole field's direction and 1 for those of its horizontal direction (eqs. 46-49).
    (A tilt error about the horizontal axis across the field is then overstated by that factor;
    the accelerometer sees it as it is.)  At a magnetic pole (``h2`` = 0) the heading is not
    observable from the field: e² is then the field's innovation unscaled, and P alone speaks.

    Noise averages out of the low-pass; what stays is an attitude error the filter has not
    explained — a gyro bias it has not learned (FM has no gyro-bias state: its heading then lags
    by bias × its correction time), a field it is pulled by — so the std covers an error P does not
    see, and shrinks only as the sensors agree again.  It cannot cover an error the sensors do not
    reveal: a world field that turns slowly is followed, its innovations stay small."""
    ea = xs[o] * xs[o] + xs[o + 1] * xs[o + 1] + xs[o + 2] * xs[o + 2]
    em = xs[o + 3] * xs[o + 3] + xs[o + 4] * xs[o + 4] + xs[o + 5] * xs[o + 5]
    if h2 > 0.0:
        em = em / h2
    return ea if ea > em else em


def chi2_cdf(x: float, dof: int) -> float:
    r"""The :math:`\chi^2` distribution function for 1, 2 or 3 degrees of freedom (closed forms:
    :math:`\mathrm{erf}\sqrt{x/2}`, :math:`1 - e^{-x/2}`,
    :math:`\mathrm{erf}\sqrt{x/2} - \sqrt{2x/\pi}\,e^{-x/2}`)."""
    if x <= 0.0:
        return 0.0
    if dof == 1:
        return math.erf(math.sqrt(0.5 * x))
    if dof == 2:
        return -math.expm1(-0.5 * x)
    if dof == 3:
        return math.erf(math.sqrt(0.5 * x)) - math.sqrt(2.0 * x / math.pi) * math.exp(-0.5 * x)
    raise ValueError(f"chi2_cdf: dof must be 1, 2 or 3, got {dof}")


def chi2_sf(x: float, dof: int) -> float:
    """1 - :func:`chi2_cdf`, computed directly (accurate far in the tail)."""
    if x <= 0.0:
        return 1.0
    if dof == 1:
        return erfc(math.sqrt(0.5 * x))
    if dof == 2:
        return exp(-0.5 * x)
    if dof == 3:
        return erfc(math.sqrt(0.5 * x)) + math.sqrt(2.0 * x / math.pi) * exp(-0.5 * x)
    raise ValueError(f"chi2_sf: dof must be 1, 2 or 3, got {dof}")


def _bisect(below) -> float:
    """The smallest x > 0 that is not ``below(x)`` (a monotone predicate), to the last bit:
    doubling up from 1, then halving the bracket."""
    lo, hi = 0.0, 1.0
    while below(hi):
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if below(mid):
            lo = mid
        else:
            hi = mid
    return hi


def chi2_quantile(p: float, dof: int) -> float:
    """The x with :func:`chi2_cdf` (x, dof) = p (bisection to the last bit on the distribution
    function, or on :func:`chi2_sf` in the upper tail; 0 < p < 1)."""
    if not 0.0 < p < 1.0:
        raise ValueError(f"chi2_quantile: p must be in (0, 1), got {p}")
    if p > 0.5:
        return _upper_quantile(1.0 - p, dof)
    return _bisect(lambda x: chi2_cdf(x, dof) < p)


def _upper_quantile(alpha: float, dof: int) -> float:
    """The x with :func:`chi2_sf` (x, dof) = alpha, without forming 1 - alpha (the C twin is
    ``fa_gate_bound`` in fmu_src/native/fieldahrs_params.c)."""
    return _bisect(lambda x: chi2_sf(x, dof) > alpha)


def gate_bound(alpha, dof: int = 3) -> float:
    """The gate's bound on the normalised innovation squared for level ``alpha`` (False, None or
    0: no gate, ``inf``).

    Examples
    --------
    >>> round(gate_bound(1e-6), 3), gate_bound(False)
    (30.665, inf)
    >>> round(gate_bound(0.01, dof=1), 4)        # the familiar 2.576 sigma, squared
    6.6349
    """
    if alpha is None or alpha is False or alpha == 0:
        return math.inf
    a = float(alpha)
    if not 0.0 < a < 1.0:
        raise ValueError(f"gate level must be a probability in (0, 1) (or 0 / False for no gate), got {alpha!r}")
    return _upper_quantile(a, dof)


def gate_clear(e2, r, bound):
    r"""Whether a sample is inside a gate on its innovation's length alone: :math:`|\nu|^2 \le`
    ``bound`` · r, ``e2`` = :math:`|\nu|^2`.

    Every gate here tests :math:`\nu^T S^{-1}\nu` with :math:`S = HPH^T + D`, P a covariance
    (positive semidefinite) and D diagonal with no entry below r, so every eigenvalue of S is at
    least r and :math:`\nu^T S^{-1}\nu \le |\nu|^2/r`: a sample with :math:`|\nu|^2 \le` bound·r
    is inside the gate and its S need not be formed.  That is most samples of a consistent
    filter: with the default bound 30.66 (:data:`GATE_ALPHA`) and FM's :math:`r_a` = 4e-4, every
    innovation of the unit gravity direction below 0.11.  False only says that the full test
    (:func:`nis3`) decides.  A NaN r or ``e2`` gives False.

    Examples
    --------
    >>> gate_clear(0.01, 4e-4, 30.66), gate_clear(0.02, 4e-4, 30.66)
    (True, False)
    """
    return e2 <= bound * r


def inverse_sym3(P):
    """Inverse of a symmetric 3x3 matrix given as its upper triangle, by cofactors."""
    p00, p01, p02, p11, p12, p22 = P
    c00, c01, c02 = p11 * p22 - p12 * p12, p02 * p12 - p01 * p22, p01 * p12 - p02 * p11
    c11, c12, c22 = p00 * p22 - p02 * p02, p01 * p02 - p00 * p12, p00 * p11 - p01 * p01
    det = p00 * c00 + p01 * c01 + p02 * c02
    idet = 1.0 / det if det != 0.0 else math.inf     # singular: inf/NaN, which the callers' guards catch
    return c00 * idet, c01 * idet, c02 * idet, c11 * idet, c12 * idet, c22 * idet


def nis3(S, v0, v1, v2):
    r"""Normalised innovation squared :math:`\nu^T S^{-1}\nu` of a 3-vector innovation, S given as
    its upper triangle (symmetric positive definite)."""
    i00, i01, i02, i11, i12, i22 = inverse_sym3(S)
    return (v0 * (i00 * v0 + i01 * v1 + i02 * v2) + v1 * (i01 * v0 + i11 * v1 + i12 * v2)
            + v2 * (i02 * v0 + i12 * v1 + i22 * v2))


def rows_nis(P, rows, extra):
    r"""Normalised innovation squared of a group of 1-3 scalar measurement rows ``(ν, H0, H1, H2, r)``
    (the rows of :func:`fieldahrs.euler.sequential_update`), :math:`\nu^T S^{-1}\nu` with
    :math:`S = H P H^T + \mathrm{diag}(r_j + \text{extra})`, P as its upper triangle; plain
    arithmetic (the Euler-difference filters call it every sample)."""
    p00, p01, p02, p11, p12, p22 = P

    def pu(h0, h1, h2):                      # P h
        return p00 * h0 + p01 * h1 + p02 * h2, p01 * h0 + p11 * h1 + p12 * h2, p02 * h0 + p12 * h1 + p22 * h2

    n0, a0, a1, a2, r0 = rows[0]
    u0, u1, u2 = pu(a0, a1, a2)
    s00 = a0 * u0 + a1 * u1 + a2 * u2 + r0 + extra
    if len(rows) == 1:
        return n0 * n0 / s00
    n1, b0, b1, b2, r1 = rows[1]
    v0, v1, v2 = pu(b0, b1, b2)
    s01 = a0 * v0 + a1 * v1 + a2 * v2
    s11 = b0 * v0 + b1 * v1 + b2 * v2 + r1 + extra
    if len(rows) == 2:
        return (s11 * n0 * n0 - 2.0 * s01 * n0 * n1 + s00 * n1 * n1) / (s00 * s11 - s01 * s01)
    n2, c0, c1, c2, r2 = rows[2]
    w0, w1, w2 = pu(c0, c1, c2)
    return nis3((s00, s01, a0 * w0 + a1 * w1 + a2 * w2, s11, b0 * w0 + b1 * w1 + b2 * w2,
                 c0 * w0 + c1 * w1 + c2 * w2 + r2 + extra), n0, n1, n2)


def innovation_cov3(P, H, r):
    r"""Upper triangle of :math:`S = H P H^T + r I` for three measurement rows ``H`` (3-tuples)
    and P given as its upper triangle."""
    p00, p01, p02, p11, p12, p22 = P
    (h00, h01, h02), (h10, h11, h12), (h20, h21, h22) = H
    u00, u01, u02 = p00 * h00 + p01 * h01 + p02 * h02, p01 * h00 + p11 * h01 + p12 * h02, p02 * h00 + p12 * h01 + p22 * h02
    u10, u11, u12 = p00 * h10 + p01 * h11 + p02 * h12, p01 * h10 + p11 * h11 + p12 * h12, p02 * h10 + p12 * h11 + p22 * h12
    u20, u21, u22 = p00 * h20 + p01 * h21 + p02 * h22, p01 * h20 + p11 * h21 + p12 * h22, p02 * h20 + p12 * h21 + p22 * h22
    return (h00 * u00 + h01 * u01 + h02 * u02 + r, h00 * u10 + h01 * u11 + h02 * u12, h00 * u20 + h01 * u21 + h02 * u22,
            h10 * u10 + h11 * u11 + h12 * u12 + r, h10 * u20 + h11 * u21 + h12 * u22,
            h20 * u20 + h21 * u21 + h22 * u22 + r)


def gate_rejects3(P, H, r, v0, v1, v2, bound):
    r"""Whether a finite gate ``bound`` rejects the innovation ν = (v0, v1, v2) of three rows ``H``:
    :math:`\nu^T S^{-1}\nu` not ≤ bound, :math:`S = HPH^T + rI` (:func:`innovation_cov3`, P as its
    upper triangle), S formed only where :func:`gate_clear` does not decide."""
    if not bound < math.inf or gate_clear(v0 * v0 + v1 * v1 + v2 * v2, r, bound):
        return False
    return not nis3(innovation_cov3(P, H, r), v0, v1, v2) <= bound


def sync_variance(sync2, gx, gy, gz, mx, my, mz, dm2, dt):
    """(|ω| τ |m|)²: the variance (µT² per axis) a timing uncertainty τ (``sync2`` = τ²) between a
    field sample m and the rate ω gives the field's prediction — counting only the turn that the
    magnetometer saw as well: |ω|²|m|² is capped by the squared change of the raw field since the
    previous sample over dt, ``dm2``/dt² (so a gyro glitch, which the field does not follow, and a
    field spike, which the gyro does not, get no allowance)."""
    if not dt > 0.0:
        return 0.0
    w2m2 = (gx * gx + gy * gy + gz * gz) * (mx * mx + my * my + mz * mz)
    dt2 = dt * dt
    if dt2 == 0.0:         # dt below 1.5e-162: the cap is beyond every float (in IEEE arithmetic inf, or NaN
        return sync2 * w2m2    # for dm2 = 0, either way min gives w2m2; Python would raise ZeroDivisionError)
    return sync2 * min(w2m2, dm2 / dt2)
