"""Sensor models: statistics against the preset parameters, determinism, configuration errors."""
import math

import numpy as np
import pytest

from fieldahrs.sim import sensors as sn
from fieldahrs.sim import vehicle as vh
from fieldahrs.metrics import allan_deviation
from fieldahrs.rotation import euler_to_dcm_array

GX4 = sn.IMU_PRESETS["3dm_gx4_25"]
QUIET = {k: 0.0 for k in ("gyro_noise_density", "gyro_bias_instability", "gyro_turn_on_bias", "gyro_scale_error",
                          "acc_noise_density", "acc_bias_instability", "acc_turn_on_bias", "acc_scale_error",
                          "mag_noise_density", "mag_turn_on_bias")}


@pytest.fixture(scope="module")
def long_static():
    tr = vh.static(duration=4 * 3600.0, sway=vh.NO_SWAY)
    cfg = sn.SensorConfig(overrides={"gyro_bias_corr_time": 30.0, "acc_bias_corr_time": 30.0})
    return tr, sn.simulate(tr, cfg, seed=3), cfg.imu()


def test_white_noise_matches_noise_density(long_static):
    tr, d, p = long_static
    taus, ad = allan_deviation(d.gyro, tr.rate, taus=[0.1, 0.3, 1.0])
    np.testing.assert_allclose(ad.mean(1), p.gyro_noise_density / np.sqrt(taus), rtol=0.1)
    taus, ad = allan_deviation(d.acc, tr.rate, taus=[0.1, 1.0])
    np.testing.assert_allclose(ad.mean(1), p.acc_noise_density / np.sqrt(taus), rtol=0.1)
    mag_std = (d.mag - d.mag.mean(0)).std(0)
    np.testing.assert_allclose(mag_std, p.mag_noise_density * math.sqrt(tr.rate), rtol=0.05)


def test_bias_instability_is_the_allan_deviation_peak(long_static):
    tr, d, p = long_static
    tau = 1.89 * p.gyro_bias_corr_time
    taus, ad = allan_deviation(d.gyro, tr.rate, taus=[tau])
    expected = math.sqrt(p.gyro_noise_density ** 2 / tau + p.gyro_bias_instability ** 2)
    assert abs(ad.mean() - expected) < 0.25 * expected
    # and it is a peak: well above the white-noise line there
    assert ad.mean() > 2 * p.gyro_noise_density / math.sqrt(tau)


def test_turn_on_bias_spread_matches_preset():
    tr = vh.static(duration=0.5, sway=vh.NO_SWAY)
    cfg = sn.SensorConfig(overrides={k: 0.0 for k in ("gyro_noise_density", "gyro_bias_instability")})
    b = np.array([sn.simulate(tr, cfg, seed=s).gyro[0] for s in range(400)])
    np.testing.assert_allclose(b.std(0), GX4.gyro_turn_on_bias, rtol=0.15)


