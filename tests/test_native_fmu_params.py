"""The native estimator FMUs' parameters: a value FMQ or the method refuses, NaN in any Real
parameter and every other bad value refused at ExitInitializationMode with an error naming the
variable (the host goes on); gate_alpha unused without gates but bounded; a tunable set between
steps applies from the next one, a bad one is refused and the running parameters kept; and
fa_fm_params and fa_gate_bound (fieldahrs_params.c) equal to FM._params(), MagBiasKF and
gating.gate_bound."""
import ctypes
import math

import numpy as np
import pytest

from fieldahrs import registry
from fieldahrs.fmu import native_fmu

from _fmu_helpers import H, N, Inst, _Settings, fill_common_settings, params_library, run


# ------------------------------------------------------------------ refused at initialisation
#: values FMQ refuses (ValueError) and the FMU with them: FMU parameters, FMQ keywords, the message
FMQ_REFUSED = [
    ({"acc_lowpass_order": 3}, {"acc_lowpass_order": 3}, "parameter acc_lowpass_order: must be 1 or 2, got 3"),
    ({"acc_lowpass_order": 0}, {"acc_lowpass_order": 0}, "parameter acc_lowpass_order: must be 1 or 2, got 0"),
    ({"acc_lowpass": -1.0}, {"acc_lowpass": -1.0}, "parameter acc_lowpass: must not be negative, got -1"),
    ({"acc_lowpass": float("inf")}, {"acc_lowpass": float("inf")}, "parameter acc_lowpass: must be a finite number"),
    ({"acc_lowpass": float("nan")}, {"acc_lowpass": float("nan")}, "parameter acc_lowpass: must be a finite number"),
    ({"gyro_bias_std0": float("nan")}, {"bias_std0": float("nan")},
     "parameter gyro_bias_std0: must be a finite number, got nan"),
    ({"gyro_bias_std0": 0.0}, {"bias_std0": 0.0}, "parameter gyro_bias_std0: must be positive, got 0"),
    ({"gyro_bias_std0": -0.01}, {"bias_std0": -0.01}, "parameter gyro_bias_std0: must be positive"),
]


def _exit_init_refused(inst, fmi):
    """Enter initialisation, expect ExitInitializationMode to fail; its FMICallException."""
    from fmpy.fmi1 import FMICallException
    if fmi == 2:
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
    else:
        inst.fmu.enterInitializationMode(startTime=0.0)
    with pytest.raises(FMICallException) as e:
        inst.fmu.exitInitializationMode()
    return e.value


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("params,kw,message", FMQ_REFUSED, ids=[str(p) for p, _, _ in FMQ_REFUSED])
def test_fmq_settings_fmq_refuses_are_refused_by_name(native, fmi, params, kw, message):
    """What FMQ refuses the FMU refuses at ExitInitializationMode (Error, not Fatal) with the
    message naming the variable, INVALID_PARAMETERS in status, doStep refused; the host goes on
    (a second, valid instance then runs)."""
    import fieldahrs as fa
    from fmpy.fmi1 import FMICallException
    with pytest.raises(ValueError):
        fa.FMQ(**kw)
    inst = Inst(native[fmi], "bad", {"method": 6, **params})
    try:
        assert _exit_init_refused(inst, fmi).status == 3
        assert any(st == 3 and message in m for st, m in inst.messages), inst.messages
        assert inst.status() & 2048
        with pytest.raises(FMICallException):
            inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
    finally:
        inst.fmu.freeInstance()
    ok = Inst(native[fmi], "good", {"method": 6}).initialise()
    try:
        ok.step([0.0, 0.0, 0.0, 0.0, 0.0, -9.80665, 30.7198, -4.1355, 39.0659], 0)
        assert ok.status() & 2048 == 0
    finally:
        ok.close()


