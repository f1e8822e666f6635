"""The C kernel (``fmu_src/native/``): FM's whole sample and the §3.2 bias filter, the extension
module ``fieldahrs._kernel`` (and the same shared object through ctypes, at first use).

The C functions are one-to-one ports of the Python kernel functions (:func:`fieldahrs.fm.fm_step`,
:func:`fieldahrs.magbias.bias_step`, ... with the prefix ``fa_``) and give the interpreted
Python's floats bit for bit (``tests/test_native.py``).  They work on the very state and
parameter vectors the Python kernels take: ``FM._xs`` (``FM_STATE_SIZE`` float64),
``FM.bias_filter._a`` (``BIAS_STATE_SIZE``), ``FM._params()`` (``FM_PARAM_SIZE``) and
``FM.bias_filter._p`` (``BIAS_PARAM_SIZE``): :func:`vector`'s (a :data:`Vector`, the extension's
float64 buffer type, so that a process stepping a filter needs no numpy), or C-contiguous float64
numpy arrays.

The shared object is ``fieldahrs/_kernel.<abi>.so``, built by ``pip install`` (an optional
setuptools extension: without a compiler the package installs without it).  :data:`AVAILABLE`
tells whether it was loaded, :data:`REASON` why not; ``FIELDAHRS_NATIVE=0`` disables it.  Without
it everything runs interpreted (the same floats, slower), and the package says so once per
process with an :class:`InterpretedWarning`.
The other methods' kernels (EKF, SR, CF, NECF: ``filters.c``, ``necf.c``, on the one front-end
``fa_sample``) have the same four entries each, ``<m>_step``, ``<m>_step_out``, ``<m>_outputs``,
``<m>_run``, on the method's vectors (:data:`METHOD_SIZES`); the classes call them when
:data:`AVAILABLE`.

Wrappers (``*_fast``: the same, the extension module's entry itself when there is one; the
library's classes call these when :data:`AVAILABLE`: ``FM.step``, ``FM.step_outputs``,
``FM._run_arrays``, ``MagBiasKF.step/predict/update``):

* :func:`fm_step`, :func:`bias_step`, :func:`fm_run`: the Python functions' signatures, every
  array argument checked on every call (dtype, contiguity, size, writeable): a wrong array raises
  ``TypeError``/``ValueError``, it never reaches C;
* :func:`bind`: the four state and parameter vectors checked once, returning a :class:`Bound`
  whose ``step`` passes the remembered addresses (the per-sample path; it keeps the arrays alive,
  and is stale if the owner replaces an array, e.g. ``FM.set_state``).

Per-call cost: a ctypes call with 14 arguments costs more than the step itself, whatever the
argtypes (``fieldahrs bench --native`` measures the variants), so the per-sample :func:`fm_step`
and :meth:`Bound.step` go through the extension module's own ``METH_FASTCALL`` entries
(``fmu_src/native/pymodule.c``: the arrays checked there through the buffer protocol, or bound
addresses); ctypes calls everything else (:func:`fm_run`, :func:`bias_step`), its functions
declared at their first use (:class:`_CLib`), so that the import loads neither ctypes nor numpy:
the kernel is the extension module, its ``abi()`` checked.
``FM.step`` itself calls a :data:`Stepper` (the extension type ``_kernel.Stepper``: ``fa_fm_step``
bound to the filter's four vectors, called with the sample's three 3-sequences and dt, writing
the status into the instance), a fraction of a ctypes call's cost.
:func:`fm_lanes` steps M runs in one call (``fieldahrs.batch.BatchFM``), and
:func:`image_pack`/:func:`image_unpack` make and read state images (:mod:`fieldahrs.image`).
"""
from __future__ import annotations

import os
import sys

from . import _numpy_on_demand

__all__ = ["AVAILABLE", "REASON", "LIBRARY", "FASTCALL", "InterpretedWarning", "Stepper", "fm_lanes", "LANE_ROW", "LANE_BLOCK", "lane_blocks", "fm_step", "fm_step_ctypes", "fm_step_out", "fm_step_out_ctypes", "fm_run", "bias_step", "bias_predict", "bias_update", "fm_outputs", "bind", "Bound",
           "FM_STATE_SIZE", "FM_PARAM_SIZE", "BIAS_STATE_SIZE", "BIAS_PARAM_SIZE", "FM_OUTPUT_SIZE", "vector"]

from .layout import SIZES as _SIZES  # noqa: E402
FM_STATE_SIZE, FM_PARAM_SIZE, BIAS_STATE_SIZE, BIAS_PARAM_SIZE, FM_OUTPUT_SIZE = (
    _SIZES[k] for k in ("FM_STATE_SIZE", "FM_PARAM_SIZE", "BIAS_STATE_SIZE", "BIAS_PARAM_SIZE", "FM_OUTPUT_SIZE"))