def test_same_seed_same_data_different_seed_different_noise():
    tr = vh.static(duration=5.0)
    a, b, c = (sn.simulate(tr, seed=s, dvl="rdi_navigator") for s in (5, 5, 6))
    for f in ("gyro", "acc", "mag", "dvl"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
        assert not np.allclose(getattr(a, f), getattr(c, f))


def test_noise_free_magnetometer_is_eq11_with_soft_and_hard_iron():
    tr = vh.exp2_rectangle(length=12.6 * 2)
    si = ((1.05, 0.02, 0.0), (0.02, 0.97, 0.01), (0.0, 0.01, 1.0))
    cfg = sn.SensorConfig(overrides=QUIET, hard_iron=(10.0, -5.0, 20.0), soft_iron=si, mag_ref=(30.0, -4.0, 40.0))
    d = sn.simulate(tr, cfg)
    R = euler_to_dcm_array(tr.euler)
    expect = np.einsum("ij,nkj,k->ni", np.array(si), R, [30.0, -4.0, 40.0]) + [10.0, -5.0, 20.0]
    np.testing.assert_allclose(d.mag, expect, atol=1e-12)
    # specific force includes the vehicle's own acceleration; gyro = body rate
    f = np.einsum("nji,nj->ni", R, tr.acc - [0, 0, 9.80665])
    np.testing.assert_allclose(d.acc, f, atol=1e-12)
    np.testing.assert_allclose(d.gyro, tr.omega, atol=1e-15)
    np.testing.assert_allclose(d.acc[0], [0, 0, -9.80665], atol=0.6)


def test_saturation_and_quantisation():
    tr = vh.exp2_rectangle(length=25.2)
    cfg = sn.SensorConfig(overrides={**QUIET, "gyro_range": 0.05}, quantise=(1e-3, 1e-2, 0.1))
    d = sn.simulate(tr, cfg)
    assert np.abs(d.gyro).max() == pytest.approx(0.05)
    assert np.abs(tr.omega).max() > 0.05
    np.testing.assert_allclose(d.mag / 0.1, np.round(d.mag / 0.1), atol=1e-9)


def test_dvl_model():
    tr = vh.exp2_rectangle(length=25.2)
    exact = sn.DvlPreset("exact", "", rate=100.0, noise=0.0, scale_error=0.0, offset=0.0, dropout_rate=0.0,
                         dropout_duration=1.0, range=10.0)
    u = sn.simulate_dvl(tr, exact)
    np.testing.assert_allclose(u, np.einsum("nji,nj->ni", euler_to_dcm_array(tr.euler), tr.vel), atol=1e-15)
    lossy = sn.DvlPreset("lossy", "", rate=5.0, noise=0.01, scale_error=0.0, offset=0.0, dropout_rate=0.05,
                         dropout_duration=2.0, range=10.0)
    v = sn.simulate_dvl(tr, lossy, seed=1)
    lost = np.isnan(v).any(1)
    assert 0.02 < lost.mean() < 0.3
    ok = ~lost
    runs = np.diff(np.flatnonzero(np.diff(v[ok, 0]) != 0))   # each ping held until the next
    assert np.median(runs) == 20                              # 100 Hz / 5 Hz


def test_reference_attitude_accuracy():
    tr = vh.static(duration=3600.0, sway=vh.NO_SWAY)
    ref = sn.reference_attitude(tr, "spatial_fog", seed=2)
    e = np.degrees(ref - tr.euler)
    np.testing.assert_allclose(e.std(0), [0.01, 0.01, 0.05], rtol=0.3)
    np.testing.assert_array_equal(sn.reference_attitude(tr, "truth"), tr.euler)


@pytest.mark.parametrize("kw,msg", [
    ({"preset": "3dm_gx5"}, "unknown sensor preset"),
    ({"overrides": {"gyro_noise_density": -1.0}}, "gyro_noise_density"),
    ({"overrides": {"gyro_noise": 1.0}}, "unknown sensor parameter 'gyro_noise'"),
    ({"overrides": {"acc_range": 0.0}}, "acc_range"),
    ({"hard_iron": (1.0, 2.0)}, "hard_iron"),
    ({"soft_iron": np.zeros((3, 3))}, "soft_iron"),
    ({"soft_iron": ((1, 0), (0, 1))}, "soft_iron"),
    ({"mag_ref": (0, 0, 0)}, "mag_ref"),
    ({"mag_drift": -1}, "mag_drift"),
    ({"quantise": (1e-3, 0, 1)}, r"quantise\[acc\]"),
])
def test_bad_configuration_is_named(kw, msg):
    with pytest.raises(ValueError, match=msg):
        sn.simulate(vh.static(duration=1.0), sn.SensorConfig(**kw))


def test_bad_run_arguments():
    with pytest.raises(ValueError, match="rate"):
        sn.simulate(vh.static(duration=1.0, rate=50.0))
    with pytest.raises(ValueError, match="seed"):
        sn.simulate(vh.static(duration=1.0), seed=-1)
    with pytest.raises(ValueError, match="unknown DVL preset"):
        sn.simulate(vh.static(duration=1.0), dvl="workhorse")


def test_field_from_world_magnetic_model():
    cfg = sn.SensorConfig.at_location(35.0, 130.0, 0.0, "2019-01-09", "WMM2015v2", overrides=QUIET,
                                      hard_iron=(0, 0, 0), soft_iron=np.eye(3))
    np.testing.assert_allclose(cfg.mag_ref, [30.776, -4.306, 37.892], atol=1e-3)
    d = sn.simulate(vh.static(duration=1.0, sway=vh.NO_SWAY), cfg)
    np.testing.assert_allclose(d.mag[0], cfg.mag_ref, atol=1e-12)


def test_gauss_markov_is_scipys_first_order_filter_bit_for_bit():
    """The recursion written out gives ``scipy.signal.lfilter([1], [1, -a], w)``'s floats."""
    signal = pytest.importorskip("scipy.signal")
    for seed, (sigma, tau) in enumerate([(0.3, 100.0), (1e-4, 0.5), (2.0, 3600.0)]):
        got = sn.gauss_markov(np.random.default_rng(seed), 5000, 0.01, sigma, tau)
        rng, a = np.random.default_rng(seed), math.exp(-0.01 / tau)
        w = rng.normal(size=(5000, 3)) * sigma * math.sqrt(1 - a * a)
        w[0] = rng.normal(size=3) * sigma
        assert got.tobytes() == signal.lfilter([1.0], [1.0, -a], w, axis=0).tobytes()


def test_the_sensor_models_need_numpy_only(tmp_path):
    """The sensor FMU's simulation (a built-in scenario, the AHRS and the DVL) runs with scipy and
    pygeomag unimportable; only a CSV trajectory asks for scipy, by name."""
    import subprocess
    import sys
    code = ("import sys\nsys.modules['scipy'] = None\nsys.modules['pygeomag'] = None\n"
            "from fieldahrs.sim import sensors, vehicle\n"
            "t = vehicle.scenario('exp1_circle', rate=100.0)\n"
            "d = sensors.simulate(t, sensors.SensorConfig(), seed=0, dvl='rdi_navigator')\n"
            "assert d.gyro.shape == (len(t), 3)\n"
            f"open({str(tmp_path / 't.csv')!r}, 'w').write('t,roll,pitch,yaw,vn,ve,vd\\n0,0,0,0,0,0,0\\n1,0,0,0,0,0,0\\n')\n"
            "try:\n"
            f"    vehicle.from_csv({str(tmp_path / 't.csv')!r})\n"
            "except ValueError as e:\n"
            "    assert 'needs scipy' in str(e), e\n"
            "else:\n"
            "    raise SystemExit('no error')\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
