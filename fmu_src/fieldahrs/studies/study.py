"""One simulated run of the paper's experiments: scenario + sensors + estimators -> tables.

:func:`run_study` simulates a scenario with a sensor preset and seed, runs a list of
estimators on the same data and returns a :class:`StudyResult` holding

* the attitude-error statistics of the paper's Table 3 (Mn, MnA, Std, PtP per axis, degrees,
  errors wrapped, against the reference attitude), and
* the dead-reckoned end point and its distance to the destination (the origin), as in Table 4,

with a plain-text rendering (:meth:`StudyResult.to_text`) and a CSV export
(:meth:`StudyResult.to_csv`).
"""
from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field

import numpy as np

from .. import METHODS
from ..base import run
from ..metrics import STAT_NAMES, euler_errors, paper_stats
from ..sim.navigation import dead_reckon, end_point_error
from ..sim.sensors import POOL_FIELDS, SensorConfig, reference_attitude, simulate
from ..sim.vehicle import scenario as make_scenario

__all__ = ["parse_estimator", "score_methods", "run_study", "StudyResult", "DEFAULT_ESTIMATORS", "SCENARIO_DEFAULTS"]

_BY_NAME = {cls.name: cls for cls in METHODS.values()}

#: sensor preset, DVL preset and pool field the paper used for each scenario
SCENARIO_DEFAULTS = {
    "exp1_circle": ("3dm_gx4_25", "rdi_navigator", "exp1"),
    "exp2_circle": ("3dm_gx3_25", "navquest600_micro", "exp2"),
    "exp2_rectangle": ("3dm_gx3_25", "navquest600_micro", "exp2"),
    "static": ("3dm_gx4_25", "rdi_navigator", "exp1"),
}

DEFAULT_ESTIMATORS = ("FM+bias", "FM", "SR+bias", "SR", "NECF+bias", "NECF", "EKF+bias", "EKF",
                      "CF+bias", "CF")


def parse_estimator(spec):
    """``"FM"``, ``"FM+bias"``, ``"FM+horizontal+bias"``, ... or ``(label, cls, kwargs)``.

    The studies reproduce the paper, so its filters run as the paper has them: without the
    innovation gates (``gate=False``) unless the spec says ``+gate``.  Returns ``(label, cls, kwargs)``.
    """
    if isinstance(spec, tuple):
        if len(spec) != 3:
            raise ValueError(f"an estimator spec tuple is (label, class, kwargs), got {spec!r}")
        return spec
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"estimator must be a name like 'FM+bias', got {spec!r}")
    name, *opts = spec.split("+")
    if name not in _BY_NAME:
        raise ValueError(f"unknown estimator {name!r} in {spec!r}; choose one of {', '.join(_BY_NAME)}")
    kw = {"gate": False}
    for o in opts:
        if o == "bias":
            kw["bias_compensation"] = True
        elif o == "horizontal" and name == "FM":
            kw["horizontal_mag"] = True
        elif o == "gate":
            kw.pop("gate")
        else:
            raise ValueError(f"unknown option {o!r} in estimator {spec!r} (known: bias, gate, horizontal for FM)")
    return spec, _BY_NAME[name], kw


@dataclass
class StudyResult:
    scenario: str
    preset: str
    seed: int
    skip: float
    attitude: list = field(default_factory=list)        #: [{"method", "stats": {name: (3,) deg}}]
    dead_reckoning: list = field(default_factory=list)  #: [{"method", "end": (3,), "distance": m}]
    estimates: dict = field(default_factory=dict)       #: method -> (N,3) Euler (if kept)

    def stats(self, method: str) -> dict:
        for r in self.attitude:
            if r["method"] == method:
                return r["stats"]
        raise KeyError(method)

    def to_text(self) -> str:
        out = io.StringIO()
        out.write(f"scenario {self.scenario}, sensors {self.preset}, seed {self.seed} "
                  f"(errors in degrees, first {self.skip:g} s skipped)\n")
        head = " ".join(f"{s + ' ' + a:>10}" for s in STAT_NAMES for a in ("roll", "pitch", "yaw"))
        out.write(f"{'method':<20} {head}\n")
        for r in self.attitude:
            vals = " ".join(f"{v:>10.4f}" for s in STAT_NAMES for v in r["stats"][s])
            out.write(f"{r['method']:<20} {vals}\n")
        if self.dead_reckoning:
            out.write(f"\n{'method':<20} {'end north':>10} {'end east':>10} {'end down':>10} {'distance':>10}  (m)\n")
            for r in self.dead_reckoning:
                e = r["end"]
                out.write(f"{r['method']:<20} {e[0]:>10.4f} {e[1]:>10.4f} {e[2]:>10.4f} {r['distance']:>10.4f}\n")
        return out.getvalue()

    def rows(self):
        """Flat rows (dicts) of both tables, as written by :meth:`to_csv`."""
        dr = {r["method"]: r for r in self.dead_reckoning}
        for r in self.attitude:
            row = {"scenario": self.scenario, "preset": self.preset, "seed": self.seed, "method": r["method"]}
            for s in STAT_NAMES:
                for a, v in zip(("roll", "pitch", "yaw"), r["stats"][s]):
                    row[f"{s}_{a}_deg"] = float(v)
            d = dr.get(r["method"])
            row["end_north_m"], row["end_east_m"], row["end_down_m"] = (
                (float(d["end"][0]), float(d["end"][1]), float(d["end"][2])) if d else (np.nan,) * 3)
            row["distance_m"] = float(d["distance"]) if d else np.nan
            yield row

    def to_csv(self, path=None) -> str:
        """Write the tables as CSV (one row per method); returns the text."""
        rows = list(self.rows())
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
        text = buf.getvalue()
        if path is not None:
            with open(path, "w", newline="") as fh:
                fh.write(text)
        return text


