"""The FMI contract of the native estimator FMUs (FMI 2.0 and 3.0), through fmpy's raw calls: every
function in every state returns OK where the standard's state machine allows it and Error
elsewhere, naming the function and the state, with nothing changed (the serialized FMU state —
mode, time, every variable, the filter's vectors — byte for byte) and the instance still usable;
doStep's step size and communication point, the tunable parameters (checked when set, as
ExitInitializationMode checks them), the parameter bounds of fieldahrs.bounds (every value outside
refused by name, every value at a bound accepted with finite outputs, dt_max below the first
step refused there), NULL arrays, SetDebugLogging's categories and FMI 3.0's
instantiation flags are guarded the same way, and the estimator's floats are those of a run that
never saw the refused calls."""
import ctypes
import math
import shutil

import numpy as np
import pytest

H = 0.01
STATES = ("Instantiated", "Initialization Mode", "Step Mode", "Terminated", "Error")
I, N, S, T, E = STATES
ALL = set(STATES)
U = [0.01, -0.02, 0.03, 0.1, -0.2, -9.80665, 30.7198, -4.1355, 39.0659]     # a valid sample
INPUTS = [f"{s}_{a}" for s in ("gyro", "acc", "mag") for a in "xyz"]
OUTPUTS = ["roll", "pitch", "yaw", "q_w", "q_x", "q_y", "q_z", "mag_bias_x", "mag_bias_y", "mag_bias_z",
           "roll_std", "pitch_std", "yaw_std"]



class Lib:
    """A native FMU's library loaded once through fmpy (FMU2Slave / FMU3Slave), for many instances."""

    def __init__(self, path):
        from fmpy import extract, read_model_description
        self.md = read_model_description(str(path))
        self.fmi = 2 if self.md.fmiVersion == "2.0" else 3
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.unzip = extract(str(path))
        kw = dict(guid=self.md.guid, unzipDirectory=self.unzip, modelIdentifier=self.md.coSimulation.modelIdentifier,
                  instanceName="guards")
        if self.fmi == 2:
            from fmpy.fmi2 import FMU2Slave
            self.fmu = FMU2Slave(**kw)
        else:
            from fmpy.fmi3 import FMU3Slave
            self.fmu = FMU3Slave(**kw)
        self.insts = []

    def new(self, params=None, logging=True, state=I):
        inst = Inst(self, logging)
        self.insts.append(inst)
        for k, v in (params or {}).items():
            assert inst.set(k, v) == 0, inst.messages
        inst.goto(state)
        return inst

    def close(self):
        for i in self.insts:
            i.free()
        self.fmu.freeLibrary()
        shutil.rmtree(self.unzip, ignore_errors=True)


def _status(f, *args):
    """The fmi status of an fmpy raw call: fmpy raises FMICallException above Warning."""
    from fmpy.fmi1 import FMICallException
    try:
        f(*args)
    except FMICallException as e:
        return e.status
    return 0


