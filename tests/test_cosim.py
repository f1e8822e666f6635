"""The co-simulation driver, its real-time mode, and the SSP package."""
import csv

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs.sim import sensors as sn
from fieldahrs.sim import vehicle as vh
from fieldahrs.fmu.cosim import CONNECTED, CoSimulation
from fieldahrs.metrics import euler_errors

def _estimator(fmus):
    """The estimator of the main job: the native AttitudeEstimator.fmu (skipped where no C compiler
    built it)."""
    if fmus.get("AttitudeEstimator") is None:
        pytest.skip("the native FMUs were not built (no C compiler)")
    return fmus["AttitudeEstimator"]


RECT = {"scenario": "exp2_rectangle", "sensor_preset": "3dm_gx3_25", "dvl_preset": "navquest600_micro", "seed": 3}


def test_cosimulation_matches_the_library_pipeline(fmus):
    cs = CoSimulation(fmus["UUVSensors"], _estimator(fmus), sensor_params=RECT)
    r = cs.run(stop_time=60.0)
    d = r.data
    assert len(d) == 6000 and d["time"][1] == pytest.approx(0.01)
    # the same data and filter through the library
    traj = vh.exp2_rectangle()
    data = sn.simulate(traj, sn.SensorConfig(preset="3dm_gx3_25", overrides={"rate": 100.0}), seed=3,
                       dvl="navquest600_micro")
    np.testing.assert_allclose(d["gyro_x"], data.gyro[:6000, 0], atol=0, rtol=0)
    np.testing.assert_allclose(d["true_yaw"], traj.euler[:6000, 2], atol=0, rtol=0)
    lib = fa.run(fa.FM(bias_compensation=True), data.gyro[:6000], data.acc[:6000], data.mag[:6000], 0.01)
    np.testing.assert_allclose(r.euler(), lib.euler, atol=1e-12, rtol=0)
    assert np.all(d["status"] == lib.status)


def test_result_tables_csv_and_plot(fmus, tmp_path):
    cs = CoSimulation(fmus["UUVSensors"], _estimator(fmus), sensor_params=RECT)
    r = cs.run(stop_time=120.0)
    s = r.stats()
    assert s["MnA"][2] < 10.0 and s["PtP"].shape == (3,)
    end, dist = r.dead_reckoning()
    assert np.isfinite(dist)
    text = r.report()
    assert "Mn" in text and "dead-reckoned" in text and "real time" in text
    p = tmp_path / "out.csv"
    r.to_csv(p)
    rows = list(csv.DictReader(open(p)))
    assert len(rows) == 12000 and float(rows[10]["yaw"]) == r.data["yaw"][10]
    png = r.plot(tmp_path / "yaw.png")
    assert png.stat().st_size > 10_000 and open(png, "rb").read(4) == b"\x89PNG"


def test_realtime_mode_paces_to_the_wall_clock(fmus):
    cs = CoSimulation(fmus["UUVSensors"], _estimator(fmus), sensor_params=RECT)
    r = cs.run(stop_time=0.5, realtime=True, speed=1.0)
    assert r.wall_time >= 0.49
    rt = r.realtime
    assert rt["steps"] == 50 and {"overruns", "jitter_std_us", "max_late_us"} <= set(rt)
    assert "real-time mode" in r.report()


def test_bad_arguments_and_failed_initialisation(fmus):
    with pytest.raises(FileNotFoundError, match="build_fmu"):
        CoSimulation("/nonexistent/UUVSensors.fmu", _estimator(fmus))
    with pytest.raises(ValueError, match="step"):
        CoSimulation(fmus["UUVSensors"], _estimator(fmus), step=0.0)
    cs = CoSimulation(fmus["UUVSensors"], _estimator(fmus), estimator_params={"method": 42})
    with pytest.raises(RuntimeError, match="method"):
        cs.run(stop_time=1.0)


def test_ssp_package_simulates_with_fmpy(fmus):
    from fmpy.ssp.simulation import simulate_ssp
    r = simulate_ssp(str(fmus["ssp"]), stop_time=20.0, step_size=0.01)
    est = np.column_stack([r["estimator.roll"], r["estimator.pitch"], r["estimator.yaw"]])
    true = np.column_stack([r["sensors.true_roll"], r["sensors.true_pitch"], r["sensors.true_yaw"]])
    err = np.degrees(np.abs(euler_errors(est, true)))[100:]
    assert err[:, :2].max() < 3.0          # roll/pitch right from the start
    assert np.all(np.isfinite(err))


