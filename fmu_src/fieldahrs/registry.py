"""The estimator methods: one list, the C kernel's ``fieldahrs_methods.h``, read for the Python side.

Every method is registered by its line ``X(id, NAME, m, XS, PRM, kind, gyro_bias, "description")``
in ``FA_METHODS`` (``fmu_src/native/``; an installed package keeps a copy next to this module),
from which the C side makes the extension module's entries, the native FMU's method table and its
check of ``method``; this module reads the same lines, so that :data:`fieldahrs.METHODS`,
:data:`fieldahrs.native.METHOD_SIZES`, the FMU's Enumeration items
(:data:`fieldahrs.fmu.native_fmu.METHOD_NAMES`, ``METHOD_ITEMS``) and the bound of ``method``
(:mod:`fieldahrs.bounds`) list the methods the C side has::

    from fieldahrs.registry import METHODS
    METHODS[3].name, METHODS[3].module   # ('CF', 'cf'): the class fieldahrs.cf.CF
    METHODS[3].sizes                     # (13, 35): CF_STATE_SIZE, CF_PARAM_SIZE

:data:`METHODS` maps each id to its :class:`Method`, in the list's order; :func:`classes` imports
the classes.  (Parsed with str methods alone, as :mod:`fieldahrs.layout`.)
"""
import os

from .layout import SIZES, _call, _is_name   # the list's line form, read as the layout list's is

__all__ = ["Method", "METHODS", "FILE", "KINDS", "read", "classes", "flat"]

_NAME = "fieldahrs_methods.h"
_HERE = os.path.dirname(os.path.realpath(__file__))
#: where the list is looked for: next to this module (an installed package), then the kernel's sources
_PLACES = (os.path.join(_HERE, _NAME), os.path.join(os.path.dirname(_HERE), "native", _NAME))
#: the kinds of a method (the list's comment says what each means)
KINDS = ("FA_FLAT", "FA_PLAIN", "FA_OWN")


class Method:
    """One method of the list.

    Attributes
    ----------
    id : int
        The FMU parameter ``method``'s value and the state images' method id.
    name : str
        The FMU Enumeration item's name and the Python class's (``fieldahrs.<module>.<name>``).
    module : str
        The C prefix (``fa_<module>_step``) and the Python module (``fieldahrs.<module>``).
    xs, prm : str
        The size names of its state and parameter vectors (``FM_STATE_SIZE``).
    sizes : tuple
        Their sizes (:data:`fieldahrs.layout.SIZES`).
    kind : str
        One of :data:`KINDS`.
    gyro_bias : bool
        The FMU's outputs ``gyro_bias_*`` are the method's estimate.
    description : str
        The Enumeration item's description.
    """

    __slots__ = ("id", "name", "module", "xs", "prm", "sizes", "kind", "gyro_bias", "description")

    def __init__(self, id, name, module, xs, prm, kind, gyro_bias, description):
        self.id, self.name, self.module, self.xs, self.prm = id, name, module, xs, prm
        self.kind, self.gyro_bias, self.description = kind, gyro_bias, description
        self.sizes = (SIZES[xs], SIZES[prm])

    def cls(self):
        """The method's class, ``fieldahrs.<module>.<name>`` (imported)."""
        from . import _submodule
        return getattr(_submodule(self.module), self.name)

    def __repr__(self):
        return f"<Method {self.id} {self.name} (fieldahrs.{self.module}, {self.kind})>"


def read(path):
    """Parse a method list: id -> :class:`Method`, in order."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    i = next((k for k, line in enumerate(lines) if line.startswith("#define FA_METHODS(X)")), None)
    if i is None:
        raise RuntimeError(f"{_NAME}: no #define FA_METHODS(X)")
    out = {}
    while lines[i].rstrip().endswith("\\"):
        i += 1
        where, text = f"{_NAME}:{i + 1}", lines[i].strip()
        if text.endswith("\\"):
            text = text[:-1].rstrip()
        if text.startswith("/*") and text.endswith("*/"):
            continue
        call = _call(text, "X")
        if call is None or not text.endswith('")'):
            raise RuntimeError(f"{where}: not a method line: {text!r}")
        args, doc = call[:-1], call[-1]
        if (len(args) != 7 or not args[0].isdigit() or not all(map(_is_name, args[1:6])) or args[5] not in KINDS
                or args[6] not in ("0", "1")):
            raise RuntimeError(f"{where}: not a method line X(id, NAME, m, XS, PRM, kind, gyro_bias, \"...\"): "
                               f"{text!r}")
        mid = int(args[0])
        if mid in out:
            raise RuntimeError(f"{where}: method id {mid} twice")
        for n in args[3:5]:
            if n not in SIZES:
                raise RuntimeError(f"{where}: {n} is not a vector size of fieldahrs_layout.h")
        out[mid] = Method(mid, args[1], args[2], args[3], args[4], args[5], args[6] == "1", doc)
    if not out:
        raise RuntimeError(f"{_NAME}: FA_METHODS lists no method")
    return out


def _find():
    for p in _PLACES:
        if os.path.isfile(p):
            return p
    raise RuntimeError(f"the method list {_NAME} is missing: looked for " + " and ".join(_PLACES)
                       + " (a broken install: reinstall fieldahrs)")


#: the list read
FILE = _find()
#: id -> :class:`Method`
METHODS = read(FILE)


def classes():
    """id -> the method's class, every method of the list (imported)."""
    return {i: m.cls() for i, m in METHODS.items()}


def flat():
    """The methods with the four vectors (kinds ``FA_FLAT`` and ``FA_PLAIN``: the extension's
    generic entries ``<m>_step``, ...), id -> :class:`Method`."""
    return {i: m for i, m in METHODS.items() if m.kind != "FA_OWN"}
