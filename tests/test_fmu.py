"""The FMUs: modelDescription contract, bit-exact state, robustness, library equivalence.

The estimator tests run on the native ``AttitudeEstimator.fmu`` of the session (C, FMI 2.0; the
fixture ``est_fmu``), which runs all six methods; the sensor tests on the pythonfmu
``UUVSensors.fmu``."""
import csv
import math
import zipfile

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import registry
from fieldahrs.fmu.cosim import CONNECTED, ESTIMATOR_OUTPUTS, Fmu
from fieldahrs.sim.synthetic import tumbling

from conftest import ROOT, build_fmu

H = 0.01
@pytest.fixture
def est_fmu(fmus):
    """("native", path) of the estimator FMU of the session."""
    path = fmus.get("AttitudeEstimator")
    if path is None:
        pytest.skip("AttitudeEstimator.fmu was not built (it needs a C compiler)")
    return "native", path


def estimator(est_fmu, params=None, name="est"):
    f = Fmu(est_fmu[1], name, params)
    f.initialise()
    return f


def step(f, inputs, k):
    f.fmu.setReal(f.vr(CONNECTED), [float(v) for v in inputs])
    f.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
    return f.fmu.getReal(f.vr(ESTIMATOR_OUTPUTS))


@pytest.fixture(scope="module")
def motion():
    m = tumbling(duration=8.0, mag_bias=(6.0, -4.0, 9.0))
    rng = np.random.default_rng(0)
    return (np.hstack([m.gyro + rng.normal(scale=0.003, size=m.gyro.shape),
                       m.acc + rng.normal(scale=0.03, size=m.acc.shape),
                       m.mag + rng.normal(scale=0.3, size=m.mag.shape)]), m)


# ------------------------------------------------------------------ model description
ESTIMATOR_CONTRACT = {
    "input": [f"{s}_{a}" for s in ("gyro", "acc", "mag") for a in "xyz"],
    "output": ["roll", "pitch", "yaw", "q_w", "q_x", "q_y", "q_z", "mag_bias_x", "mag_bias_y", "mag_bias_z",
               "roll_std", "pitch_std", "yaw_std", "status"],
    "parameter": ["method", "bias_compensation", "horizontal_mag", "mag_ref_north", "mag_ref_east", "mag_ref_down"],
}
SENSOR_CONTRACT = {
    "output": [f"{s}_{a}" for s in ("gyro", "acc", "mag") for a in "xyz"]
    + ["dvl_u", "dvl_v", "dvl_w", "true_roll", "true_pitch", "true_yaw", "pos_north", "pos_east", "pos_down"],
    "parameter": ["scenario", "sensor_preset", "seed", "hard_iron_x", "soft_iron_xx", "sample_rate",
                  "mag_field_north", "gyro_noise_density"],
}
UNITS = {"gyro_x": "rad/s", "acc_y": "m/s2", "mag_z": "uT", "roll": "rad", "mag_bias_x": "uT", "yaw_std": "rad"}


@pytest.mark.parametrize("model,contract", [("AttitudeEstimator", ESTIMATOR_CONTRACT),
                                            ("UUVSensors", SENSOR_CONTRACT)])
