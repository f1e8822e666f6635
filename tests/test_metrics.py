"""The error metrics on hand-computed cases (the paper's Table 3 statistics, BROAD's quaternion errors)."""
import math

import numpy as np
import pytest

from fieldahrs.metrics import euler_errors, paper_stats, quat_errors, rms
from fieldahrs.rotation import quat_from_rotvec


def test_paper_stats_by_hand():
    err = np.array([[1.0, -2.0, 0.5], [3.0, 2.0, -0.5], [-1.0, 0.0, 1.5], [1.0, 4.0, 2.5]])
    s = paper_stats(err)
    np.testing.assert_allclose(s["Mn"], [1.0, 1.0, 1.0])
    np.testing.assert_allclose(s["MnA"], [1.5, 2.0, 1.25])
    # population std: roll deviations 0, 2, -2, 0 -> sqrt(8/4)
    np.testing.assert_allclose(s["Std"], [math.sqrt(2.0), math.sqrt((9 + 1 + 1 + 9) / 4), math.sqrt(5 / 4)])
    np.testing.assert_allclose(s["PtP"], [4.0, 6.0, 3.0])


def test_paper_stats_skips_nan_rows_and_refuses_nothing():
    err = np.array([[1.0, 1.0, 1.0], [np.nan, 0.0, 0.0], [3.0, 3.0, 3.0]])
    np.testing.assert_allclose(paper_stats(err)["Mn"], [2.0, 2.0, 2.0])
    with pytest.raises(ValueError):
        paper_stats(np.full((3, 3), np.nan))
    with pytest.raises(ValueError):
        paper_stats(np.zeros((3, 2)))


def test_euler_errors_are_wrapped():
    est = np.array([[3.1, 0.0, -3.1], [0.1, 0.2, math.pi]])
    ref = np.array([[-3.1, 0.0, 3.1], [0.0, 0.0, -math.pi]])
    e = euler_errors(est, ref)
    np.testing.assert_allclose(e[0], [3.1 - (-3.1) - 2 * math.pi, 0.0, -3.1 - 3.1 + 2 * math.pi], atol=1e-12)
    np.testing.assert_allclose(e[1], [0.1, 0.2, 0.0], atol=1e-12)     # pi - (-pi) = 2 pi -> 0
    assert np.all(e > -math.pi) and np.all(e <= math.pi)


def test_quat_errors_by_hand():
    ref = np.array([[1.0, 0.0, 0.0, 0.0]] * 3)
    # 10 deg about z: all heading; 10 deg about x: all inclination; 90 deg about z then 30 about x
    qz = quat_from_rotvec(0.0, 0.0, math.radians(10))
    qx = quat_from_rotvec(math.radians(10), 0.0, 0.0)
    est = np.array([qz, qx, qx])
    est[2] = np.array(quat_from_rotvec(0.0, 0.0, math.radians(90)))
    total, heading, incl = (np.degrees(v) for v in quat_errors(est, ref))
    np.testing.assert_allclose(total, [10.0, 10.0, 90.0], atol=1e-9)
    np.testing.assert_allclose(heading, [10.0, 0.0, 90.0], atol=1e-9)
    np.testing.assert_allclose(incl, [0.0, 10.0, 0.0], atol=1e-9)
    # the sign of a quaternion does not matter, and the error is relative to the reference
    t2, _, _ = quat_errors(-est, ref)
    np.testing.assert_allclose(np.degrees(t2), total, atol=1e-9)
    tr, _, _ = quat_errors(est[:1], est[:1])
    assert abs(tr[0]) < 1e-7


def test_rms_ignores_nan():
    assert rms(np.array([3.0, np.nan, 4.0])) == pytest.approx(math.sqrt(12.5))
