"""EKF (measured attitude, H = I): the scalar Riccati equation's closed form."""
import math

import numpy as np
import pytest

import fieldahrs as fa


def test_static_covariance_is_the_riccati_fixed_point():
    """At rest F = 0, so each angle is a random walk (q Δt per step) measured with variance r:
    P⁻ = P⁺ + qΔt, P⁺ = P⁻r/(P⁻ + r), whose fixed point is P⁻ = (a + sqrt(a² + 4ar))/2, a = qΔt."""
    q, dt, r = (1e-6, 2e-6, 5e-6), 0.01, (4e-4, 4e-4, 1e-3)
    n = 40000
    mag = (40.0, 0.0, 30.0)
    est = fa.EKF(mag_ref=mag, Q=q, r_roll=r[0], r_pitch=r[1], r_yaw=r[2], x0=(0.0, 0.0, 0.0))
    fa.run(est, np.zeros((n, 3)), np.tile((0.0, 0.0, -fa.GRAVITY), (n, 1)), np.tile(mag, (n, 1)), dt)
    for i in range(3):
        a = q[i] * dt
        pm = (a + math.sqrt(a * a + 4 * a * r[i])) / 2
        assert est.P[i, i] == pytest.approx(pm - a, rel=1e-9)
    assert np.count_nonzero(est.P - np.diag(np.diag(est.P))) == 0


def test_gain_of_a_static_update_is_p_over_p_plus_r():
    est = fa.EKF(mag_ref=(40.0, 0.0, 30.0), x0=(0.1, 0.0, 0.0))
    P0 = est.P.copy()
    est.step((0.0, 0.0, 0.0), (0.0, 0.0, -fa.GRAVITY), (40.0, 0.0, 30.0), 0.01)
    K = est.K
    pm = P0[0, 0] + 1e-6 * 0.01
    assert K[0, 0] == pytest.approx(pm / (pm + est.r[0]), rel=1e-12)
