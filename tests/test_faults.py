"""Recovery from absurd and implausible sensor values, through the estimator FMU with its defaults.

A simulated 200 s circle (two laps of exp1's 2 m circle with sway, 3DM-GX4-25 noise, a 6/-4/9 µT
hard iron and the default soft iron); one fault at 60 s.  After the inputs are healthy again the
attitude error (worst axis, wrapped) must be within 3° from 20 s on, and the §3.2 hard-iron estimate
within 3 µT of the truth from 60 s on — for FM + bias (method 1) and FMQ (method 6).
"""
import numpy as np
import pytest

from fieldahrs.fmu.cosim import CONNECTED, Fmu, estimator_fmu
from fieldahrs.sim.faults import FAULTS, inject
from fieldahrs.metrics import euler_errors
from fieldahrs.sim.sensors import SensorConfig, simulate
from fieldahrs.sim.vehicle import exp1_circle

T_FAULT = 60.0
ISSUE_FAULTS = ["mag_axis_1e30_3s", "gyro_axis_1e30_1s", "acc_axis_1e30_1s", "mag_sample_-1e12", "mag_10x_0.5s",
                "acc_shock_5g_50ms", "gyro_glitch_20rads", "mag_frozen_5s"]
OWN_FAULTS = [f for f in FAULTS if f not in ISSUE_FAULTS]
OUT = ("roll", "pitch", "yaw", "mag_bias_x", "mag_bias_y", "mag_bias_z", "status")


@pytest.fixture(scope="module")
def circle():
    traj = exp1_circle(duration=200.0, length=25.2)
    data = simulate(traj, SensorConfig(hard_iron=(6.0, -4.0, 9.0)), seed=0)
    return traj, data


def run_fmu(fmus, method, data, gyro, acc, mag):
    params = {"method": method, "mag_ref_north": data.mag_ref[0], "mag_ref_east": data.mag_ref[1],
              "mag_ref_down": data.mag_ref[2]}
    # the native AttitudeEstimator.fmu (every method)
    f = Fmu(estimator_fmu(fmus["UUVSensors"].parent, params), "est", params)
    try:
        f.initialise()
        u = np.hstack([gyro, acc, mag])
        vin, vout = f.vr(CONNECTED), f.vr(OUT[:-1])
        vst = f.vr(("status",))
        n = len(u)
        out = np.empty((n, 6))
        status = np.empty(n, dtype=np.int64)
        fmu, h = f.fmu, data.dt
        for k in range(n):
            fmu.setReal(vin, u[k].tolist())
            fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)   # raises unless OK
            out[k] = fmu.getReal(vout)
            status[k] = fmu.getInteger(vst)[0]
    finally:
        f.close()
    return out, status


def recovery(traj, data, out, k_healthy):
    rate = 1.0 / data.dt
    err = np.degrees(np.abs(euler_errors(out[:, :3], traj.euler)))
    att = err[k_healthy + int(20 * rate):].max()
    hard_iron = np.linalg.norm(out[:, 3:6] - data.mag_bias, axis=1)[k_healthy + int(60 * rate):].max()
    return att, hard_iron


#: known to fail (none: FMQ re-anchors on a plausible field 30° off its attitude, so the 0.6 rad gyro
#: fault that left it 5.3° off after 20 s is now within the bound)
KNOWN = set()


@pytest.mark.parametrize("method", [1, 6], ids=["FM+bias", "FMQ"])
@pytest.mark.parametrize("fault", ISSUE_FAULTS + OWN_FAULTS)
def test_recovers_after_fault(fmus, circle, method, fault, request):
    if (fault, method) in KNOWN:
        request.applymarker(pytest.mark.xfail(strict=True, reason="FMQ: no re-anchoring of its own gates"))
    traj, data = circle
    g, a, m = data.gyro.copy(), data.acc.copy(), data.mag.copy()
    k0 = int(T_FAULT / data.dt)
    n = inject(fault, g, a, m, k0, 1.0 / data.dt)
    out, status = run_fmu(fmus, method, data, g, a, m)
    assert np.all(np.isfinite(out))
    att, hard_iron = recovery(traj, data, out, k0 + n)
    assert att < 3.0, f"attitude error {att:.2f} deg 20 s after the fault"
    assert hard_iron < 3.0, f"hard-iron error {hard_iron:.2f} uT 60 s after the fault"
    # the fault is seen: a status bit during it (a frozen accelerometer is a plausible reading and
    # needs none)
    if fault != "acc_frozen_5s":
        assert np.bitwise_or.reduce(status[k0:k0 + n + 1]) != 0


def test_ranges_refuse_finite_absurd_values_without_a_gate():
    """The ranges alone (gate off) keep 1e30 out of the filters; with infinite ranges and no gate,
    the same value destroys the estimate."""
    import fieldahrs as fa
    from fieldahrs.sim.synthetic import tumbling
    mo = tumbling(duration=20.0, mag_bias=(6.0, -4.0, 9.0))
    g, a, m = mo.gyro.copy(), mo.acc.copy(), mo.mag.copy()
    m[1000:1300, 0] = 1e30
    ok = fa.run(fa.FM(bias_compensation=True, gate=False), g, a, m, 0.01)
    assert np.all(ok.status[1000:1300] & fa.Status.SATURATED)
    assert np.abs(ok.mag_bias[-1] - (6.0, -4.0, 9.0)).max() < 0.5
    bad = fa.run(fa.FM(bias_compensation=True, gate=False, gyro_range=None, acc_range=None, mag_range=None),
                 g, a, m, 0.01)
    assert np.abs(bad.mag_bias[-1]).max() > 1e6


def test_mag_10x_teaches_no_bias_with_the_gate_and_does_without(circle):
    """The bias filter's gate is what keeps a plausible-but-wrong magnetometer out of the hard iron."""
    import fieldahrs as fa
    traj, data = circle
    g, a, m = data.gyro.copy(), data.acc.copy(), data.mag.copy()
    k0 = int(T_FAULT / data.dt)
    inject("mag_10x_0.5s", g, a, m, k0, 1.0 / data.dt)
    res = {}
    for gate in (1e-6, False):
        r = fa.run(fa.FM(mag_ref=data.mag_ref, bias_compensation=True, gate=gate), g, a, m, data.dt)
        res[gate] = np.linalg.norm(r.mag_bias[k0 + 100] - data.mag_bias)
        if gate:
            assert np.all(r.status[k0:k0 + 50] & fa.Status.MAG_GATED)
    assert res[1e-6] < 2.0 < 5.0 < res[False]
