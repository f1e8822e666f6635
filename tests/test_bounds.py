"""The estimator classes take their checks from the FMU's one table of parameter bounds
(fieldahrs.bounds) and decide as the FMU does: for every bounded parameter, the bounds themselves
and the doubles just inside them are accepted by the class (through the keyword the parameter
reaches, the bound's ``keyword``) and by both FMUs at ExitInitializationMode; the doubles just
outside, NaN and the infinities are refused by both (the class with a ValueError naming the
keyword, the FMU parameter, the value, the range and why), but for the documented "off" of the
class (inf for a range or acc_tol), which the FMU cannot express.  The FMU's tunables decide the
same when set on a running class and in Step Mode, the value in use kept on a refusal.  The
keywords are the FMU's: a parameter set to a value inside its bounds gives the FMU and the class
the same state and parameter vectors, bit for bit (the FMU's serialized state against the class's
vectors).  The FMU side comes from tests/test_fmi_guards.py (its Lib, Inst and ``lib`` fixture)."""
import doctest
import math
import struct

import numpy as np
import pytest

import fieldahrs as fa
import fieldahrs.bounds
from fieldahrs.bounds import BOUNDS, KEYWORDS, check, require, require_all
from fieldahrs.fmu import native_fmu
from test_fmi_guards import ACTS_IN, N, S, lib  # noqa: F401  (lib: the FMU fixture, FMI 2.0 and 3.0)

VARS = {v["name"]: v for v in native_fmu.variables()}
#: the bounded parameters a class takes (``method`` chooses the class)
PARAMS = [n for n in BOUNDS if n != "method"]
TUNABLES = [n for n in PARAMS if VARS[n]["kind"] == "TUN"]
#: where the class documents inf as "off" (no range, no tolerance): the FMU has no such value
OFF = {"acc_tol", "gyro_range", "acc_range", "mag_range"}


def _start(name):
    return float(VARS[name]["start"])


def _keyword(name):
    """(class keyword, component index or None) of an FMU parameter: ``Q[2]`` -> ("Q", 2)."""
    kw = BOUNDS[name].keyword or name
    base, _, idx = kw.partition("[")
    return base, (int(idx[:-1]) if idx else None)


def class_kwargs(name, value):
    """The class keywords that give FMU parameter ``name`` the value, the others at the FMU's
    start values: a vector keyword's other components, and FMQ's acc_tol (methods.c passes the FMU's;
    FMQ's own default is inf)."""
    base, i = _keyword(name)
    kw = {"bias_compensation": True}
    if ACTS_IN.get(name, 1) == 6:
        kw["acc_tol"] = _start("acc_tol")
    if i is not None:
        vec = [_start(KEYWORDS[f"{base}[{j}]"]) for j in range(3)]
        vec[i] = value
        kw[base] = tuple(vec)
    elif base.startswith("bias_filter."):
        kw["bias_filter"] = {base.split(".", 1)[1]: value}
    else:
        kw[base] = value
    return kw


def make(name, value):
    """The class of the method the parameter acts in, with the parameter at ``value``."""
    return fa.METHODS[ACTS_IN.get(name, 1)](**class_kwargs(name, value))


def fmu_params(name, value):
    p = {"method": ACTS_IN.get(name, 1), name: int(value) if VARS[name]["type"] == "I" else value}
    if name.startswith("init_"):
        p["init_from_fields"] = False
    return p


def cases(name):
    """(value, inside): the bounds, the doubles just inside and just outside them, NaN and the
    infinities (integers: the bounds and one beyond each)."""
    b = BOUNDS[name]
    if VARS[name]["type"] == "I":
        return [(b.min, True), (b.max, True), (b.min - 1, False), (b.max + 1, False)]
    lo, hi = float(b.min), float(b.max)
    return [(lo, True), (hi, True), (math.nextafter(lo, math.inf), True), (math.nextafter(hi, -math.inf), True),
            (math.nextafter(lo, -math.inf), False), (math.nextafter(hi, math.inf), False),
            (math.nan, False), (math.inf, False), (-math.inf, False)]


def class_refusal(fn):
    """The ValueError message of ``fn()``, or None when it is accepted."""
    try:
        fn()
    except ValueError as e:
        return str(e)
    return None


def assert_names_the_bound(msg, name, value):
    """A class's refusal names its keyword and the FMU parameter, the value, the range and why
    (a non-finite component of mag_ref or x0: refused first by the vector's own check, which
    names the keyword and asks for finite numbers)."""
    b, (base, i) = BOUNDS[name], _keyword(name)
    if base in ("mag_ref", "x0") and not math.isfinite(value):
        assert msg.startswith(f"{base} must be three finite numbers"), msg
        return
    assert msg.startswith(b.keyword or name) and b.why in msg, msg
    assert f"[{b.min:g}, {b.max:g}]" in msg, msg
    assert repr(float(value)) in msg, msg
    if b.keyword:
        assert f"(the FMU's {name})" in msg, msg


