"""State images (fieldahrs.image, fmu_src/native/image.c): the C kernel and the Python reference
make the same bytes; an image restores bit for bit mid-run and the run continues identically; a
truncated, extended, corrupted, foreign-version, foreign-method or foreign-layout image is refused
with ValueError and leaves the instance unchanged."""
import struct

import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import image, native
from fieldahrs.studies.bench import InterpretedFM
from test_native import CONFIGS, faulty

KINDS = [pytest.param(fa.FM, id="C"), pytest.param(InterpretedFM, id="interpreted")]


def bits(v):
    return np.asarray(v, dtype=np.float64).view(np.int64).copy()


def snapshot(est):
    return [bits(v) for v in est._image_vectors()] + [est.status]


def same(a, b):
    return all(np.array_equal(x, y) for x, y in zip(a[:-1], b[:-1])) and a[-1] == b[-1]


def mid_run(cls, kw, k0=1200):
    g, a, m, dts = faulty(n=3000, seed=3)
    est = cls(**kw)
    for k in range(k0):
        est.step(g[k], a[k], m[k], dts[k])
    return est, (g, a, m, dts)


def reseal(b: bytes) -> bytes:
    """b with a correct checksum again (so that a later check is what refuses it)."""
    return b[:-8] + struct.pack("<Q", image.fnv1a(b[:-8]))


@pytest.mark.skipif(not native.AVAILABLE, reason=native.REASON or "C kernel not built")
@pytest.mark.parametrize("kw", CONFIGS.values(), ids=CONFIGS.keys())
def test_c_and_python_make_the_same_bytes(kw):
    est, _ = mid_run(fa.FM, kw)
    b = est.get_image()
    assert b == image.pack(1, est.status, [list(v) for v in est._image_vectors()])
    assert len(b) == image.image_size([fa.fm.FM_STATE_SIZE, fa.magbias.BIAS_STATE_SIZE]) == 8 + 16 + 4 * 2 + 8 * (57 + 140) + 8
    status, vecs = image.unpack(1, [fa.fm.FM_STATE_SIZE, fa.magbias.BIAS_STATE_SIZE], b)
    assert status == est.status
    assert all(np.array_equal(bits(v), bits(w)) for v, w in zip(vecs, est._image_vectors()))
    assert image.fnv1a(b"") == 14695981039346656037 and image.fnv1a(b"a") == 0xaf63dc4c8601ec8c


@pytest.mark.parametrize("cls", KINDS)
@pytest.mark.parametrize("kw", [{}, {"bias_compensation": True}], ids=["FM", "FM+bias"])
def test_round_trip_mid_run_continues_identically(cls, kw):
    est, (g, a, m, dts) = mid_run(cls, kw)
    b = est.get_image()
    other = cls(**kw)
    other.set_image(b)
    assert same(snapshot(other), snapshot(est)) and other.get_image() == b
    for k in range(1200, 1600):                # through gaps, bad samples and a dt of 0
        assert other.step(g[k], a[k], m[k], dts[k]) == est.step(g[k], a[k], m[k], dts[k]), k
        assert other.status == est.status
    assert same(snapshot(other), snapshot(est))
    # an image from the C instance restores into the interpreted one and back
    twin = (InterpretedFM if cls is fa.FM else fa.FM)(**kw)
    twin.set_image(est.get_image())
    assert twin.get_image() == est.get_image()


def bad_images(b):
    n = len(b)
    yield "truncated", b[:-1]
    yield "truncated to nothing", b""
    yield "truncated header", b[:20]
    yield "extended", b + b"\0"
    for pos in (0, 9, 14, 17, 25, 40, 300, n - 9, n - 1):        # magic, version, method, status, sizes, data, sum
        for bit in (0, 7):
            c = bytearray(b)
            c[pos] ^= 1 << bit
            yield f"bit {bit} of byte {pos} flipped", bytes(c)
    yield "wrong version", reseal(b[:8] + struct.pack("<I", image.FORMAT + 1) + b[12:])
    yield "wrong method", reseal(b[:12] + struct.pack("<I", 2) + b[16:])
    yield "wrong layout", reseal(b[:24] + struct.pack("<I", 49) + b[28:])
    yield "wrong magic", reseal(b"FAHRSFMU" + b[8:])


@pytest.mark.parametrize("cls", KINDS)
def test_bad_images_are_refused_and_leave_the_instance_unchanged(cls):
    est, _ = mid_run(cls, {"bias_compensation": True})
    good = est.get_image()
    victim, _ = mid_run(cls, {"bias_compensation": True}, k0=700)
    before = snapshot(victim)
    messages = set()
    for what, b in bad_images(good):
        with pytest.raises(ValueError, match="refused state image") as e:
            victim.set_image(b)
        messages.add(str(e.value))
        assert same(snapshot(victim), before), what
    assert len(messages) == 6                       # each check names its reason
    for what, b in bad_images(good):                # the Python reference refuses the same
        with pytest.raises(ValueError):
            image.unpack(1, [fa.fm.FM_STATE_SIZE, fa.magbias.BIAS_STATE_SIZE], b)
    with pytest.raises(TypeError):
        victim.set_image(12)
    victim.set_image(good)                          # and the good one still restores
    assert same(snapshot(victim), snapshot(est))


#: every method's class, with bias compensation (FMQ's ellipsoid fit and rest detector on)
METHODS = [pytest.param(c, kw, id=c.name) for c, kw in (
    (fa.FM, {"bias_compensation": True}), (fa.EKF, {"bias_compensation": True}), (fa.CF, {"bias_compensation": True}),
    (fa.NECF, {"bias_compensation": True}), (fa.SR, {"bias_compensation": True}), (fa.FMQ, {"rest": True}))]


@pytest.mark.parametrize("cls,kw", METHODS)
def test_every_method_round_trips_and_refuses_a_bad_or_foreign_image(cls, kw):
    """Each method's image (its method number, all its vectors): mid-run it restores bit for bit
    and the run continues identically; a flipped bit, a truncated image and another method's
    image are refused with ValueError and leave the instance unchanged."""
    g, a, m, dts = faulty(n=3000, seed=5)
    est = cls(**kw)
    for k in range(1200):
        est.step(g[k], a[k], m[k], dts[k])
    b = est.get_image()
    assert struct.unpack_from("<I", b, 12)[0] == est._IMAGE_METHOD
    other = cls(**kw)
    other.set_image(b)
    assert same(snapshot(other), snapshot(est)) and other.get_image() == b
    for k in range(1200, 1500):
        assert other.step(g[k], a[k], m[k], dts[k]) == est.step(g[k], a[k], m[k], dts[k]), k
    assert other.get_image() == est.get_image()
    before = snapshot(other)
    flipped = bytearray(b)
    flipped[len(b) // 2] ^= 0x10
    foreign = (fa.EKF if cls is not fa.EKF else fa.CF)(bias_compensation=True).get_image()
    for bad in (bytes(flipped), b[:-3], foreign):
        with pytest.raises(ValueError):
            other.set_image(bad)
        assert same(snapshot(other), before)
