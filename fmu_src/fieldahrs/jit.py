"""Compiled hot paths: the equation functions, compiled by numba from their one Python source.

The functional core of the FM filter and of the bias filter (:mod:`fieldahrs.euler`,
:mod:`fieldahrs.fm`, :mod:`fieldahrs.magbias`) is written in plain arithmetic on floats and
tuples.  :func:`compiled` compiles such a function with ``numba.njit`` — the same source, no
second copy of an equation — so that the per-sample step (library, FMU) and the batch engine run as
machine code.  The compiled and the interpreted function give the same floats: IEEE arithmetic
without fast-math, the kernels' sines and cosines from :func:`fieldahrs.trig.sincos` (plain
arithmetic), and numba calls the same libm for atan2 and sqrt (tested).

Degraded mode: if numba cannot be imported, or the environment sets ``FIELDAHRS_JIT=0``,
:func:`compiled` returns the function unchanged, the state vectors are lists of floats
(:func:`vector`) and everything runs interpreted — same results, slower (see ``python -m
fieldahrs.bench``: the "(interpreted)" rows).  :data:`ENABLED` tells which mode is active.

Array arguments: numba counts references to every array passed to a compiled function, with
atomic operations (about 10 ns per array and call).  The kernels therefore take their state
and parameter vectors through :func:`borrowed` once at the top, so that the functions they call
and the row views of the batch engine cost nothing of the kind.  Small float/tuple functions
marked with :func:`inline` are inlined into their compiled callers.

Vectorised lanes: a loop whose body is branch-free arithmetic on one array, indexed at constant
offsets from the loop counter (the batch engine's :func:`fieldahrs.fm.fm_lanes`, with
:func:`store_if` for its stores), is vectorised by LLVM across iterations — 4 runs per AVX2
instruction.  It is compiled with ``error_model="numpy"`` (see :func:`compiled`), in about 17 s.

Compilation happens on first use (about 7 s for the FM kernels) and is cached on disk beside
the sources, or in numba's user cache folder, so later processes load it in well under a second;
where no cache folder is writable (:data:`CACHE` false) every process compiles again.  A cached
kernel is valid only for the exact sources it was compiled from (:func:`package_stamp`, a hash of
every file of the package: a kernel inlines functions of other files).
"""
from __future__ import annotations

import os
import types

import numpy as np

__all__ = ["ENABLED", "REASON", "CACHE", "compiled", "inline", "vector", "borrowed", "store_if", "store3_if"]

_DISABLED = os.environ.get("FIELDAHRS_JIT", "1").strip().lower() in ("0", "false", "no", "off")
_numba = None
_loaded = False      # numba is imported at the first need only (``import fieldahrs`` does not import it)
_STATE = {}          # ENABLED, REASON, CACHE once numba was tried


def _load_numba():
    """Import numba (once) and set :data:`ENABLED`, :data:`REASON`, :data:`CACHE`; the numba module
    or None.  Called at the first compiled twin or the first look at those names."""
    global _numba, _loaded
    if _loaded:
        return _numba
    _loaded = True
    reason = ""
    if _DISABLED:
        reason = "disabled by FIELDAHRS_JIT=0"
    else:
        try:
            import numba
            _numba = numba
        except Exception as e:  # ImportError, or a broken llvmlite
            reason = f"numba not importable ({type(e).__name__}: {e})"
    _STATE["ENABLED"] = _numba is not None
    _STATE["REASON"] = reason
    _STATE["CACHE"] = _numba is not None and _cache_possible() and _install_locator()
    if _numba is not None:
        _register_borrowed(_numba)
    return _numba


