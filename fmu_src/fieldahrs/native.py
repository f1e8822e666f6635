"""The C kernel (``fmu_src/native/``) through its one binding, the extension module
``fieldahrs._kernel`` (``fmu_src/native/python/``): every method's whole sample, the §3.2 bias
filter, FMQ's ellipsoid fit and rest detector, BatchFM's lanes and the state images.

The C functions are ports of the Python kernel functions (:func:`fieldahrs.fm.fm_step`,
:func:`fieldahrs.magbias.bias_step`, ...; the C names have the prefix ``fa_``) and give the
interpreted Python's floats bit for bit (``tests/test_native*.py``).  They work on the very state
and parameter vectors the Python kernels take: ``FM._xs`` (``FM_STATE_SIZE`` float64),
``FM.bias_filter._a`` (``BIAS_STATE_SIZE``), ``FM._params()`` (``FM_PARAM_SIZE``) and
``FM.bias_filter._p`` (``BIAS_PARAM_SIZE``): :func:`vector`'s (a :data:`Vector`, the extension's
float64 buffer type, so that a process stepping a filter needs no numpy), or C-contiguous float64
numpy arrays.

The shared object is ``fieldahrs/_kernel.<abi>.so``, built by ``pip install`` (an optional
setuptools extension: without a compiler the package installs without it).  :data:`AVAILABLE`
tells whether it was loaded, :data:`REASON` why not; ``FIELDAHRS_NATIVE=0`` disables it.  Without
it everything runs interpreted (the same floats, slower), the package says so once per process
with an :class:`InterpretedWarning`, and the functions here raise ``RuntimeError``.

Every function here calls one of the extension module's ``METH_FASTCALL`` entries
(``fmu_src/native/python/pyentries.c``) with the signature of its Python twin; the entry checks
every array argument in C through the buffer protocol on every call (dtype, C-contiguity,
alignment, shape, writeable; the states distinct): a wrong array raises ``TypeError`` or
``ValueError`` naming it and never reaches the kernel.  For FM, EKF, SR, CF, NECF and every other
method of the method list with four vectors (m; :mod:`fieldahrs.registry`): ``<m>_step``,
``<m>_step_out``, ``<m>_outputs``, ``<m>_run`` on the method's vectors (:data:`METHOD_SIZES`), and ``fmq_step``, ``fmq_step_out``, ``fmq_outputs``, ``fmq_run`` on FMQ's
eight; :func:`bias_step`, :func:`bias_predict`, :func:`bias_update`; :func:`fmq_reset_state`,
:func:`ellipsoid_update`, :func:`rest_update`; :func:`fm_lanes` (M runs in one call,
``fieldahrs.batch.BatchFM``); :func:`image_pack` and :func:`image_unpack` (:mod:`fieldahrs.image`);
:func:`sym3_eigh`, :func:`ldlt_pd`, :func:`ldlt_solve` (the tests').  The ``*_fast`` names
(``fm_step_fast``, ``fm_run_fast``, ``ekf_step_out_fast``, ...) are the entries themselves, without
a Python frame between (positional arguments only): the library's classes call them when
:data:`AVAILABLE`.  :func:`bind` checks FM's four vectors once and returns a :class:`Bound` whose
``step`` passes their addresses.

One binding, the extension module, and no ctypes: a ctypes call with 14 scalar arguments costs
more than the step itself, whatever the argtypes, and ctypes' checks of a run's arrays in Python
cost more than a short run (``fieldahrs bench --native`` measures both against the extension's
entries).  ``FM.step`` itself calls a :data:`Stepper` (``_kernel.Stepper``: the method's step bound
to the filter's four vectors, called with the sample's three 3-sequences and dt, writing the
status into the instance).  The import loads neither ctypes nor numpy.
"""
from __future__ import annotations

import os

from . import _numpy_on_demand

__all__ = ["AVAILABLE", "REASON", "LIBRARY", "FASTCALL", "InterpretedWarning", "Stepper", "fm_lanes", "LANE_ROW",
           "LANE_BLOCK", "lane_blocks", "fm_step", "fm_step_out", "fm_run", "bias_step", "bias_predict", "bias_update",
           "fm_outputs", "bind", "Bound", "FM_STATE_SIZE", "FM_PARAM_SIZE", "BIAS_STATE_SIZE", "BIAS_PARAM_SIZE",
           "FM_OUTPUT_SIZE", "vector"]

