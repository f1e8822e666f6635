"""The peers' frame mappings: each converges to the truth on noise-free data in our conventions."""
import numpy as np
import pytest

from fieldahrs.studies import peers
from fieldahrs.metrics import quat_errors
from fieldahrs.sim.synthetic import tumbling


@pytest.mark.parametrize("name", peers.PEERS)
def test_peer_attitude_in_ned(name):
    if not peers.available(name):
        pytest.skip(f"{name} not installed")
    # varying rotation faster than vqf's rest threshold (2 °/s): a slow constant rate is taken as rest
    # by vqf, which then learns it as gyro bias
    m = tumbling(duration=60.0, amplitude=0.2, x0=(0.2, -0.1, 0.8))
    q = peers.run_peer(name, m.gyro, m.acc, m.mag, m.dt)
    err = np.degrees(quat_errors(q[-500:], m.quat[-500:])[0])
    assert err.max() < 2.0, err.max()
    # and a yaw off by 90° would have been caught: the heading part is small too
    assert np.degrees(quat_errors(q[-500:], m.quat[-500:])[1]).max() < 2.0


def test_unknown_peer():
    with pytest.raises(ValueError, match="unknown peer"):
        peers.run_peer("kalman9000", np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3)), 0.01)
