r"""Linearised stability and observability of the filters, with python-control.

Everything here linearises with the estimator's own code: the prediction Jacobian F of eq. (8)
(:func:`fieldahrs.euler.F_matrix`), the measurement Jacobian H of eqs. (30)-(42)
(:func:`fieldahrs.fm.acc_model`, :func:`fieldahrs.fm.mag_model`) and the bias filter's exact
transition (:func:`fieldahrs.rotation.rotvec_exp`, as in :class:`fieldahrs.magbias.MagBiasKF`).

1. **Attitude observability** (:func:`attitude_system`, :func:`attitude_observability`): the
   discrete pair :math:`(\Phi, H)`, :math:`\Phi = I + F\Delta t` (the filter's eq. 10 form) as a
   ``control.StateSpace``, the rank, singular values and condition number of
   ``control.obsv(Φ, H)``.
2. **Bias-filter observability** (:func:`bias_gramian`): the 6-state time-varying system of
   eqs. (18)-(19) over a window of a rate history: the discrete observability Gramian
   :math:`W = \sum_k \Phi(k,0)^T H^T H \Phi(k,0)` (python-control has no time-varying Gramian;
   the sum is evaluated in closed form, see the function), its singular values and weakest direction.
3. **Stability and tuning** (:func:`steady_state`, :func:`complementary_equivalent`): the
   steady-state Kalman gain from ``control.dlqe``, the error-dynamics poles
   :math:`|\mathrm{eig}((I-KH)\Phi)| < 1` and their time constants, and the frequency responses of
   the equivalent complementary filter (field channel vs gyro channel, ``control.frequency_response``)
   with their crossover frequency per axis.

Horizontal magnetometer (§3.5, eqs. 46-49): the analysis uses the filter's own rows — the
Jacobian of :math:`R^T\,{}^h m_g^u` (eqs. 34-42 with the horizontal reference), as
:func:`fieldahrs.fm.correction_rows` builds them — and so, like the filter, it sees the rows depend
on roll and pitch: at (0, 0, 0.7) rad the magnetometer alone gives observability rank 2.  What they
say about tilt is partly the accelerometer's, repeated: the measured horizontal component
:math:`{}^h m = m - (m\cdot a)a` is formed with the *measured* gravity direction, so the
accelerometer's noise enters the magnetometer rows.  :func:`measurement_noise` gives the joint R of
:math:`z = (a^u, {}^h m^u)` with that correlation, :math:`J = \partial\,{}^h m^u / \partial a^u`
(the filter's own :func:`~fieldahrs.fm.horizontal_component`, differentiated numerically):
:math:`R = \begin{pmatrix} r_a I & r_a J^T\\ r_a J & r_m I + r_a J J^T\end{pmatrix}`.  Against it,
the filter's diagonal R is overconfident: at (0.3, -0.2, 1.2) rad its steady roll + pitch variance
is 8 % and its yaw variance 32 % below the correlated R's (``tests/test_analysis.py``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..base import MAG_REF_EXP1, PITCH_MARGIN
from ..euler import F_matrix
from ..fm import acc_model, horizontal_component, horizontal_reference, mag_model
from ..rotation import rotvec_exp

__all__ = ["measurement_jacobian", "measurement_noise", "attitude_system", "attitude_observability", "pitch_sweep",
           "bias_gramian", "bias_observability", "bias_observability_history", "steady_state",
           "complementary_equivalent", "SingularOperatingPoint", "report", "plots", "main_cli"]


class SingularOperatingPoint(ValueError):
    """The linearisation does not exist at the requested operating point."""


def _check_x(x):
    x = np.asarray(x, dtype=float)
    if x.shape != (3,) or not np.all(np.isfinite(x)):
        raise ValueError(f"attitude must be three finite angles (rad), got {x!r}")
    if abs(x[1]) >= math.pi / 2 - PITCH_MARGIN:
        raise SingularOperatingPoint(
            f"pitch {math.degrees(x[1]):.4f} deg: the Euler-angle model (eq. 3, sec θ) is singular at ±90°; "
            f"operating points need |pitch| < {math.degrees(math.pi / 2 - PITCH_MARGIN):.4f} deg")
    return x


def _unit_ref(mag_ref, horizontal):
    m = np.asarray(mag_ref, dtype=float)
    if m.shape != (3,) or not np.all(np.isfinite(m)):
        raise ValueError(f"mag_ref must be three finite numbers, got {mag_ref!r}")
    n = np.linalg.norm(m)
    if n < 1e-9:
        raise SingularOperatingPoint("mag_ref is the zero vector: no magnetic reference, nothing to linearise")
    return np.array(horizontal_reference(m)) if horizontal else m / n


def measurement_jacobian(x, mag_ref=MAG_REF_EXP1, use_acc=True, use_mag=True, horizontal_mag=False):
    """Rows of H (eqs. 30-42, with the horizontal reference of eq. 49 for ``horizontal_mag``) for
    the chosen measurements: the rows the filter itself uses (see the module note)."""
    x = _check_x(x)
    sf, cf, st, ct = math.sin(x[0]), math.cos(x[0]), math.sin(x[1]), math.cos(x[1])
    rows = []
    _, Ha = acc_model(sf, cf, st, ct)
    if use_acc:
        rows += [list(r) for r in Ha]
    if use_mag:
        mg = _unit_ref(mag_ref, horizontal_mag)
        _, Hm = mag_model(sf, cf, st, ct, math.sin(x[2]), math.cos(x[2]), *mg)
        rows += [list(r) for r in Hm]
    if not rows:
        raise ValueError("use_acc and use_mag are both False: there is no measurement")
    return np.array(rows)


def _horizontal_unit(m, a):
    """Eqs. (46)-(47): the normalised horizontal component of m with the gravity direction a
    (normalised first, as the filter's a^u is)."""
    a = np.asarray(a, float) / np.linalg.norm(a)
    h = np.array(horizontal_component(tuple(m), tuple(a)))
    return h / np.linalg.norm(h)


def measurement_noise(x, mag_ref=MAG_REF_EXP1, r_acc=4e-4, r_mag=4e-4, use_acc=True, use_mag=True,
                      horizontal_mag=False, eps=1e-6) -> np.ndarray:
    """R of the measurements of :func:`measurement_jacobian` at attitude x.

    Diagonal for the full field; with ``horizontal_mag``, the accelerometer noise that the
    horizontal component carries (module note): the blocks r_a J^T, r_m I + r_a J J^T with
    J = ∂(ʰm^u)/∂(a^u) at the predicted measurements, by central differences (step ``eps``) of the
    filter's own :func:`~fieldahrs.fm.horizontal_component`.
    """
    x = _check_x(x)
    sf, cf, st, ct = math.sin(x[0]), math.cos(x[0]), math.sin(x[1]), math.cos(x[1])
    n = 3 * (int(use_acc) + int(use_mag))
    if n == 0:
        raise ValueError("use_acc and use_mag are both False: there is no measurement")
    R = np.diag([r_acc] * (3 if use_acc else 0) + [r_mag] * (3 if use_mag else 0))
    if not (use_mag and horizontal_mag):
        return R
    a = np.array(acc_model(sf, cf, st, ct)[0])
    mg = _unit_ref(mag_ref, False)
    m = np.array(mag_model(sf, cf, st, ct, math.sin(x[2]), math.cos(x[2]), *mg)[0])    # R^T m_g^u
    J = np.empty((3, 3))
    for j in range(3):
        d = np.zeros(3)
        d[j] = eps
        J[:, j] = (_horizontal_unit(m, a + d) - _horizontal_unit(m, a - d)) / (2 * eps)
    k = 3 if use_acc else 0
    R[k:, k:] += r_acc * J @ J.T
    if use_acc:
        R[:3, 3:] = r_acc * J.T
        R[3:, :3] = r_acc * J
    return R


def attitude_system(x, omega=(0.0, 0.0, 0.0), dt=0.01, mag_ref=MAG_REF_EXP1, use_acc=True, use_mag=True,
                    horizontal_mag=False):
    """The linearised discrete filter model at an operating point as a ``control.StateSpace``.

    State: roll, pitch, yaw error; A = Φ = I + F Δt (F of eq. 8 at x, ω); B = I Δt (gyro error in);
    C = H (eqs. 30-42); D = 0.
    """
    import control
    x = _check_x(x)
    w = np.asarray(omega, dtype=float)
    if w.shape != (3,) or not np.all(np.isfinite(w)):
        raise ValueError(f"omega must be three finite rates (rad/s), got {omega!r}")
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"dt must be positive, got {dt!r}")
    Phi = np.eye(3) + F_matrix(x[0], x[1], *w) * dt
    H = measurement_jacobian(x, mag_ref, use_acc, use_mag, horizontal_mag)
    return control.ss(Phi, np.eye(3) * dt, H, np.zeros((H.shape[0], 3)), dt)


