"""The native estimator FMUs' FMU state: got and set, serialised and deserialised, bit-exact for
every method (FMQ's gyro-bias outputs with it); a corrupted image, an image of the layout before
gyro_bias_* and an image of another method refused with an error, the instance unchanged."""
import pytest

from fieldahrs.fmu import native_fmu

from _fmu_helpers import Inst, _gyro_bias, _run_with_gyro_bias, run


def _get_state(inst):
    return inst.fmu.getFMUstate() if inst.fmi == 2 else inst.fmu.getFMUState()


def _set_state(inst, s):
    return inst.fmu.setFMUstate(s) if inst.fmi == 2 else inst.fmu.setFMUState(s)


def _free_state(inst, s):
    return inst.fmu.freeFMUstate(s) if inst.fmi == 2 else inst.fmu.freeFMUState(s)


def _serialize(inst, s):
    return bytes(inst.fmu.serializeFMUstate(s) if inst.fmi == 2 else inst.fmu.serializeFMUState(s))


def _deserialize(inst, b):
    return inst.fmu.deSerializeFMUstate(b) if inst.fmi == 2 else inst.fmu.deserializeFMUState(b)


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("params", [{}, {"bias_compensation": False}] + [{"method": m} for m in range(2, 7)])
def test_state_get_set_serialize_round_trip_bit_exact(native, reference, fmi, params):
    u, _ = reference
    inst = Inst(native[fmi], params=params).initialise()
    try:
        run(inst, u, 0, 150)
        s = _get_state(inst)
        first = run(inst, u, 150, 300)
        _set_state(inst, s)
        again = run(inst, u, 150, 300)
        assert again.tobytes() == first.tobytes()
        blob = _serialize(inst, s)
        _free_state(inst, s)
        run(inst, u, 300, 350)
        s2 = _deserialize(inst, blob)
        _set_state(inst, s2)
        third = run(inst, u, 150, 300)
        assert third.tobytes() == first.tobytes()
        assert _serialize(inst, s2) == blob
        _free_state(inst, s2)
    finally:
        inst.close()


@pytest.mark.parametrize("fmi", [2, 3])
def test_corrupted_serialized_state_is_refused_and_the_instance_is_unchanged(native, reference, fmi):
    from fmpy.fmi1 import FMICallException
    u, _ = reference
    inst = Inst(native[fmi]).initialise()
    try:
        run(inst, u, 0, 80)
        s = _get_state(inst)
        blob = _serialize(inst, s)
        ref = run(inst, u, 80, 120)
        _set_state(inst, s)
        flipped = bytearray(blob)
        flipped[len(blob) // 2] ^= 0x10
        for bad, why in ((blob[: len(blob) // 2], "wrong size"), (bytes(flipped), "checksum"),
                         (b"x" * len(blob), "not an AttitudeEstimator state")):
            n = len(inst.messages)
            with pytest.raises(FMICallException) as e:
                _deserialize(inst, bad)
            assert e.value.status == 3
            assert any("refused an invalid FMU state" in m and why in m for _, m in inst.messages[n:])
        assert run(inst, u, 80, 120).tobytes() == ref.tobytes()       # unchanged, carries on
        _free_state(inst, s)
    finally:
        inst.close()


@pytest.mark.parametrize("fmi", [2, 3])
def test_an_image_of_the_layout_before_gyro_bias_is_refused(native, reference, fmi):
    """An image carries FA_NV (the number of variables): one of the 61-variable FMU (before
    gyro_bias_* and FMQ's low-pass parameters were appended) is refused as made by another version,
    and the instance carries on unchanged."""
    import struct
    from fmpy.fmi1 import FMICallException
    u, _ = reference
    inst = Inst(native[fmi]).initialise()
    try:
        run(inst, u, 0, 40)
        s = _get_state(inst)
        blob = bytearray(_serialize(inst, s))
        assert blob[:8] == b"FAHRSFMU" and struct.unpack_from("<I", blob, 16)[0] == len(native_fmu.variables()) == 71
        ref = run(inst, u, 40, 80)
        _set_state(inst, s)
        struct.pack_into("<I", blob, 16, 61)
        n = len(inst.messages)
        with pytest.raises(FMICallException) as e:
            _deserialize(inst, bytes(blob))
        assert e.value.status == 3
        assert any("refused an invalid FMU state" in m and "another version of the FMU" in m
                   for _, m in inst.messages[n:]), inst.messages[n:]
        assert run(inst, u, 40, 80).tobytes() == ref.tobytes()
        _free_state(inst, s)
    finally:
        inst.close()


@pytest.mark.parametrize("fmi", [2, 3])
def test_gyro_bias_comes_back_with_the_fmu_state(native, biased, fmi):
    """FMQ's gyro-bias outputs after setting a state (or its serialized image) are those at the
    time it was taken, and the run goes on bit for bit."""
    u = biased[:600]
    inst = Inst(native[fmi], params={"method": 6}).initialise()
    try:
        run(inst, u, 0, 300)
        at = _gyro_bias(inst)
        s = _get_state(inst)
        first, gb1 = _run_with_gyro_bias(inst, u, 300)
        blob = _serialize(inst, s)
        _free_state(inst, s)
        s2 = _deserialize(inst, blob)
        _set_state(inst, s2)
        assert _gyro_bias(inst) == at and any(at)
        again, gb2 = _run_with_gyro_bias(inst, u, 300)
        assert again.tobytes() == first.tobytes() and gb2.tobytes() == gb1.tobytes()
        _free_state(inst, s2)
    finally:
        inst.close()


@pytest.mark.parametrize("fmi", [2, 3])
def test_image_of_another_method_is_refused(native, reference, fmi):
    """An FMU state image carries its method and vector sizes: an instance configured for another
    method refuses it (Error, named), and an instance of the same method takes it."""
    from fmpy.fmi1 import FMICallException
    u, _ = reference
    a = Inst(native[fmi], "a").initialise()
    other = next(m for m in native_fmu.registered_methods() if m != 1)
    b = Inst(native[fmi], "b", {"method": other})
    c = Inst(native[fmi], "c")
    try:
        run(a, u, 0, 50)
        blob = _serialize(a, _get_state(a))
        with pytest.raises(FMICallException) as e:
            _deserialize(b, blob)
        assert e.value.status == 3
        assert any(st == 3 and "an image of method 1 (FM)" in m and f"configured for method {other}" in m
                   for st, m in b.messages), b.messages
        _set_state(c, _deserialize(c, blob))
        assert run(c, u, 50, 100).tobytes() == run(a, u, 50, 100).tobytes()
    finally:
        a.close()
        b.fmu.freeInstance()
        c.close()
