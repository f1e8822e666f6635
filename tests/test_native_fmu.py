"""The native (C) estimator FMUs AttitudeEstimator.fmu (FMI 2.0) and AttitudeEstimator_fmi3.fmu
(FMI 3.0), built by build_fmu.py (the session fixture ``fmus``): valid, equal to the interpreted
Python library bit for bit (gates on and off, gates firing; every method 1-6 against its
class; the gyro-bias outputs FMQ's and NECF's estimates, FMQ's low-pass and gyro-bias prior set
through the FMU), the committed interface (interface.csv beside model.c), independent instances.
Their parameters: test_native_fmu_params.py; their FMU state: test_native_fmu_state.py; their
log: test_native_fmu_log.py; their binaries and their building: test_native_fmu_build.py."""
import math
import zipfile

import numpy as np
import pytest

from fieldahrs import registry
from fieldahrs.fmu import native_fmu

from _fmu_helpers import (CASES, GYRO_BIAS, H, INPUTS, N, OUTPUTS, SO, TRUE_GYRO_BIAS, Inst, _run_with_gyro_bias,
                          run)

ACC_GATED, MAG_GATED, GATE_REANCHOR = 16384, 32768, 65536


# ------------------------------------------------------------------ packaging
@pytest.mark.parametrize("fmi", [2, 3])
def test_validates_and_follows_the_contract(native, fmi):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu
    path = native[fmi]
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    by = {v.name: v for v in md.modelVariables}
    for n in INPUTS:
        assert by[n].causality == "input"
    for n in OUTPUTS + ["status"]:
        assert by[n].causality == "output"
    for n in ("method", "bias_compensation", "horizontal_mag", "mag_ref_north", "q_yaw", "bias_std0", "gyro_range"):
        assert by[n].causality == "parameter"
    assert all(v.description for v in md.modelVariables)
    units = {"gyro_x": "rad/s", "acc_y": "m/s2", "mag_z": "uT", "roll": "rad", "mag_bias_x": "uT", "yaw_std": "rad",
             "q_roll": "rad2/s", "bias_q_field": "uT2/s", "cf_tau": "s"}
    for n, u in units.items():
        assert by[n].unit == u, n
    assert by["status"].type == ("Integer" if fmi == 2 else "Int32")
    assert by["method"].variability == "fixed" and by["q_yaw"].variability == "tunable"
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert float(md.defaultExperiment.stepSize) == 0.01
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
    assert not any(n.endswith(".py") for n in names)
    plat = "linux64" if fmi == 2 else "x86_64-linux"
    assert f"binaries/{plat}/" + SO in names
    listed = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    assert set(listed) == set(native_fmu.UNITS[fmi]) and all(f"sources/{f}" in names for f in listed)
    if fmi == 3:
        assert "sources/buildDescription.xml" in names
    assert "documentation/index.html" in names and "documentation/licenses/license.txt" in names
    assert not any(n.startswith("sources/fmi") and n.endswith(".h") for n in names)   # the importer's own
    # the 200 kB limit: the FMU with its sources and the Linux binary; a win64 binary built where
    # mingw-w64 is installed comes on top (about 69 kB compressed), and is reported, not limited
    with zipfile.ZipFile(path) as z:
        other = sum(i.compress_size for i in z.infolist()
                    if i.filename.startswith("binaries/") and f"binaries/{plat}/" not in i.filename)
    assert path.stat().st_size - other <= 200_000, (path.stat().st_size, other)