def __getattr__(name):
    # PEP 562: ENABLED (True when the hot paths are compiled by numba), REASON (why not), CACHE
    # (whether compiled code is cached on disk) import numba when first looked at
    if name in ("ENABLED", "REASON", "CACHE"):
        _load_numba()
        return _STATE[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _cache_possible() -> bool:
    # numba caches beside the sources, or under NUMBA_CACHE_DIR, or in the user's cache folder;
    # with none of them writable, cache=True would fail at the first call (e.g. a read-only FMU
    # resources folder and no home directory), so compile without a cache instead
    for d in (os.environ.get("NUMBA_CACHE_DIR"), os.path.dirname(os.path.abspath(__file__)),
              os.path.expanduser("~/.cache")):
        if d and os.path.isdir(d) and os.access(d, os.W_OK):
            return True
    return False


def package_stamp() -> str:
    """A hash of every source file of the package: the freshness stamp of its cached kernels.

    numba stamps a cached function with its own file's time and size only, so a kernel inlining a
    function from another file (every FM kernel inlines :func:`fieldahrs.trig.sincos`) would be
    loaded stale after that file changed — different floats from the interpreted code, silently.
    """
    import hashlib
    h = hashlib.sha256()
    root = os.path.dirname(os.path.abspath(__file__))
    for name in sorted(os.listdir(root)):
        if name.endswith(".py"):
            with open(os.path.join(root, name), "rb") as f:
                h.update(name.encode() + b"\0" + f.read())
    return h.hexdigest()


def _install_locator() -> bool:
    """Make numba stamp fieldahrs' cached kernels with :func:`package_stamp` (a locator in front
    of numba's own, for this package's functions only).  False if numba's caching machinery is
    not as expected: then nothing is cached rather than risk a stale kernel."""
    try:
        from numba.core import caching
        base, chain = caching._CacheLocator, caching.CacheImpl._locator_classes
    except (ImportError, AttributeError):
        return False
    stamp = package_stamp()

    class PackageStampLocator(base):
        def __init__(self, inner):
            self._inner = inner

        def __getattr__(self, name):          # numba's own attributes of a locator (_py_file, ...)
            return getattr(self._inner, name)

        def ensure_cache_path(self):
            return self._inner.ensure_cache_path()

        def get_cache_path(self):
            return self._inner.get_cache_path()

        def get_source_stamp(self):
            return stamp

        def get_disambiguator(self):
            return self._inner.get_disambiguator()

        @classmethod
        def from_function(cls, py_func, py_file):
            if not _ours(py_func):
                return None
            for other in chain:
                if other is not cls:
                    inner = other.from_function(py_func, py_file)
                    if inner is not None:
                        return cls(inner)
            return None

    if not any(c.__name__ == "PackageStampLocator" for c in chain):
        chain.insert(0, PackageStampLocator)
    return True


_TWINS: dict = {}
_INLINE: set = set()


def inline(fn):
    """Mark a small kernel function (floats and tuples in and out) to be inlined into its compiled
    callers.  numba passes tuples through memory and checks an error status after every call;
    inlining the small ones saves 8 % of the instructions of an FM step, 18 % with the bias
    filter (callgrind).  Returns ``fn`` itself; interpreted code is unaffected."""
    _INLINE.add(fn)
    return fn


def _ours(obj) -> bool:
    return isinstance(obj, types.FunctionType) and (obj.__module__ or "").split(".")[0] == __package__


def compiled(fn, error_model="python"):
    """The compiled twin of a functional-core function, its callees compiled with it.

    The twin runs ``fn``'s own code object; every fieldahrs function it calls (a global name
    or a default argument such as ``wrap=wrap_angle``) is replaced by that function's compiled
    twin, recursively.  The public Python functions stay as they are (they also take numpy
    arrays or lists where documented); the kernels call the twins.  Without numba, returns ``fn``.

    ``error_model="numpy"`` (for a loop that numba should vectorise: the batch lanes) lets a
    division by zero give inf or NaN instead of raising, in ``fn`` and the functions inlined
    into it; the interpreted function would raise instead, so it is only for code whose results
    are discarded where that can happen.
    """
    if _load_numba() is None:
        return fn
    key = fn if error_model == "python" else (fn, error_model)
    twin = _TWINS.get(key)
    if twin is not None:
        return twin
    g = dict(fn.__globals__)
    for name in fn.__code__.co_names:
        obj = g.get(name)
        if _ours(obj):
            g[name] = compiled(obj)
    defaults = None if fn.__defaults__ is None else tuple(
        compiled(d) if _ours(d) else d for d in fn.__defaults__)
    py = types.FunctionType(fn.__code__, g, fn.__name__, defaults, fn.__closure__)
    py.__qualname__, py.__module__, py.__doc__ = fn.__qualname__, fn.__module__, fn.__doc__
    twin = _TWINS[key] = _numba.njit(cache=_STATE["CACHE"], nogil=True, error_model=error_model,
                                     inline="always" if fn in _INLINE else "never")(py)
    return twin


def borrowed(a):
    """``a`` itself, as a borrowed reference inside compiled code.

    Interpreted, this is the identity.  Compiled, it returns the same array (same data, shape
    and strides) without its reference-count handle, so that passing it on to other compiled
    functions costs no atomic reference counting — about 10 ns for each array argument of
    each call otherwise (taking it out raised the batch engine from 3.6-3.9 to 5.1-6.4 million
    FM steps per second).  Only for arrays that the caller keeps alive for the whole call (the
    state and parameter vectors); the result must not be returned or stored.
    """
    return a


def _register_borrowed(numba):
    """The compiled twin of :func:`borrowed` (an intrinsic), registered when numba is imported."""
    from numba.core import cgutils as _cgutils
    from numba.extending import intrinsic as _intrinsic

    @_intrinsic
    def _borrowed(typingctx, a):
        if not isinstance(a, numba.types.Array):
            return None

        def codegen(context, builder, sig, args):
            ary = context.make_array(sig.args[0])(context, builder, value=args[0])
            ary.meminfo = _cgutils.get_null_value(ary.meminfo.type)   # no NRT handle
            ary.parent = _cgutils.get_null_value(ary.parent.type)     # no Python object
            return ary._getvalue()

        return a(a), codegen

    _TWINS[borrowed] = _borrowed


def store_if(W, i, ok, value):
    """``W[i] = value`` where ``ok``, else ``W[i]`` written back unchanged: a store without a
    branch, so that a loop of them can be vectorised (the batch engine's lanes)."""
    W[i] = value if ok else W[i]


def store3_if(W, i, L, ok, u0, u1, u2):
    """:func:`store_if` of three numbers into ``W[i]``, ``W[i + L]``, ``W[i + 2L]``."""
    store_if(W, i, ok, u0)
    store_if(W, i + L, ok, u1)
    store_if(W, i + 2 * L, ok, u2)


_INLINE.update((store_if, store3_if))


def vector(values):
    """A state or parameter vector of the kernels: a float64 array when they are compiled (the C
    kernel or numba), a list of floats when they run interpreted (Python floats: about 3x faster
    than numpy scalars)."""
    if not _native_available() and _load_numba() is None:
        return [float(v) for v in values]
    return np.array(values, dtype=float)


def _native_available() -> bool:
    """Whether the C kernel (:mod:`fieldahrs.native`) is loaded: its vectors are float64 arrays."""
    global _NATIVE
    if _NATIVE is None:
        from . import native
        _NATIVE = native.AVAILABLE
    return _NATIVE


_NATIVE = None