@pytest.mark.parametrize("method", [2, 3, 4, 5, 6])
def test_cosim_runs_every_method_on_the_native_estimator(fmus, tmp_path, method):
    """Given the models folder, CoSimulation takes AttitudeEstimator.fmu for every method (there is
    no other estimator FMU; a folder without it is an error naming the build), and the co-simulated
    attitude and status are the library class's on the sensor FMU's outputs."""
    from fieldahrs.fmu.cosim import estimator_fmu
    models = _estimator(fmus).parent
    assert estimator_fmu(models, {"method": method, "no_such": 0.0}).name == "AttitudeEstimator.fmu"
    with pytest.raises(FileNotFoundError, match="build_fmu.py"):
        estimator_fmu(tmp_path, {"method": method})
    cs = CoSimulation(fmus["UUVSensors"], models, sensor_params=RECT, estimator_params={"method": method})
    assert cs.estimator_path.name == "AttitudeEstimator.fmu"
    try:
        r = cs.run(stop_time=20.0)
    finally:
        cs.close()
    d = r.data
    g, a, m = (np.column_stack([d[f"{s}_{x}"] for x in "xyz"]) for s in ("gyro", "acc", "mag"))
    lib = fa.run(fa.METHODS[method](bias_compensation=True), g, a, m, 0.01)
    np.testing.assert_allclose(r.euler(), lib.euler, atol=1e-12, rtol=0)
    assert np.array_equal(d["status"], lib.status)


def test_ssp_holds_the_native_estimator_and_names_both_ends_of_every_connection(fmus):
    import re
    import zipfile
    _estimator(fmus)
    with zipfile.ZipFile(fmus["ssp"]) as z:
        names = set(z.namelist())
        ssd = z.read("SystemStructure.ssd").decode()
    assert "resources/AttitudeEstimator.fmu" in names and "resources/UUVSensors.fmu" in names
    assert not any(n.endswith(".fmu") and n not in ("resources/AttitudeEstimator.fmu", "resources/UUVSensors.fmu")
                   for n in names)
    conns = re.findall(r"<ssd:Connection [^>]*/>", ssd)
    assert len(conns) == len(CONNECTED)
    assert all('startElement="sensors"' in c and 'endElement="estimator"' in c for c in conns)   # libcosim needs both
    assert '<ssd:Connector name="status" kind="output"><ssc:Integer/></ssd:Connector>' in ssd   # the estimator's


def test_ssp_runs_in_libcosim(fmus):
    """The SSP as another importer reads it: libcosim (libcosimpy) loads it and runs 5 s; the
    estimator's attitude follows the sensor FMU's truth."""
    lc = pytest.importorskip("libcosimpy.CosimExecution", reason="libcosimpy is not installed "
                             "(pip install libcosimpy): the SSP was not tried in libcosim")
    from libcosimpy.CosimObserver import CosimObserver
    ex = lc.CosimExecution.from_ssp_file(str(fmus["ssp"]), step_size=10_000_000)   # 10 ms, in ns
    idx = {s.name.decode(): s.index for s in ex.slave_infos()}
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    assert ex.simulate_until(target_time=5_000_000_000)
    e, s = idx["estimator"], idx["sensors"]
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(e)}
    vs = {v.name.decode(): v.reference for v in ex.slave_variables(s)}
    est = np.array(obs.last_real_values(e, [vr["roll"], vr["pitch"], vr["yaw"]]))
    true = np.array(obs.last_real_values(s, [vs["true_roll"], vs["true_pitch"], vs["true_yaw"]]))
    assert np.all(np.isfinite(est)) and np.degrees(np.abs(euler_errors(est[None], true[None]))).max() < 3.0
    assert obs.last_integer_values(e, [vr["status"]]) == [0]


def test_result_records_what_was_run_and_writes_every_nth_row(fmus, tmp_path):
    """The result carries the method and settings the FMUs ran with (their start values where none
    was set), names them in the report, and writes every n-th macro step as CSV."""
    cs = CoSimulation(fmus["UUVSensors"], _estimator(fmus), sensor_params=RECT,
                      estimator_params={"method": 3, "bias_compensation": False})
    r = cs.run(stop_time=2.0)
    assert r.settings == {"method": 3, "bias_compensation": False, "scenario": "exp2_rectangle", "seed": 3,
                          "sensor_preset": "3dm_gx3_25", "dvl_preset": "navquest600_micro"}
    text = "CF, bias compensation off, exp2_rectangle, sensors 3dm_gx3_25 + navquest600_micro, seed 3"
    assert r.describe() == text and r.report().splitlines()[0] == text
    p = r.to_csv(tmp_path / "every10.csv", every=10)
    rows = list(csv.DictReader(open(p)))
    assert len(rows) == 20 and [r_["time"] for r_ in rows[:3]] == ["0.0", "0.1", "0.2"]
    assert [float(r_["yaw"]) for r_ in rows] == r.data["yaw"][::10].tolist()
    for bad in (0, 2.5, True):
        with pytest.raises(ValueError, match="every"):
            r.to_csv(tmp_path / "bad.csv", every=bad)
    r = CoSimulation(fmus["UUVSensors"], _estimator(fmus), sensor_params={"scenario": "static"}).run(stop_time=0.1)
    assert r.settings["method"] == 1 and r.settings["bias_compensation"] is True
    assert r.describe().startswith("FM, bias compensation on, static, sensors 3dm_gx4_25")