class Inst:
    """One instance (a component of a Lib), with its own log of (status, category, message)."""

    def __init__(self, lib, logging=True):
        self.lib, self.fmi, self.messages = lib, lib.fmi, []
        fmu = lib.fmu
        if self.fmi == 2:
            from conftest import fmi2_callbacks
            cb = self._cb = fmi2_callbacks(lambda st, cat, msg: self.messages.append((st, cat, msg)))
            self.c = fmu.fmi2Instantiate(b"guards", 1, lib.md.guid.encode(), b"file:///tmp", ctypes.byref(cb), 0,
                                         int(logging))
        else:
            self.c, self._cb = instantiate3(lib, self.messages, logging=logging)
        assert self.c, self.messages

    def raw(self, name, *args):
        """fmi<2|3><name>(component, *args): its status."""
        return _status(getattr(self.lib.fmu, f"fmi{self.fmi}{name}"), self.c, *args)

    # values
    def _arrays(self, names, ctype):
        vr = (ctypes.c_uint * len(names))(*[self.lib.vr[n] for n in names])
        return vr, (ctype * len(names))()

    def set(self, name, value):
        t = next(v.type for v in self.lib.md.modelVariables if v.name == name)
        if t in ("Real", "Float64"):
            return self.set_reals({name: value})
        if t == "Enumeration":                  # method: fmi2SetInteger, FMI 3.0's Int64 API
            t = "Integer" if self.fmi == 2 else "Int64"
        ctype = {"Integer": ctypes.c_int, "Int32": ctypes.c_int32, "Int64": ctypes.c_int64}.get(
            t, ctypes.c_int if self.fmi == 2 else ctypes.c_bool)
        vr, val = self._arrays([name], ctype)
        val[0] = value
        fn = {"Integer": "SetInteger", "Int32": "SetInt32", "Int64": "SetInt64"}.get(t, "SetBoolean")
        return self.raw(fn, vr, 1, val) if self.fmi == 2 else self.raw(fn, vr, 1, val, 1)

    def set_reals(self, values: dict):
        vr, val = self._arrays(list(values), ctypes.c_double)
        val[:] = [float(v) for v in values.values()]
        return self.raw("SetReal", vr, len(vr), val) if self.fmi == 2 else self.raw("SetFloat64", vr, len(vr), val,
                                                                                    len(vr))

    def get_reals(self, names):
        vr, val = self._arrays(names, ctypes.c_double)
        st = self.raw("GetReal", vr, len(vr), val) if self.fmi == 2 else self.raw("GetFloat64", vr, len(vr), val,
                                                                                  len(vr))
        assert st == 0, self.messages[-3:]
        return list(val)

    def outputs(self):
        return self.get_reals(OUTPUTS)

    def time(self):
        """The FMU's time: fmi2GetRealStatus(fmi2LastSuccessfulTime) / the variable `time`."""
        if self.fmi == 3:
            return self.get_reals(["time"])[0]
        t = ctypes.c_double()
        assert self.raw("GetRealStatus", 2, ctypes.byref(t)) == 0
        return t.value

    def image(self):
        """The serialized FMU state: everything a doStep depends on, and the mode."""
        sfx = "FMUstate" if self.fmi == 2 else "FMUState"
        s, n = ctypes.c_void_p(), ctypes.c_size_t()
        assert self.raw(f"Get{sfx}", ctypes.byref(s)) == 0
        assert self.raw(f"Serialized{sfx}Size", s, ctypes.byref(n)) == 0
        buf = ((ctypes.c_char if self.fmi == 2 else ctypes.c_uint8) * n.value)()
        assert self.raw(f"Serialize{sfx}", s, buf, n) == 0
        assert self.raw(f"Free{sfx}", ctypes.byref(s)) == 0
        return bytes(buf)

    # life cycle
    def enter_init(self, start=0.0, stop=None):
        if self.fmi == 2:
            st = self.raw("SetupExperiment", 0, 0.0, start, int(stop is not None), stop or 0.0)
            return st or self.raw("EnterInitializationMode")
        return self.raw("EnterInitializationMode", False, 0.0, start, stop is not None, stop or 0.0)

    def goto(self, state):
        if state == I:
            return
        if state == E:
            assert self.set("method", 9) == 0
        assert self.enter_init() == 0
        if state == N:
            return
        assert self.raw("ExitInitializationMode") == (3 if state == E else 0)
        if state == T:
            assert self.raw("Terminate") == 0

    def step(self, t, h=H, u=None):
        """doStep from t by h after setting the inputs u (None: leave them); (status, lastSuccessfulTime)."""
        if u is not None:
            assert self.set_reals(dict(zip(INPUTS, u))) == 0
        if self.fmi == 2:
            return self.raw("DoStep", t, h, 1), None
        flags = [ctypes.c_bool() for _ in range(3)]
        last = ctypes.c_double(-12345.0)
        st = self.raw("DoStep", t, h, True, *[ctypes.byref(f) for f in flags], ctypes.byref(last))
        return st, last.value

    def errors(self, n0=0):
        return [m for st, _, m in self.messages[n0:] if st == 3]

    def free(self):
        if self.c:
            getattr(self.lib.fmu, f"fmi{self.fmi}FreeInstance")(self.c)
            self.c = None


def instantiate3(lib, messages, logging=True, event_mode=False, required=()):
    """fmi3InstantiateCoSimulation with the given flags: the instance (None if refused) and the
    logger callback (to be kept as long as the instance)."""
    from fmpy.fmi3 import fmi3IntermediateUpdateCallback, fmi3LogMessageCallback

    def log(env, status, cat, msg):
        messages.append((int(status), cat.decode(), msg.decode()))
    cb = fmi3LogMessageCallback(log)
    req = (ctypes.c_uint * len(required))(*required)
    return lib.fmu.fmi3InstantiateCoSimulation(b"guards", lib.md.instantiationToken.encode(), None, False, logging,
                                               event_mode, False, req, len(required), None, cb,
                                               fmi3IntermediateUpdateCallback()), cb


@pytest.fixture(params=[2, 3], ids=["fmi2", "fmi3"])
def lib(native, request):
    lib = Lib(native[request.param])
    yield lib
    lib.close()