@dataclass
class Observability:
    rank: int
    singular_values: np.ndarray
    condition: float              #: σ_max/σ_min (inf when rank deficient)
    unobservable: np.ndarray      #: (3, 3 - rank) basis of the unobservable directions

    def observes(self, axis: int, tol=1e-8) -> bool:
        """Is state ``axis`` (0 roll, 1 pitch, 2 yaw) observable on its own, i.e. orthogonal to
        every unobservable direction?"""
        if self.unobservable.size == 0:
            return True
        e = np.zeros(3)
        e[axis] = 1.0
        return np.linalg.norm(self.unobservable.T @ e) < tol


def _obs_summary(O, n, rtol=1e-9):
    _, s, vt = np.linalg.svd(O)
    tol = rtol * max(s[0], 1e-300)
    rank = int(np.sum(s > tol))
    cond = float(s[0] / s[n - 1]) if rank == n else math.inf
    return Observability(rank, s, cond, vt[rank:].T)


def attitude_observability(x, omega=(0.0, 0.0, 0.0), dt=0.01, **kw) -> Observability:
    """Rank, singular values and condition number of ``control.obsv(Φ, H)`` at an operating point."""
    import control
    sys = attitude_system(x, omega, dt, **kw)
    return _obs_summary(control.obsv(sys.A, sys.C), 3)


