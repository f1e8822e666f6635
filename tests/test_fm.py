"""FM: measurement model, Jacobians, correction form and the horizontal option."""
import math

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import euler as eu
from fieldahrs import fm, native
from fieldahrs.rotation import euler_to_dcm
from fieldahrs.metrics import quat_errors
from fieldahrs.sim.synthetic import from_rates, tumbling

MGU = np.array(fa.MAG_REF_EXP1) / np.linalg.norm(fa.MAG_REF_EXP1)


def random_states(rng, n=25):
    return np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-1.4, 1.4, n), rng.uniform(-3, 3, n)])


def test_jacobian_F_matches_central_differences(rng):
    eps = 1e-6
    for x in random_states(rng):
        w = rng.normal(scale=0.5, size=3)
        F = eu.F_matrix(x[0], x[1], *w)
        Fd = np.zeros((3, 3))
        for j in range(3):
            d = np.zeros(3)
            d[j] = eps
            fp = np.array(eu.f(*(x + d)[:2], *w))
            fm_ = np.array(eu.f(*(x - d)[:2], *w))
            Fd[:, j] = (fp - fm_) / (2 * eps)
        np.testing.assert_allclose(F, Fd, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("horizontal", [False, True])
def test_jacobian_H_matches_central_differences(rng, horizontal):
    mg = fm.horizontal_reference(fa.MAG_REF_EXP1) if horizontal else MGU
    eps = 1e-6
    for x in random_states(rng):
        Hd = np.column_stack([(fm.h(x + d, mg) - fm.h(x - d, mg)) / (2 * eps) for d in np.eye(3) * eps])
        np.testing.assert_allclose(fm.H(x, mg), Hd, atol=1e-8)


def test_h_is_rotated_reference_fields(rng):
    for x in random_states(rng, 10):
        R = euler_to_dcm(*x)
        np.testing.assert_allclose(fm.h(x, MGU), np.concatenate([R.T @ [0, 0, -1], R.T @ MGU]), atol=1e-14)


def _update_problem(rng):
    """A random prior, the six FM measurement rows at it, and the batch gain of eq. (44)."""
    x = rng.uniform(-1, 1, 3)
    A = rng.normal(size=(3, 3))
    Pm = A @ A.T + 0.1 * np.eye(3)
    Hm = fm.H(x, MGU)
    z = fm.h(x, MGU) + rng.normal(scale=0.05, size=6)
    r = np.array([4e-4] * 3 + [9e-4] * 3)
    rows = [(z[i] - fm.h(x, MGU)[i], *Hm[i], r[i]) for i in range(6)]
    K = Pm @ Hm.T @ np.linalg.inv(Hm @ Pm @ Hm.T + np.diag(r))        # eq. (44)
    return x, Pm, Hm, z, rows, K


def test_sequential_update_equals_batch_eqs_43_to_45(rng):
    for _ in range(10):
        x, Pm, Hm, z, rows, K = _update_problem(rng)
        xs, Ps = eu.sequential_update(tuple(x), eu.matrix_to_P6(Pm), rows)
        xb = x + K @ (z - fm.h(x, MGU))                                  # eq. (43)
        Pb = Pm - K @ Hm @ Pm                                            # eq. (45)
        np.testing.assert_allclose(xs, xb, atol=1e-12)
        np.testing.assert_allclose(eu.P6_to_matrix(Ps), Pb, atol=1e-12)


def test_information_form_equals_batch_eqs_43_to_45(rng):
    """FM's correction (euler.information_update) is the batch update; a row with r = inf and
    nu = 0 is exactly no measurement (how FM drops an unusable sensor group)."""
    for _ in range(10):
        x, Pm, Hm, z, rows, K = _update_problem(rng)
        xs, Ps = eu.information_update(tuple(x), eu.matrix_to_P6(Pm), rows)
        np.testing.assert_allclose(xs, x + K @ (z - fm.h(x, MGU)), atol=1e-12)   # eq. (43)
        np.testing.assert_allclose(eu.P6_to_matrix(Ps), Pm - K @ Hm @ Pm, atol=1e-12)  # eq. (45)
        # the accelerometer rows only, and the same with the magnetometer rows "switched off"
        only = eu.information_update(tuple(x), eu.matrix_to_P6(Pm), rows[:3])
        off = eu.information_update(tuple(x), eu.matrix_to_P6(Pm),
                                    rows[:3] + [(0.0, *Hm[i], np.inf) for i in range(3, 6)])
        assert only == off
        seq = eu.sequential_update(tuple(x), eu.matrix_to_P6(Pm), rows[:3])
        np.testing.assert_allclose(only[0], seq[0], atol=1e-12)
        np.testing.assert_allclose(only[1], seq[1], atol=1e-12)


def test_covariance_prediction_is_eq10_plus_second_order(rng):
    P = eu.matrix_to_P6(np.diag([0.1, 0.2, 0.3]))
    x, w, dt, Q = (0.3, -0.4), (0.2, -0.1, 0.3), 0.01, (1e-4, 2e-4, 3e-4)
    Fm = eu.F_matrix(*x, *w)
    Pm = eu.P6_to_matrix(P)
    eq10 = Pm + (Fm @ Pm + Pm @ Fm.T + np.diag(Q)) * dt
    got = eu.P6_to_matrix(eu.predict_covariance(P, eu.jacobian_F(*x, *w), dt, Q))
    np.testing.assert_allclose(got, eq10 + Fm @ Pm @ Fm.T * dt * dt, atol=1e-15)


def test_K_property_is_batch_gain():
    m = tumbling(duration=2.0)
    est = fa.FM(bias_compensation=False)
    fa.run(est, m.gyro, m.acc, m.mag, m.dt)
    Pm, rows = est._last
    H = np.array([r[1:4] for r in rows])
    Pm = eu.P6_to_matrix(Pm)
    K = est.K
    assert K.shape == (3, 6)
    np.testing.assert_allclose(est.P, Pm - K @ H @ Pm, atol=1e-14)
    assert est.R.shape == (6, 6)


def test_horizontal_mag_protects_roll_pitch_from_vertical_field_error():
    """§3.5: a wrong vertical magnetic component corrupts roll/pitch of full FM, not of the
    horizontal variant (bias compensation off, an 8 µT error along the world vertical)."""
    n, dt = 6000, 0.01
    t = np.arange(n) * dt
    w = np.column_stack([0.2 * np.sin(0.5 * t), 0.2 * np.cos(0.4 * t), 0.3 * np.ones(n)])
    m = from_rates(w, dt)
    mag = m.mag + np.einsum("nji,j->ni", np.array([euler_to_dcm(*e) for e in m.euler]), [0, 0, 8.0])
    incl = {}
    for hz in (False, True):
        est = fa.FM(horizontal_mag=hz)
        r = fa.run(est, m.gyro, m.acc, mag, m.dt)
        incl[hz] = np.degrees(quat_errors(r.quat, m.quat)[2][1000:].max())
    assert incl[True] < 0.2 * incl[False]
    assert incl[True] < 0.5   # what first-order prediction (eq. 9) lag alone gives here


def test_horizontal_reference_needs_horizontal_field():
    with pytest.raises(ValueError, match="horizontal"):
        fa.FM(mag_ref=(0.0, 0.0, 40.0), horizontal_mag=True)


def test_innovation_and_its_covariance_are_exposed():
    """y, S and H of the last correction (filterpy's names): y = z - h(x⁻) with FM's own model,
    S = H P⁻ Hᵀ + R, and K = P⁻ Hᵀ S⁻¹ moves x⁻ by K y."""
    from fieldahrs.sim.synthetic import tumbling
    m = tumbling(duration=5.0)
    est = fa.FM(bias_compensation=False)
    fa.run(est, m.gyro[:400], m.acc[:400], m.mag[:400], m.dt)
    x_before = est.x.copy()
    g, a, mg = m.gyro[400] + 0.0, m.acc[400], m.mag[400]
    est.step(g, a, mg, m.dt)
    y, S, H, K = est.y, est.S, est.H, est.K
    assert y.shape == (6,) and S.shape == (6, 6) and H.shape == (6, 3)
    # y is the measurement minus the model at the predicted state
    xp = fa.euler.predict(tuple(x_before), tuple(fa.euler.matrix_to_P6(np.eye(3))), est.Q, *g, m.dt)[0]
    z = np.concatenate([a / np.linalg.norm(a), mg / np.linalg.norm(mg)])
    np.testing.assert_allclose(y, z - fm.h(xp, est._mgu), atol=1e-12)
    np.testing.assert_allclose(S, S.T, atol=1e-18)
    assert np.all(np.linalg.eigvalsh(S) > 0)
    np.testing.assert_allclose(est.x, np.array(xp) + K @ y, atol=1e-12)
    np.testing.assert_allclose(H, fm.H(xp, est._mgu), atol=1e-12)


#: FM's whole sample on both paths: the interpreted reference (fm.fm_step) and the C kernel's
#: (native.fm_step, what FM.step calls where it is built), on an instance's own vectors
PATHS = [pytest.param("python", id="python"),
         pytest.param("c", id="c",
                      marks=pytest.mark.skipif(not native.AVAILABLE, reason=f"no C kernel: {native.REASON}"))]


def _fm_sample(path, est, gyro, acc, mag, dt):
    step = fm.fm_step if path == "python" else native.fm_step
    bf = est.bias_filter
    return step(est._xs, bf._a, est._params(), bf._p, *gyro, *acc, *mag, dt)


@pytest.mark.parametrize("path", PATHS)
def test_eq46_projects_on_the_measured_gravity(path):
    """Eq. (46) by hand.  Predicted level, heading north (R = I), so h(x⁻) has a^u = (0, 0, -1) and,
    with m_g = (30, 0, 40) µT, the horizontal reference (eq. 49) (1, 0, 0).  The accelerometer
    measures a^u = (0, -0.6, -0.8), a tilt the prediction does not have; the field is
    m = (36, 27, -9) µT, m·a^u = -9, so ʰm = m + 9 a^u = (36, 21.6, -16.2), |ʰm| = 45, and
    ʰm^u = (0.8, 0.48, -0.36) (eq. 47): the magnetometer's innovation is (-0.2, 0.48, -0.36).
    Projected on the predicted gravity instead it would be (36, 27, 0)/45 - (1, 0, 0) =
    (-0.2, 0.6, 0), which is right only when the accelerometer sample is unusable (NaN): then the
    predicted gravity is the one there is."""
    g = 9.80665
    au = (0.0, -0.6, -0.8)
    m = (36.0, 27.0, -9.0)
    assert fm.horizontal_component(m, au) == pytest.approx((36.0, 21.6, -16.2), abs=1e-12)
    for acc, status, want in (((g * au[0], g * au[1], g * au[2]), 0, [0.0, -0.6, 0.2, -0.2, 0.48, -0.36]),
                              ((float("nan"),) * 3, fa.Status.ACC_INVALID, [-0.2, 0.6, 0.0])):
        est = fa.FM(mag_ref=(30.0, 0.0, 40.0), horizontal_mag=True, bias_compensation=False, gate=False)
        est.x = (0.0, 0.0, 0.0)
        assert _fm_sample(path, est, (0.0, 0.0, 0.0), acc, m, 0.01) == status
        np.testing.assert_allclose(est.y, want, atol=1e-12)


@pytest.mark.parametrize("path", PATHS)
def test_std_adds_the_low_passed_innovations(path):
    """The sample of :func:`test_eq46_projects_on_the_measured_gravity` from zero low-passed
    innovations: each sensor's becomes α ν, α = Δt/(2 s + Δt) (gating.INNOV_TAU), the accelerometer's
    only on a sample it corrects with (NaN: kept); the std is √(P_ii + e²), e² the larger squared
    norm of the two, by hand.  Then ten thousand samples of the same: ν(1 - (1 - α)^n)."""
    g, al = 9.80665, 0.01 / 2.01
    m = (36.0, 27.0, -9.0)
    for acc, nu in (((0.0, -0.6 * g, -0.8 * g), [0.0, -0.6, 0.2, -0.2, 0.48, -0.36]),
                    ((float("nan"),) * 3, [0.0, 0.0, 0.0, -0.2, 0.6, 0.0])):
        est = fa.FM(mag_ref=(30.0, 0.0, 40.0), horizontal_mag=True, bias_compensation=False, gate=False)
        est.x = (0.0, 0.0, 0.0)
        _fm_sample(path, est, (0.0, 0.0, 0.0), acc, m, 0.01)
        e = np.asarray(est._xs[eu._INNOV:eu._INNOV + 6])
        np.testing.assert_allclose(e, al * np.array(nu), rtol=1e-12, atol=1e-15)
        e2 = max(np.sum(e[:3] ** 2), np.sum(e[3:] ** 2))
        P = est.P
        want = np.sqrt(np.diag(P) + e2)
        np.testing.assert_allclose(est.euler_std, want, rtol=1e-12)
        assert np.all(est.euler_std > np.sqrt(np.diag(P)))
        held = list(est._xs[eu._INNOV:eu._INNOV + 6])
        _fm_sample(path, est, (0.0, 0.0, 0.0), acc, (float("nan"),) * 3, 0.01)   # no field: its low-pass kept
        assert list(est._xs[eu._INNOV + 3:eu._INNOV + 6]) == held[3:]
    est = fa.FM(mag_ref=(30.0, 0.0, 40.0), horizontal_mag=True, bias_compensation=False, gate=False)
    est.x = (0.0, 0.0, 0.0)
    xs0 = list(est._xs)
    n = 300
    for _ in range(n):
        est._xs[:] = xs0[:eu._INNOV] + list(est._xs[eu._INNOV:])   # the same predicted state each time
        _fm_sample(path, est, (0.0, 0.0, 0.0), (0.0, -0.6 * g, -0.8 * g), m, 0.01)
    want = np.array([0.0, -0.6, 0.2, -0.2, 0.48, -0.36]) * (1.0 - (1.0 - al) ** n)
    np.testing.assert_allclose(est._xs[eu._INNOV:eu._INNOV + 6], want, rtol=1e-9, atol=1e-15)


def test_fm_says_how_wrong_it_is_under_a_gyro_bias_step():
    """FM has no gyro-bias state: +1 °/s on z from 30 s (the fault campaign's) leaves its heading
    several degrees behind for as long as it lasts.  Its std covers that (the field's low-passed
    innovation, :func:`fieldahrs.gating.innovation_variance`): at most 1 % of the samples silent
    (before: 98 %), σ over three times its clean value where the error is over 5°."""
    from fieldahrs.studies import campaign as C
    from _campaign import campaign_run
    x = campaign_run("gyro_bias_step", "FM+bias", start=30.0, after=89.0)
    r, err, sig, k0 = x["r"], x["err"], x["sigma"], x["k0"]
    assert err[k0:].max() > 5.0 and err[-1000:].min() > 3.0          # the fault did what it says: it lasts
    assert C.silent_share(err, sig, r.status, k0) < 0.01
    assert np.median(sig[err > 5.0]) > 3.0 * np.median(sig[k0 - 1000:k0])


@pytest.mark.parametrize("path", PATHS)
def test_std_reads_the_fields_innovation_as_a_heading(path):
    """With the whole field (no ``horizontal_mag``), m_g = (30, 0, 40): a heading error δ turns the
    unit field by 0.6 δ, so the field's low-passed innovation counts as |ε_m|²/0.36 in the std
    (the accelerometer's as it is), by hand; the C outputs the same floats."""
    est = fa.FM(mag_ref=(30.0, 0.0, 40.0), bias_compensation=False)
    est.x = (0.1, -0.2, 0.3)
    est._xs[eu._INNOV:eu._INNOV + 6] = [0.01, 0.0, 0.0, 0.0, 0.012, 0.0]
    P = np.diag(est.P)
    np.testing.assert_allclose(est.euler_std, np.sqrt(P + 0.012 ** 2 / 0.36), rtol=1e-14)
    est._xs[eu._INNOV] = 0.03                                   # now the accelerometer's is the larger
    np.testing.assert_allclose(est.euler_std, np.sqrt(P + 0.03 ** 2), rtol=1e-14)
    if path == "c":
        out = np.empty(fm.FM_OUTPUT_SIZE)
        native.fm_outputs(est._xs, est.bias_filter._a, est._params(), out)
        assert tuple(out[10:13]) == tuple(eu.euler_std(est._xs, est.bias_filter._a, est._params()))


def test_a_reanchor_starts_from_the_field_attitude_of_its_sample():
    """A state left near pitch +87° (as a pitch glitch leaves it) whose accelerometer gate has run
    past its timeout: the re-anchor puts the state on the sample's field attitude (the init's:
    roll and pitch of a^u, the tilt-compensated yaw of m), P on its prior, then takes the sample,
    whose innovations there are zero for a^u and the horizontal field: the state is within 0.5° of
    the field attitude (10°, -5°, 30°) and ``GATE_REANCHOR`` is set (the update linearised at the
    old state, as the re-anchor was before, left it at (-66°, 40°, 98°)); with the clock short of
    its timeout the sample is rejected and the state stays where it was."""
    from fieldahrs import fm as F
    from fieldahrs.front import _TACC, _GTO
    from fieldahrs.rotation import euler_to_dcm
    truth = np.radians([10.0, -5.0, 30.0])
    R = euler_to_dcm(*truth)                                   # body -> world
    g = fa.base.GRAVITY
    au = R.T @ np.array([0.0, 0.0, -1.0])                      # specific force, normalised
    m = R.T @ np.array(fa.base.MAG_REF_EXP1)
    for anchor in (True, False):
        est = fa.FM(mag_ref=fa.base.MAG_REF_EXP1)
        est.step((0.0, 0.0, 0.0), au * g, m, 0.01)             # initialised at the truth
        est._xs[0], est._xs[1], est._xs[2] = math.radians(40.0), math.radians(87.0), math.radians(-120.0)
        prm = est._params()
        est._xs[_TACC] = est._xs[F._TMAG] = prm[_GTO] + (1.0 if anchor else -1.0)
        st = F.fm_correct(est._xs, est.bias_filter._a, prm, 0.01, True, *au, True, *m, 0.0)
        x = np.degrees(est._xs[:3])
        if anchor:
            assert st & fa.Status.GATE_REANCHOR
            np.testing.assert_allclose(x, np.degrees(truth), atol=0.5)
        else:
            assert not st & fa.Status.GATE_REANCHOR and abs(x[1] - (-5.0)) > 50.0


@pytest.mark.parametrize("seed", [6, 3])
def test_fm_is_back_within_twenty_seconds_of_a_drawn_gyro_glitch(seed):
    """The campaign's drawn glitches of seeds 6 (24 rad/s on y for 0.16 s: FM left near pitch 87°)
    and 3: back within 20 s (before the re-anchor from the field attitude: 48.1 and 17.9 s, the
    filter stuck near pitch ±90° with both sensors gated), nothing silent."""
    from fieldahrs.studies import campaign as C
    from _campaign import campaign_run
    x = campaign_run("gyro_glitch", "FM+bias", start=60.0, after=60.0, seed=seed)
    assert x["err"][x["k0"]:].max() > 80.0                     # the fault did what it says
    back = C.back_after(x["err"], x["k_end"], C.RATE)
    assert back is not None and back <= 20.0
    assert C.silent_share(x["err"], x["sigma"], x["r"].status, x["k0"]) < 0.01


def test_a_reanchor_is_on_probation_and_says_so():
    """The campaign's magnet near the path (20 µT east, a sin² peak over 20 s from 60 s) turns the
    field 30° within seconds while the gyro says nothing: FM's yaw gate rejects, times out, and
    re-anchors on the disturbed field (34° off).  Its covariance, back to the prior and shrunk
    again by that field, cannot say so, so the re-anchored attitude is on probation: ``DEGRADED``
    from each ``GATE_REANCHOR`` for GUARD_PROBATION = 10 s (1000 samples at 100 Hz, to within one
    of the clock's sum of 0.01 s steps); nothing silent (before: 2.3 %)."""
    from fieldahrs.studies import campaign as C
    from _campaign import campaign_run
    x = campaign_run("world_magnet", "FM+bias", start=60.0, after=79.0)
    err, sig, k0 = x["err"], x["sigma"], x["k0"]
    st = np.asarray(x["r"].status)
    assert err[k0:].max() > 30.0                                     # the fault did what it says
    assert C.silent_share(err, sig, st, k0) < 0.01
    re = np.flatnonzero(st & fa.Status.GATE_REANCHOR)
    assert len(re) >= 2 and not np.any(st[:re[0]] & fa.Status.DEGRADED)
    for k in re:
        run = np.argmax((st[k:] & fa.Status.DEGRADED) == 0)          # the samples flagged from k on
        nxt = re[re > k]
        assert run >= 999 and (run <= 1001 or (len(nxt) and nxt[0] < k + 1001)), (k, run)
