"""NECF (Mahony, Hamel & Pflimlin 2008): the explicit complementary filter's known answers."""
import math

import numpy as np
import pytest

import fieldahrs as fa

MAG = (40.0, 0.0, 30.0)     # no declination: the horizontal reference is body x at yaw 0


def static(n, gyro):
    return (np.tile(gyro, (n, 1)), np.tile((0.0, 0.0, -fa.GRAVITY), (n, 1)), np.tile(MAG, (n, 1)))


def test_the_gyro_bias_is_estimated_and_the_attitude_error_vanishes():
    b = (0.01, -0.02, 0.005)
    est = fa.NECF(mag_ref=MAG, x0=(0.0, 0.0, 0.0))
    r = fa.run(est, *static(60000, b), 0.01)
    np.testing.assert_allclose(est.gyro_bias, b, atol=1e-6)
    assert np.abs(r.euler[-1]).max() < 1e-5


def test_roll_error_decays_with_the_slow_root_of_s2_plus_kp_s_plus_ki():
    """Linearised about the truth, a roll error e and bias error b̃ obey ė = -b̃ - k_P e,
    b̃' = k_I e (gravity's cross product gives e, the horizontal field along body x nothing):
    s² + k_P s + k_I = 0, slow root (k_P - sqrt(k_P² - 4k_I))/2."""
    kp, ki = 0.5, 0.02
    est = fa.NECF(mag_ref=MAG, kp=kp, ki=ki, x0=(0.0, 0.0, 0.0))
    r = fa.run(est, *static(30000, (0.01, 0.0, 0.0)), 0.01)
    lam = (kp - math.sqrt(kp * kp - 4 * ki)) / 2
    e1, e2 = abs(r.euler[10000, 0]), abs(r.euler[20000, 0])
    assert math.log(e1 / e2) / 100.0 == pytest.approx(lam, rel=0.02)