KERNEL_VERSION = 19
#: runs per block of :func:`fm_lanes`'s state array (the kernel's FA_LANE_BLOCK, checked at load)
LANE_BLOCK = 16

# the dtypes of the array checks (compared with numpy's dtype, which equals its name)
_F8, _I8 = "float64", "int64"

np = _numpy_on_demand(globals())   # numpy at its first use (fieldahrs._NumpyOnDemand)

REASON = ""
LIBRARY = None        #: path of the loaded shared object


def _load():
    """The extension module ``fieldahrs._kernel`` (imported: its ``abi()`` checked), or None and
    :data:`REASON`.  No ctypes here: :data:`_lib` loads the same shared object at its first use."""
    global REASON, LIBRARY
    if os.environ.get("FIELDAHRS_NATIVE", "1").strip().lower() in ("0", "false", "no", "off"):
        REASON = "disabled by FIELDAHRS_NATIVE=0"
        return None
    try:
        from . import _kernel as ext
    except ModuleNotFoundError as e:
        if e.name != __package__ + "._kernel":
            raise      # pragma: no cover - something the kernel imports (nothing does)
        REASON = "the C kernel was not built (fieldahrs/_kernel.* missing: no C compiler at install?)"
        return None
    except ImportError as e:
        REASON = f"the C kernel could not be loaded ({type(e).__name__}: {e})"
        return None
    origin = getattr(ext, "__file__", "fieldahrs._kernel")
    expect = (FM_STATE_SIZE, FM_PARAM_SIZE, BIAS_STATE_SIZE, BIAS_PARAM_SIZE, FM_OUTPUT_SIZE)
    try:
        version, sizes = ext.abi()
        missing = next((n for n in ("Stepper", "Vector") if not hasattr(ext, n)), None)
        if missing is None and getattr(ext, "LANE_BLOCK", None) != LANE_BLOCK:
            missing = f"LANE_BLOCK = {LANE_BLOCK}"    # (fm_lanes's layout, kept out of KERNEL_VERSION)
    except AttributeError:      # built from sources older than abi()
        version, sizes, missing = None, None, "abi"
    if version != KERNEL_VERSION or tuple(sizes) != expect or missing:
        REASON = (f"the C kernel {origin} is stale (version {version}, layout {sizes}"
                  f"{f', no {missing}' if missing else ''}; expected {KERNEL_VERSION}, {expect}): reinstall the package")
        return None
    LIBRARY = origin
    return ext


#: the ctypes signatures of the kernel's entries (result:arguments; d double, i int, q int64,
#: p address, s bytes, - none), declared at a function's first use (:class:`_CLib`)
_SIGNATURES = {
    "fa_kernel_abi": "i:p",
    "fa_fm_step": "i:pppp" + "d" * 10,
    "fa_fm_step_out": "i:pppppdp",
    "fa_fm_outputs": "-:pppp",
    "fa_fm_run": "-:ppppq" + "p" * 9,
    "fa_bias_step": "i:ppidddiddddp",
    "fa_bias_predict": "-:ppidddd",
    "fa_bias_update": "i:ppddddddd",
    "fa_sincos": "-:dpp",
    # the other estimators
    **{f"fa_{m}_{what}": sig for m in ("ekf", "sr", "cf", "necf") for what, sig in (
        ("step", "i:pppp" + "d" * 10), ("step_out", "i:pppppdp"), ("outputs", "-:pppp"), ("run", "-:ppppq" + "p" * 9))},
    # (fmq)
    "fa_fmq_step": "i:" + "p" * 8 + "d" * 10,
    "fa_fmq_step_out": "i:" + "p" * 9 + "dp",
    "fa_fmq_outputs": "-:pppp",
    "fa_fmq_run": "-:" + "p" * 8 + "q" + "p" * 9,
    "fa_fmq_reset_state": "-:ppppp",
    "fa_ellipsoid_update": "i:pp" + "d" * 7,
    "fa_rest_update": "i:ppidddidddd",
    "fa_sym3_eigh_api": "-:ppp",
    "fa_ldlt_pd_api": "i:pid",
    "fa_ldlt_solve_api": "i:pipp",
    # (image)
    "fa_image_size": "q:ip",
    "fa_image_pack": "q:iiipppq",
    "fa_image_unpack": "i:iipppsq",
    # (lanes)
    "fa_fm_lanes": "-:pqppppdp",
}