# ------------------------------------------------------------------ the allowed-state table
#: the functions probed in every state, with valid arguments, and the states the FMI standard (2.0:
#: section 4.2.4; 3.0: sections 2.3 and 4) allows them in for this FMU (no Event Mode, no
#: asynchronous step).  Terminate is also accepted in Error (after a refused
#: ExitInitializationMode): hosts terminate before freeing on every path.
def _probes(inst):
    i, fmi = inst, inst.fmi
    vr_in, val_in = i._arrays(["gyro_x"], ctypes.c_double)
    val_in[0] = 0.1
    vr_out, val_out = i._arrays(["roll"], ctypes.c_double)
    vr_st, val_st = i._arrays(["status"], ctypes.c_int32)
    vr_b, val_b = i._arrays(["bias_compensation"], ctypes.c_int if fmi == 2 else ctypes.c_bool)
    n = () if fmi == 2 else (1,)
    z = () if fmi == 2 else (0,)
    p = {
        "EnterInitializationMode": ((), {I}) if fmi == 2 else ((False, 0.0, 0.0, False, 0.0), {I}),
        "ExitInitializationMode": ((), {N}),
        "Terminate": ((), {S, E}),
        "Reset": ((), ALL),
        "DoStep": ((0.0, H, 1), {S}) if fmi == 2 else ((0.0, H, True, None, None, None, None), {S}),
        "SetDebugLogging": ((True, 0, None), ALL),
        ("SetReal" if fmi == 2 else "SetFloat64"): ((vr_in, 1, val_in, *n), {I, N, S}),
        ("SetInteger" if fmi == 2 else "SetInt32"): ((None, 0, None, *z), {I, N, S}),
        "SetBoolean": ((None, 0, None, *z), {I, N, S}),
        ("GetReal" if fmi == 2 else "GetFloat64"): ((vr_out, 1, val_out, *n), {N, S, T, E}),
        ("GetInteger" if fmi == 2 else "GetInt32"): ((vr_st, 1, val_st, *n), {N, S, T, E}),
        "GetBoolean": ((vr_b, 1, val_b, *n), {N, S, T, E}),
    }
    if fmi == 2:
        p["SetupExperiment"] = ((0, 0.0, 0.0, 0, 0.0), {I})
        p["GetRealStatus"] = ((2, ctypes.byref(ctypes.c_double())), {S, T})
        p["GetBooleanStatus"] = ((3, ctypes.byref(ctypes.c_int())), {S, T})
        p["CancelStep"] = ((), set())
    else:
        vr_m, val_m = i._arrays(["method"], ctypes.c_int64)          # the Enumeration: the Int64 API
        val_m[0] = 1
        p["EnterStepMode"] = ((), set())
        p["EnterEventMode"] = ((), set())
        p["GetNumberOfContinuousStates"] = ((ctypes.byref(ctypes.c_size_t()),), ALL)
        p["GetInt64"] = ((vr_m, 1, val_m, 1), {N, S, T, E})
        p["SetInt64"] = ((None, 0, None, 0), {I, N, S})
    return p


#: after a refused call, the call that moves the instance on from each state
PROCEED = {I: "EnterInitializationMode", N: "ExitInitializationMode", S: "DoStep", T: "Reset", E: "Reset"}


def test_every_function_in_every_state(lib):
    """OK where allowed; elsewhere Error, a message naming the function and the state, the serialized
    state byte-identical, and the call that moves the instance on from that state still works."""
    names = list(_probes(lib.new()))
    checked = 0
    for state in STATES:
        for name in names:
            inst = lib.new(state=state)
            args, allowed = _probes(inst)[name]
            before, n0 = inst.image(), len(inst.messages)
            st = inst.raw(name, *args)
            if state in allowed:
                assert st == 0, (name, state, inst.messages[n0:])
            else:
                assert st == 3, (name, state)
                assert inst.image() == before, (name, state)
                fn = f"fmi{lib.fmi}{name}"
                errs = inst.errors(n0)
                assert errs and all(m.startswith(fn + ":") for m in errs), (name, state, errs)
                assert allowed == set() or f"not allowed in the state {state}" in errs[0], errs
                nxt, nargs = PROCEED[state], _probes(inst)[PROCEED[state]][0]
                assert inst.raw(nxt, *nargs) == 0, (name, state, nxt, inst.messages[n0:])
                checked += 1
            inst.free()
    assert checked >= 30


def test_terminate_twice_and_steps_after_terminate_are_errors(lib):
    inst = lib.new(state=S)
    assert inst.step(0.0, u=U)[0] == 0
    out = inst.outputs()
    assert inst.raw("Terminate") == 0
    before = inst.image()
    assert inst.raw("Terminate") == 3
    assert inst.step(H)[0] == 3
    assert inst.image() == before and inst.outputs() == out
    assert any(f"fmi{lib.fmi}DoStep: not allowed in the state Terminated (allowed in: Step Mode)" in m
               for m in inst.errors())
    assert inst.raw("Reset") == 0 and inst.enter_init() == 0 and inst.raw("ExitInitializationMode") == 0
    assert inst.step(0.0, u=U)[0] == 0 and inst.outputs() == out                # the same first step again