from . import registry as _registry  # noqa: E402
from .layout import OFFSETS as _OFFSETS, SIZES as _SIZES  # noqa: E402
FM_STATE_SIZE, FM_PARAM_SIZE, BIAS_STATE_SIZE, BIAS_PARAM_SIZE, FM_OUTPUT_SIZE = (
    _SIZES[k] for k in ("FM_STATE_SIZE", "FM_PARAM_SIZE", "BIAS_STATE_SIZE", "BIAS_PARAM_SIZE", "FM_OUTPUT_SIZE"))
KERNEL_VERSION = 20
#: runs per block of :func:`fm_lanes`'s state array (the kernel's FA_LANE_BLOCK, checked at load)
LANE_BLOCK = 16

np = _numpy_on_demand(globals())   # numpy at its first use (fieldahrs._NumpyOnDemand)

REASON = ""
LIBRARY = None        #: path of the loaded shared object


def _load():
    """The extension module ``fieldahrs._kernel`` (imported: its ``abi()`` checked), or None and
    :data:`REASON`."""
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
        # (and the entries of every method of the list: a kernel built before a method was added lacks them)
        missing = next((n for n in ("Stepper", "Vector", "_fm_bind", *(f"{m.module}_run" for m in _registry.flat().values()))
                        if not hasattr(ext, n)), None)
        if missing is None and getattr(ext, "LANE_BLOCK", None) != LANE_BLOCK:
            missing = f"LANE_BLOCK = {LANE_BLOCK}"    # (fm_lanes's layout, kept out of KERNEL_VERSION)
        if missing is None and tuple(getattr(ext, "LAYOUT", ())) != tuple(_OFFSETS.values()):
            missing = "the layout list's offsets"   # (the list read at import, the kernel built from another)
    except AttributeError:      # built from sources older than abi()
        version, sizes, missing = None, None, "abi"
    if version != KERNEL_VERSION or tuple(sizes) != expect or missing:
        REASON = (f"the C kernel {origin} is stale (version {version}, layout {sizes}"
                  f"{f', no {missing}' if missing else ''}; expected {KERNEL_VERSION}, {expect}): reinstall the package")
        return None
    LIBRARY = origin
    return ext


_ext = _load()
#: True when the C kernel is loaded
AVAILABLE = _ext is not None


class InterpretedWarning(RuntimeWarning):
    """Issued once per process, at the first import of fieldahrs' estimators, when the C kernel
    is not loaded (:data:`REASON` says why): everything runs interpreted, same numbers, slower.
    Silence it with ``warnings.simplefilter("ignore", fieldahrs.native.InterpretedWarning)``."""


if not AVAILABLE:
    import warnings
    warnings.warn(f"fieldahrs runs interpreted, without its C kernel (same numbers, slower): {REASON}",
                  InterpretedWarning, stacklevel=2)

#: True when the calls go through the extension module's METH_FASTCALL entries (always with the
#: kernel: it is loaded as that module)
FASTCALL = _ext is not None
#: ``_kernel.Stepper`` (FM.step's per-sample call: fa_fm_step bound to four vectors), or None
Stepper = _ext.Stepper if FASTCALL else None
#: ``_kernel.Vector``, the type of :func:`vector` with the kernel, or None
Vector = _ext.Vector if FASTCALL else None


def vector(values):
    """A state or parameter vector of the kernels: a :data:`Vector` (``_kernel.Vector``: float64 in
    one buffer, which the kernel's entries take; an index gives a float, a slice a new Vector (a
    copy), slice assignment as a numpy array's) when the C kernel is loaded, a list of Python floats
    when everything runs interpreted.  Neither needs numpy."""
    if _ext is None:
        return [float(v) for v in values]
    return _ext.Vector(values)


def _need():
    if _ext is None:
        raise RuntimeError(f"fieldahrs C kernel not available: {REASON}")


class _Missing:
    """Stands for the extension module when the kernel is not loaded: each entry raises
    ``RuntimeError`` (:data:`REASON`)."""

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)

        def missing(*args, **kw):
            _need()
        return missing


#: the extension module, or its stand-in
_k = _ext if _ext is not None else _Missing()


def fm_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> int:
    """:func:`fieldahrs.fm.fm_step` in C (``fa_fm_step``); returns the status bits."""
    return _k.fm_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt)


def fm_outputs(xs, bs, prm, out):
    """:func:`fieldahrs.fm.fm_outputs` in C: the 13 published numbers into ``out``."""
    _k.fm_outputs(xs, bs, prm, out)


def fm_step_out(xs, bs, prm, bprm, u, dt, out) -> int:
    """:func:`fieldahrs.fm.fm_step_out` in C: the step on the 9 inputs ``u`` (float64 vector), the 13
    outputs into ``out``; returns the status (the FMU's per-step call)."""
    return _k.fm_step_out(xs, bs, prm, bprm, u, dt, out)