class _CLib:
    """The shared object through ctypes (``ctypes.CDLL``), loaded at the first attribute asked for,
    each function declared (:data:`_SIGNATURES`) at its first use: ``import fieldahrs`` pays for
    neither (the per-sample calls go through the extension module's own entries)."""

    _cdll = None

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        import ctypes
        if self._cdll is None:
            self._cdll = ctypes.CDLL(LIBRARY)
        try:
            f = getattr(self._cdll, name)
        except AttributeError:
            raise RuntimeError(f"the C kernel {LIBRARY} is stale (no {name}): reinstall the package") from None
        sig = _SIGNATURES.get(name)
        if sig is not None:
            t = {"d": ctypes.c_double, "i": ctypes.c_int, "q": ctypes.c_int64, "p": ctypes.c_void_p,
                 "s": ctypes.c_char_p, "-": None}
            res, args = sig.split(":")
            f.restype, f.argtypes = t[res], [t[c] for c in args]
        setattr(self, name, f)
        return f


_ext = _load()
#: True when the C kernel is loaded
AVAILABLE = _ext is not None
#: the kernel's functions through ctypes (declared at first use), or None
_lib = _CLib() if AVAILABLE else None


class InterpretedWarning(RuntimeWarning):
    """Issued once per process, at the first import of fieldahrs' estimators, when the C kernel
    is not loaded (:data:`REASON` says why): everything runs interpreted, same numbers, slower.
    Silence it with ``warnings.simplefilter("ignore", fieldahrs.native.InterpretedWarning)``."""


if not AVAILABLE:
    import warnings
    warnings.warn(f"fieldahrs runs interpreted, without its C kernel (same numbers, slower): {REASON}",
                  InterpretedWarning, stacklevel=2)

#: True when the per-sample calls go through the extension module's METH_FASTCALL entries (always
#: with the kernel: it is loaded as that module)
FASTCALL = _ext is not None
#: ``_kernel.Stepper`` (FM.step's per-sample call: fa_fm_step bound to four vectors), or None
Stepper = _ext.Stepper if FASTCALL else None
#: ``_kernel.Vector``, the type of :func:`vector` with the kernel, or None
Vector = _ext.Vector if FASTCALL else None
if FASTCALL:        # the per-sample entries the library's classes call, without a Python frame between
    fm_step_fast, fm_step_out_fast = _ext.fm_step, _ext.fm_step_out
    bias_step_fast, bias_predict_fast, bias_update_fast = _ext.bias_step, _ext.bias_predict, _ext.bias_update


def vector(values):
    """A state or parameter vector of the kernels: a :data:`Vector` (``_kernel.Vector``: float64 in
    one buffer, which the kernel's entries and ctypes take; an index gives a float, a slice a new
    Vector (a copy), slice assignment as a numpy array's) when the C kernel is loaded, a list of Python floats when
    everything runs interpreted.  Neither needs numpy."""
    if _ext is None:
        return [float(v) for v in values]
    return _ext.Vector(values)


def _need():
    if _lib is None:
        raise RuntimeError(f"fieldahrs C kernel not available: {REASON}")


def _vec(name, a, size, writeable):
    """The address of a C-contiguous float64 vector of ``size`` numbers, or raise."""
    return _arr(name, a, (size,), _F8, writeable)


def _is_ndarray(a):
    np = sys.modules.get("numpy")        # no numpy loaded: a is no numpy array
    return np is not None and type(a) is np.ndarray


def _arr(name, a, shape, dtype, writeable):
    """The address of a C-contiguous, aligned array of ``shape`` and ``dtype`` (a numpy array, or a
    :data:`Vector` for a float64 vector), or raise."""
    if Vector is not None and type(a) is Vector:
        if dtype != _F8:
            raise TypeError(f"{name} must have dtype {dtype}, got a float64 Vector")
        if (len(a),) != shape:
            raise ValueError(f"{name} must have shape {shape}, got ({len(a)},)")
        import ctypes
        return ctypes.addressof(ctypes.c_double.from_buffer(a))
    if not _is_ndarray(a):
        raise TypeError(f"{name} must be a numpy array or a fieldahrs.native.Vector, got {type(a).__name__}")
    if a.dtype != dtype:
        raise TypeError(f"{name} must have dtype {dtype}, got {a.dtype}")
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    fl = a.flags
    if not fl.c_contiguous or not fl.aligned:
        raise ValueError(f"{name} must be C-contiguous and aligned")
    if writeable and not fl.writeable:
        raise ValueError(f"{name} must be writeable")
    return a.ctypes.data