def pitch_sweep(pitches_deg, roll=0.0, yaw=0.3, **kw):
    """Condition number of the observability matrix along a pitch sweep (degrees)."""
    return np.array([attitude_observability((roll, math.radians(p), yaw), **kw).condition for p in pitches_deg])


# ----------------------------------------------------------------------------- bias filter
_T = np.block([[np.eye(3), np.eye(3)], [np.zeros((3, 3)), np.eye(3)]])   # (m, b) -> (m̃, b)


def bias_gramian(gyro, dt):
    """Observability Gramian of the bias filter (eqs. 18-19) over a window of rates (N,3).

    In the filter's internal coordinates (m = m̃ - b, b), Φ(k,0) = diag(Q_k, I) with Q_k the
    accumulated exact rotation exp(-S(ω)Δt) (the same ``rotvec_exp`` the filter uses) and H = (I I),
    so :math:`W_{int} = \\sum_k [Q_k\\; I]^T[Q_k\\; I] = [[N I, S^T], [S, N I]]`,
    :math:`S = \\sum_k Q_k`.  It is returned in the paper's coordinates (m̃, b):
    :math:`W = T^{-T} W_{int} T^{-1}`.  A zero rate history gives rank 3 (the bias is not observable).
    """
    w = np.asarray(gyro, dtype=float)
    if w.ndim != 2 or w.shape[1] != 3 or len(w) == 0:
        raise ValueError(f"gyro must have shape (N, 3) with N >= 1, got {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError("gyro must be finite")
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"dt must be positive, got {dt!r}")
    Q = np.eye(3)
    S = np.eye(3)           # k = 0 term (measurement at the window start)
    for gx, gy, gz in w[1:].tolist():
        Q = np.array(rotvec_exp(-gx * dt, -gy * dt, -gz * dt)).reshape(3, 3) @ Q
        S += Q
    n = len(w)
    W_int = np.block([[n * np.eye(3), S.T], [S, n * np.eye(3)]])
    Ti = np.linalg.inv(_T)
    return Ti.T @ W_int @ Ti