REFUSED = [({"method": 9}, "method"), ({"method": 0}, "method"), ({"method": 6, "mag_delay": 1.5}, "mag_delay"),
           ({"method": 2, "r_yaw": 0.0}, "r_yaw"), ({"method": 5, "r_roll": -1.0}, "r_roll"),
           ({"method": 3, "cf_tau": 0.0}, "cf_tau"), ({"method": 4, "necf_kp": -0.5}, "necf_kp"),
           ({"method": 4, "necf_ki": float("nan")}, "necf_ki"),
           ({"method": 4, "mag_ref_north": 0.0, "mag_ref_east": 0.0}, "mag_ref"),
           ({"r_acc": -1.0}, "r_acc"), ({"mag_ref_north": 0.0, "mag_ref_east": 0.0, "mag_ref_down": 0.0}, "mag_ref"),
           ({"q_yaw": float("nan")}, "q_yaw"), ({"dt_max": 0.0}, "dt_max"), ({"bias_std0": 0.0}, "bias_std0"),
           ({"gravity": float("inf")}, "gravity"), ({"gyro_range": -1.0}, "gyro_range"),
           ({"init_from_fields": False, "init_yaw": float("nan")}, "init_yaw"),
           ({"horizontal_mag": True, "mag_ref_north": 0.0, "mag_ref_east": 0.0}, "horizontal_mag"),
           ({"gyro_range": 0.0}, "gyro_range"), ({"mag_range": float("inf")}, "mag_range"),
           ({"gate_alpha": 1.0}, "gate_alpha"), ({"gate_alpha": 0.0}, "gate_alpha"),
           ({"gate": False, "gate_alpha": float("nan")}, "gate_alpha"), ({"gate_timeout": 0.0}, "gate_timeout"),
           ({"gate_sync": -0.01}, "gate_sync"), ({"mag_delay": -1.0}, "mag_delay"),
           ({"mag_delay": float("nan")}, "mag_delay")]


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("params,name", REFUSED, ids=[f"{n}-{i}" for i, (_, n) in enumerate(REFUSED)])
def test_refused_parameter_gives_error_at_exit_initialisation(native, fmi, params, name):
    from fmpy.fmi1 import FMICallException
    inst = Inst(native[fmi], "bad", params)
    try:
        assert _exit_init_refused(inst, fmi).status == 3               # fmi2Error / fmi3Error, not Fatal
        errors = [m for st, m in inst.messages if st == 3]
        assert any(f"parameter {name}" in m for m in errors), inst.messages
        if name == "method":
            ids = ", ".join(map(str, registry.METHODS))      # every method of the list
            assert any(f"must be one of [{ids}] (1=FM, 2=EKF" in m for m in errors)
        assert inst.status() & 2048
        with pytest.raises(FMICallException):
            inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
    finally:
        inst.fmu.freeInstance()                                        # always safe


#: every Real parameter: NaN is refused, naming it (init_*: checked when init_from_fields is false)
REAL_PARAMETERS = [v["name"] for v in native_fmu.variables() if v["type"] == "R" and v["kind"] in ("FIX", "TUN")]


@pytest.mark.parametrize("name", REAL_PARAMETERS)
def test_every_real_parameter_refuses_nan_by_name(native, name):
    from fmpy.fmi1 import FMICallException
    params = {name: float("nan")}
    if name.startswith("init_"):
        params["init_from_fields"] = False
    inst = Inst(native[3], "bad", params)
    try:
        inst.fmu.enterInitializationMode(startTime=0.0)
        with pytest.raises(FMICallException) as e:
            inst.fmu.exitInitializationMode()
        assert e.value.status == 3
        assert any(st == 3 and f"parameter {name}: must be a finite number" in m for st, m in inst.messages), \
            inst.messages
    finally:
        inst.fmu.freeInstance()


