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


def test_initial_attitude_is_fmq_s_first_attitude():
    """The peers' start is where FMQ starts: the first sample's tilt and tilt-compensated heading."""
    from fieldahrs.base import MAG_REF_EXP1
    from fieldahrs.fmq import FMQ
    from fieldahrs.rotation import euler_to_quat
    m = tumbling(duration=1.0, amplitude=0.2, x0=(0.3, -0.2, 2.5))
    rng = np.random.default_rng(1)
    acc, mag = m.acc + rng.normal(0, 0.05, m.acc.shape), m.mag + rng.normal(0, 0.5, m.mag.shape)
    q0 = peers.initial_attitude(acc, mag, MAG_REF_EXP1)
    f = FMQ(mag_ref=MAG_REF_EXP1)
    f.step(m.gyro[0], acc[0], mag[0], m.dt)
    np.testing.assert_allclose(q0, euler_to_quat(*f.attitude), atol=1e-12)
    # on noise-free data it is the truth; a sample without a field is passed over
    mag2 = m.mag.copy()
    mag2[0] = np.nan
    assert np.degrees(quat_errors(peers.initial_attitude(m.acc, mag2)[None], m.quat[1:2])[0][0]) < 1e-4
    with pytest.raises(ValueError, match="no sample"):
        peers.initial_attitude(m.acc, np.zeros_like(m.mag))


@pytest.mark.parametrize("name", ["ahrs_ekf", "ahrs_madgwick", "ahrs_mahony"])
def test_ahrs_peers_start_from_the_first_sample(name):
    """Heading 143°, tilted: from the identity these filters would start 140° off (Madgwick's
    0.041 rad/s takes a minute to turn that far)."""
    if not peers.available(name):
        pytest.skip(f"{name} not installed")
    m = tumbling(duration=2.0, amplitude=0.2, x0=(0.3, -0.2, 2.5))
    q = peers.run_peer(name, m.gyro, m.acc, m.mag, m.dt)
    assert np.degrees(quat_errors(q[:1], m.quat[:1])[0][0]) < 0.5