# ------------------------------------------------------------------ equality with the library
@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("case", list(CASES))
def test_outputs_equal_the_interpreted_library_bit_for_bit(native, reference, fmi, case):
    _, ref = reference
    params, kw, which = CASES[case]
    u = ref["_inputs"][which]
    inst = Inst(native[fmi], params=params).initialise()
    try:
        got = run(inst, u)
    finally:
        inst.close()
    exp = ref[case]
    assert np.array_equal(got[:, 13], exp[:, 13])                     # status bits
    assert got[:, :13].tobytes() == exp[:, :13].tobytes()             # every float, bit for bit
    st = exp[:, 13].astype(int)
    assert (st & 1).any()                                              # the faults were exercised
    gated = st & (ACC_GATED | MAG_GATED | GATE_REANCHOR)
    if params.get("gate", True) is False:
        assert not gated.any()
    elif which == "glitch":                                            # the gates fired
        assert (st[100:140] & (ACC_GATED | MAG_GATED)).any(), np.unique(gated)      # after the gyro glitch
        assert (st & GATE_REANCHOR).any(), np.unique(gated)                          # and re-anchored
        if kw["bias_compensation"]:      # the 10x field (invisible to FM alone, which normalises it)
            assert (st[320:370] & MAG_GATED).any(), np.unique(gated)
    elif case == "bias":                 # clean data, bias compensated: never (uncompensated, the
        assert not gated.any()           # biased field is rightly rejected: case "plain")


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("bias", [True, False], ids=["bias", "nobias"])
@pytest.mark.parametrize("method", sorted(native_fmu.METHOD_NAMES), ids=lambda m: native_fmu.METHOD_NAMES[m])
def test_every_method_equals_its_class_bit_for_bit(native, reference, fmi, method, bias):
    """Each of the six methods, bias compensation on and off, FMI 2.0 and 3.0: the FMU's 13 outputs
    and status over 400 steps (a NaN gyro, a zero accelerometer and a saturated gyro among them)
    are those of ``fieldahrs.run(<the class>(bias_compensation=...))``, bit for bit; CF and NECF,
    which have no covariance, give std 0."""
    import fieldahrs as fa
    u, _ = reference
    inst = Inst(native[fmi], params={"method": method, "bias_compensation": bias}).initialise()
    try:
        got = run(inst, u)
    finally:
        inst.close()
    cls = fa.METHODS[method]
    assert cls.name == native_fmu.METHOD_NAMES[method]
    r = fa.run(cls(bias_compensation=bias), u[:, :3], u[:, 3:6], u[:, 6:], H)
    std = r.std if r.std is not None else np.zeros((N, 3))
    want = np.hstack([r.euler, r.quat, r.mag_bias, std, r.status[:, None]])
    assert got.shape == want.shape == (N, 14)
    assert got.tobytes() == want.tobytes(), np.abs(got - want).max(axis=0)
    assert (got[:, 13] != 0).any() and np.isfinite(got).all()   # the faults were flagged
    if not bias:
        assert (got[:, 7:10] == 0).all()


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("method", sorted(native_fmu.METHOD_NAMES), ids=lambda m: native_fmu.METHOD_NAMES[m])
def test_acc_valid_and_mag_valid_are_the_librarys_masks(native, biased, fmi, method):
    """The inputs ``acc_valid`` and ``mag_valid``: a 10 Hz magnetometer (true on every tenth step,
    garbage in mag_x/y/z between) and an accelerometer that misses every fifth step give
    ``fieldahrs.run(..., acc_valid, mag_valid)``'s outputs bit for bit, and no INVALID bit."""
    import fieldahrs as fa
    u = biased[:1500].copy()
    n = len(u)
    mv, av = np.arange(n) % 10 == 0, np.arange(n) % 5 != 4
    junk = u.copy()
    junk[~mv, 6:] = 1e30                 # ignored: would be saturated if it were used
    junk[~av, 3:6] = np.nan
    inst = Inst(native[fmi], params={"method": method}).initialise()
    try:
        rows = []
        for k in range(n):
            inst.set("acc_valid", av[k])
            inst.set("mag_valid", mv[k])
            rows.append(inst.step(junk[k], k))
        got = np.array(rows)
    finally:
        inst.close()
    r = fa.run(fa.METHODS[method](bias_compensation=True), u[:, :3], u[:, 3:6], u[:, 6:], H, acc_valid=av,
               mag_valid=mv)
    std = r.std if r.std is not None else np.zeros((n, 3))
    want = np.hstack([r.euler, r.quat, r.mag_bias, std, r.status[:, None]])
    assert got.tobytes() == want.tobytes(), np.abs(got - want).max(axis=0)
    assert not (got[:, 13].astype(int) & (2 | 8)).any()          # ACC_INVALID, MAG_INVALID


