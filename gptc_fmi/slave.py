"""Base class of the project's pythonfmu slaves.

Adds what pythonfmu 0.7 leaves out of modelDescription.xml:
- a ``unit`` on every Real variable and the matching ``<UnitDefinitions>``;
- ``initial="exact"`` start values on outputs (so ``fmpy validate`` accepts the FMU);
- ``dependencies=""`` on every output in ``<ModelStructure>``: the outputs change only in
  fmi2DoStep (and at fmi2ExitInitializationMode), never in response to fmi2SetReal, so no output
  depends directly on a current input.  Without this, hosts assume full feedthrough and report
  algebraic loops.
"""

from __future__ import annotations

import math
from typing import Callable, Dict, Optional
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

# FMI 2.0 BaseUnit exponents (kg, m, s, A, K, mol, cd, rad) of every unit the FMUs use.
_UNITS: Dict[str, Dict[str, int]] = {
    "1": {},
    "s": {"s": 1},
    "1/s": {"s": -1},
    "1/s2": {"s": -2},
    "1/s3": {"s": -3},
    "1/s4": {"s": -4},
    "1/s5": {"s": -5},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "rad/s3": {"rad": 1, "s": -3},
    "m": {"m": 1},
    "m2": {"m": 2},
    "kg.m2": {"kg": 1, "m": 2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m/s": {"kg": 1, "m": 2, "s": -3},
}


def chain_unit(i: int) -> str:
    """Unit of the chain state x_i = d^(i-1) x1 / dt^(i-1) when x1 is dimensionless."""
    return "1" if i == 1 else "1/s" if i == 2 else f"1/s{i - 1}"


class UnitReal(Real):
    """A pythonfmu Real that writes its unit into the XML."""

    def __init__(self, name: str, unit: str, **kwargs):
        if unit not in _UNITS:
            raise ValueError(f"unit {unit!r} of {name} is not in the unit table")
        super().__init__(name, **kwargs)
        self.unit = unit

    def to_xml(self) -> Element:
        node = super().to_xml()
        node.find("Real").set("unit", self.unit)
        return node


class GptcSlave(Fmi2Slave):
    """pythonfmu slave with unit-annotated variables and exact output start values.

    Subclasses implement :meth:`initialize` (build the core model from the parameters) and
    :meth:`step`.  No Python exception may cross into pythonfmu: it turns one into fmi2Fatal and
    leaves the interpreter in a state where the host process later crashes in garbage
    collection (measured with pythonfmu 0.7).  So an exception is logged with status Error
    and the step returns False (fmi2Discard, with the message in the log); a failure while
    initialising is logged at fmi2ExitInitializationMode and makes every later step fail the
    same way.
    """

    author = "gptc project"
    license = "MIT"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._failure: Optional[str] = None
        self._in_init = False  # between fmi2EnterInitializationMode and ...Exit...

    def initialize(self) -> None:
        """Build the core model from the parameters (at fmi2ExitInitializationMode)."""

    def step(self, current_time: float, step_size: float) -> None:
        raise NotImplementedError

    def enter_initialization_mode(self):
        self._in_init = True

    def exit_initialization_mode(self):
        self._in_init = False
        try:
            self.initialize()
        except Exception as exc:
            self._fail(exc)

    def _initial_outputs(self) -> None:
        """In initialisation mode the outputs report what the values set so far give (a plant's
        x_i = x_i_0, its d(t0)): FMI 2.0 lets a host read them there, and some hosts copy their
        connections only then (fmpy's container FMU).  The model is built again, quietly, on
        every read there (a few reads per instance); a failure is reported at
        fmi2ExitInitializationMode, where the model is built with the final values."""
        try:
            self.initialize()
        except Exception:
            pass

    def do_step(self, current_time, step_size):
        if self._failure is not None:
            self.log(self._failure, Fmi2Status.error)
            return False
        try:
            self.step(current_time, step_size)
        except Exception as exc:
            self._fail(exc)
            return False
        return True

    # -- fast value access (pythonfmu's get_real/set_real check each variable's class: ~40 % of
    #    the adapter's cost per step in the aircraft loop, measured with cProfile) -------------
    def _accessors(self):
        if getattr(self, "_real_get", None) is None:
            reals = {vr: v for vr, v in self.vars.items() if isinstance(v, Real)}
            self._real_get = {vr: v.getter for vr, v in reals.items()}
            self._real_set = {vr: v.setter for vr, v in reals.items() if v.setter is not None}
        return self._real_get, self._real_set

    def get_real(self, vrs):
        getters = self._accessors()[0]
        if self._in_init:
            self._initial_outputs()
        try:
            return [float(getters[vr]()) for vr in vrs]
        except KeyError as exc:
            raise TypeError(f"Variable with valueReference={exc.args[0]} is not of type Real!")

    def set_real(self, vrs, values):
        setters = self._accessors()[1]
        try:
            for vr, value in zip(vrs, values):
                setters[vr](value)
        except KeyError as exc:
            raise TypeError(f"Variable with valueReference={exc.args[0]} is not a settable Real!")

    # -- FMU state (fmi2GetFMUstate / SetFMUstate / Serialize): pythonfmu saves only the
    #    registered variables; the internal state of the core model goes along -------------
    def internal_state(self) -> dict:
        """JSON-serialisable internal state beyond the registered variables (subclasses)."""
        return {}

    def restore_internal(self, state: dict) -> None:
        """Inverse of :meth:`internal_state` (subclasses)."""

    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["__gptc_internal__"] = {"failure": self._failure, **self.internal_state()}
        return state

    def _set_fmu_state(self, state):
        state = dict(state)
        internal = dict(state.pop("__gptc_internal__", {}))
        super()._set_fmu_state(state)
        self._failure = internal.pop("failure", None)
        self.restore_internal(internal)

    def _fail(self, exc: Exception) -> None:
        self._failure = f"{type(exc).__name__}: {exc}"
        self.log(self._failure, Fmi2Status.error)

    # -- declaration helpers ------------------------------------------------------------
    def parameter(self, name: str, start: float, unit: str, description: str) -> None:
        setattr(self, name, float(start))
        self.register_variable(UnitReal(
            name, unit, start=float(start), description=description,
            causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
            initial=Fmi2Initial.exact))

    def int_parameter(self, name: str, start: int, description: str) -> None:
        setattr(self, name, int(start))
        self.register_variable(Integer(
            name, start=int(start), description=description,
            causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
            initial=Fmi2Initial.exact))

    def input(self, name: str, start: float, unit: str, description: str) -> None:
        setattr(self, name, float(start))
        self.register_variable(UnitReal(
            name, unit, start=float(start), description=description,
            causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))

    def output(self, name: str, start: float, unit: str, description: str,
               getter: Optional[Callable[[], float]] = None) -> None:
        if getter is None:
            setattr(self, name, float(start))
        self.register_variable(UnitReal(
            name, unit, start=float(start), description=description,
            causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
            initial=Fmi2Initial.exact, getter=getter))

    # -- checks shared by the blocks --------------------------------------------------------
    def finite_inputs(self, *names: str) -> None:
        """Raise ValueError naming the first input that is NaN or infinite."""
        for name in names:
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"input {name} is not finite: {value!r}")

    # -- modelDescription.xml -------------------------------------------------------------
    def to_xml(self, model_options: Dict[str, str] = dict()) -> Element:
        root = super().to_xml(model_options)
        used = sorted({v.unit for v in self.vars.values() if isinstance(v, UnitReal)})
        units = Element("UnitDefinitions")
        for name in used:
            unit = SubElement(units, "Unit", {"name": name})
            SubElement(unit, "BaseUnit", {k: str(e) for k, e in _UNITS[name].items()})
        position = list(root).index(root.find("CoSimulation")) + 1
        root.insert(position, units)
        outputs = root.find("ModelStructure/Outputs")
        if outputs is not None:
            for unknown in outputs:
                unknown.set("dependencies", "")
        return root