def test_model_description_is_valid_and_follows_the_contract(fmus, model, contract):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu
    if fmus.get(model) is None:
        pytest.skip(f"{model}.fmu was not built (no C compiler)")
    assert validate_fmu(str(fmus[model])) == []
    md = read_model_description(str(fmus[model]))
    by_name = {v.name: v for v in md.modelVariables}
    for causality, names in contract.items():
        for n in names:
            assert n in by_name, n
            assert by_name[n].causality == causality, n
    assert all(v.description for v in md.modelVariables)
    assert md.defaultExperiment is not None and float(md.defaultExperiment.stepSize) == 0.01
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert len(md.initialUnknowns) == len(outputs)
    if model.startswith("AttitudeEstimator"):
        for n, u in UNITS.items():
            assert by_name[n].unit == u
        assert by_name["status"].type == "Integer"
        assert by_name["method"].type == "Enumeration" and by_name["method"].variability == "fixed"
        assert by_name["bias_compensation"].type == "Boolean"
        assert by_name["q_yaw"].variability == "tunable"
    with zipfile.ZipFile(fmus[model]) as z:
        names = z.namelist()
        if model in build_fmu.NATIVE:            # C: its sources, no Python
            assert "sources/model.c" in names and not any(n.endswith(".py") for n in names)
        else:                                    # the pythonfmu sensor model: its packed core
            assert "resources/fieldahrs/fm.py" in names and "resources/requirements.txt" in names
            # the kernel's lists that fieldahrs.layout and fieldahrs.registry read at import,
            # beside them (a host without the repository has no fmu_src/native)
            assert {"resources/fieldahrs/fieldahrs_layout.h", "resources/fieldahrs/fieldahrs_methods.h"} <= set(names)
            assert "numpy" in z.read("resources/requirements.txt").decode()
            # the core and fieldahrs.sim, no tool around the FMUs but the slave's base class
            py = [n for n in names if n.startswith("resources/fieldahrs/") and n.endswith(".py")]
            assert "resources/fieldahrs/sim/sensors.py" in py and "resources/fieldahrs/fmu/fmi.py" in py
            assert not [n for n in py if n.startswith("resources/fieldahrs/studies/")], py
            assert sorted(n for n in py if n.startswith("resources/fieldahrs/fmu/")) == [
                "resources/fieldahrs/fmu/__init__.py", "resources/fieldahrs/fmu/fmi.py"], py
            assert not any(n.endswith(("/bench.py", "/cosim.py", "/soak.py", "/cli.py")) for n in py), py
        assert "documentation/index.html" in names


# ------------------------------------------------------------------ equivalence with the library
@pytest.mark.parametrize("method", sorted(registry.METHODS))
@pytest.mark.parametrize("bias", [True, False])
def test_fmu_outputs_equal_the_library(est_fmu, motion, method, bias):
    inputs, m = motion
    f = estimator(est_fmu, {"method": method, "bias_compensation": bias})
    try:
        got = np.array([step(f, inputs[k], k) for k in range(400)])
    finally:
        f.close()
    est = fa.METHODS[method](bias_compensation=bias)
    r = fa.run(est, inputs[:400, :3], inputs[:400, 3:6], inputs[:400, 6:], H)
    np.testing.assert_allclose(got[:, :3], r.euler, atol=1e-12, rtol=0)
    np.testing.assert_allclose(got[:, 3:7], r.quat, atol=1e-12, rtol=0)
    np.testing.assert_allclose(got[:, 7:10], r.mag_bias, atol=1e-12, rtol=0)
    if r.std is not None:
        np.testing.assert_allclose(got[:, 10:13], r.std, atol=1e-12, rtol=0)
    else:
        assert np.all(got[:, 10:13] == 0)


def _read_reference(model):
    with open(ROOT / "fmu_src" / build_fmu.REFERENCE_DIR[model] / "reference.csv") as fh:
        rows = list(csv.DictReader(fh))
    return list(rows[0]), np.array([[float(v) for v in r.values()] for r in rows])


@pytest.mark.parametrize("model", ["AttitudeEstimator", "UUVSensors"])
def test_reference_output(fmus, model):
    """The built FMU reproduces the checked-in reference output of its folder's reference.csv
    (the estimator's, fmu_src/AttitudeEstimatorNative/: bit for bit, its generator
    build_fmu.reference_run; the pythonfmu UUVSensors' within 1e-9, its numpy's last bits)."""
    if fmus.get(model) is None:
        pytest.skip(f"{model}.fmu was not built (no C compiler)")
    names, ref = _read_reference(model)
    rows = build_fmu.reference_run(model, fmus[model])
    got = np.array([[r[n] for n in names] for r in rows])
    if model == "AttitudeEstimator":
        assert got.shape == ref.shape and got.tobytes() == ref.tobytes(), np.abs(got - ref).max()
    else:
        np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("model", ["AttitudeEstimator", "AttitudeEstimator_fmi3"])