def score_methods(scenario="exp1_circle", seed: int = 0, methods=DEFAULT_ESTIMATORS, peers=(), preset=None,
                  dvl=None, reference="spatial_fog", skip: float = 10.0, scenario_kw=None, sensor_kw=None):
    """Simulate ``scenario`` once and run every method on the same data (the one pipeline behind
    :func:`run_study` and the Monte Carlo tasks of :mod:`fieldahrs.studies.experiments`).

    Returns ``(imu, traj, data, rows)``: the IMU preset, the trajectory, the sensor data and a
    generator yielding one dict per method — ``method``, ``euler`` (N,3), ``err`` (degrees, wrapped,
    after ``skip``), ``stats`` (the paper's statistics) and, with a DVL, ``path``, ``end``,
    ``distance`` — so that only one method's series is held at a time.  ``peers`` names packages of
    :mod:`fieldahrs.studies.peers` run on the same data (skipped if not installed).
    """
    d_preset, d_dvl, pool = SCENARIO_DEFAULTS.get(scenario, ("3dm_gx4_25", "rdi_navigator", "exp1"))
    preset = d_preset if preset is None else preset
    dvl = d_dvl if dvl is None else (None if dvl is False else dvl)
    specs = [parse_estimator(s) for s in methods]
    if not specs:
        raise ValueError("estimators must name at least one estimator")
    skw = {"mag_ref": POOL_FIELDS[pool], **(sensor_kw or {})}
    config = SensorConfig(preset=preset, **skw)
    imu = config.imu()
    traj = make_scenario(scenario, rate=imu.rate, **(scenario_kw or {}))
    data = simulate(traj, config, seed=seed, dvl=dvl)
    ref = reference_attitude(traj, reference, seed=seed)
    k0 = int(round(float(skip) * imu.rate))
    if not 0 <= k0 < len(traj) - 1:
        raise ValueError(f"skip {skip} s leaves no samples of the {traj.duration:.1f} s scenario")

    def rows():
        from . import peers as peer_mod
        from ..rotation import quat_to_euler_array
        runs = [(label, lambda cls=cls, kw=kw: run(cls(mag_ref=data.mag_ref, **kw), data.gyro, data.acc, data.mag,
                                                   data.dt).euler) for label, cls, kw in specs]
        runs += [(name, lambda name=name: quat_to_euler_array(
                    peer_mod.run_peer(name, data.gyro, data.acc, data.mag, data.dt, mag_ref=data.mag_ref)))
                 for name in peers if peer_mod.available(name)]
        for label, fn in runs:
            euler = fn()
            err = np.degrees(euler_errors(euler, ref))[k0:]
            row = {"method": label, "euler": euler, "err": err, "stats": paper_stats(err)}
            if data.dvl is not None:
                row["path"] = dead_reckon(euler, data.dvl, data.dt)
                row["end"], row["distance"] = end_point_error(row["path"])
            yield row

    return imu, traj, data, rows()


def run_study(scenario="exp1_circle", preset=None, seed: int = 0, estimators=DEFAULT_ESTIMATORS,
              dvl=None, reference="spatial_fog", skip: float = 10.0, scenario_kw=None, sensor_kw=None,
              keep_estimates=False) -> StudyResult:
    """Simulate ``scenario`` and score each estimator.

    Parameters
    ----------
    scenario : str
        Name in :data:`fieldahrs.sim.vehicle.SCENARIOS` or a trajectory CSV path.
    preset, dvl : str, optional
        IMU and DVL presets (default: the paper's for the scenario, :data:`SCENARIO_DEFAULTS`).
        ``dvl=False`` skips dead reckoning.
    reference : str
        Reference attitude the errors are taken against (``"spatial_fog"`` or ``"truth"``).
    skip : float
        Seconds at the start left out of the statistics.
    scenario_kw, sensor_kw : dict
        Extra arguments of the scenario function and of :class:`~fieldahrs.sim.sensors.SensorConfig`.
    """
    imu, _, _, rows = score_methods(scenario, seed, estimators, (), preset, dvl, reference, skip, scenario_kw,
                                    sensor_kw)
    res = StudyResult(str(scenario), imu.name, int(seed), float(skip))
    for row in rows:
        res.attitude.append({"method": row["method"], "stats": row["stats"]})
        if "end" in row:
            res.dead_reckoning.append({"method": row["method"], "end": row["end"], "distance": row["distance"]})
        if keep_estimates:
            res.estimates[row["method"]] = row["euler"]
    return res