def test_the_error_state_names_the_refused_parameter(lib):
    """After a refused ExitInitializationMode a doStep is refused naming the state and why; status
    reads 2048; reset and a valid initialisation run again."""
    inst = lib.new(state=E)
    n0 = len(inst.messages)
    assert inst.step(0.0)[0] == 3
    assert any("not allowed in the state Error (parameter method: must be one of" in m for m in inst.errors(n0))
    vr, val = inst._arrays(["status"], ctypes.c_int32)
    assert (inst.raw("GetInteger", vr, 1, val) if lib.fmi == 2 else inst.raw("GetInt32", vr, 1, val, 1)) == 0
    assert val[0] & 2048
    assert inst.raw("Reset") == 0 and inst.enter_init() == 0 and inst.raw("ExitInitializationMode") == 0
    assert inst.step(0.0, u=U)[0] == 0


# ------------------------------------------------------------------ doStep
#: (currentCommunicationPoint - the FMU's time, communicationStepSize) refused
BAD_STEPS = {"h=0": (0.0, 0.0), "h<0": (0.0, -H), "h=nan": (0.0, math.nan), "h=inf": (0.0, math.inf),
             "t+5s": (5.0, H), "t=nan": (math.nan, H), "t=inf": (math.inf, H), "backwards": (-H, H),
             "t+3e-9": (3e-9, H), "h=-0": (0.0, -0.0)}


