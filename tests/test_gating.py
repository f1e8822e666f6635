"""The chi-square innovation gates: their bounds and algebra, and that on the paper's clean
simulated missions they never fire (the gated filters are the paper's filters bit for bit there)."""
import math

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs.gating import chi2_cdf, chi2_quantile, gate_bound, innovation_cov3, inverse_sym3, nis3

GATE_BITS = fa.Status.ACC_GATED | fa.Status.MAG_GATED | fa.Status.GATE_REANCHOR


@pytest.mark.parametrize("dof", [1, 2, 3])
def test_chi2_quantiles_match_scipy(dof):
    from scipy.stats import chi2
    for p in (0.5, 0.9, 0.999, 1 - 1e-6, 1 - 1e-9):
        assert chi2_quantile(p, dof) == pytest.approx(chi2.ppf(p, dof), rel=1e-9)
        assert chi2_cdf(chi2.ppf(p, dof), dof) == pytest.approx(p, rel=1e-12)
        assert gate_bound(1.0 - p, dof) == pytest.approx(chi2.isf(1.0 - p, dof), rel=1e-9)
    assert gate_bound(1e-6, 3) == pytest.approx(30.664, abs=1e-3)
    assert gate_bound(False) == math.inf and gate_bound(0) == math.inf


def test_gate_bound_refuses_non_probabilities():
    for bad in (1.0, 1.5, -0.1, float("nan")):
        with pytest.raises(ValueError):
            gate_bound(bad)


def test_nis_and_innovation_covariance_against_numpy(rng):
    for _ in range(50):
        A = rng.normal(size=(3, 3))
        P = A @ A.T + 0.1 * np.eye(3)
        H = rng.normal(size=(3, 3))
        r = float(rng.uniform(0.01, 1.0))
        P6 = (P[0, 0], P[0, 1], P[0, 2], P[1, 1], P[1, 2], P[2, 2])
        S6 = innovation_cov3(P6, tuple(map(tuple, H)), r)
        S = H @ P @ H.T + r * np.eye(3)
        np.testing.assert_allclose(S6, (S[0, 0], S[0, 1], S[0, 2], S[1, 1], S[1, 2], S[2, 2]), rtol=1e-12)
        v = rng.normal(size=3)
        assert nis3(S6, *v) == pytest.approx(v @ np.linalg.solve(S, v), rel=1e-10)
        Si = inverse_sym3(S6)
        np.testing.assert_allclose(Si, np.linalg.inv(S)[np.triu_indices(3)], rtol=1e-9, atol=1e-12)
    # a singular matrix gives inf/NaN rather than raising (the filters' guards catch it)
    assert not all(math.isfinite(v) for v in inverse_sym3((0.0, 0.0, 0.0, 0.0, 0.0, 0.0)))


@pytest.fixture(scope="module", params=["exp1_circle", "exp2_rectangle"])
def mission(request):
    from fieldahrs.sim.sensors import POOL_FIELDS, SensorConfig, simulate
    from fieldahrs.studies.study import SCENARIO_DEFAULTS
    from fieldahrs.sim.vehicle import scenario
    preset, _, pool = SCENARIO_DEFAULTS[request.param]
    traj = scenario(request.param)
    return simulate(traj, SensorConfig(preset=preset, mag_ref=POOL_FIELDS[pool]), seed=0)


@pytest.mark.parametrize("cls,kw", [(fa.FM, {"bias_compensation": True}), (fa.FM, {}),
                                    (fa.FM, {"bias_compensation": True, "horizontal_mag": True}),
                                    (fa.EKF, {"bias_compensation": True}), (fa.SR, {"bias_compensation": True})],
                         ids=["FM+bias", "FM", "FM+horizontal+bias", "EKF+bias", "SR+bias"])
def test_the_gates_never_fire_on_the_papers_missions(mission, cls, kw):
    d = mission
    gated = fa.run(cls(mag_ref=d.mag_ref, **kw), d.gyro, d.acc, d.mag, d.dt)
    paper = fa.run(cls(mag_ref=d.mag_ref, gate=False, **kw), d.gyro, d.acc, d.mag, d.dt)
    assert not np.any(gated.status & GATE_BITS)
    assert np.array_equal(gated.euler, paper.euler)
    assert np.array_equal(gated.mag_bias, paper.mag_bias)


def test_a_gyro_glitch_is_gated_then_reanchored():
    """One 20 rad/s gyro sample turns the predictions by 0.2 rad: FM's measurements and the bias
    filter's field are refused for gate_timeout, then both re-anchor; the hard iron is not
    disturbed.  Without the gates the bias filter takes the turned field for a bias change."""
    from fieldahrs.sim.synthetic import tumbling
    m = tumbling(duration=60.0, amplitude=0.2, mag_bias=(6.0, -4.0, 9.0))
    g = m.gyro.copy()
    g[2000, 0] = 20.0
    res = {}
    for gate in (1e-6, False):
        r = fa.run(fa.FM(gate=gate, bias_compensation=True), g, m.acc, m.mag, m.dt)
        res[gate] = np.abs(r.mag_bias[2300] - (6.0, -4.0, 9.0)).max()
        if gate:
            assert np.all(r.status[2001:2150] & (fa.Status.ACC_GATED | fa.Status.MAG_GATED))
            assert np.any(r.status[2150:2300] & fa.Status.GATE_REANCHOR)
            err = np.degrees(np.abs(fa.rotation.wrap_angle_array(r.euler - m.euler)))
            assert err[2300:].max() < 0.5
    assert res[1e-6] < 0.1 < 1.0 < res[False]