def test_gate_alpha_is_not_used_without_gates_but_bounded(native, reference):
    """gate = false: gate_alpha does not act (any value in its bounds gives the ungated run, bit for
    bit), but a value outside its bounds is refused all the same (the model description declares
    them: an importer refuses it too)."""
    from fieldahrs.bounds import BOUNDS
    _, ref = reference
    inst = Inst(native[2], params={"gate": False, "gate_alpha": BOUNDS["gate_alpha"].max}).initialise()
    try:
        assert run(inst, ref["_inputs"]["clean"]).tobytes() == ref["nogate"].tobytes()
    finally:
        inst.close()
    bad = Inst(native[2], "bad", {"gate": False, "gate_alpha": 5.0})
    try:
        assert _exit_init_refused(bad, 2).status == 3
        assert any("parameter gate_alpha: must be in [1e-12, 0.1], got 5" in m for _, m in bad.messages), bad.messages
    finally:
        bad.fmu.freeInstance()


# ------------------------------------------------------------------ tunable parameters
@pytest.mark.parametrize("fmi", [2, 3])
def test_tunable_change_and_refusal(native, reference, fmi):
    """A tunable parameter set between steps applies from the next step; an invalid one is refused
    when it is set (Error, an error message naming it), the old value kept and read back."""
    from fmpy.fmi1 import FMICallException
    u, ref = reference
    inst = Inst(native[fmi]).initialise()
    get = inst.fmu.getReal if fmi == 2 else inst.fmu.getFloat64
    try:
        first = run(inst, u, 0, 100)
        assert first.tobytes() == ref["bias"][:100].tobytes()
        n = len(inst.messages)
        with pytest.raises(FMICallException) as e:
            inst.set("q_yaw", -1.0)
        assert e.value.status == 3
        assert any("q_yaw" in m and "refused" in m for st, m in inst.messages[n:] if st == 3)
        assert get([inst.vars["q_yaw"].valueReference]) == [1e-6]
        assert run(inst, u, 100, 200).tobytes() == ref["bias"][100:200].tobytes()   # refused: unchanged
        inst.set("q_yaw", 1e-6)
        assert run(inst, u, 200, N).tobytes() == ref["bias"][200:].tobytes()
    finally:
        inst.close()


@pytest.mark.parametrize("method,name,bad", [(2, "r_yaw", 0.0), (3, "cf_tau", 0.0), (5, "r_pitch", 0.0)])
def test_a_tunable_refused_by_the_method_keeps_the_running_parameters(native, reference, method, name, bad):
    """A value the method refuses (a zero variance or time constant) is refused when it is set
    (Error, the message naming the FMU variable); the filter goes on with its old parameters, bit
    for bit."""
    from fmpy.fmi1 import FMICallException
    u, _ = reference
    alone = Inst(native[2], "alone", {"method": method}).initialise()
    inst = Inst(native[2], "tuned", {"method": method}).initialise()
    try:
        want = run(alone, u)
        first = run(inst, u, 0, 100)
        with pytest.raises(FMICallException) as e:
            inst.set(name, bad)
        assert e.value.status == 3
        rest = run(inst, u, 100, N)
        assert np.vstack([first, rest]).tobytes() == want.tobytes()
        assert any(st == 3 and f"parameter {name}: refused" in m for st, m in inst.messages), inst.messages
    finally:
        alone.close()
        inst.close()


# ------------------------------------------------------------------ fa_fm_params, fa_gate_bound
@pytest.fixture(scope="module")
def params_lib(tmp_path_factory):
    lib = params_library(tmp_path_factory.mktemp("prm"))
    lib.fa_gate_bound.restype = lib.fa_chi2_sf.restype = ctypes.c_double
    lib.fa_gate_bound.argtypes = lib.fa_chi2_sf.argtypes = [ctypes.c_double, ctypes.c_int]
    lib.fa_fm_settings_default.argtypes = [ctypes.POINTER(_Settings)]
    lib.fa_fm_params.argtypes = [ctypes.POINTER(_Settings), ctypes.POINTER(ctypes.c_double),
                                 ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_char_p)]
    return lib