@dataclass
class BiasObservability:
    rank: int
    singular_values: np.ndarray   #: of the Gramian, descending
    weakest: np.ndarray           #: (6,) direction of the smallest singular value, (m̃, b)
    weakest_bias_axis: np.ndarray  #: its bias part, normalised (which bias direction is weakest)


def bias_observability(gyro, dt, rtol=1e-9) -> BiasObservability:
    W = bias_gramian(gyro, dt)
    U, s, _ = np.linalg.svd(W)
    rank = int(np.sum(s > rtol * s[0]))
    v = U[:, -1]
    b = v[3:]
    nb = np.linalg.norm(b)
    return BiasObservability(rank, s, v, b / nb if nb > 0 else b)


def bias_observability_history(gyro, dt, window: float = 60.0, every: float = 10.0):
    """Smallest Gramian singular value (normalised by the window length) and the body-z share of
    the weakest bias direction, for sliding windows: ``(t, sigma_min, z_share)``."""
    w = np.asarray(gyro, dtype=float)
    n = max(2, int(round(window / dt)))
    step = max(1, int(round(every / dt)))
    ts, smin, zs = [], [], []
    for k0 in range(0, len(w) - n + 1, step):
        r = bias_observability(w[k0:k0 + n], dt)
        ts.append((k0 + n) * dt)
        smin.append(r.singular_values[-1] / n)
        zs.append(abs(r.weakest_bias_axis[2]))
    return np.array(ts), np.array(smin), np.array(zs)


# ----------------------------------------------------------------------------- steady state
@dataclass
class SteadyState:
    K: np.ndarray         #: filter-form gain (3, m): x̂ = x̂⁻ + K(z - h)
    P: np.ndarray         #: steady a-priori covariance (dlqe's Riccati solution)
    poles: np.ndarray     #: eig((I - KH)Φ)
    time_constants: np.ndarray  #: -Δt / ln|pole|, s (ascending)
    dt: float
    Phi: np.ndarray       #: the transition matrix used
    H: np.ndarray         #: the measurement matrix used


def steady_state(x=(0.0, 0.0, 0.3), omega=(0.0, 0.0, 0.0), dt=0.01, Q=1e-6, R=None, mag_ref=MAG_REF_EXP1,
                 r_acc=4e-4, r_mag=4e-4, H=None, **kw) -> SteadyState:
    """Steady-state Kalman gain (``control.dlqe``) and error-dynamics poles at an operating point.

    ``Q`` is the process-noise density (rad²/s, scalar or 3); R defaults to
    :func:`measurement_noise` (FM's ``r_acc``, ``r_mag``, with the horizontal component's
    accelerometer noise when ``horizontal_mag``); pass ``H`` (m, 3) and ``R`` to analyse another
    measurement (e.g. H = I for the EKF baseline, or FM's own diagonal R).
    """
    import control
    if H is None:
        sys = attitude_system(x, omega, dt, mag_ref, **kw)
        Phi, H = sys.A, sys.C
        if R is None:
            R = measurement_noise(x, mag_ref, r_acc, r_mag, kw.get("use_acc", True), kw.get("use_mag", True),
                                  kw.get("horizontal_mag", False))
    else:
        x = _check_x(x)
        Phi = np.eye(3) + F_matrix(x[0], x[1], *np.asarray(omega, float)) * dt
        H = np.asarray(H, float)
    R = np.atleast_2d(np.asarray(R, float))
    Qd = np.diag(np.broadcast_to(np.asarray(Q, float), (3,))) * dt
    if np.any(np.diag(Qd) < 0) or np.any(np.linalg.eigvalsh(0.5 * (R + R.T)) <= 0):
        raise ValueError("Q must be non-negative and R positive definite")
    obs = _obs_summary(control.obsv(Phi, H), 3)
    if obs.rank < 3:
        raise SingularOperatingPoint(f"the pair (Φ, H) is not observable (rank {obs.rank}): no steady-state gain")
    _, P, _ = control.dlqe(Phi, np.eye(3), H, Qd, R)
    P = np.asarray(P)
    K = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
    poles = np.linalg.eigvals((np.eye(3) - K @ H) @ Phi)
    tc = np.sort(-dt / np.log(np.abs(poles)))
    return SteadyState(K, P, poles, tc, dt, Phi, H)