def bias_step(a, p, has_gyro, gx, gy, gz, has_mag, mx, my, mz, dt):
    """:func:`fieldahrs.magbias.bias_step` in C; returns the bias estimate (3 floats) and the gate's
    status bits."""
    return _k.bias_step(a, p, has_gyro, gx, gy, gz, has_mag, mx, my, mz, dt)


def bias_predict(a, p, has_gyro, gx, gy, gz, dt):
    """:func:`fieldahrs.magbias.bias_predict` in C."""
    _k.bias_predict(a, p, has_gyro, gx, gy, gz, dt)


def bias_update(a, p, mx, my, mz, dt, gx, gy, gz) -> int:
    """:func:`fieldahrs.magbias.bias_update` in C; returns the gate's status bits."""
    return _k.bias_update(a, p, mx, my, mz, dt, gx, gy, gz)


def fm_run(xs, bs, prm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std):
    """:func:`fieldahrs.fm.fm_run` in C (``fa_fm_run``): fm_step over N samples, one call, the GIL
    released.

    ``gyro``, ``acc``, ``mag`` (N, 3) and ``dts`` (N,) float64; ``euler``, ``bias``, ``std`` (N, 3),
    ``quat`` (N, 4) float64 and ``status`` (N,) int64 are filled; all C-contiguous."""
    _k.fm_run(xs, bs, prm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std)


if FASTCALL:        # the per-sample entries the library's classes call, without a Python frame between
    fm_step_fast, fm_step_out_fast = _ext.fm_step, _ext.fm_step_out
    bias_step_fast, bias_predict_fast, bias_update_fast = _ext.bias_step, _ext.bias_predict, _ext.bias_update
    fm_run_fast = _ext.fm_run
else:
    fm_step_fast, fm_step_out_fast, fm_run_fast = fm_step, fm_step_out, fm_run
    bias_step_fast, bias_predict_fast, bias_update_fast = bias_step, bias_predict, bias_update


# (image)
def image_pack(method, status, vectors) -> bytes:
    """``fa_image_pack``: the state image (:mod:`fieldahrs.image`) of these float64 vectors."""
    return _k.image_pack(int(method), int(status) & 0xFFFFFFFF, vectors)


def image_unpack(method, vectors, data) -> int:
    """``fa_image_unpack``: the image's numbers into ``vectors`` (float64, in place) once every
    check passed; returns its status.  ``ValueError`` (vectors untouched) otherwise."""
    from .image import ERRORS
    _need()
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise TypeError(f"a state image is bytes, got {type(data).__name__}")
    code, status = _k.image_unpack(int(method), vectors, data)
    if code:
        raise ValueError(f"refused state image: {ERRORS.get(code, code)}")
    return status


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
    _k.fm_lanes(W, prm, bprm, gyro, acc, mag, dt, status)

# ----------------------------------------------------------------------------- (fmq) FMQ's kernel
FMQ_STATE_SIZE, FMQ_PARAM_SIZE, FMQ_OUTPUT_SIZE = (_SIZES[k] for k in ("FMQ_STATE_SIZE", "FMQ_PARAM_SIZE", "FMQ_OUTPUT_SIZE"))
ELLIPSOID_STATE_SIZE, ELLIPSOID_PARAM_SIZE, REST_STATE_SIZE, REST_PARAM_SIZE = (
    _SIZES[k] for k in ("ELLIPSOID_STATE_SIZE", "ELLIPSOID_PARAM_SIZE", "REST_STATE_SIZE", "REST_PARAM_SIZE"))