def _states(xs, bs, prm, bprm):
    return (_vec("xs", xs, FM_STATE_SIZE, True), _vec("bs", bs, BIAS_STATE_SIZE, True),
            _vec("prm", prm, FM_PARAM_SIZE, False), _vec("bprm", bprm, BIAS_PARAM_SIZE, False))


def fm_step_ctypes(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> int:
    """:func:`fm_step` through ctypes (the arrays checked here in Python)."""
    _need()
    a, b, c, d = _states(xs, bs, prm, bprm)
    if a == b:
        raise ValueError("xs and bs must be different arrays")
    return _lib.fa_fm_step(a, b, c, d, gx, gy, gz, ax, ay, az, mx, my, mz, dt)


def fm_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> int:
    """:func:`fieldahrs.fm.fm_step` in C (``fa_fm_step``); returns the status bits."""
    if _ext is None:
        return fm_step_ctypes(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt)
    return _ext.fm_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt)


def fm_outputs(xs, bs, prm, out):
    """:func:`fieldahrs.fm.fm_outputs` in C: the 13 published numbers into ``out``."""
    _need()
    _lib.fa_fm_outputs(_vec("xs", xs, FM_STATE_SIZE, False), _vec("bs", bs, BIAS_STATE_SIZE, False),
                       _vec("prm", prm, FM_PARAM_SIZE, False), _vec("out", out, FM_OUTPUT_SIZE, True))


def fm_step_out_ctypes(xs, bs, prm, bprm, u, dt, out) -> int:
    """:func:`fm_step_out` through ctypes."""
    _need()
    a, b, c, d = _states(xs, bs, prm, bprm)
    if a == b:
        raise ValueError("xs and bs must be different arrays")
    return _lib.fa_fm_step_out(a, b, c, d, _vec("u", u, 9, False), dt, _vec("out", out, FM_OUTPUT_SIZE, True))


def fm_step_out(xs, bs, prm, bprm, u, dt, out) -> int:
    """:func:`fieldahrs.fm.fm_step_out` in C: the step on the 9 inputs ``u`` (float64 vector), the 13
    outputs into ``out``; returns the status (the FMU's per-step call)."""
    if _ext is None:
        return fm_step_out_ctypes(xs, bs, prm, bprm, u, dt, out)
    return _ext.fm_step_out(xs, bs, prm, bprm, u, dt, out)


def bias_step(a, p, has_gyro, gx, gy, gz, has_mag, mx, my, mz, dt):
    """:func:`fieldahrs.magbias.bias_step` in C; returns the bias estimate (3 floats) and the gate's
    status bits."""
    if _ext is not None:
        return _ext.bias_step(a, p, has_gyro, gx, gy, gz, has_mag, mx, my, mz, dt)
    _need()
    pa = _vec("a", a, BIAS_STATE_SIZE, True)
    gst = _lib.fa_bias_step(pa, _vec("p", p, BIAS_PARAM_SIZE, False), bool(has_gyro), gx, gy, gz, bool(has_mag),
                            mx, my, mz, dt, None)
    return float(a[3]), float(a[4]), float(a[5]), gst


def bias_predict(a, p, has_gyro, gx, gy, gz, dt):
    """:func:`fieldahrs.magbias.bias_predict` in C."""
    if _ext is not None:
        return _ext.bias_predict(a, p, has_gyro, gx, gy, gz, dt)
    _need()
    _lib.fa_bias_predict(_vec("a", a, BIAS_STATE_SIZE, True), _vec("p", p, BIAS_PARAM_SIZE, False), bool(has_gyro),
                         gx, gy, gz, dt)


def bias_update(a, p, mx, my, mz, dt, gx, gy, gz) -> int:
    """:func:`fieldahrs.magbias.bias_update` in C; returns the gate's status bits."""
    if _ext is not None:
        return _ext.bias_update(a, p, mx, my, mz, dt, gx, gy, gz)
    _need()
    return _lib.fa_bias_update(_vec("a", a, BIAS_STATE_SIZE, True), _vec("p", p, BIAS_PARAM_SIZE, False), mx, my, mz,
                               dt, gx, gy, gz)