def complementary_equivalent(ss: SteadyState, omegas=None):
    r"""Frequency responses of the steady filter seen as a complementary filter, per axis.

    The filter is :math:`\hat x_k = A\hat x_{k-1} + (I-KH)\Delta\theta_k + K z_k` with
    :math:`A = (I-KH)\Phi`.  Writing the field measurement as an angle measurement
    :math:`z = H x_m`, the field channel is :math:`L(z) = (I - A z^{-1})^{-1} K H` (a low-pass) and
    the gyro channel, which carries the integrated angle increments, is its complement
    :math:`G = I - L` (a high-pass).  Returns ``(omega, |L_ii|, |G_ii|, crossover)`` with the
    crossover the angular frequency (rad/s) where :math:`|L_{ii}| = |G_{ii}|` on each axis.
    """
    import control
    dt, H = ss.dt, ss.H
    A = (np.eye(3) - ss.K @ H) @ ss.Phi
    KH = ss.K @ H
    # state x_{k-1}, input x_m,k, output x_k = A x_{k-1} + KH x_m,k  ->  C = A, D = KH
    sysL = control.ss(A, KH, A, KH, dt)
    if omegas is None:
        omegas = np.logspace(-3, math.log10(math.pi / dt) - 1e-9, 800)
    resp = control.frequency_response(sysL, omega=omegas, squeeze=False)
    Lf = np.asarray(resp.complex)                                       # (out, in, freq)
    omegas = np.asarray(resp.omega)
    Lmag = np.abs(np.array([Lf[i, i] for i in range(3)]))
    Gmag = np.abs(np.array([1.0 - Lf[i, i] for i in range(3)]))
    cross = np.full(3, np.nan)
    for i in range(3):
        d = np.log(Lmag[i]) - np.log(Gmag[i])
        idx = np.flatnonzero(np.diff(np.sign(d)) != 0)
        if idx.size:
            j = idx[0]
            f = d[j] / (d[j] - d[j + 1])
            cross[i] = math.exp(math.log(omegas[j]) + f * (math.log(omegas[j + 1]) - math.log(omegas[j])))
    return omegas, Lmag, Gmag, cross


