"""Dead reckoning."""
import numpy as np
import pytest

from fieldahrs.sim import sensors as sn
from fieldahrs.sim import vehicle as vh
from fieldahrs.sim.navigation import dead_reckon, end_point_error

EXACT = sn.DvlPreset("exact", "", rate=100.0, noise=0.0, scale_error=0.0, offset=0.0, dropout_rate=0.0,
                     dropout_duration=1.0, range=10.0)


@pytest.mark.parametrize("name", ["exp2_circle", "exp2_rectangle"])
def test_true_attitude_and_exact_dvl_return_to_origin(name):
    tr = vh.scenario(name)
    p = dead_reckon(tr.euler, sn.simulate_dvl(tr, EXACT), tr.dt)
    end, dist = end_point_error(p)
    assert dist < 1e-6
    assert np.abs(p - tr.pos).max() < 0.01     # and follows the path on the way (rectangle rule)


def test_dvl_dropouts_hold_last_velocity():
    euler = np.zeros((5, 3))
    u = np.array([[1.0, 0, 0], [np.nan, 0, 0], [np.nan, np.nan, np.nan], [2.0, 0, 0], [2.0, 0, 0]])
    p = dead_reckon(euler, u, 1.0)
    np.testing.assert_allclose(p[:, 0], [0, 1, 2, 3, 5])
    u0 = np.full((3, 3), np.nan)
    np.testing.assert_array_equal(dead_reckon(np.zeros((3, 3)), u0, 1.0), 0.0)


def test_attitude_rotates_body_velocity():
    yaw90 = np.array([[0.0, 0.0, np.pi / 2]] * 3)
    p = dead_reckon(yaw90, np.array([[1.0, 0, 0]] * 3), 0.5)
    np.testing.assert_allclose(p[-1], [0, 1.0, 0], atol=1e-15)


@pytest.mark.parametrize("args,msg", [((np.zeros((3, 3)), np.zeros((4, 3)), 0.1), "shape"),
                                      ((np.zeros((3, 3)), np.zeros((3, 3)), 0.0), "dt"),
                                      ((np.full((3, 3), np.nan), np.zeros((3, 3)), 0.1), "euler")])
def test_bad_arguments(args, msg):
    with pytest.raises(ValueError, match=msg):
        dead_reckon(*args)