def test_gate_bound_and_chi2_sf_equal_python_bit_for_bit(params_lib):
    from fieldahrs import gating
    rng = np.random.default_rng(7)
    alphas = np.concatenate([10.0 ** rng.uniform(-300, -1e-9, 1500), rng.uniform(0, 1, 500),
                             [1e-6, 1e-3, 0.05, 0.5, 0.999999, 1e-300, 5e-324]])
    for a in alphas[(alphas > 0) & (alphas < 1)]:
        for dof in (1, 2, 3):
            assert params_lib.fa_gate_bound(float(a), dof) == gating.gate_bound(float(a), dof), (a, dof)
    for x in rng.uniform(0, 300, 2000):
        for dof in (1, 2, 3):
            assert params_lib.fa_chi2_sf(float(x), dof) == gating.chi2_sf(float(x), dof)
    assert params_lib.fa_gate_bound(0.0, 3) == math.inf and math.isnan(params_lib.fa_gate_bound(1.0, 3))


def test_fa_fm_params_equal_fm_params_and_magbiaskf(params_lib):
    """fa_fm_params = FM._params() and FM.bias_filter._p (30 and 15 doubles: the bias filter's,
    the stale-sensor detector's, the guard's and the plausibility test's) on random settings,
    gates and detector on and off, bit for bit."""
    import fieldahrs as fa
    from fieldahrs.fm import FM_PARAM_SIZE
    from fieldahrs.magbias import BIAS_PARAM_SIZE
    assert (FM_PARAM_SIZE, BIAS_PARAM_SIZE) == (30, 15)
    rng = np.random.default_rng(3)
    s = _Settings()
    params_lib.fa_fm_settings_default(ctypes.byref(s))
    default = fa.FM(bias_compensation=True)
    prm, bprm = (ctypes.c_double * FM_PARAM_SIZE)(), (ctypes.c_double * BIAS_PARAM_SIZE)()
    which = ctypes.c_char_p()
    assert params_lib.fa_fm_params(ctypes.byref(s), prm, bprm, ctypes.byref(which)) == 0
    assert list(prm) == default._params().tolist() and list(bprm) == list(default.bias_filter._p)
    for k in range(1500):
        mref = rng.normal(scale=40.0, size=3)
        kw = dict(mag_ref=tuple(mref), bias_compensation=bool(k % 2), horizontal_mag=bool(k % 3 == 0),
                  Q=tuple(10.0 ** rng.uniform(-9, -2, 3)), r_acc=10.0 ** rng.uniform(-6, -1),
                  r_mag=10.0 ** rng.uniform(-6, -1), gravity=rng.uniform(9.7, 9.9), acc_tol=rng.uniform(0.05, 1),
                  dt_max=rng.uniform(0.05, 2), gyro_range=rng.uniform(1, 40), acc_range=rng.uniform(20, 200),
                  mag_range=math.inf if k % 5 == 0 else rng.uniform(100, 2000),
                  gate=False if k % 4 == 0 else float(10.0 ** rng.uniform(-12, -1)),
                  gate_timeout=rng.uniform(0.01, 5), gate_sync=0.0 if k % 7 == 0 else rng.uniform(0, 0.05),
                  bias_filter=dict(q_field=rng.uniform(0, 1), q_bias=rng.uniform(0, 1e-2), r=rng.uniform(0.01, 2),
                                   bias_std0=rng.uniform(1, 100), bias0=tuple(rng.normal(size=3))),
                  stale_time=0.0 if k % 6 == 0 else rng.uniform(0, 3), stale_angle=rng.uniform(1e-4, 0.78))
        f = fa.FM(**kw)
        s.mag_ref[:] = mref
        s.bias_compensation, s.horizontal_mag = kw["bias_compensation"], kw["horizontal_mag"]
        s.Q[:] = kw["Q"]
        s.r_acc, s.r_mag = kw["r_acc"], kw["r_mag"]
        fill_common_settings(s, kw)
        s.stale_time, s.stale_angle = kw["stale_time"], kw["stale_angle"]
        assert params_lib.fa_fm_params(ctypes.byref(s), prm, bprm, ctypes.byref(which)) == 0, which.value
        assert np.array(prm).tobytes() == f._params().tobytes(), k
        assert np.array(bprm).tobytes() == np.asarray(f.bias_filter._p, dtype=float).tobytes(), k