# ------------------------------------------------------------------ the table and the helper
def test_every_bound_has_one_class_keyword():
    """Each bounded parameter reaches one class keyword (its own name unless the bound says
    another), no two the same; the vector keywords have their three components."""
    assert list(KEYWORDS.values()) == list(BOUNDS) and len(KEYWORDS) == len(BOUNDS)
    for base in ("mag_ref", "Q", "x0"):
        assert [KEYWORDS[f"{base}[{j}]"] for j in range(3)]
    assert KEYWORDS["tau"] == "cf_tau" and KEYWORDS["bias_std0"] == "gyro_bias_std0"
    assert KEYWORDS["bias_filter.bias_std0"] == "bias_std0" and KEYWORDS["gate"] == "gate_alpha"


def test_require_is_check_with_the_keyword_and_why():
    """require takes what check takes and returns float(value) unchanged; it refuses what check
    refuses, naming the keyword, the FMU parameter and why; inf only with allow_inf."""
    for name in PARAMS:
        kw = BOUNDS[name].keyword or name
        for value, inside in cases(name):
            assert (check(name, value) is None) == inside, (name, value)
            if inside:
                got = require(kw, value)
                assert type(got) is float and got == value, (name, value)
            else:
                with pytest.raises(ValueError) as e:
                    require(kw, value)
                assert BOUNDS[name].why in str(e.value) and kw in str(e.value)
    assert require("acc_tol", math.inf, allow_inf=True) == math.inf
    with pytest.raises(ValueError, match="acc_tol must be a finite number in"):
        require("acc_tol", -math.inf, allow_inf=True)
    with pytest.raises(ValueError, match=r"gravity must be a number in \[9.5, 10.5\], got 'g'"):
        require("gravity", "g")
    assert require_all("Q", 1e-6) == (1e-6,) * 3
    with pytest.raises(ValueError, match=r"^Q\[2\] \(the FMU's q_yaw\) must be in \[0, 1\], got 2.0: "):
        require_all("Q", (0.0, 0.0, 2.0))


def test_the_doctests_of_the_bounds_module():
    res = doctest.testmod(fieldahrs.bounds, optionflags=doctest.ELLIPSIS)
    assert res.attempted >= 5 and res.failed == 0


# ------------------------------------------------------------------ the class decides as the FMU
def test_method_is_a_registered_class():
    """method's bounds are the ids of fieldahrs.METHODS, the classes the FMU runs."""
    b = BOUNDS["method"]
    assert sorted(fa.METHODS) == list(range(int(b.min), int(b.max) + 1))
    assert {i: c.name for i, c in fa.METHODS.items()} == native_fmu.registered_methods()


def test_the_class_refuses_what_the_fmu_refuses(lib):
    """Every bounded parameter at its bounds, just inside, just outside, NaN, +-inf: the class
    (constructed with the parameter's keyword) and the FMU (at ExitInitializationMode) accept and
    refuse the same values, but inf where the class documents it as off; a refusal of the class
    names the keyword, the FMU parameter, the value, the range and why, the FMU's names the
    parameter."""
    wrong, seen = [], 0
    for name in PARAMS:
        for value, inside in cases(name):
            inst = lib.new(fmu_params(name, value), state=N)
            fmu_ok = inst.raw("ExitInitializationMode") == 0
            if not fmu_ok:
                assert any(f"parameter {name}:" in m for m in inst.errors()), (name, value, inst.errors())
            inst.free()
            msg = class_refusal(lambda: make(name, value))
            class_ok = msg is None
            want_class = inside or (value == math.inf and name in OFF)
            if fmu_ok != inside or class_ok != want_class:
                wrong.append((name, value, "fmu", fmu_ok, "class", class_ok, msg))
            elif msg is not None:
                assert_names_the_bound(msg, name, value)
            seen += 1
    assert not wrong, wrong
    assert seen == sum(len(cases(n)) for n in PARAMS) > 300