def test_do_step_refuses_bad_step_sizes_and_communication_points(lib):
    """Each refused doStep: Error naming the argument, outputs, time and the whole state unchanged,
    FMI 3.0's lastSuccessfulTime the FMU's time (never backwards); the run then goes on with a
    correct call, its floats bit for bit those of a run that never saw the refused calls."""
    rng = np.random.default_rng(7)
    u = np.array(U) + rng.normal(scale=[0.01] * 3 + [0.05] * 3 + [0.3] * 3, size=(60, 9))
    clean, inst = lib.new(state=S), lib.new(state=S)
    want = []
    for k in range(60):
        assert clean.step(k * H, u=u[k])[0] == 0
        want.append(clean.outputs())
    got, bad = [], list(BAD_STEPS.items())
    for k in range(60):
        if k % 6 == 3:
            name, (dt, h) = bad[k // 6]
            assert inst.set_reals(dict(zip(INPUTS, u[k]))) == 0
            now, out, before, n0 = inst.time(), inst.outputs(), inst.image(), len(inst.messages)
            st, last = inst.step(now + dt, h)
            assert st == 3, name
            assert inst.image() == before and inst.outputs() == out and inst.time() == now, name
            assert last is None or last == now, (name, last, now)
            errs = inst.errors(n0)
            assert errs and errs[0].startswith(f"fmi{lib.fmi}DoStep: ") and "nothing was computed" in errs[0], errs
            assert ("communicationStepSize" if name.startswith("h") else "currentCommunicationPoint") in errs[0], \
                (name, errs)
        # off by less than the documented tolerance 1e-9 * max(1, |t|) (with the last step's offset): accepted
        tol = 0.3e-9 * max(1.0, k * H)
        st, last = inst.step(k * H + (tol if k % 2 else -tol), u=u[k])
        assert st == 0, inst.messages[-2:]
        assert last is None or last == pytest.approx((k + 1) * H, abs=1e-9)
        got.append(inst.outputs())
    assert np.array(got).tobytes() == np.array(want).tobytes()


def test_a_step_past_the_stop_time_is_refused(lib):
    inst = lib.new()
    assert inst.enter_init(0.0, stop=0.05) == 0 and inst.raw("ExitInitializationMode") == 0
    for k in range(5):
        assert inst.step(k * H, u=U)[0] == 0
    before = inst.image()
    assert inst.step(5 * H)[0] == 3
    assert inst.image() == before and any("goes past the stop time" in m for m in inst.errors())


def test_setup_refuses_a_bad_start_or_stop_time(lib):
    for start, stop in ((math.nan, None), (math.inf, None), (1.0, 0.5), (0.0, math.nan)):
        inst = lib.new()
        before = inst.image()
        assert inst.enter_init(start, stop) == 3, (start, stop)
        assert inst.image() == before
        assert inst.enter_init(0.0) == 0                                         # a valid one works
        inst.free()


# ------------------------------------------------------------------ tunable parameters
#: (parameters of the instance, tunable values set in one call and refused, a later valid change):
#: refused by the check ExitInitializationMode applies to the same values
BAD_TUNABLES = [({}, {"q_roll": math.nan}, {"q_roll": 3e-5}), ({}, {"q_pitch": math.inf}, {"q_pitch": 3e-5}),
                ({}, {"q_yaw": -1e-6}, {"q_yaw": 3e-5}), ({}, {"r_acc": 0.0}, {"r_acc": 1e-3}),
                ({}, {"r_mag": -4e-4}, {"r_mag": 1e-3}), ({"method": 2}, {"r_yaw": 0.0}, {"r_yaw": 3e-3}),
                ({"method": 5}, {"r_roll": math.nan}, {"r_roll": 1e-3}),
                ({"method": 3}, {"cf_tau": 0.0}, {"cf_tau": 1.0}),
                ({"method": 4}, {"necf_kp": -0.5}, {"necf_kp": 0.8}),
                ({"method": 4}, {"necf_ki": math.inf}, {"necf_ki": 0.05}),
                ({}, {"mag_ref_east": math.nan}, {"mag_ref_east": -2.0}),
                ({}, {"mag_ref_north": 0.0, "mag_ref_east": 0.0, "mag_ref_down": 0.0},
                 {"mag_ref_north": 25.0, "mag_ref_east": 0.0, "mag_ref_down": 42.0}),
                ({"horizontal_mag": True}, {"mag_ref_north": 0.0, "mag_ref_east": 0.0}, {"mag_ref_north": 25.0}),
                ({"method": 6}, {"q_roll": -1.0}, {"mag_ref_down": 45.0})]


@pytest.mark.parametrize("params,bad,good", BAD_TUNABLES, ids=[",".join(b) for _, b, _ in BAD_TUNABLES])
def test_a_refused_tunable_changes_nothing_and_a_valid_one_still_applies(lib, params, bad, good):
    """In Step Mode a set call with an invalid tunable value returns Error (naming it), sets nothing
    (the other values of the call neither), reads back the value in use; the filter goes on bit for
    bit; a later valid change applies from the next step.  ExitInitializationMode refuses the same
    values."""
    u = np.array(U)
    ref, tuned, inst = lib.new(params, state=S), lib.new(params, state=S), lib.new(params, state=S)
    runs = {id(ref): [], id(tuned): [], id(inst): []}
    for k in range(40):
        if k == 10:
            old = inst.get_reals(list(bad) + ["gyro_x"])
            before, n0 = inst.image(), len(inst.messages)
            assert inst.set_reals({**bad, "gyro_x": 1.0}) == 3
            assert inst.get_reals(list(bad) + ["gyro_x"]) == old and inst.image() == before
            errs = inst.errors(n0)
            assert errs and errs[0].startswith(f"fmi{lib.fmi}{'SetReal' if lib.fmi == 2 else 'SetFloat64'}: ")
            assert any(f"parameter {n}: refused" in errs[0] for n in list(bad) + ["mag_ref_north"]), errs
        if k == 20:
            assert inst.set_reals(good) == 0 and tuned.set_reals(good) == 0
            assert inst.get_reals(list(good)) == list(good.values())
        for f in (ref, tuned, inst):
            assert f.step(k * H, u=u + 0.01 * math.sin(k))[0] == 0
            runs[id(f)].append(f.outputs())
    r, t, g = (np.array(runs[id(f)]) for f in (ref, tuned, inst))
    assert g.tobytes() == t.tobytes()
    assert g[:20].tobytes() == r[:20].tobytes() and g[20:].tobytes() != r[20:].tobytes()
    # ExitInitializationMode refuses the same values
    first = lib.new({**params, **bad}, state=N)
    assert first.raw("ExitInitializationMode") == 3
    assert any("parameter " in m for m in first.errors())


def test_tunables_set_before_exit_initialisation_are_checked_there(lib):
    """Before ExitInitializationMode a tunable is only stored (the set returns OK: lib.new checks
    it); the refusal comes at ExitInitializationMode, naming it."""
    inst = lib.new({"q_roll": math.nan}, state=N)
    assert inst.raw("ExitInitializationMode") == 3
    assert any("parameter q_roll: must be a finite number" in m for m in inst.errors())


def test_a_new_reference_field_in_one_call_is_accepted(lib):
    """A field moved from north to east component by component would pass through zero; in one
    call it is accepted (and a fixed parameter in Step Mode is refused, changing nothing)."""
    inst = lib.new({"mag_ref_north": 30.0, "mag_ref_east": 0.0, "mag_ref_down": 0.0}, state=S)
    assert inst.set_reals({"mag_ref_north": 0.0}) == 3
    assert inst.set_reals({"mag_ref_north": 0.0, "mag_ref_east": 30.0}) == 0
    assert inst.get_reals(["mag_ref_north", "mag_ref_east"]) == [0.0, 30.0]
    before = inst.image()
    assert inst.set_reals({"gyro_x": 0.5, "dt_max": 2.0}) == 3
    assert inst.image() == before


# ------------------------------------------------------------------ NULL arrays, instantiation
def test_null_arrays_are_errors_not_crashes(lib):
    """Each array or pointer argument NULL with n > 0: Error naming it, nothing changed, the
    instance goes on."""
    inst = lib.new(state=S)
    assert inst.step(0.0, u=U)[0] == 0
    vr, val = inst._arrays(["gyro_x", "gyro_y"], ctypes.c_double)
    vi, ival = inst._arrays(["status"], ctypes.c_int32)
    bval = (ctypes.c_int if lib.fmi == 2 else ctypes.c_bool) * 2
    n = () if lib.fmi == 2 else (2,)
    calls = [("GetReal" if lib.fmi == 2 else "GetFloat64", (None, 2, val, *n)),
             ("GetReal" if lib.fmi == 2 else "GetFloat64", (vr, 2, None, *n)),
             ("SetReal" if lib.fmi == 2 else "SetFloat64", (None, 2, val, *n)),
             ("SetReal" if lib.fmi == 2 else "SetFloat64", (vr, 2, None, *n)),
             ("GetInteger" if lib.fmi == 2 else "GetInt32", (vi, 1, None) + (() if lib.fmi == 2 else (1,))),
             ("SetInteger" if lib.fmi == 2 else "SetInt32", (None, 1, ival) + (() if lib.fmi == 2 else (1,))),
             ("GetBoolean", (None, 2, bval(), *n)), ("SetBoolean", (vr, 2, None, *n)),
             ("SetDebugLogging", (True, 2, None)),
             ("GetFMUstate" if lib.fmi == 2 else "GetFMUState", (None,)),
             ("SerializedFMUstateSize" if lib.fmi == 2 else "SerializedFMUStateSize", (None, None))]
    if lib.fmi == 2:
        calls += [("GetRealStatus", (2, None)), ("GetBooleanStatus", (3, None))]
    else:
        calls += [("GetNumberOfContinuousStates", (None,))]
    for name, args in calls:
        before, n0 = inst.image(), len(inst.messages)
        assert inst.raw(name, *args) == 3, name
        assert inst.image() == before, name
        assert inst.errors(n0) and inst.errors(n0)[0].startswith(f"fmi{lib.fmi}{name}: "), (name, inst.messages[n0:])
    assert inst.step(H, u=U)[0] == 0


def test_fmi3_instantiation_refuses_event_mode_and_intermediate_variables(native):
    """hasEventMode="false": eventModeUsed = true is refused at instantiation (NULL, logged), as are
    required intermediate variables (none has intermediateUpdate); the plain call instantiates."""
    lib = Lib(native[3])
    try:
        for kw, why in (({"event_mode": True}, "eventModeUsed"), ({"required": (0,)}, "intermediate")):
            log = []
            assert not instantiate3(lib, log, **kw)[0]
            assert any(st == 3 and why in m for st, _, m in log), log
        log = []
        c, cb = instantiate3(lib, log)
        assert c and not log
        lib.fmu.fmi3FreeInstance(c)
    finally:
        lib.close()


# ------------------------------------------------------------------ SetDebugLogging
def test_set_debug_logging_honours_its_categories(lib):
    """Only the categories switched on reach the logger: logStatusWarning (input faults),
    logStatusError (refused calls), logEvents (episode ends, fault counts at terminate); an unknown category is an
    Error that changes nothing; the categories are the model description's."""
    assert [c.name for c in lib.md.logCategories] == ["logStatusError", "logStatusWarning", "logEvents"]
    inst = lib.new(state=S)

    def log(on, names):
        arr = (ctypes.c_char_p * max(1, len(names)))(*[n.encode() for n in names])
        return inst.raw("SetDebugLogging", on, len(names), arr)

    def faults(*samples):
        """a step with each sample (a new kind of input fault each), then a refused doStep: the
        categories logged"""
        n0 = len(inst.messages)
        for x in samples:
            assert inst.step(inst.time(), u=x)[0] == 0
        assert inst.step(inst.time() + 5.0)[0] == 3
        return {c for _, c, _ in inst.messages[n0:]}

    nan_gyro, zero_acc, zero_mag = [math.nan] + U[1:], U[:3] + [0.0] * 3 + U[6:], U[:6] + [0.0] * 3
    big_acc, fast_gyro = U[:3] + [0.0, 0.0, -30.0] + U[6:], [40.0] + U[1:]
    assert log(True, ["logStatusError"]) == 0
    assert faults(nan_gyro) == {"logStatusError"}
    assert log(True, ["logStatusWarning"]) == 0
    assert faults(zero_acc) == {"logStatusWarning"}
    assert log(True, ["logStatusError", "noSuchCategory"]) == 3                 # refused: warnings only still
    assert faults(big_acc) == {"logStatusWarning"}
    assert log(True, ["logStatusError"]) == 0
    n0 = len(inst.messages)
    assert log(True, ["logEvents", "noSuchCategory"]) == 3
    assert [m for _, _, m in inst.messages[n0:]] == [
        f'fmi{lib.fmi}SetDebugLogging: unknown log category "noSuchCategory" (this FMU\'s: logStatusError, '
        'logStatusWarning, logEvents); nothing was changed']
    assert faults(zero_mag, zero_mag) == {"logStatusError"}                      # errors only still
    assert log(False, []) == 0
    n0 = len(inst.messages)
    assert faults(fast_gyro) == set()                                            # all off
    assert log(True, ["logEvents"]) == 0
    assert inst.raw("Terminate") == 0
    assert {c for _, c, _ in inst.messages[n0:]} == {"logEvents"}
    assert any(m.startswith("MAG_INVALID: 2 samples in 1 episode") for _, _, m in inst.messages[n0:])
    assert log(True, []) == 0                                                    # n = 0: every category


def test_errors_are_logged_by_default_without_debug_logging(lib):
    """loggingOn = false at instantiation: errors still reach the logger (FMI 2.0 expects the
    message of an Error), warnings do not."""
    inst = lib.new(logging=False, state=S)
    assert inst.step(0.0, u=[math.nan] + U[1:])[0] == 0 and inst.step(7.0)[0] == 3
    assert {c for _, c, _ in inst.messages} == {"logStatusError"}


# ------------------------------------------------------------------ parameter bounds
#: the parameters that were accepted and then made an output non-finite or the filter silently
#: wrong: fixed ones, refused at ExitInitializationMode (instance parameters, the bad values)
BAD_FIXED = [({}, {"bias_std0": 1e155}), ({}, {"bias_std0": 5e-324}), ({}, {"bias_r": 1e308}),
             ({}, {"bias_r": 5e-324}), ({}, {"bias_q_field": 1e308}), ({}, {"dt_max": 5e-324}),
             ({}, {"acc_tol": 5e-324}), ({"method": 6}, {"gyro_bias_std0": 5e-324}), ({}, {"gate_timeout": 5e-324})]
#: tunable ones, refused by the set call in Step Mode (and at ExitInitializationMode before it)
BAD_TUNED = [({"method": 4}, {"necf_kp": 1e308}), ({"method": 4}, {"necf_ki": 1e308}), ({}, {"r_acc": 1e308}),
             ({}, {"r_acc": 5e-324}), ({}, {"r_mag": 2.2e-308}), ({"method": 2}, {"r_yaw": 5e-324}),
             ({"method": 3}, {"cf_tau": 5e-324}), ({}, {"q_roll": 1e308}), ({}, {"mag_ref_down": 3e4})]


def _ids(cases):
    return ["{}={:g}".format(*next(iter(b.items()))) for _, b in cases]


@pytest.mark.parametrize("params,bad", BAD_FIXED + BAD_TUNED, ids=_ids(BAD_FIXED + BAD_TUNED))
def test_an_out_of_bounds_parameter_is_refused_at_exit_initialisation(lib, params, bad):
    """Set before initialisation (stored, OK), refused at ExitInitializationMode: Error naming the
    parameter and its bounds, status 2048, the value read back as set (never clamped), doStep
    refused."""
    from fieldahrs.bounds import BOUNDS
    (name, value), = bad.items()
    inst = lib.new({**params, **bad}, state=N)
    assert inst.raw("ExitInitializationMode") == 3
    b = BOUNDS[name]
    assert any(f"parameter {name}: must be in [{b.min:g}, {b.max:g}], got " in m for m in inst.errors()), \
        inst.errors()
    assert inst.get_reals([name]) == [value]
    vr, val = inst._arrays(["status"], ctypes.c_int32)
    assert (inst.raw("GetInteger", vr, 1, val) if lib.fmi == 2 else inst.raw("GetInt32", vr, 1, val, 1)) == 0
    assert val[0] & 2048
    assert inst.step(0.0)[0] == 3


@pytest.mark.parametrize("params,bad", BAD_TUNED, ids=_ids(BAD_TUNED))
def test_an_out_of_bounds_tunable_is_refused_when_set(lib, params, bad):
    """In Step Mode the set call returns Error naming the parameter and its bounds, sets nothing
    (the value in use reads back, the FMU state byte for byte), and the filter goes on bit for bit
    as an instance that never saw the call."""
    from fieldahrs.bounds import BOUNDS
    (name, value), = bad.items()
    ref, inst = lib.new(params, state=S), lib.new(params, state=S)
    u = np.array(U)
    for k in range(30):
        if k == 10:
            old, before, n0 = inst.get_reals([name]), inst.image(), len(inst.messages)
            assert inst.set_reals(bad) == 3
            assert inst.get_reals([name]) == old and inst.image() == before
            b = BOUNDS[name]
            fn = "fmi2SetReal" if lib.fmi == 2 else "fmi3SetFloat64"
            assert any(m.startswith(f"{fn}: parameter {name}: refused new value ") and
                       f"(must be in [{b.min:g}, {b.max:g}])" in m for m in inst.errors(n0)), inst.errors(n0)
        uk = u + 0.02 * math.sin(0.3 * k)
        assert ref.step(k * H, u=uk)[0] == 0 and inst.step(k * H, u=uk)[0] == 0
        assert inst.outputs() == ref.outputs()


def _motion(k):
    """A turning, noisy-looking sample k: every sensor moving."""
    s, c = math.sin(0.05 * k), math.cos(0.05 * k)
    return [0.3 * s, 0.2 * c, 0.1, 0.5 * s, -0.4 * c, -9.80665 + 0.1 * s, 30.7198 * c, -4.1355 + 20.0 * s, 39.0659]


#: the method each parameter acts in (FM for the rest)
ACTS_IN = {"necf_kp": 4, "necf_ki": 4, "cf_tau": 3, "r_roll": 2, "r_pitch": 5, "r_yaw": 2, "mag_delay": 6,
           "acc_lowpass": 6, "acc_lowpass_order": 6, "gyro_bias_std0": 6}


@pytest.mark.parametrize("end", ["min", "max"])
def test_every_parameter_at_its_bounds_is_accepted_and_the_outputs_stay_finite(lib, end):
    """Each parameter at its min and at its max (the others at their defaults), in the method it
    acts in: ExitInitializationMode accepts it and 200 steps of a turning vehicle give finite
    outputs, a unit quaternion and non-negative standard deviations (dt_max at its min with a step
    of that length)."""
    from fieldahrs.bounds import BOUNDS
    for name, b in BOUNDS.items():
        x = getattr(b, end)
        params = {"method": ACTS_IN.get(name, 1), name: x}
        if name.startswith("init_"):
            params["init_from_fields"] = False
        if name in ("method", "acc_lowpass_order"):
            params[name] = int(x)
        inst = lib.new(params, state=S)
        h = min(H, params.get("dt_max", H))
        for k in range(200):
            assert inst.step(k * h, h, u=_motion(k))[0] == 0, (name, x, inst.errors()[-2:])
            out = inst.outputs()
            assert all(math.isfinite(o) for o in out), (name, x, k, out)
        assert abs(math.hypot(*out[3:7]) - 1.0) < 1e-9 and min(out[10:13]) >= 0.0, (name, x, out)
        inst.free()


def test_dt_max_below_the_first_step_is_refused_there(lib):
    """dt_max shorter than the first communication step (every step would be a data gap): that
    doStep returns Error naming dt_max, computes nothing (state and time unchanged, FMI 3.0's
    lastSuccessfulTime the start); a step within dt_max then runs, and a later longer step is a
    data gap as before (status DT_GAP), not an Error."""
    inst = lib.new({"dt_max": 0.005}, state=S)
    assert inst.set_reals(dict(zip(INPUTS, U))) == 0
    before, n0 = inst.image(), len(inst.messages)
    st, last = inst.step(0.0, H)
    assert st == 3 and inst.image() == before and inst.time() == 0.0 and last in (None, 0.0)
    errs = inst.errors(n0)
    assert errs and errs[0].startswith(f"fmi{lib.fmi}DoStep: parameter dt_max: 0.0050000000000000001 s is shorter "
                                       "than the first communicationStepSize 0.01") and "nothing was computed" in errs[0]
    assert inst.step(0.0, 0.005)[0] == 0
    assert inst.step(0.005, H)[0] == 0
    vr, val = inst._arrays(["status"], ctypes.c_int32)
    assert (inst.raw("GetInteger", vr, 1, val) if lib.fmi == 2 else inst.raw("GetInt32", vr, 1, val, 1)) == 0
    assert val[0] & 64                                                    # DT_GAP
