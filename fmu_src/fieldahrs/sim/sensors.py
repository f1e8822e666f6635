"""Sensor models: MEMS AHRS (gyro, accelerometer, magnetometer), FOG-grade reference, DVL.

Every model is deterministic for a given seed; each error source draws from its own
stream (``numpy.random.SeedSequence.spawn``), so changing one parameter leaves the others'
noise unchanged.

Gyro and accelerometer
----------------------
:math:`y = (I + S)\\,u + b_0 + b(t) + n`, with u the true body rate or specific force
:math:`f_b = R^T(a_{NED} - (0, 0, g))`, S a scale-factor error, :math:`b_0` the turn-on bias
(drawn once per run, 1σ = datasheet initial bias error), b(t) the in-run bias
and n white noise of density N (σ = N·√rate).  The in-run bias is a first-order Gauss–Markov
process of correlation time τ_c and standard deviation σ_GM = B / 0.618, so that its Allan
deviation peaks at the datasheet bias instability B near averaging time 1.89 τ_c.

Magnetometer (paper eq. 11)
---------------------------
:math:`\\tilde m = S_{si}\\, R^T m_g + b_{hi} + b_s + d(t) + n` — soft-iron matrix
:math:`S_{si}` and hard-iron bias :math:`b_{hi}` of the vehicle, the sensor's own offset
:math:`b_s`, an optional random-walk disturbance d(t) (density ``mag_drift``, µT/√s) and
white noise.

Saturation (clip at the range) is on by default; quantisation to a given LSB is optional.

Presets
-------
Values from the LORD MicroStrain datasheets the paper cites ([26], [29]); the paper's own
Table 2 gives 10°/h gyro bias instability for the 3DM-GX4-25.  Where a datasheet states a
bound (±) it is used as 1σ.  Correlation times are not in the datasheets; 300 s is assumed.
The vehicle's hard- and soft-iron distortion is not a sensor property: the defaults here are
assumptions typical of a small ROV, to be overridden per vehicle.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ..base import GRAVITY, MAG_REF_EXP1, MAG_REF_EXP2
from ..rotation import euler_to_dcm_array, wrap_angle_array
from .vehicle import Trajectory

__all__ = ["ImuPreset", "DvlPreset", "ReferencePreset", "IMU_PRESETS", "DVL_PRESETS", "REFERENCE_PRESETS",
           "POOL_FIELDS", "SensorConfig", "SensorData", "simulate", "simulate_dvl", "reference_attitude",
           "gauss_markov"]

_DEG = math.pi / 180.0


@dataclass(frozen=True)
class ImuPreset:
    """MEMS AHRS error parameters (SI units; magnetometer in µT)."""
    name: str
    source: str
    rate: float                    #: Hz
    gyro_noise_density: float      #: rad/s/√Hz
    gyro_bias_instability: float   #: rad/s (Allan deviation floor)
    gyro_bias_corr_time: float     #: s
    gyro_turn_on_bias: float       #: rad/s, 1σ
    gyro_scale_error: float        #: fraction, 1σ
    gyro_range: float              #: rad/s
    acc_noise_density: float       #: m/s²/√Hz
    acc_bias_instability: float    #: m/s²
    acc_bias_corr_time: float      #: s
    acc_turn_on_bias: float        #: m/s², 1σ
    acc_scale_error: float         #: fraction, 1σ
    acc_range: float               #: m/s²
    mag_noise_density: float       #: µT/√Hz
    mag_turn_on_bias: float        #: µT, 1σ (sensor offset, not the vehicle's hard iron)
    mag_range: float               #: µT


_MG = 1e-3 * GRAVITY   # one milli-g in m/s²

IMU_PRESETS = {
    "3dm_gx4_25": ImuPreset(
        name="3dm_gx4_25",
        source="LORD MicroStrain 3DM-GX4-25 datasheet / user manual 8500-0047 rev. C (paper ref. [26]); "
               "gyro bias instability 10°/h as in the paper's Table 2",
        rate=100.0,
        gyro_noise_density=0.005 * _DEG, gyro_bias_instability=10.0 * _DEG / 3600.0,
        gyro_bias_corr_time=300.0, gyro_turn_on_bias=0.08 * _DEG, gyro_scale_error=0.0005,
        gyro_range=300.0 * _DEG,
        acc_noise_density=100e-6 * GRAVITY, acc_bias_instability=0.04 * _MG, acc_bias_corr_time=300.0,
        acc_turn_on_bias=2.0 * _MG, acc_scale_error=0.0005, acc_range=5.0 * GRAVITY,
        mag_noise_density=100e-6 * 100.0, mag_turn_on_bias=0.003 * 100.0, mag_range=2.5 * 100.0),
    "3dm_gx3_25": ImuPreset(
        name="3dm_gx3_25",
        source="LORD MicroStrain 3DM-GX3-25 product datasheet (2014, paper ref. [29])",
        rate=100.0,
        gyro_noise_density=0.03 * _DEG, gyro_bias_instability=18.0 * _DEG / 3600.0,
        gyro_bias_corr_time=300.0, gyro_turn_on_bias=0.25 * _DEG, gyro_scale_error=0.005,
        gyro_range=300.0 * _DEG,
        acc_noise_density=80e-6 * GRAVITY, acc_bias_instability=0.04 * _MG, acc_bias_corr_time=300.0,
        acc_turn_on_bias=3.0 * _MG, acc_scale_error=0.005, acc_range=5.0 * GRAVITY,
        mag_noise_density=100e-6 * 100.0, mag_turn_on_bias=0.01 * 100.0, mag_range=2.5 * 100.0),
}


@dataclass(frozen=True)
class DvlPreset:
    """Doppler velocity log error parameters."""
    name: str
    source: str
    rate: float            #: ping rate, Hz
    noise: float           #: white noise per ping, m/s (1σ)
    scale_error: float     #: scale-factor error, fraction (1σ, drawn once per run and axis)
    offset: float          #: velocity offset, m/s (1σ, drawn once per run and axis)
    dropout_rate: float    #: dropouts per second
    dropout_duration: float  #: mean dropout length, s
    range: float           #: m/s


DVL_PRESETS = {
    "rdi_navigator": DvlPreset(
        "rdi_navigator", "Teledyne RD Instruments Navigator DVL technical manual P/N 957-6172-00 (paper ref. "
        "[28]): long-term accuracy ±0.2 % ±0.1 cm/s", rate=5.0, noise=0.003, scale_error=0.002,
        offset=0.001, dropout_rate=0.002, dropout_duration=2.0, range=10.0),
    "navquest600_micro": DvlPreset(
        "navquest600_micro", "LinkQuest NavQuest 600 Micro DVL user's guide (paper ref. [30]): accuracy "
        "±0.2 % ±1 mm/s", rate=5.0, noise=0.005, scale_error=0.002, offset=0.001,
        dropout_rate=0.005, dropout_duration=2.0, range=10.0),
}


@dataclass(frozen=True)
class ReferencePreset:
    """Reference attitude sensor: slowly varying errors of the stated accuracy."""
    name: str
    source: str
    roll_pitch_std: float   #: rad
    heading_std: float      #: rad
    corr_time: float        #: s


REFERENCE_PRESETS = {
    "spatial_fog": ReferencePreset(
        "spatial_fog", "Advanced Navigation Spatial FOG reference manual v2.2 (paper ref. [27], Table 1): "
        "roll/pitch 0.01°, heading 0.05°", 0.01 * _DEG, 0.05 * _DEG, 60.0),
    "truth": ReferencePreset("truth", "error-free reference", 0.0, 0.0, 1.0),
}

#: the paper's m_g of the two pools (µT)
POOL_FIELDS = {"exp1": MAG_REF_EXP1, "exp2": MAG_REF_EXP2}


def _finite(name, v, nonneg=True):
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {v!r}") from None
    if not math.isfinite(x) or (nonneg and x < 0):
        raise ValueError(f"{name} must be a {'non-negative ' if nonneg else ''}finite number, got {v!r}")
    return x


@dataclass
class SensorConfig:
    """Everything the sensor simulation needs; validated by :meth:`check`.

    ``preset`` is a name of :data:`IMU_PRESETS` or an :class:`ImuPreset`; ``overrides`` replaces
    preset fields by name (e.g. ``{"gyro_noise_density": 0}``).
    """
    preset: object = "3dm_gx4_25"
    overrides: dict = field(default_factory=dict)
    mag_ref: tuple = MAG_REF_EXP1                 #: true geomagnetic field, NED µT
    hard_iron: tuple = (4.0, -2.5, 6.0)           #: vehicle hard-iron bias, µT
    soft_iron: tuple = ((1.02, 0.01, -0.005), (0.01, 0.985, 0.008), (-0.005, 0.008, 1.01))
    mag_drift: float = 0.0                        #: random-walk disturbance density, µT/√s
    saturate: bool = True
    quantise: tuple | None = None                 #: (gyro LSB rad/s, acc LSB m/s², mag LSB µT)
    gravity: float = GRAVITY

    @classmethod
    def at_location(cls, lat, lon, alt=0.0, date=None, model=None, **kw) -> "SensorConfig":
        """A configuration whose true field is the World Magnetic Model's at a place and date
        (:func:`fieldahrs.sim.geomag.field`)."""
        from .geomag import field
        return cls(mag_ref=tuple(field(lat, lon, alt, date, model)), **kw)

    def imu(self) -> ImuPreset:
        p = self.preset
        if isinstance(p, str):
            if p not in IMU_PRESETS:
                raise ValueError(f"unknown sensor preset {p!r}; choose one of {', '.join(IMU_PRESETS)}")
            p = IMU_PRESETS[p]
        elif not isinstance(p, ImuPreset):
            raise ValueError(f"preset must be a preset name or an ImuPreset, got {p!r}")
        names = {f.name for f in fields(ImuPreset)} - {"name", "source"}
        for k, v in (self.overrides or {}).items():
            if k not in names:
                raise ValueError(f"unknown sensor parameter {k!r} in overrides; known: {', '.join(sorted(names))}")
            _finite(k, v)
        p = replace(p, **(self.overrides or {}))
        for f in fields(p):
            if f.name not in ("name", "source"):
                _finite(f.name, getattr(p, f.name))
        if p.rate <= 0:
            raise ValueError(f"rate must be positive, got {p.rate}")
        for r in ("gyro_range", "acc_range", "mag_range", "gyro_bias_corr_time", "acc_bias_corr_time"):
            if getattr(p, r) <= 0:
                raise ValueError(f"{r} must be positive, got {getattr(p, r)}")
        return p

    def check(self):
        imu = self.imu()
        mg = np.asarray(self.mag_ref, dtype=float)
        if mg.shape != (3,) or not np.all(np.isfinite(mg)) or np.linalg.norm(mg) == 0:
            raise ValueError(f"mag_ref must be three finite numbers, not all zero, got {self.mag_ref!r}")
        hi = np.asarray(self.hard_iron, dtype=float)
        if hi.shape != (3,) or not np.all(np.isfinite(hi)):
            raise ValueError(f"hard_iron must be three finite numbers (µT), got {self.hard_iron!r}")
        si = np.asarray(self.soft_iron, dtype=float)
        if si.shape != (3, 3) or not np.all(np.isfinite(si)):
            raise ValueError(f"soft_iron must be a finite 3x3 matrix, got {self.soft_iron!r}")
        if abs(np.linalg.det(si)) < 1e-6:
            raise ValueError("soft_iron must be invertible")
        _finite("mag_drift", self.mag_drift)
        _finite("gravity", self.gravity)
        if self.quantise is not None:
            q = tuple(self.quantise)
            if len(q) != 3:
                raise ValueError("quantise must be (gyro LSB, acc LSB, mag LSB)")
            for n, v in zip(("quantise[gyro]", "quantise[acc]", "quantise[mag]"), q):
                if _finite(n, v) <= 0:
                    raise ValueError(f"{n} must be positive")
        return imu, mg, hi, si


@dataclass
class SensorData:
    """Simulated AHRS (and optionally DVL) output with the truth behind it."""
    t: np.ndarray
    dt: float
    gyro: np.ndarray      #: (N,3) rad/s
    acc: np.ndarray       #: (N,3) m/s²
    mag: np.ndarray       #: (N,3) µT
    truth: Trajectory
    mag_ref: np.ndarray   #: the true field (NED µT)
    gyro_bias: np.ndarray  #: (N,3) total gyro bias, rad/s
    mag_bias: np.ndarray   #: (3,) total constant magnetometer offset (hard iron + sensor), µT
    dvl: np.ndarray | None = None  #: (N,3) body velocity, m/s, NaN in dropouts
    preset: str = ""
    seed: int = 0


def gauss_markov(rng, n, dt, sigma, tau, dims=3):
    r"""First-order Gauss–Markov samples (n, dims), stationary start: :math:`x_k = a x_{k-1} + w_k`,
    :math:`a = e^{-\Delta t/\tau}` (the recursion written out, numpy only: the sensor FMU needs no
    scipy; the floats of ``scipy.signal.lfilter([1], [1, -a], w)``, tested)."""
    if sigma == 0:
        return np.zeros((n, dims))
    a = math.exp(-dt / tau)
    w = rng.normal(size=(n, dims)) * sigma * math.sqrt(1 - a * a)
    w[0] = rng.normal(size=dims) * sigma
    x = w.T.tolist()                   # one list per component: the recursion on Python floats
    for c in x:
        for k in range(1, n):
            c[k] = c[k] + a * c[k - 1]
    return np.array(x).T.copy()


def _white(rng, n, density, rate, dims=3):
    return rng.normal(size=(n, dims)) * (density * math.sqrt(rate)) if density > 0 else np.zeros((n, dims))


def simulate(traj: Trajectory, config: SensorConfig | None = None, seed: int = 0, dvl=None) -> SensorData:
    """Simulate the AHRS (and a DVL, if ``dvl`` names a preset) along a trajectory.

    The trajectory's rate must equal the preset's rate (build the trajectory with
    ``rate=preset.rate``); a mismatch is an error rather than a silent resampling.
    """
    config = SensorConfig() if config is None else config
    imu, mg, hi, si = config.check()
    if abs(traj.rate - imu.rate) > 1e-9 * imu.rate:
        raise ValueError(f"trajectory rate {traj.rate} Hz differs from the sensor rate {imu.rate} Hz")
    try:
        seed = int(seed)
    except (TypeError, ValueError):
        raise ValueError(f"seed must be an integer, got {seed!r}") from None
    if seed < 0:
        raise ValueError(f"seed must be non-negative, got {seed}")
    ss = np.random.SeedSequence(seed)
    (r_gw, r_gb, r_g0, r_gs, r_aw, r_ab, r_a0, r_as, r_mw, r_m0, r_md, r_dvl) = (
        np.random.default_rng(s) for s in ss.spawn(12))
    n, dt, rate = len(traj), traj.dt, traj.rate
    R = euler_to_dcm_array(traj.euler)                         # body -> NED
    g = np.array([0.0, 0.0, config.gravity])
    f_true = np.einsum("nji,nj->ni", R, traj.acc - g)           # specific force, body
    m_true = np.einsum("nji,j->ni", R, mg)                      # R^T m_g
    # gyro
    g_bias = (r_g0.normal(size=3) * imu.gyro_turn_on_bias
              + gauss_markov(r_gb, n, dt, imu.gyro_bias_instability / 0.618, imu.gyro_bias_corr_time))
    g_scale = 1.0 + r_gs.normal(size=3) * imu.gyro_scale_error
    gyro = traj.omega * g_scale + g_bias + _white(r_gw, n, imu.gyro_noise_density, rate)
    # accelerometer
    a_bias = (r_a0.normal(size=3) * imu.acc_turn_on_bias
              + gauss_markov(r_ab, n, dt, imu.acc_bias_instability / 0.618, imu.acc_bias_corr_time))
    a_scale = 1.0 + r_as.normal(size=3) * imu.acc_scale_error
    acc = f_true * a_scale + a_bias + _white(r_aw, n, imu.acc_noise_density, rate)
    # magnetometer, eq. (11)
    b_s = r_m0.normal(size=3) * imu.mag_turn_on_bias
    mag = m_true @ si.T + hi + b_s + _white(r_mw, n, imu.mag_noise_density, rate)
    if config.mag_drift > 0:
        mag += np.cumsum(r_md.normal(size=(n, 3)) * config.mag_drift * math.sqrt(dt), axis=0)
    if config.quantise is not None:
        for arr, lsb in zip((gyro, acc, mag), config.quantise):
            arr[:] = np.round(arr / lsb) * lsb
    if config.saturate:
        np.clip(gyro, -imu.gyro_range, imu.gyro_range, out=gyro)
        np.clip(acc, -imu.acc_range, imu.acc_range, out=acc)
        np.clip(mag, -imu.mag_range, imu.mag_range, out=mag)
    out = SensorData(traj.t.copy(), dt, gyro, acc, mag, traj, mg.copy(), g_bias, hi + b_s,
                     preset=imu.name, seed=seed)
    if dvl is not None:
        out.dvl = simulate_dvl(traj, dvl, rng=r_dvl, R=R)
    return out


def simulate_dvl(traj: Trajectory, preset="rdi_navigator", seed: int = 0, rng=None, R=None) -> np.ndarray:
    """Body-frame DVL velocity at the trajectory's samples: each ping held until the next,
    NaN during dropouts."""
    if isinstance(preset, str):
        if preset not in DVL_PRESETS:
            raise ValueError(f"unknown DVL preset {preset!r}; choose one of {', '.join(DVL_PRESETS)}")
        preset = DVL_PRESETS[preset]
    for f in fields(preset):
        if f.name not in ("name", "source"):
            _finite(f.name, getattr(preset, f.name))
    if preset.rate <= 0:
        raise ValueError(f"rate must be positive, got {preset.rate}")
    rng = np.random.default_rng(seed) if rng is None else rng
    n, dt = len(traj), traj.dt
    if R is None:
        R = euler_to_dcm_array(traj.euler)
    u = np.einsum("nji,nj->ni", R, traj.vel)
    scale = 1.0 + rng.normal(size=3) * preset.scale_error
    offset = rng.normal(size=3) * preset.offset
    ping_every = max(1, int(round(traj.rate / preset.rate)))
    pings = np.arange(0, n, ping_every)
    meas = u[pings] * scale + offset + rng.normal(size=(len(pings), 3)) * preset.noise
    np.clip(meas, -preset.range, preset.range, out=meas)
    out = np.repeat(meas, ping_every, axis=0)[:n]
    if preset.dropout_rate > 0:
        lost = np.zeros(n, dtype=bool)
        k = 0
        p_start = preset.dropout_rate * dt
        starts = np.flatnonzero(rng.random(n) < p_start)
        lengths = rng.exponential(preset.dropout_duration, size=len(starts))
        for s, L in zip(starts, lengths):
            if s >= k:
                e = min(n, s + max(1, int(L / dt)))
                lost[s:e] = True
                k = e
        out[lost] = np.nan
    return out


def reference_attitude(traj: Trajectory, preset="spatial_fog", seed: int = 0) -> np.ndarray:
    """Reference Euler angles as an attitude sensor would give them (truth + its errors)."""
    if isinstance(preset, str):
        if preset not in REFERENCE_PRESETS:
            raise ValueError(f"unknown reference preset {preset!r}; choose one of {', '.join(REFERENCE_PRESETS)}")
        preset = REFERENCE_PRESETS[preset]
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 7]))
    e = gauss_markov(rng, len(traj), traj.dt, 1.0, preset.corr_time)
    e *= np.array([preset.roll_pitch_std, preset.roll_pitch_std, preset.heading_std])
    ref = traj.euler + e
    ref[:, 0] = wrap_angle_array(ref[:, 0])
    ref[:, 2] = wrap_angle_array(ref[:, 2])
    return ref
