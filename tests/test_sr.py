"""SR (Ko, Jeong & Bae 2016): the sine rotation vector and its innovation."""
import math

import numpy as np
import pytest

from fieldahrs.rotation import euler_to_dcm_array
from fieldahrs.sr import sine_rotation_vector


def _relative(xp, xm):
    A = euler_to_dcm_array(np.array([xp]))[0]
    B = euler_to_dcm_array(np.array([xm]))[0]
    return A.T @ B


@pytest.mark.parametrize("xp,xm", [((0.1, -0.2, 0.3), (0.15, -0.25, 0.5)), ((0.0, 0.0, 0.0), (0.0, 0.0, 2.5)),
                                   ((0.4, 0.3, -2.0), (-0.5, 0.1, 1.0))])
def test_sine_rotation_vector_is_sin_angle_times_axis(xp, xm):
    """s = vex((D - Dᵀ)/2) of the relative rotation D = R(x⁻)ᵀR(x_m) is sin(θ) n for D = rotation
    by θ about n (body frame of the prediction)."""
    D = _relative(xp, xm)
    theta = math.acos(max(-1.0, min(1.0, (np.trace(D) - 1) / 2)))
    n = np.array([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]]) / (2 * math.sin(theta))
    np.testing.assert_allclose(sine_rotation_vector(xp, xm), math.sin(theta) * n, atol=1e-12)


def test_small_differences_give_the_body_rotation_vector():
    xp = (0.2, -0.1, 0.7)
    d = np.array([1e-4, -2e-4, 3e-4])
    s = np.array(sine_rotation_vector(xp, tuple(np.add(xp, d))))
    # to first order the body rotation from Euler increments is W(x)^-1 d (W of eq. 3)
    phi, theta = xp[0], xp[1]
    W = np.array([[1, math.sin(phi) * math.tan(theta), math.cos(phi) * math.tan(theta)],
                  [0, math.cos(phi), -math.sin(phi)],
                  [0, math.sin(phi) / math.cos(theta), math.cos(phi) / math.cos(theta)]])
    np.testing.assert_allclose(s, np.linalg.solve(W, d), rtol=1e-3, atol=1e-10)


def test_a_half_turn_has_no_sine_vector():
    assert np.allclose(sine_rotation_vector((0.0, 0.0, 0.0), (0.0, 0.0, math.pi)), 0.0, atol=1e-15)