@pytest.mark.parametrize("n", [1, 2, 3])
def test_rows_nis_against_numpy(rng, n):
    """The Euler-difference filters' group NIS (plain arithmetic) equals ν^T S^-1 ν by numpy."""
    from fieldahrs.gating import rows_nis
    for _ in range(100):
        A = rng.normal(size=(3, 3))
        P = A @ A.T + 0.1 * np.eye(3)
        rows = [tuple(rng.normal(size=4)) + (float(rng.uniform(0.01, 1.0)),) for _ in range(n)]
        H = np.array([r[1:4] for r in rows])
        S = H @ P @ H.T + np.diag([r[4] + 0.05 for r in rows])
        nu = np.array([r[0] for r in rows])
        P6 = (P[0, 0], P[0, 1], P[0, 2], P[1, 1], P[1, 2], P[2, 2])
        assert rows_nis(P6, rows, 0.05) == pytest.approx(nu @ np.linalg.solve(S, nu), rel=1e-9)


def test_gate_clear_never_passes_what_the_full_test_rejects(rng):
    """|ν|² <= bound·r implies ν^T S^-1 ν <= bound for S = H P H^T + r I, P positive
    semidefinite (rank-deficient ones included), up to innovations at 1.2 times that length."""
    from fieldahrs.gating import gate_clear
    bound, cleared = 30.66, 0
    for k in range(4000):
        A = rng.normal(size=(3, 3 if k % 2 else 1))          # every other P of rank 1
        P = A @ A.T * 10.0 ** rng.uniform(-6, 1)
        H = rng.normal(size=(3, 3))
        r = 10.0 ** rng.uniform(-5, 1)
        v = rng.normal(size=3)
        v *= math.sqrt(rng.uniform(0.0, 1.2) * bound * r) / np.linalg.norm(v)
        S6 = innovation_cov3((P[0, 0], P[0, 1], P[0, 2], P[1, 1], P[1, 2], P[2, 2]), tuple(map(tuple, H)), r)
        if gate_clear(float(v @ v), r, bound):
            cleared += 1
            assert nis3(S6, *v) <= bound
    assert 3000 < cleared < 4000
    assert not gate_clear(math.nan, 1.0, bound) and not gate_clear(0.0, math.nan, bound)


def test_gate_clear_decides_no_sample_differently(monkeypatch):
    """FM + bias (interpreted reference) through a gyro glitch, with and without the shortcut:
    the same floats and status at every sample, and the shortcut decided most samples."""
    from fieldahrs import fm, gating, magbias
    from fieldahrs.gating import gate_clear
    from fieldahrs.sim.synthetic import tumbling
    m = tumbling(duration=12.0, amplitude=0.2, mag_bias=(6.0, -4.0, 9.0))
    g = m.gyro.copy()
    g[600, 0] = 20.0

    def run():
        est = fa.FM(gate=1e-6, bias_compensation=True)
        xs, bs, prm, bprm = ([float(v) for v in a] for a in (est._xs, est.bias_filter._a, est._params(),
                                                             est.bias_filter._p))
        out, rec = [0.0] * fm.FM_OUTPUT_SIZE, []
        for gk, ak, mk in zip(g.tolist(), m.acc.tolist(), m.mag.tolist()):
            st = fm.fm_step(xs, bs, prm, bprm, *gk, *ak, *mk, m.dt)
            fm.fm_outputs(xs, bs, prm, out)
            rec.append([float(st)] + xs + bs + out)
        return np.array(rec)

    calls = []

    def counting(*a):
        calls.append(gate_clear(*a))
        return calls[-1]
    for mod in (gating, magbias):   # gating's: gate_rejects3's
        monkeypatch.setattr(mod, "gate_clear", counting)
    with_shortcut = run()
    for mod in (gating, magbias):   # gating's: gate_rejects3's
        monkeypatch.setattr(mod, "gate_clear", lambda *a: False)
    without = run()
    assert np.any(with_shortcut[:, 0].astype(int) & fa.Status.MAG_GATED)     # the glitch was gated
    np.testing.assert_array_equal(with_shortcut.view(np.int64), without.view(np.int64))
    assert sum(calls) > 0.9 * len(calls) > 2000


def test_innovation_low_pass_gain_and_variance_by_hand():
    """α = Δt/(2 s + Δt); e² = max(|ε_a|², |ε_m|²/h²), h² = 0 leaving the field's term as it is."""
    from fieldahrs.gating import innovation_alpha, innovation_variance
    assert innovation_alpha(0.01) == 0.01 / 2.01 and innovation_alpha(2.0) == 0.5
    e = [0.0, 0.03, 0.04, 0.02, 0.0, 0.0]                       # |ε_a|² = 0.0025, |ε_m|² = 0.0004
    assert innovation_variance(e, 0, 1.0) == pytest.approx(0.0025, rel=1e-15)
    assert innovation_variance(e, 0, 0.1) == pytest.approx(0.004, rel=1e-14)     # the field's, as a heading
    assert innovation_variance(e, 0, 0.0) == pytest.approx(0.0025, rel=1e-15)
    assert innovation_variance([9.0] + e, 1, 0.1) == pytest.approx(0.004, rel=1e-14)   # from offset o