# ------------------------------------------------------------------ gyro bias; FMQ's low-pass and prior
def _python_with_gyro_bias(est, u, attr):
    """The class's outputs (fieldahrs.run's layout) and its gyro-bias estimate ``attr`` after each
    step (first row: after the reset), one est.step per sample."""
    gb = [np.array(getattr(est, attr), dtype=float)]
    for k in range(len(u)):
        est.step(u[k, :3], u[k, 3:6], u[k, 6:], H)
        gb.append(np.array(getattr(est, attr), dtype=float))
    return np.array(gb)


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("method", sorted(native_fmu.METHOD_NAMES), ids=lambda m: native_fmu.METHOD_NAMES[m])
def test_gyro_bias_outputs_are_the_estimators_bit_for_bit(native, biased, fmi, method):
    """gyro_bias_x/y/z: FMQ's gyro_bias_estimate (method 6) and NECF's integral term gyro_bias
    (method 4; both the b of the rate gyro - b they integrate), bit for bit at every communication
    step of a run with a biased gyro, ending near the true bias; 0 for FM, EKF, CF and SR, which
    have no gyro-bias state."""
    import fieldahrs as fa
    u = biased
    inst = Inst(native[fmi], params={"method": method}).initialise()
    try:
        got, gb = _run_with_gyro_bias(inst, u)
    finally:
        inst.close()
    r = fa.run(fa.METHODS[method](bias_compensation=True), u[:, :3], u[:, 3:6], u[:, 6:], H)
    std = r.std if r.std is not None else np.zeros((len(u), 3))
    assert got.tobytes() == np.hstack([r.euler, r.quat, r.mag_bias, std, r.status[:, None]]).tobytes()
    if method in (4, 6):
        est = fa.NECF(bias_compensation=True) if method == 4 else fa.FMQ(bias_compensation=True)
        want = _python_with_gyro_bias(est, u, "gyro_bias" if method == 4 else "gyro_bias_estimate")
        assert gb.shape == want.shape == (len(u) + 1, 3)
        assert gb.tobytes() == want.tobytes(), np.abs(gb - want).max(axis=0)
        assert (gb[0] == 0).all() and (gb[1:] != 0).any()
        if method == 6:            # FMQ learns it (NECF's slow integral, ki = 0.02, does not in 40 s)
            np.testing.assert_allclose(gb[-1], TRUE_GYRO_BIAS, atol=1e-3)
            assert np.abs(gb[-500:] - TRUE_GYRO_BIAS).max() < 1.5e-3
    else:
        assert (gb == 0).all()


#: FMQ's settings through the FMU: FMU parameters -> FMQ(...) keywords
FMQ_SETTINGS = {
    "order1": ({"acc_lowpass_order": 1}, {"acc_lowpass_order": 1}),
    "lowpass": ({"acc_lowpass": 0.5}, {"acc_lowpass": 0.5}),
    "lowpass_off": ({"acc_lowpass": 0.0}, {"acc_lowpass": 0.0}),
    "prior": ({"gyro_bias_std0": 0.01}, {"bias_std0": 0.01}),
    "all": ({"acc_lowpass_order": 1, "acc_lowpass": 0.5, "gyro_bias_std0": 0.01},
            {"acc_lowpass_order": 1, "acc_lowpass": 0.5, "bias_std0": 0.01}),
}


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("case", list(FMQ_SETTINGS))
def test_fmq_lowpass_and_gyro_bias_prior_set_through_the_fmu_equal_fmq(native, biased, fmi, case):
    """acc_lowpass, acc_lowpass_order and gyro_bias_std0 reach FMQ's acc_lowpass, acc_lowpass_order
    and bias_std0: the FMU's outputs, status and gyro bias are those of FMQ(...) with them, bit for
    bit, and not those of the defaults (acc_tol: the FMU passes its own, 0.5)."""
    import fieldahrs as fa
    params, kw = FMQ_SETTINGS[case]
    u = biased[:1000]
    out = {}
    for name, p in (("set", params), ("default", {})):
        inst = Inst(native[fmi], params={"method": 6, **p}).initialise()
        try:
            out[name] = _run_with_gyro_bias(inst, u)
        finally:
            inst.close()
    got, gb = out["set"]
    est = fa.FMQ(bias_compensation=True, acc_tol=0.5, **kw)
    r = fa.run(est, u[:, :3], u[:, 3:6], u[:, 6:], H)
    assert got.tobytes() == np.hstack([r.euler, r.quat, r.mag_bias, r.std, r.status[:, None]]).tobytes()
    want = _python_with_gyro_bias(fa.FMQ(bias_compensation=True, acc_tol=0.5, **kw), u, "gyro_bias_estimate")
    assert gb.tobytes() == want.tobytes()
    assert got[:, :13].tobytes() != out["default"][0][:, :13].tobytes()      # the setting acts
    assert gb.tobytes() != out["default"][1].tobytes()


def test_fmq_defaults_are_fmqs(native):
    """The start values of acc_lowpass, acc_lowpass_order and gyro_bias_std0 are FMQ's defaults
    (bias_std0 = math.radians(0.5) to the last bit)."""
    import inspect
    import fieldahrs as fa
    from fmpy import read_model_description
    sig = inspect.signature(fa.FMQ.__init__).parameters
    for path in native.values():
        by = {v.name: v for v in read_model_description(str(path)).modelVariables}
        assert float(by["acc_lowpass"].start) == sig["acc_lowpass"].default == 1.0
        assert int(by["acc_lowpass_order"].start) == sig["acc_lowpass_order"].default == 2
        assert float(by["gyro_bias_std0"].start) == sig["bias_std0"].default == math.radians(0.5)
        assert (by["acc_lowpass"].unit, by["gyro_bias_std0"].unit) == ("s", "rad/s")
        assert all(by[n].causality == "output" and by[n].unit == "rad/s" for n in GYRO_BIAS)
        assert all(by[n].variability == "fixed" and by[n].description.startswith("FMQ:")
                   for n in ("acc_lowpass", "acc_lowpass_order", "gyro_bias_std0"))
    assert [v["name"] for v in native_fmu.variables()][-10:] == GYRO_BIAS + [
        "acc_lowpass", "acc_lowpass_order", "gyro_bias_std0", "stale_time", "stale_angle", "acc_valid", "mag_valid"]