def fmq_step(xs, es, rs, bs, prm, eprm, rprm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> int:
    """:func:`fieldahrs.fmq.fmq_step` in C (``fa_fmq_step``); returns the status bits."""
    return _k.fmq_step(xs, es, rs, bs, prm, eprm, rprm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt)


def fmq_step_out(xs, es, rs, bs, prm, eprm, rprm, bprm, u, dt, out) -> int:
    """:func:`fmq_step` on the 9 inputs ``u``, then the 13 outputs (:func:`fieldahrs.fmq.fmq_outputs`) into
    ``out`` (``fa_fmq_step_out``); returns the status."""
    return _k.fmq_step_out(xs, es, rs, bs, prm, eprm, rprm, bprm, u, dt, out)


def fmq_outputs(xs, bs, prm, out):
    """:func:`fieldahrs.fmq.fmq_outputs` in C."""
    _k.fmq_outputs(xs, bs, prm, out)


def fmq_run(xs, es, rs, bs, prm, eprm, rprm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std):
    """:func:`fieldahrs.fmq.fmq_run` in C (``fa_fmq_run``): arrays as :func:`fm_run`'s, every one checked."""
    _k.fmq_run(xs, es, rs, bs, prm, eprm, rprm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std)


def fmq_reset_state(xs, es, rs, prm, eprm):
    """:func:`fieldahrs.fmq.fmq_reset_state` in C."""
    _k.fmq_reset_state(xs, es, rs, prm, eprm)


def ellipsoid_update(s, p, gx, gy, gz, mx, my, mz, dt) -> bool:
    """:func:`fieldahrs.magcal.ellipsoid_update` in C; returns whether a centre is accepted."""
    return _k.ellipsoid_update(s, p, gx, gy, gz, mx, my, mz, dt)


def rest_update(s, p, has_gyro, gx, gy, gz, has_acc, ax, ay, az, dt) -> bool:
    """:func:`fieldahrs.rest.rest_update` in C; returns whether at rest."""
    return _k.rest_update(s, p, has_gyro, gx, gy, gz, has_acc, ax, ay, az, dt)


def sym3_eigh(a00, a01, a02, a11, a12, a22):
    """:func:`fieldahrs.linalg.sym3_eigh` in C: ``(w, V)`` as lists."""
    return _k.sym3_eigh(a00, a01, a02, a11, a12, a22)


def ldlt_pd(A, n, shift=0.0) -> bool:
    """:func:`fieldahrs.linalg.ldlt_pd` in C (n <= 9)."""
    _need()
    a = np.ascontiguousarray(A, dtype=float).ravel()
    if a.size != n * n or not 1 <= n <= 9:
        raise ValueError("A must have n*n numbers, 1 <= n <= 9")
    return _k.ldlt_pd(a, n, shift)


def ldlt_solve(A, n, y):
    """:func:`fieldahrs.linalg.ldlt_solve` in C (n <= 9): the list x, or None."""
    _need()
    a = np.ascontiguousarray(A, dtype=float).ravel()
    yy = np.ascontiguousarray(y, dtype=float).ravel()
    if a.size != n * n or yy.size != n or not 1 <= n <= 9:
        raise ValueError("A must have n*n numbers and y n, 1 <= n <= 9")
    return _k.ldlt_solve(a, n, yy)


if FASTCALL:
    fmq_step_fast, fmq_step_out_fast, fmq_run_fast = _ext.fmq_step, _ext.fmq_step_out, _ext.fmq_run
else:
    fmq_step_fast, fmq_step_out_fast, fmq_run_fast = fmq_step, fmq_step_out, fmq_run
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
        import functools
        addresses = _k._fm_bind(xs, bs, prm, bprm)
        self.xs, self.bs, self.prm, self.bprm = xs, bs, prm, bprm
        self.step = functools.partial(_k._fm_step_at, *addresses)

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
# <m>_step_out_fast (the same functions)
#: (state size, parameter size) of each method's vectors, every method of the list with the four
#: vectors but FM (fieldahrs_methods.h, through :mod:`fieldahrs.registry`)
METHOD_SIZES = {m.module: m.sizes for m in _registry.flat().values() if m.module != "fm"}


def _method_kernels(m):
    c_step, c_step_out, c_outputs, c_run = (getattr(_k, f"{m}_{w}") for w in ("step", "step_out", "outputs", "run"))

    def step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt) -> int:
        return c_step(xs, bs, prm, bprm, gx, gy, gz, ax, ay, az, mx, my, mz, dt)

    def step_out(xs, bs, prm, bprm, u, dt, out) -> int:
        return c_step_out(xs, bs, prm, bprm, u, dt, out)

    def outputs(xs, bs, prm, out):
        c_outputs(xs, bs, prm, out)

    def run(xs, bs, prm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std):
        c_run(xs, bs, prm, bprm, gyro, acc, mag, dts, euler, quat, status, bias, std)

    for f, what in ((step, "step"), (step_out, "step_out"), (outputs, "outputs"), (run, "run")):
        f.__name__ = f.__qualname__ = f"{m}_{what}"
        f.__doc__ = f":func:`fieldahrs.{m}.{m}_{what}` in C (``fa_{m}_{what}``)."
    fast = (c_step, c_step_out) if FASTCALL else (step, step_out)
    return (step, step_out, outputs, run) + fast


for _m in METHOD_SIZES:     # ekf_step, ekf_step_out, ..., necf_run_fast, and every other method's of the list
    globals().update(zip((f"{_m}_{w}" for w in ("step", "step_out", "outputs", "run", "step_fast", "step_out_fast")),
                         _method_kernels(_m)))
del _m


# ---- (end of filters)