def fm_run(xs, bs, prm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std):
    """:func:`fieldahrs.fm.fm_run` in C (``fa_fm_run``): fm_step over N samples, one call.

    ``gyro``, ``acc``, ``mag`` (N, 3) and ``dts`` (N,) float64; ``euler``, ``bias``, ``std`` (N, 3),
    ``quat`` (N, 4) float64 and ``status`` (N,) int64 are filled; all C-contiguous."""
    _need()
    a, b, c, d = _states(xs, bs, prm, bprm)
    if a == b:
        raise ValueError("xs and bs must be different arrays")
    if not _is_ndarray(gyro) or gyro.ndim != 2:
        raise ValueError("gyro must be an (N, 3) float64 array")
    n = gyro.shape[0]
    ptrs = [_arr(name, v, shape, dt, w) for name, v, shape, dt, w in (
        ("gyro", gyro, (n, 3), _F8, False), ("acc", acc, (n, 3), _F8, False), ("mag", mag, (n, 3), _F8, False),
        ("dts", dts, (n,), _F8, False), ("euler", euler, (n, 3), _F8, True), ("quat", quat, (n, 4), _F8, True),
        ("status", status, (n,), _I8, True), ("bias", bias, (n, 3), _F8, True), ("std", std, (n, 3), _F8, True))]
    _lib.fa_fm_run(a, b, c, d, n, *ptrs)


fm_run_fast = fm_run


# (image)
def _image_layout(vectors, writeable):
    import ctypes
    n = len(vectors)
    sizes = (ctypes.c_int * n)(*[len(v) for v in vectors])
    ptrs = (ctypes.c_void_p * n)(*[_vec(f"state vector {i}", v, len(v), writeable) for i, v in enumerate(vectors)])
    return n, sizes, ptrs


def image_pack(method, status, vectors) -> bytes:
    """``fa_image_pack``: the state image (:mod:`fieldahrs.image`) of these float64 vectors."""
    import ctypes
    _need()
    n, sizes, ptrs = _image_layout(vectors, False)
    cap = _lib.fa_image_size(n, sizes)
    buf = ctypes.create_string_buffer(cap)
    if _lib.fa_image_pack(int(method), int(status) & 0xFFFFFFFF, n, sizes, ptrs, buf, cap) != cap:
        raise RuntimeError("fa_image_pack failed")    # pragma: no cover - cap is the size
    return buf.raw


def image_unpack(method, vectors, data) -> int:
    """``fa_image_unpack``: the image's numbers into ``vectors`` (float64, in place) once every
    check passed; returns its status.  ``ValueError`` (vectors untouched) otherwise."""
    import ctypes
    from .image import ERRORS
    _need()
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise TypeError(f"a state image is bytes, got {type(data).__name__}")
    data = bytes(data)
    n, sizes, ptrs = _image_layout(vectors, True)
    st = ctypes.c_int(0)
    code = _lib.fa_image_unpack(int(method), n, sizes, ptrs, ctypes.byref(st), data, len(data))
    if code:
        raise ValueError(f"refused state image: {ERRORS.get(code, code)}")
    return st.value


# (lanes)
#: doubles per run of :func:`fm_lanes`'s state array: FM's state vector, then the bias filter's
LANE_ROW = FM_STATE_SIZE + BIAS_STATE_SIZE


