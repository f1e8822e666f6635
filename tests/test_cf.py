"""CF: the complementary filter's known answers."""
import math

import numpy as np
import pytest

import fieldahrs as fa

MAG = (40.0, 0.0, 30.0)


def static(n, gyro=(0.0, 0.0, 0.0)):
    g = np.tile(gyro, (n, 1))
    a = np.tile((0.0, 0.0, -fa.GRAVITY), (n, 1))
    m = np.tile(MAG, (n, 1))
    return g, a, m


@pytest.mark.parametrize("tau", [0.5, 2.0])
def test_a_constant_gyro_bias_leaves_bias_times_tau(tau):
    """x_k = (1 - α)(x_{k-1} + b Δt) with α = Δt/(τ + Δt) has the fixed point b τ exactly."""
    b = 0.01
    g, a, m = static(int(40 * tau / 0.01) + 2000, (b, 0.0, 0.0))
    r = fa.run(fa.CF(mag_ref=MAG, tau=tau, x0=(0.0, 0.0, 0.0)), g, a, m, 0.01)
    assert r.euler[-1, 0] == pytest.approx(b * tau, rel=1e-9)
    assert abs(r.euler[-1, 1]) < 1e-12 and abs(r.euler[-1, 2]) < 1e-12


def test_a_step_in_the_field_attitude_is_followed_with_time_constant_tau():
    tau, dt = 2.0, 0.01
    g, a, m = static(int(3 * tau / dt))
    x0 = (0.2, 0.0, 0.0)           # the estimate starts 0.2 rad off the (level) field attitude
    r = fa.run(fa.CF(mag_ref=MAG, tau=tau, x0=x0), g, a, m, dt)
    k = int(tau / dt)
    alpha = dt / (tau + dt)
    assert r.euler[k - 1, 0] == pytest.approx(0.2 * (1 - alpha) ** k, rel=1e-9)
    assert r.euler[k - 1, 0] == pytest.approx(0.2 * math.exp(-1.0), rel=0.01)     # e^-1 after one τ