def test_tunables_set_on_a_running_class_decide_as_the_fmu_in_step_mode(lib):
    """The FMU's tunables (q_*, r_*, cf_tau, necf_kp, necf_ki, mag_ref_*) set in Step Mode and on
    a running class (its attribute, property or set_mag_ref: Q, r_acc, tau, kp, r_roll, mag_ref):
    the same values accepted and refused, and a refused one leaves the value in use."""
    assert set(TUNABLES) == {"mag_ref_north", "mag_ref_east", "mag_ref_down", "q_roll", "q_pitch", "q_yaw",
                             "r_acc", "r_mag", "r_roll", "r_pitch", "r_yaw", "cf_tau", "necf_kp", "necf_ki"}
    u = (0.01, -0.02, 0.03, 0.1, -0.2, -9.80665, 30.7198, -4.1355, 39.0659)
    wrong = []
    for name in TUNABLES:
        base, i = _keyword(name)
        inst = lib.new({"method": ACTS_IN.get(name, 1)}, state=S)
        est = make(name, _start(name))
        for k in range(3):
            assert inst.step(k * 0.01, u=u)[0] == 0
            est.step(u[:3], u[3:6], u[6:], 0.01)
        for value, inside in cases(name):
            fmu_ok = inst.set_reals({name: value}) == 0
            before = getattr(est, base)
            if i is None:
                fn = lambda: setattr(est, base, value)             # noqa: E731
            else:
                vec = [float(c) for c in before]
                vec[i] = value
                fn = lambda: setattr(est, base, tuple(vec))         # noqa: E731
            msg = class_refusal(fn)
            if fmu_ok != inside or (msg is None) != inside:
                wrong.append((name, value, fmu_ok, msg))
            if msg is not None:
                assert_names_the_bound(msg, name, value)
                assert np.array_equal(getattr(est, base), before), (name, value)    # the value in use kept
            else:
                assert float(np.asarray(getattr(est, base), dtype=float).ravel()[i or 0]) == value
        inst.free()
    assert not wrong, wrong


# ------------------------------------------------------------------ the keywords are the FMU's
def fmu_vectors(image):
    """(xs, bs, prm, bprm) of a serialized FMU state (fmustate.c's image, version 4: magic, the u32
    header with FA_NV, FA_NFAULT and the four sizes, 13 + 6 FA_NFAULT u32 in all, then time,
    t_started, three doubles per fault kind, the variables, the applied reference field and the
    vectors as little-endian doubles)."""
    u = struct.unpack_from("<12I", image, 8)
    assert u[0] == 4, "another image version: update this reader with fmustate.c's"
    nv, nfault, sizes = u[2], u[3], u[5:9]
    head = 2 + 3 * nfault
    f = np.frombuffer(image, dtype="<f8", count=head + nv + 3 + sum(sizes), offset=8 + 4 * (13 + 6 * nfault))
    out, k = [], head + nv + 3
    for n in sizes:
        out.append(f[k:k + n].copy())
        k += n
    return out


def class_vectors(est):
    """The class's (xs, bs, prm, bprm) in the FMU's layout (FMQ: its, the ellipsoid fit's and the
    rest detector's vectors one after the other)."""
    if isinstance(est, fa.FMQ):
        xs, es, rs, bs, prm, ep, rp, bp = (np.asarray(v, dtype=float) for v in est._vectors())
        return [np.concatenate([xs, es, rs]), bs, np.concatenate([prm, ep, rp]), bp]
    return [np.asarray(v, dtype=float) for v in (est._xs, est.bias_filter._a, est._params(), est.bias_filter._p)]


def _another_inside(name):
    """A value inside the bounds other than the start value: half way to the farther bound."""
    b, s = BOUNDS[name], _start(name)
    if VARS[name]["type"] == "I":
        return b.min if s != b.min else b.max
    return (s + b.max) / 2 if b.max - s >= s - b.min else (s + b.min) / 2


def test_each_parameter_reaches_its_keyword_bit_for_bit(lib):
    """Each bounded parameter set to another value inside its bounds: the FMU's state and
    parameter vectors after ExitInitializationMode are the class's with the keyword at that value,
    bit for bit (so the keyword is the FMU's and a value in the bounds changes no float), and they
    differ from the FMU's at the start values (the parameter reaches them)."""
    for m in sorted(fa.METHODS):                # the start values are the classes' defaults
        inst = lib.new({"method": m}, state=S)
        kw = {"bias_compensation": True, **({"acc_tol": _start("acc_tol")} if m == 6 else {})}
        got, want = fmu_vectors(inst.image()), class_vectors(fa.METHODS[m](**kw))
        assert [a.tobytes() for a in got] == [b.tobytes() for b in want], m
        inst.free()
    for name in PARAMS:
        value = _another_inside(name)
        assert check(name, value) is None and value != _start(name)
        inst = lib.new(fmu_params(name, value), state=S)
        got = fmu_vectors(inst.image())
        inst.free()
        base = lib.new(fmu_params(name, _start(name)), state=S)
        start = fmu_vectors(base.image())
        base.free()
        want = class_vectors(make(name, value))
        assert [len(a) for a in got] == [len(b) for b in want], name
        for what, a, b in zip(("xs", "bs", "prm", "bprm"), got, want):
            assert a.tobytes() == b.tobytes(), (name, value, what, np.flatnonzero(a != b))
        assert any(a.tobytes() != b.tobytes() for a, b in zip(got, start)), (name, value)
