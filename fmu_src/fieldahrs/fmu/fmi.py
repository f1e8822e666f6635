"""FMI 2.0 glue shared by the project's FMUs (written once, used by every model's slave).

The slave classes in ``fmu_src/<Model>/<Model>.py`` only declare their variables and map
them onto the :mod:`fieldahrs` core.  This base adds what pythonfmu does not do on its own:

* **units and descriptions** in the modelDescription (``UnitDefinitions`` and the ``unit``
  attribute of every Real);
* **ModelStructure/InitialUnknowns** listing every output (pythonfmu lists none; fmpy's
  validator requires them for outputs whose initial value is calculated);
* **complete FMU state**: pythonfmu's ``fmi2GetFMUstate`` only stores registered variables;
  here :meth:`core_state`/:meth:`set_core_state` add the model's internal state (filter state,
  covariances, bias filter, bookkeeping), and the whole state round-trips through JSON bit for bit;
* **one log message per kind of fault** (:meth:`log_once`), with counts at terminate;
* fast ``get_real``/``set_real`` paths (name lists cached per value-reference list).

The class is called ``Fmi2Slave`` on purpose: pythonfmu's loader finds the model class by the
pattern ``class <Name>(Fmi2Slave):`` in the slave module, so a model declares
``from fieldahrs.fmu.fmi import Fmi2Slave`` and ``class UUVSensors(Fmi2Slave):``.

Errors: pythonfmu turns every Python exception raised in an FMI call into ``fmi2Fatal`` (its
C++ wrapper has no path to ``fmi2Error``), and a host that then calls ``fmi2FreeInstance`` —
as most do — crashes (seen here: a segmentation fault in the host process).  So no FMI call of
these FMUs raises.  :meth:`exit_initialization_mode` runs the model's
:meth:`initialise_model`; a parameter it refuses (:meth:`fail`) is logged with its name at
status error, the model stays in a *failed* state, and every ``fmi2DoStep`` then returns
``fmi2Discard`` without computing (the estimator also sets its ``status`` output bit 2048).
A corrupted serialized state is refused with an error message and the current state is kept.
"""
from __future__ import annotations

import math
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, Integer, Real, String
from pythonfmu import Fmi2Slave as _PythonFmuSlave
from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Status, Fmi2Variability

__all__ = ["Fmi2Slave", "Fmi2Status", "ParameterError"]

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_VAR = {"fixed": Fmi2Variability.fixed, "tunable": Fmi2Variability.tunable,
        "continuous": Fmi2Variability.continuous, "discrete": Fmi2Variability.discrete}


class ParameterError(ValueError):
    """A parameter value that the model cannot run with."""