def lane_blocks(M):
    """Blocks of :func:`fm_lanes`'s state array for M runs: ceil(M / LANE_BLOCK)."""
    return -(-int(M) // LANE_BLOCK)


def fm_lanes(W, prm, bprm, gyro, acc, mag, dt, status):
    """``fa_fm_lanes``: :func:`fieldahrs.fm.fm_step` on each of M runs at one sample, in place.

    ``W`` (:func:`lane_blocks` (M), LANE_ROW, LANE_BLOCK) float64 holds run j's FM state then its
    bias-filter state in ``W[j // LANE_BLOCK, :, j % LANE_BLOCK]`` (blocks of LANE_BLOCK runs,
    struct of arrays; the last block's columns beyond M are padding, stepped but never read);
    ``gyro``, ``acc``, ``mag`` (M, 3) float64; ``status`` (M,) int64 receives the status bits;
    all C-contiguous (checked: ``TypeError``/``ValueError``).  The GIL is released."""
    _need()
    if _ext is not None:
        return _ext.fm_lanes(W, prm, bprm, gyro, acc, mag, dt, status)
    if not _is_ndarray(status) or status.ndim != 1:
        raise ValueError("status must be an (M,) int64 array")
    M = status.shape[0]
    ptrs = [_arr(name, v, shape, t, w) for name, v, shape, t, w in (
        ("W", W, (lane_blocks(M), LANE_ROW, LANE_BLOCK), _F8, True), ("prm", prm, (FM_PARAM_SIZE,), _F8, False),
        ("bprm", bprm, (BIAS_PARAM_SIZE,), _F8, False), ("gyro", gyro, (M, 3), _F8, False),
        ("acc", acc, (M, 3), _F8, False), ("mag", mag, (M, 3), _F8, False), ("status", status, (M,), _I8, True))]
    _lib.fa_fm_lanes(ptrs[0], M, *ptrs[1:6], float(dt), ptrs[6])

# ----------------------------------------------------------------------------- (fmq) FMQ's kernel
FMQ_STATE_SIZE, FMQ_PARAM_SIZE, FMQ_OUTPUT_SIZE = (_SIZES[k] for k in ("FMQ_STATE_SIZE", "FMQ_PARAM_SIZE", "FMQ_OUTPUT_SIZE"))
ELLIPSOID_STATE_SIZE, ELLIPSOID_PARAM_SIZE, REST_STATE_SIZE, REST_PARAM_SIZE = (
    _SIZES[k] for k in ("ELLIPSOID_STATE_SIZE", "ELLIPSOID_PARAM_SIZE", "REST_STATE_SIZE", "REST_PARAM_SIZE"))
_FMQ_VECTORS = (("xs", FMQ_STATE_SIZE, True), ("es", ELLIPSOID_STATE_SIZE, True), ("rs", REST_STATE_SIZE, True),
                ("bs", BIAS_STATE_SIZE, True), ("prm", FMQ_PARAM_SIZE, False), ("eprm", ELLIPSOID_PARAM_SIZE, False),
                ("rprm", REST_PARAM_SIZE, False), ("bprm", BIAS_PARAM_SIZE, False))


def _fmq_vectors(vs):
    """The addresses of FMQ's 8 state and parameter vectors (checked), the states distinct."""
    ptrs = [_vec(name, v, size, w) for (name, size, w), v in zip(_FMQ_VECTORS, vs)]
    if len(set(ptrs[:4])) != 4:
        raise ValueError("xs, es, rs and bs must be different arrays")
    return ptrs


def fmq_step(xs, es, rs, bs, prm, eprm, rprm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> int:
    """:func:`fieldahrs.fmq.fmq_step` in C (``fa_fmq_step``); returns the status bits."""
    if _ext is not None:
        return _ext.fmq_step(xs, es, rs, bs, prm, eprm, rprm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt)
    _need()
    return _lib.fa_fmq_step(*_fmq_vectors((xs, es, rs, bs, prm, eprm, rprm, bprm)), gx, gy, gz, ax, ay, az, mx, my,
                            mz, dt)


def fmq_step_out(xs, es, rs, bs, prm, eprm, rprm, bprm, u, dt, out) -> int:
    """:func:`fmq_step` on the 9 inputs ``u``, then the 13 outputs (:func:`fieldahrs.fmq.fmq_outputs`) into
    ``out`` (``fa_fmq_step_out``); returns the status."""
    if _ext is not None:
        return _ext.fmq_step_out(xs, es, rs, bs, prm, eprm, rprm, bprm, u, dt, out)
    _need()
    return _lib.fa_fmq_step_out(*_fmq_vectors((xs, es, rs, bs, prm, eprm, rprm, bprm)), _vec("u", u, 9, False), dt,
                                _vec("out", out, FMQ_OUTPUT_SIZE, True))


def fmq_outputs(xs, bs, prm, out):
    """:func:`fieldahrs.fmq.fmq_outputs` in C."""
    _need()
    _lib.fa_fmq_outputs(_vec("xs", xs, FMQ_STATE_SIZE, False), _vec("bs", bs, BIAS_STATE_SIZE, False),
                        _vec("prm", prm, FMQ_PARAM_SIZE, False), _vec("out", out, FMQ_OUTPUT_SIZE, True))


def fmq_run(xs, es, rs, bs, prm, eprm, rprm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std):
    """:func:`fieldahrs.fmq.fmq_run` in C (``fa_fmq_run``): arrays as :func:`fm_run`'s, every one checked."""
    _need()
    p = _fmq_vectors((xs, es, rs, bs, prm, eprm, rprm, bprm))
    if not _is_ndarray(gyro) or gyro.ndim != 2:
        raise ValueError("gyro must be an (N, 3) float64 array")
    n = gyro.shape[0]
    ptrs = [_arr(name, v, shape, t, w) for name, v, shape, t, w in (
        ("gyro", gyro, (n, 3), _F8, False), ("acc", acc, (n, 3), _F8, False), ("mag", mag, (n, 3), _F8, False),
        ("dts", dts, (n,), _F8, False), ("euler", euler, (n, 3), _F8, True), ("quat", quat, (n, 4), _F8, True),
        ("status", status, (n,), _I8, True), ("bias", bias, (n, 3), _F8, True), ("std", std, (n, 3), _F8, True))]
    _lib.fa_fmq_run(*p, n, *ptrs)


def fmq_reset_state(xs, es, rs, prm, eprm):
    """:func:`fieldahrs.fmq.fmq_reset_state` in C."""
    _need()
    _lib.fa_fmq_reset_state(_vec("xs", xs, FMQ_STATE_SIZE, True), _vec("es", es, ELLIPSOID_STATE_SIZE, True),
                      _vec("rs", rs, REST_STATE_SIZE, True), _vec("prm", prm, FMQ_PARAM_SIZE, False),
                      _vec("eprm", eprm, ELLIPSOID_PARAM_SIZE, False))


def ellipsoid_update(s, p, gx, gy, gz, mx, my, mz, dt) -> bool:
    """:func:`fieldahrs.magcal.ellipsoid_update` in C; returns whether a centre is accepted."""
    _need()
    return bool(_lib.fa_ellipsoid_update(_vec("s", s, ELLIPSOID_STATE_SIZE, True),
                                         _vec("p", p, ELLIPSOID_PARAM_SIZE, False), gx, gy, gz, mx, my, mz, dt))


def rest_update(s, p, has_gyro, gx, gy, gz, has_acc, ax, ay, az, dt) -> bool:
    """:func:`fieldahrs.rest.rest_update` in C; returns whether at rest."""
    _need()
    return bool(_lib.fa_rest_update(_vec("s", s, REST_STATE_SIZE, True), _vec("p", p, REST_PARAM_SIZE, False),
                                    bool(has_gyro), gx, gy, gz, bool(has_acc), ax, ay, az, dt))


def sym3_eigh(a00, a01, a02, a11, a12, a22):
    """:func:`fieldahrs.linalg.sym3_eigh` in C: ``(w, V)`` as lists."""
    _need()
    a = np.array([a00, a01, a02, a11, a12, a22], dtype=float)
    w, V = np.empty(3), np.empty(9)
    _lib.fa_sym3_eigh_api(a.ctypes.data, w.ctypes.data, V.ctypes.data)
    return w.tolist(), V.tolist()


def ldlt_pd(A, n, shift=0.0) -> bool:
    """:func:`fieldahrs.linalg.ldlt_pd` in C (n <= 9)."""
    _need()
    a = np.ascontiguousarray(A, dtype=float).ravel()
    if a.size != n * n or not 1 <= n <= 9:
        raise ValueError("A must have n*n numbers, 1 <= n <= 9")
    return bool(_lib.fa_ldlt_pd_api(a.ctypes.data, n, shift))


def ldlt_solve(A, n, y):
    """:func:`fieldahrs.linalg.ldlt_solve` in C (n <= 9): the list x, or None."""
    _need()
    a = np.ascontiguousarray(A, dtype=float).ravel()
    yy = np.ascontiguousarray(y, dtype=float).ravel()
    if a.size != n * n or yy.size != n or not 1 <= n <= 9:
        raise ValueError("A must have n*n numbers and y n, 1 <= n <= 9")
    x = np.zeros(n)
    return x.tolist() if _lib.fa_ldlt_solve_api(a.ctypes.data, n, yy.ctypes.data, x.ctypes.data) else None


if FASTCALL:
    fmq_step_fast, fmq_step_out_fast = _ext.fmq_step, _ext.fmq_step_out
else:
    fmq_step_fast, fmq_step_out_fast = fmq_step, fmq_step_out
fmq_run_fast = fmq_run
# (end of fmq)


class Bound:
    """The C step bound to one filter's four vectors (checked once by :func:`bind`).

    ``step(gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> status`` is :func:`fm_step` on them without
    the per-call checks; ``run(gyro, acc, mag, dts, euler, quat, status, bias, std)`` is
    :func:`fm_run` on them.  The arrays are kept alive by this object.  Replacing an array in its
    owner (``FM.set_state`` makes a new ``_xs``) leaves this object on the old one: bind again.
    """

    __slots__ = ("xs", "bs", "prm", "bprm", "step", "run")

    def __init__(self, xs, bs, prm, bprm):
        pa, pb, pc, pd = _states(xs, bs, prm, bprm)
        if pa == pb:
            raise ValueError("xs and bs must be different arrays")
        self.xs, self.bs, self.prm, self.bprm = xs, bs, prm, bprm
        import functools
        f = _lib.fa_fm_step if _ext is None else _ext._fm_step_at
        self.step = functools.partial(f, pa, pb, pc, pd)

        def run(gyro, acc, mag, dts, euler, quat, status, bias, std):
            fm_run(xs, bs, prm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std)

        self.run = run


def bind(xs, bs, prm, bprm) -> Bound:
    """:class:`Bound` for these state and parameter vectors (checked here, once)."""
    _need()
    return Bound(xs, bs, prm, bprm)


# ---- (filters) the other methods' kernels (ekf.py, sr.py, cf.py, necf.py): for each method m,
# <m>_step, <m>_step_out, <m>_outputs, <m>_run with the signatures of fm_step, fm_step_out,
# fm_outputs, fm_run on the method's vectors (every array checked), and <m>_step_fast,
# <m>_step_out_fast (the extension module's entries when there are)
#: (state size, parameter size) of each method's vectors (fieldahrs_kernel.h)
METHOD_SIZES = {m: (_SIZES[f"{s}_STATE_SIZE"], _SIZES[f"{p}_PARAM_SIZE"])
                for m, s, p in (("ekf", "FM", "EKF"), ("sr", "FM", "EKF"), ("cf", "CF", "CF"), ("necf", "NECF", "NECF"))}


def _method_states(m, xs, bs, prm, bprm):
    xsz, psz = METHOD_SIZES[m]
    a, b = _vec("xs", xs, xsz, True), _vec("bs", bs, BIAS_STATE_SIZE, True)
    if a == b:
        raise ValueError("xs and bs must be different arrays")
    return a, b, _vec("prm", prm, psz, False), _vec("bprm", bprm, BIAS_PARAM_SIZE, False)


def _method_kernels(m):
    def step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> int:
        if _ext is not None:
            return getattr(_ext, m + "_step")(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt)
        _need()
        return getattr(_lib, f"fa_{m}_step")(*_method_states(m, xs, bs, prm, bprm), gx, gy, gz, ax, ay, az, mx, my,
                                              mz, dt)

    def step_out(xs, bs, prm, bprm, u, dt, out) -> int:
        if _ext is not None:
            return getattr(_ext, m + "_step_out")(xs, bs, prm, bprm, u, dt, out)
        _need()
        return getattr(_lib, f"fa_{m}_step_out")(*_method_states(m, xs, bs, prm, bprm), _vec("u", u, 9, False), dt,
                                                  _vec("out", out, FM_OUTPUT_SIZE, True))

    def outputs(xs, bs, prm, out):
        _need()
        xsz, psz = METHOD_SIZES[m]
        getattr(_lib, f"fa_{m}_outputs")(_vec("xs", xs, xsz, False), _vec("bs", bs, BIAS_STATE_SIZE, False),
                                         _vec("prm", prm, psz, False), _vec("out", out, FM_OUTPUT_SIZE, True))

    def run(xs, bs, prm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std):
        _need()
        a, b, c, d = _method_states(m, xs, bs, prm, bprm)
        if not _is_ndarray(gyro) or gyro.ndim != 2:
            raise ValueError("gyro must be an (N, 3) float64 array")
        n = gyro.shape[0]
        ptrs = [_arr(name, v, shape, dtype, w) for name, v, shape, dtype, w in (
            ("gyro", gyro, (n, 3), _F8, False), ("acc", acc, (n, 3), _F8, False), ("mag", mag, (n, 3), _F8, False),
            ("dts", dts, (n,), _F8, False), ("euler", euler, (n, 3), _F8, True), ("quat", quat, (n, 4), _F8, True),
            ("status", status, (n,), _I8, True), ("bias", bias, (n, 3), _F8, True), ("std", std, (n, 3), _F8, True))]
        getattr(_lib, f"fa_{m}_run")(a, b, c, d, n, *ptrs)

    for f, what in ((step, "step"), (step_out, "step_out"), (outputs, "outputs"), (run, "run")):
        f.__name__ = f.__qualname__ = f"{m}_{what}"
        f.__doc__ = f":func:`fieldahrs.{m}.{m}_{what}` in C (``fa_{m}_{what}``)."
    fast = (getattr(_ext, m + "_step"), getattr(_ext, m + "_step_out")) if FASTCALL else (step, step_out)
    return (step, step_out, outputs, run) + fast


(ekf_step, ekf_step_out, ekf_outputs, ekf_run, ekf_step_fast, ekf_step_out_fast) = _method_kernels("ekf")
(sr_step, sr_step_out, sr_outputs, sr_run, sr_step_fast, sr_step_out_fast) = _method_kernels("sr")
(cf_step, cf_step_out, cf_outputs, cf_run, cf_step_fast, cf_step_out_fast) = _method_kernels("cf")
(necf_step, necf_step_out, necf_outputs, necf_run, necf_step_fast, necf_step_out_fast) = _method_kernels("necf")


# ---- (end of filters)


if not FASTCALL:
    fm_step_fast, fm_step_out_fast = fm_step, fm_step_out
    bias_step_fast, bias_predict_fast, bias_update_fast = bias_step, bias_predict, bias_update