def test_stale_defaults_are_the_estimators(native):
    """stale_time and stale_angle: the Estimator's defaults, after every older variable."""
    import inspect
    from fmpy import read_model_description
    from fieldahrs.base import Estimator
    sig = inspect.signature(Estimator.__init__).parameters
    for fmi in (2, 3):
        by = {v.name: v for v in read_model_description(str(native[fmi])).modelVariables}
        assert float(by["stale_time"].start) == sig["stale_time"].default == 0.25
        assert float(by["stale_angle"].start) == sig["stale_angle"].default == math.radians(5.0)
        assert (by["stale_time"].unit, by["stale_angle"].unit) == ("s", "rad")
        assert by["stale_time"].valueReference == 67 and by["stale_angle"].valueReference == 68


# ------------------------------------------------------------------ the interface
#: the interface of the estimator FMU (name, value reference, causality, variability, type, unit,
#: start, description of every variable), written once from the pythonfmu AttitudeEstimatorPy.fmu
#: that it replaced: the variable names are contracts
INTERFACE = native_fmu.MODEL_DIR / "interface.csv"


def test_interface_is_the_committed_one(native):
    """Both native FMUs declare every variable of interface.csv with the same value reference,
    causality, variability, type, unit, start value (inputs and parameters) and description, and no
    other (FMI 3.0's ``time`` apart).  Every difference is listed in the failure."""
    import csv
    from fmpy import read_model_description
    with open(INTERFACE, newline="") as fh:
        want = list(csv.DictReader(fh))
    assert len(want) == 71 and len({r["name"] for r in want}) == 71
    conv = {"Real": float, "Integer": int, "Enumeration": int, "Boolean": lambda s: str(s).lower() in ("true", "1")}
    diffs = []
    for fmi, path in native.items():
        nat = {v.name: v for v in read_model_description(str(path)).modelVariables}
        for row in want:
            name = row["name"]
            if name not in nat:
                diffs.append(f"FMI {fmi}: {name} missing")
                continue
            w = nat[name]
            got = {"valueReference": w.valueReference, "causality": w.causality, "variability": w.variability,
                   "type": {"Float64": "Real", "Int32": "Integer"}.get(w.type, w.type),
                   "unit": w.unit or None, "description": w.description}
            exp = {"valueReference": int(row["valueReference"]), "causality": row["causality"],
                   "variability": row["variability"], "type": row["type"], "unit": row["unit"] or None,
                   "description": row["description"]}
            if row["causality"] in ("parameter", "input"):
                got["start"], exp["start"] = conv[row["type"]](w.start), conv[row["type"]](row["start"])
            for k in exp:
                if got[k] != exp[k]:
                    diffs.append(f"FMI {fmi}: {name}.{k} = {got[k]!r}, interface.csv {exp[k]!r}")
        extra = set(nat) - {r["name"] for r in want} - {"time"}
        if extra:
            diffs.append(f"FMI {fmi}: variables not in interface.csv: {sorted(extra)}")
    assert not diffs, "\n".join(diffs)


def test_method_table_is_in_the_model_description(native):
    """The table of methods.c (FA_METHODS) registers every method of the list (the six built in among
    them) under its name, and the builder writes it into both model descriptions."""
    reg = native_fmu.registered_methods()
    assert reg == native_fmu.METHOD_NAMES == {i: m.name for i, m in registry.METHODS.items()}
    assert {1: "FM", 2: "EKF", 3: "CF", 4: "NECF", 5: "SR", 6: "FMQ"}.items() <= reg.items()
    for path in native.values():
        assert native_fmu.fmu_methods(path) == frozenset(reg)


# ------------------------------------------------------------------ instances
@pytest.mark.parametrize("fmi", [2, 3])
def test_instances_are_independent_and_reset_works(native, reference, fmi):
    u, ref = reference
    a, b = Inst(native[fmi], "a").initialise(), Inst(native[fmi], "b", {"bias_compensation": False}).initialise()
    try:
        out_a = []
        for k in range(N):
            out_a.append(a.step(u[k], k))
            b.step(u[(k * 7) % N], k)                                  # other data in the other instance
        assert np.array(out_a).tobytes() == ref["bias"].tobytes()
        a.fmu.reset()
        for k, v in a.params.items():
            a.set(k, v)
        a.initialise()
        assert run(a, u).tobytes() == ref["bias"].tobytes()
    finally:
        a.close()
        b.close()
