"""State images: an estimator's whole state as one flat, versioned byte string with a checksum.

``est.get_image() -> bytes`` and ``est.set_image(b)`` save and restore everything an estimator
needs to continue bit for bit (its state vectors and the last status), for checkpoints, for
moving a run to another process, or next to an FMU state.  The layout is the native FMU's image
idea (``fmu_src/AttitudeEstimatorNative/fmustate.c``) for the estimator alone; every integer
little-endian:

==========  ==============================================================================
8 bytes     magic ``b"FAHRSLIB"``
u32         image format version (:data:`FORMAT`)
u32         method id (:data:`METHOD_IDS`: the native FMU's ``method`` numbers)
u32         status bits of the last step
u32         number k of state vectors
u32 × k     their sizes (the kernel layout, e.g. FM: 50, 41)
f64 …       the vectors' numbers in that order, IEEE-754 binary64 bits
u64         FNV-1a (64 bit) of every byte before it
==========  ==============================================================================

An estimator takes part by declaring its method id (``_IMAGE_METHOD``) and its list of state
vectors (``_image_vectors()``, in a fixed order: FM: ``_xs`` then ``bias_filter._a``).
:func:`unpack` checks everything — size, magic, checksum, version, method, layout — before
anything is written, so a truncated, extended, corrupted or foreign image raises ``ValueError``
and leaves the estimator as it was.  The C kernel's ``fa_image_pack``/``fa_image_unpack``
(``fmu_src/native/image.c``) make and read the same bytes (``tests/test_image.py``).
"""
from __future__ import annotations

import struct

__all__ = ["FORMAT", "MAGIC", "METHOD_IDS", "fnv1a", "image_size", "pack", "unpack", "get_image", "set_image"]

MAGIC = b"FAHRSLIB"
#: the image format version (written, and required on reading)
FORMAT = 1
#: method ids: the native FMU's ``method`` parameter numbers
METHOD_IDS = {"FM": 1}
#: unpack's refusals (the C kernel's FA_IMAGE_E_* codes)
ERRORS = {1: "wrong size (truncated or extended)", 2: "not a fieldahrs state image (magic)",
          3: "checksum mismatch (corrupted)", 4: "another image format version",
          5: "the image of another method", 6: "another kernel layout (state vector sizes)"}

_FNV_OFFSET, _FNV_PRIME, _M64 = 14695981039346656037, 1099511628211, (1 << 64) - 1


def fnv1a(data: bytes) -> int:
    """FNV-1a, 64 bit: :math:`h_0 = 14695981039346656037`, :math:`h_{i+1} = (h_i \\oplus b_i)
    \\cdot 1099511628211 \\bmod 2^{64}`."""
    h = _FNV_OFFSET
    for b in data:
        h = ((h ^ b) * _FNV_PRIME) & _M64
    return h


def image_size(sizes) -> int:
    """Bytes of the image of vectors of these sizes."""
    return 8 + 16 + 4 * len(sizes) + 8 * sum(sizes) + 8


def pack(method: int, status: int, vectors) -> bytes:
    """The image of ``vectors`` (sequences of floats) for ``method`` with ``status``."""
    sizes = [len(v) for v in vectors]
    head = MAGIC + struct.pack(f"<4I{len(sizes)}I", FORMAT, method, int(status) & 0xFFFFFFFF, len(sizes), *sizes)
    body = b"".join(struct.pack(f"<{len(v)}d", *[float(x) for x in v]) for v in vectors)
    data = head + body
    return data + struct.pack("<Q", fnv1a(data))


def unpack(method: int, sizes, data) -> tuple:
    """Check an image against ``method`` and the vector ``sizes``; returns ``(status, vectors)``
    (lists of floats), or raises ``ValueError`` naming what is wrong."""
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise TypeError(f"a state image is bytes, got {type(data).__name__}")
    data = bytes(data)
    code = _check(method, sizes, data)
    if code:
        raise ValueError(f"refused state image: {ERRORS[code]}")
    k = len(sizes)
    status = struct.unpack_from("<I", data, 16)[0]
    off, vectors = 8 + 16 + 4 * k, []
    for n in sizes:
        vectors.append(list(struct.unpack_from(f"<{n}d", data, off)))
        off += 8 * n
    return status, vectors


def _check(method, sizes, data) -> int:
    k = len(sizes)
    if len(data) != image_size(sizes):
        return 1
    if data[:8] != MAGIC:
        return 2
    if fnv1a(data[:-8]) != struct.unpack_from("<Q", data, len(data) - 8)[0]:
        return 3
    version, meth, _, nvec = struct.unpack_from("<4I", data, 8)
    if version != FORMAT:
        return 4
    if meth != method:
        return 5
    if nvec != k or list(struct.unpack_from(f"<{k}I", data, 24)) != list(sizes):
        return 6
    return 0


def get_image(est) -> bytes:
    """:func:`pack` of an estimator's declared state vectors and status (the C kernel's
    ``fa_image_pack`` where it is loaded: the same bytes)."""
    from . import native
    vectors = est._image_vectors()
    if native.AVAILABLE and all(type(v) is not list for v in vectors):
        return native.image_pack(est._IMAGE_METHOD, est.status, vectors)
    return pack(est._IMAGE_METHOD, est.status, vectors)


def set_image(est, data):
    """Restore an image made by :func:`get_image` into ``est``'s own vectors, in place; refused
    (``ValueError``, the estimator unchanged) unless every check passes."""
    from . import native
    vectors = est._image_vectors()
    if native.AVAILABLE and all(type(v) is not list for v in vectors):
        est.status = native.image_unpack(est._IMAGE_METHOD, vectors, data)
        return
    status, values = unpack(est._IMAGE_METHOD, [len(v) for v in vectors], data)
    for v, new in zip(vectors, values):
        v[:] = new
    est.status = status