class Fmi2Slave(_PythonFmuSlave):
    """Base of the project's slaves; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._units: dict[str, str] = {}
        self._names_by_vr: dict[int, str] = {}
        self._name_cache: dict = {}
        self._log_seen: dict[str, int] = {}

    # ------------------------------------------------------------ declaring variables
    def _declare(self, kind, name, causality, variability, description, unit=None, start=None,
                 initial=None):
        cls = _TYPES[kind]
        kw = dict(causality=causality, variability=_VAR[variability], description=description)
        if initial is not None:
            kw["initial"] = initial
        if start is not None:
            setattr(self, name, float(start) if kind == "Real" else start)
        var = cls(name, **kw)
        self.register_variable(var)
        self._names_by_vr[var.value_reference] = name
        if unit:
            self._units[name] = unit
        return var

    def add_input(self, name, start, description, unit=None, kind="Real"):
        """Continuous input (``start`` is its value until the importer sets it)."""
        return self._declare(kind, name, Fmi2Causality.input, "continuous" if kind == "Real" else "discrete",
                             description, unit, start)

    def add_output(self, name, description, unit=None, kind="Real", start=0.0):
        """Output, computed at initialisation (listed under InitialUnknowns)."""
        return self._declare(kind, name, Fmi2Causality.output, "continuous" if kind == "Real" else "discrete",
                             description, unit, start, initial=Fmi2Initial.calculated)

    def add_parameter(self, name, start, description, unit=None, kind="Real", tunable=False):
        """Parameter: ``fixed`` (set before initialisation) or ``tunable`` (also between steps)."""
        return self._declare(kind, name, Fmi2Causality.parameter, "tunable" if tunable else "fixed",
                             description, unit, start, initial=Fmi2Initial.exact)

    # ------------------------------------------------------------ model description
    def to_xml(self, model_options=dict()) -> Element:
        root = super().to_xml(model_options)
        # units: a UnitDefinitions block right after CoSimulation, and unit="..." on each Real
        units = sorted(set(self._units.values()))
        if units:
            ud = Element("UnitDefinitions")
            for u in units:
                SubElement(ud, "Unit", attrib={"name": u})
            children = list(root)
            pos = next(i for i, c in enumerate(children) if c.tag == "CoSimulation") + 1
            root.insert(pos, ud)
        for sv in root.find("ModelVariables"):
            name = sv.get("name")
            if name in self._units:
                real = sv.find("Real")
                if real is not None:
                    real.set("unit", self._units[name])
        # InitialUnknowns: every output (all have initial="calculated")
        ms = root.find("ModelStructure")
        outputs = ms.find("Outputs")
        if outputs is not None and ms.find("InitialUnknowns") is None:
            iu = SubElement(ms, "InitialUnknowns")
            for u in outputs:
                SubElement(iu, "Unknown", attrib={"index": u.get("index")})
        return root

    # ------------------------------------------------------------ fast value access
    #: attribute names whose assignment must go through ``__setattr__`` (e.g. tunable parameters
    #: a model watches); every other variable is read and written straight in ``__dict__``
    watched: frozenset = frozenset()

    def _names(self, vrs):
        key = tuple(vrs)
        entry = self._name_cache.get(key)
        if entry is None:
            names = [self._names_by_vr[v] for v in key]
            entry = self._name_cache[key] = (names, not (self.watched & set(names)))
        return entry

    def get_real(self, vrs):
        d = self.__dict__
        return [d[n] for n in self._names(vrs)[0]]

    def set_real(self, vrs, values):
        names, plain = self._names(vrs)
        if plain:
            d = self.__dict__
            for n, v in zip(names, values):
                d[n] = v
        else:
            s = self.__setattr__
            for n, v in zip(names, values):
                s(n, v)

    # ------------------------------------------------------------ state
    def core_state(self) -> dict:
        """Internal state beyond the registered variables (override)."""
        return {}

    def set_core_state(self, state: dict):
        """Restore :meth:`core_state` (override)."""

    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["__core__"] = self.core_state()
        state["__log_seen__"] = dict(self._log_seen)
        return state

    @staticmethod
    def _fmu_state_from_bytes(state: bytes):
        import json
        try:
            out = json.loads(bytes(state).decode("utf-8"))
            if not isinstance(out, dict):
                raise ValueError("not a state object")
            return out
        except Exception as e:
            return {"__invalid__": f"{type(e).__name__}: {e}"}

    def _set_fmu_state(self, state):
        if not isinstance(state, dict) or "__invalid__" in state:
            why = state.get("__invalid__") if isinstance(state, dict) else type(state).__name__
            self.log(f"refused an invalid FMU state ({why}); the current state is kept", Fmi2Status.error)
            return
        saved = self._get_fmu_state()
        try:
            self._restore(state)
        except Exception as e:
            self._restore(saved)
            self.log(f"refused an FMU state that does not fit this model ({e!r}); the current state is kept",
                     Fmi2Status.error)

    def _restore(self, state):
        state = dict(state)
        core = state.pop("__core__", None)
        seen = state.pop("__log_seen__", None)
        super()._set_fmu_state(state)
        if core is not None:
            self.set_core_state(core)
        if seen is not None:
            self._log_seen = dict(seen)

    # ------------------------------------------------------------ logging
    def log_once(self, kind: str, msg: str, status=Fmi2Status.warning):
        """Log ``msg`` the first time ``kind`` happens; later ones are only counted."""
        n = self._log_seen.get(kind, 0)
        self._log_seen[kind] = n + 1
        if n == 0:
            self.log(f"{msg} (logged once; further occurrences are counted)", status)

    def log_counts(self):
        for kind, n in sorted(self._log_seen.items()):
            if n > 1:
                self.log(f"{kind}: {n} occurrences in total", Fmi2Status.ok)

    def terminate(self):
        self.log_counts()

    # ------------------------------------------------------------ life cycle (never raises)
    _failed = None

    def initialise_model(self):
        """Check the parameters and build the model (override); may call :meth:`fail`."""

    def step_model(self, current_time, step_size) -> bool:  # pragma: no cover - abstract
        raise NotImplementedError

    def on_failure(self):
        """Hook: set outputs that signal a failed initialisation (override)."""

    def exit_initialization_mode(self):
        try:
            self.initialise_model()
            self._failed = None
        except ParameterError as e:
            self._failed = str(e)
            self.on_failure()
        except Exception as e:  # an unexpected failure is reported the same way
            self._failed = f"initialisation failed: {e!r}"
            self.log(self._failed, Fmi2Status.error)
            self.on_failure()

    def do_step(self, current_time, step_size):
        if self._failed is not None:
            self.log_once("not_initialised", f"not computing: {self._failed}", Fmi2Status.error)
            return False
        try:
            return self.step_model(current_time, step_size)
        except Exception as e:
            self.log_once("internal", f"t={current_time}: internal error {e!r}; outputs held", Fmi2Status.error)
            return False

    # ------------------------------------------------------------ parameter checks
    def fail(self, name: str, msg: str):
        """Reject a parameter: log it (status error) and stop initialisation."""
        text = f"parameter {name}: {msg}"
        self.log(text, Fmi2Status.error)
        raise ParameterError(text)

    def check_finite(self, name, positive=False, nonneg=False):
        v = getattr(self, name)
        if not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(name, f"must be a finite number, got {v!r}")
        if positive and not v > 0:
            self.fail(name, f"must be positive, got {v!r}")
        if nonneg and v < 0:
            self.fail(name, f"must not be negative, got {v!r}")
        return float(v)