def test_reference_replays_in_fmpy_from_the_checked_in_input_csv(fmus, model):
    """Any FMI tool can reproduce reference.csv from input.csv alone: fmpy's own simulate_fmu, no
    fieldahrs code in the loop, gives every float of it bit for bit (FMI 2.0 and 3.0), and every
    Real output of the FMU is in it (gyro_bias_x/y/z too)."""
    from fmpy import read_model_description, simulate_fmu
    if fmus.get(model) is None:
        pytest.skip(f"{model}.fmu was not built (no C compiler)")
    names, ref = _read_reference("AttitudeEstimator")
    md = read_model_description(str(fmus[model]))
    assert names[1:] == [v.name for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Float64")]
    assert {"gyro_bias_x", "gyro_bias_y", "gyro_bias_z"} <= set(names)
    inp = np.genfromtxt(ROOT / "fmu_src" / build_fmu.REFERENCE_DIR["AttitudeEstimator"] / "input.csv",
                        delimiter=",", names=True)
    res = simulate_fmu(str(fmus[model]), input=inp, output=names[1:], stop_time=2.0, output_interval=H)
    got = np.array([[r[n] for n in names] for r in res[1:]])
    assert got.shape == ref.shape == (build_fmu.REFERENCE_STEPS, len(names))
    assert got.tobytes() == ref.tobytes(), (np.count_nonzero(got != ref), np.abs(got - ref).max())
    assert np.abs(ref[:, 1:]).max() > 0 and len({r.tobytes() for r in ref}) == len(ref)    # a run, not a blank


def test_reference_csv_is_written_repr_exact():
    """Each number of the estimator's reference.csv is the shortest string of its double (repr):
    read back, every value is the double that was written; written again, the file is the same."""
    import io
    path = ROOT / "fmu_src" / build_fmu.REFERENCE_DIR["AttitudeEstimator"] / "reference.csv"
    text = path.read_bytes().decode()              # the csv module's \r\n kept
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert all(repr(float(v)) == v for r in rows for v in r.values())
    out = io.StringIO(newline="")
    w = csv.DictWriter(out, fieldnames=list(rows[0]))
    w.writeheader()
    for r in rows:
        w.writerow({k: repr(float(v)) for k, v in r.items()})
    assert out.getvalue() == text


# ------------------------------------------------------------------ FMU state
@pytest.mark.parametrize("params", [{}, {"method": 2}, {"method": 3}, {"method": 4},
                                    {"method": 5, "bias_compensation": False}, {"method": 6}])
def test_state_save_restore_and_serialize_are_bit_exact(est_fmu, motion, params):
    inputs, _ = motion
    f = estimator(est_fmu, params)
    try:
        for k in range(200):
            step(f, inputs[k], k)
        s = f.fmu.getFMUstate()
        first = [step(f, inputs[k], k) for k in range(200, 400)]
        f.fmu.setFMUstate(s)
        again = [step(f, inputs[k], k) for k in range(200, 400)]
        assert again == first
        blob = f.fmu.serializeFMUstate(s)
        f.fmu.freeFMUstate(s)
        for k in range(400, 450):                   # move away, then come back from the bytes
            step(f, inputs[k], k)
        s2 = f.fmu.deSerializeFMUstate(blob)
        f.fmu.setFMUstate(s2)
        third = [step(f, inputs[k], k) for k in range(200, 400)]
        assert third == first
        f.fmu.freeFMUstate(s2)
    finally:
        f.close()


def test_sensor_fmu_state_round_trip(fmus):
    f = Fmu(fmus["UUVSensors"], "s", {"scenario": "exp2_rectangle"})
    names = ["gyro_x", "acc_z", "mag_y", "true_yaw", "pos_north", "dvl_u"]
    try:
        f.initialise()
        for k in range(100):
            f.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        s = f.fmu.getFMUstate()
        a = []
        for k in range(100, 150):
            f.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
            a.append(f.fmu.getReal(f.vr(names)))
        f.fmu.setFMUstate(f.fmu.deSerializeFMUstate(f.fmu.serializeFMUstate(s)))
        b = []
        for k in range(100, 150):
            f.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
            b.append(f.fmu.getReal(f.vr(names)))
        assert a == b
    finally:
        f.close()


@pytest.mark.parametrize("other", [{"method": 3}, {"method": 1, "bias_compensation": False}],
                         ids=["CF", "FM-nobias"])
def test_instances_are_independent_and_reset_works(est_fmu, motion, other):
    inputs, _ = motion
    alone = estimator(est_fmu, {"method": 1}, "alone")
    ref = [step(alone, inputs[k], k) for k in range(300)]
    alone.close()
    a, b = estimator(est_fmu, {"method": 1}, "a"), estimator(est_fmu, other, "b")
    try:
        out_a = []
        for k in range(300):
            out_a.append(step(a, inputs[k], k))
            step(b, inputs[(k * 7) % 800], k)          # different data in the other instance
        assert out_a == ref
        a.fmu.reset()
        a.fmu.setupExperiment(startTime=0.0)
        a.initialise()
        assert [step(a, inputs[k], k) for k in range(300)] == ref
    finally:
        a.close()
        b.close()


# ------------------------------------------------------------------ robustness
BAD_INPUTS = {
    "nan_gyro": ([np.nan, 0, 0], None, None, fa.Status.GYRO_INVALID),
    "inf_acc": (None, [np.inf, 0, -9.8], None, fa.Status.ACC_INVALID),
    "zero_mag": (None, None, [0, 0, 0], fa.Status.MAG_INVALID),
    "zero_acc": (None, [0, 0, 0], None, fa.Status.ACC_INVALID),
}


def test_bad_inputs_never_fail_the_step_and_are_logged_per_episode(est_fmu, motion):
    inputs, _ = motion
    f = estimator(est_fmu)
    status_vr = f.vr(["status"])
    try:
        for k in range(100):
            step(f, inputs[k], k)
        k = 100
        for name, (g, a, m, flag) in BAD_INPUTS.items():
            for _ in range(30):
                x = inputs[k].copy()
                for sl, v in ((slice(0, 3), g), (slice(3, 6), a), (slice(6, 9), m)):
                    if v is not None:
                        x[sl] = v
                out = step(f, x, k)          # raises if the FMU returned an error status
                assert all(math.isfinite(v) for v in out)
                assert f.fmu.getInteger(status_vr)[0] & flag
                k += 1
        for _ in range(200):
            step(f, inputs[k], k)
            k += 1
        assert f.fmu.getInteger(status_vr)[0] == 0
        for word in ("gyro input", "accelerometer input", "magnetometer input"):
            assert sum(word in msg for _, msg in f.messages) == 1, word
    finally:
        f.close()
    assert any(" samples in " in msg and "episode" in msg for _, msg in f.messages)


def _check_refused(f, name, status_bit=True, native=False):
    """Initialisation returns without crashing the host, the parameter is named in an error
    message, no step is computed, and the instance can still be freed.  The native estimator
    returns fmi2Error from ExitInitializationMode and every doStep; the pythonfmu sensor model
    cannot (pythonfmu turns a Python exception into fmi2Fatal): fmi2OK there, and fmi2Discard
    from doStep."""
    from fmpy.fmi1 import FMICallException
    try:
        if native:
            with pytest.raises(FMICallException, match="status 3"):
                f.initialise()
        else:
            f.initialise()
        errors = [m for st, m in f.messages if st >= 3]
        assert any(name in m and "parameter" in m for m in errors), f.messages
        if status_bit:
            assert f.get("status") & fa.Status.INVALID_PARAMETERS
        with pytest.raises(FMICallException, match="status 3" if native else "status 2"):
            f.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
    finally:
        f.close()


@pytest.mark.parametrize("params,name", [({"method": 9}, "method"), ({"r_acc": -1.0}, "r_acc"),
                                         ({"mag_ref_north": 0.0, "mag_ref_east": 0.0, "mag_ref_down": 0.0},
                                          "mag_ref"), ({"q_yaw": float("nan")}, "q_yaw"),
                                         ({"dt_max": 0.0}, "dt_max"), ({"method": 2, "r_pitch": 0.0}, "r_pitch"),
                                         ({"method": 3, "cf_tau": -2.0}, "cf_tau"),
                                         ({"method": 4, "necf_ki": -1.0}, "necf_ki"),
                                         ({"method": 4, "mag_ref_north": 0.0, "mag_ref_east": 0.0}, "mag_ref"),
                                         ({"method": 5, "q_roll": float("inf")}, "q_roll")])
def test_invalid_estimator_parameters_are_rejected_at_initialisation(est_fmu, params, name):
    kind, path = est_fmu
    _check_refused(Fmu(path, "bad", params), name, native=kind == "native")


@pytest.mark.parametrize("params,name", [({"scenario": "exp3"}, "scenario"), ({"seed": -4}, "seed"),
                                         ({"sensor_preset": "gx9"}, "sensor_preset"),
                                         ({"scenario": "csv", "trajectory_file": "/nonexistent.csv"},
                                          "trajectory_file"), ({"soft_iron_xx": 0.0, "soft_iron_yy": 0.0,
                                                                "soft_iron_zz": 0.0}, "soft_iron")])
def test_invalid_sensor_parameters_are_rejected(fmus, params, name):
    _check_refused(Fmu(fmus["UUVSensors"], "bad", params), name, status_bit=False)


def test_corrupted_serialized_state_is_refused_not_fatal(est_fmu, motion):
    from fmpy.fmi1 import FMICallException
    inputs, _ = motion
    f = estimator(est_fmu)
    try:
        for k in range(50):
            step(f, inputs[k], k)
        s = f.fmu.getFMUstate()
        blob = bytes(f.fmu.serializeFMUstate(s))
        ref = [step(f, inputs[k], k) for k in range(50, 60)]
        f.fmu.setFMUstate(s)
        with pytest.raises(FMICallException) as e:               # truncated bytes: refused, Error
            f.fmu.deSerializeFMUstate(blob[: len(blob) // 2])
        assert e.value.status == 3
        assert any("invalid FMU state" in m for _, m in f.messages)
        assert [step(f, inputs[k], k) for k in range(50, 60)] == ref
    finally:
        f.close()


def _mag_ref_east(est, v):                   # EKF and NECF see the field's horizontal direction only
    est.set_mag_ref((est.mag_ref[0], v, est.mag_ref[2]))


#: (method, FMU parameter, how the library estimator takes the new value, the new value, a refused value)
TUNABLE_CASES = {
    "FM": (1, "r_mag", "r_mag", 1e-3, -1.0), "FM-yaw": (1, "q_yaw", "Q", 3e-5, -1.0),
    "EKF-r_yaw": (2, "r_yaw", "r_yaw", 3e-3, -1.0), "EKF-q_pitch": (2, "q_pitch", "Q", 4e-5, -1.0),
    "CF": (3, "cf_tau", "tau", 0.2, -1.0), "NECF-kp": (4, "necf_kp", "kp", 2.0, -1.0),
    "NECF-ki": (4, "necf_ki", "ki", 0.3, float("nan")), "SR-r_roll": (5, "r_roll", "r_roll", 2e-3, -1.0),
    "NECF-mag_ref": (4, "mag_ref_east", _mag_ref_east, 10.0, float("nan")),
    "EKF-mag_ref": (2, "mag_ref_east", _mag_ref_east, 10.0, float("inf")),
}


@pytest.mark.parametrize("case", list(TUNABLE_CASES))
def test_tunable_parameters_change_between_steps(est_fmu, motion, case):
    """A tunable set between steps reaches the running filter as the attribute set on the library's
    estimator does (equal outputs from the next step on, and different from the untouched run); a
    refused value is an Error when set and leaves it unchanged, with an error naming the parameter."""
    from fmpy.fmi1 import FMICallException
    method, name, attr, value, bad = TUNABLE_CASES[case]
    inputs, _ = motion
    f = estimator(est_fmu, {"method": method})
    try:
        for k in range(100):
            step(f, inputs[k], k)
        f.set({name: value})
        est = fa.METHODS[method](bias_compensation=True)
        fa.run(est, inputs[:100, :3], inputs[:100, 3:6], inputs[:100, 6:], H)
        untouched = fa.run(fa.METHODS[method](bias_compensation=True), inputs[:250, :3], inputs[:250, 3:6],
                           inputs[:250, 6:], H).euler[100:]
        if callable(attr):
            attr(est, value)
        else:
            i = "rpy".index(name[2]) if attr == "Q" else None
            setattr(est, attr, tuple(value if j == i else q for j, q in enumerate(est.Q)) if attr == "Q" else value)
        lib = fa.run(est, inputs[100:250, :3], inputs[100:250, 3:6], inputs[100:250, 6:], H)
        assert np.abs(lib.euler - untouched).max() > 1e-9             # the change matters
        got = np.array([step(f, inputs[k], k) for k in range(100, 200)])
        np.testing.assert_allclose(got[:, :3], lib.euler[:100], atol=1e-12, rtol=0)
        with pytest.raises(FMICallException) as e:           # refused when set: the estimator keeps the value
            f.set({name: bad})
        assert e.value.status == 3 and f.get(name) == value   # and the value in use reads back
        got = np.array([step(f, inputs[k], k) for k in range(200, 250)])
        np.testing.assert_allclose(got[:, :3], lib.euler[100:], atol=1e-12, rtol=0)
        assert any(name in m and "refused" in m for _, m in f.messages)
    finally:
        f.close()
