import math

import numpy as np

from fieldahrs import rotation as rot
def random_euler(rng, n):
    return np.column_stack([rng.uniform(-math.pi, math.pi, n), rng.uniform(-1.5, 1.5, n),
                            rng.uniform(-math.pi, math.pi, n)])


def test_dcm_is_rz_ry_rx(rng):
    for phi, theta, psi in random_euler(rng, 20):
        Rx = np.array([[1, 0, 0], [0, math.cos(phi), -math.sin(phi)], [0, math.sin(phi), math.cos(phi)]])
        Ry = np.array([[math.cos(theta), 0, math.sin(theta)], [0, 1, 0], [-math.sin(theta), 0, math.cos(theta)]])
        Rz = np.array([[math.cos(psi), -math.sin(psi), 0], [math.sin(psi), math.cos(psi), 0], [0, 0, 1]])
        np.testing.assert_allclose(rot.euler_to_dcm(phi, theta, psi), Rz @ Ry @ Rx, atol=1e-15)


def test_round_trips(rng):
    for e in random_euler(rng, 50):
        q = rot.euler_to_quat(*e)
        np.testing.assert_allclose(rot.quat_to_euler(q), e, atol=1e-12)
        np.testing.assert_allclose(rot.quat_to_dcm(q), rot.euler_to_dcm(*e), atol=1e-14)
        np.testing.assert_allclose(rot.dcm_to_euler(rot.euler_to_dcm(*e)), e, atol=1e-12)
        np.testing.assert_allclose(rot.dcm_to_quat(rot.euler_to_dcm(*e)), q, atol=1e-12)
    E = random_euler(rng, 30)
    np.testing.assert_allclose(rot.quat_to_euler_array(rot.euler_to_quat_array(E)), E, atol=1e-12)


def test_quaternion_is_body_to_ned_hamilton():
    # yaw +90°: body x (forward) points east
    q = rot.euler_to_quat(0.0, 0.0, math.pi / 2)
    v = rot.quat_multiply(rot.quat_multiply(q, (0.0, 1.0, 0.0, 0.0)), rot.quat_conj(q))
    np.testing.assert_allclose(v[1:], [0.0, 1.0, 0.0], atol=1e-15)


def test_wrap_angle_range():
    a = np.array([-3 * math.pi, -math.pi, -1e-9, 0.0, math.pi, 3 * math.pi, 7.0])
    w = rot.wrap_angle_array(a)
    assert np.all(w > -math.pi) and np.all(w <= math.pi)
    assert rot.wrap_angle(-math.pi) == math.pi and rot.wrap_angle(math.pi) == math.pi
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)


def test_rotvec_exp_matches_quaternion(rng):
    for v in rng.normal(size=(20, 3)):
        R = np.array(rot.rotvec_exp(*v)).reshape(3, 3)
        np.testing.assert_allclose(R, rot.quat_to_dcm(rot.quat_from_rotvec(*v)), atol=1e-14)
    R = np.array(rot.rotvec_exp(1e-10, 0, 0)).reshape(3, 3)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-15)


def test_skew_is_cross(rng):
    w, v = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(rot.skew(w) @ v, np.cross(w, v), atol=1e-15)


def test_euler_rate_matrices_inverse(rng):
    for phi, theta, _ in random_euler(rng, 10):
        np.testing.assert_allclose(rot.euler_rates_matrix(phi, theta) @ rot.body_rates_matrix(phi, theta),
                                   np.eye(3), atol=1e-12)