# ----------------------------------------------------------------------------- report
def report(scenario_gyro=None, dt=0.01, pitches=(0, 30, 60, 80, 85, 88, 89, 89.9)) -> str:
    """A text summary of the analyses (what the CLI prints)."""
    lines = ["Attitude observability (FM, level, yaw 0.3 rad, still):"]
    for label, kw in (("full field", {}), ("horizontal magnetometer", {"horizontal_mag": True}),
                      ("accelerometer only", {"use_mag": False}), ("magnetometer only", {"use_acc": False}),
                      ("horizontal magnetometer only", {"use_acc": False, "horizontal_mag": True})):
        o = attitude_observability((0.0, 0.0, 0.3), **kw)
        obs = [n for i, n in enumerate(("roll", "pitch", "yaw")) if o.observes(i)]
        lines.append(f"  {label:<30} rank {o.rank}, condition {o.condition:.3g}, observes "
                     f"{', '.join(obs) or 'no single angle (one direction, about the field, is unobservable)'}")
    cond = pitch_sweep(pitches)
    lines.append("Condition number along a pitch sweep: " +
                 ", ".join(f"{p:g}°: {c:.3g}" for p, c in zip(pitches, cond)))
    ss = steady_state()
    om, L, G, cross = complementary_equivalent(ss)
    lines.append("Steady-state FM (Q = 1e-6 rad²/s, R = 4e-4, 100 Hz): poles |λ| = " +
                 ", ".join(f"{abs(p):.6f}" for p in ss.poles) + "; time constants " +
                 ", ".join(f"{t:.2f} s" for t in ss.time_constants))
    lines.append("Equivalent complementary filter crossover (rad/s): roll {:.3f}, pitch {:.3f}, yaw {:.3f}"
                 " (CF with tau = 1/crossover)".format(*cross))
    hc = steady_state(horizontal_mag=True)
    hd = steady_state(horizontal_mag=True, R=np.diag([4e-4] * 6))
    lines.append("Horizontal magnetometer, steady std (deg) with the accelerometer noise it carries: " +
                 ", ".join(f"{math.degrees(math.sqrt(v)):.3f}" for v in np.diag(hc.P)) +
                 "; with FM's diagonal R (overconfident): " +
                 ", ".join(f"{math.degrees(math.sqrt(v)):.3f}" for v in np.diag(hd.P)))
    if scenario_gyro is not None:
        for name, g in scenario_gyro.items():
            r = bias_observability(g, dt)
            s = r.singular_values
            lines.append(f"Bias-filter Gramian, {name}: σ_min/σ_max = {s[-1] / s[0]:.3g}, weakest bias "
                         f"direction (body) {np.round(r.weakest_bias_axis, 3).tolist()}")
    return "\n".join(lines)


def main_cli(args) -> int:
    """``fieldahrs analyse``: print the report and save the plots."""
    import pathlib
    from ..sim.vehicle import scenario
    gyros = {}
    for name in args.scenario or []:
        tr = scenario(name)
        gyros[name] = tr.omega
    print(report(gyros))
    if args.out:
        out = pathlib.Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        for p in plots(out, gyros):
            print(f"saved {p}")
    return 0


def plots(out, gyros, dt=0.01):
    from .plotting import pyplot, save
    plt = pyplot()
    paths = []
    p = np.linspace(0, 89.9, 200)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(p, pitch_sweep(p))
    ax.set_xlabel("pitch (deg)")
    ax.set_ylabel("condition number of obsv(Φ, H)")
    ax.set_title("FM attitude observability vs pitch")
    paths.append(save(fig, out / "observability_vs_pitch.png"))
    if gyros:
        fig, ax = plt.subplots(figsize=(8, 4))
        for name, g in gyros.items():
            t, s, z = bias_observability_history(g, dt)
            ax.semilogy(t, s, label=f"{name}")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("σ_min of the bias Gramian / window samples")
        ax.set_title("Magnetometer-bias observability (60 s windows)")
        ax.legend()
        paths.append(save(fig, out / "bias_observability.png"))
    om, L, G, cross = complementary_equivalent(steady_state())
    fig, ax = plt.subplots(figsize=(7, 4))
    for i, n in enumerate(("roll", "pitch", "yaw")):
        ax.loglog(om, L[i], color=f"C{i}", label=f"{n}: field channel")
        ax.loglog(om, G[i], color=f"C{i}", ls="--", label=f"{n}: gyro channel")
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel("|gain|")
    ax.set_title("Steady-state FM as a complementary filter")
    ax.legend(fontsize=7)
    paths.append(save(fig, out / "complementary_bode.png"))
    return paths
