"""Base class of the project's pythonfmu slaves.

Adds what pythonfmu 0.7 leaves out of modelDescription.xml:
- a ``unit`` on every Real variable whose unit the block knows statically, and the matching
  ``<UnitDefinitions>``; a variable whose unit depends on a parameter or on what the block is
  connected to (a chain quantity of order n, a controller's chain units) declares none and
  states its unit in its description (README, Modelling choices: units);
- which inputs the block uses (VendorAnnotations tool :data:`INPUTS_TOOL`, read by
  master/inputs.py): an input used only for some values of an Integer parameter, or one whose
  start value is a default the block is meant to run with;
- ``initial="exact"`` start values on outputs (so ``fmpy validate`` accepts the FMU);
- ``dependencies=""`` on every output in ``<ModelStructure>``: the outputs change only in
  fmi2DoStep (and at fmi2ExitInitializationMode), never in response to fmi2SetReal, so no output
  depends directly on a current input.  Without this, hosts assume full feedthrough and report
  algebraic loops.

And what pythonfmu cannot see: all pythonfmu FMUs in one process share one interpreter and one
``sys.modules``, so an instance of this FMU whose modules (its script, ``gptc``, ``gptc_fmi``)
were imported first from *another* FMU of a different build would silently run that FMU's code.
At instantiation :func:`module_clash` compares the digests the build recorded for this FMU
(``resources/gptc_build_info.json``, field ``modules_sha256``) with those of the FMU the loaded
modules came from (or, for modules loaded from elsewhere, the digest of their files); a clash is
logged as an Error naming both FMUs and the module, and the instance refuses to initialise
(fmi2ExitInitializationMode and every step return fmi2Error).
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from pathlib import Path
from typing import Callable, Dict, Optional
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

_isfinite = math.isfinite

#: VendorAnnotations tool under which a block declares its timing parameters: each
#: ``<Delay kind="computation" parameter=P sample=S output=O/>`` (P = steps between the sample
#: read on input S and the step from which output O acts on S's source) or
#: ``<Delay kind="input" parameter=P input=I sample=S/>`` (P = steps between reading input I
#: and the step it acts over on S's source); master/timing_rules.py derives P from its stepping.
TIMING_TOOL = "org.gptc.timing"

#: VendorAnnotations tool under which a block declares how it uses its inputs: in its one
#: ``<Inputs>`` element, each ``<Input name=I parameter=P minimum=K/>`` (input I is used only when the Integer parameter P
#: is >= K) or ``<Input name=I optional="true"/>`` (I's start value is a default the block runs
#: with, e.g. a constant reference); an input not named is used and needs a value.
INPUTS_TOOL = "org.gptc.inputs"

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


BUILD_INFO = "gptc_build_info.json"  # in the FMU's resources (written by gptc build)
_DIGESTS: Dict[str, str] = {}  # module file or folder -> its digest, computed from the files


def module_digest(path: Path) -> str:
    """SHA-256 of a module's source at ``path``, as gptc build records it: a package
    folder's *.py files (relative name, NUL, content, NUL, in sorted order), or a single file's
    bytes."""
    if path.is_dir():
        return hashlib.sha256(b"".join(
            f.relative_to(path).as_posix().encode() + b"\0" + f.read_bytes() + b"\0"
            for f in sorted(path.rglob("*.py")) if "__pycache__" not in f.parts)).hexdigest()
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _build_info(resources: Path) -> dict:
    try:
        return json.loads((resources / BUILD_INFO).read_text())
    except (OSError, ValueError):
        return {}


def _origin(module) -> Optional[Path]:
    """The file or package folder a loaded module came from."""
    file = getattr(module, "__file__", None)
    if not file:
        return None
    path = Path(file).resolve()
    return path.parent if path.name == "__init__.py" else path


def module_clash(resources: Optional[str], instance_name: str = "") -> Optional[str]:
    """The Error message when a module this FMU brings (by its build info) is loaded in this
    process from an FMU of another build (see the module docstring), else None.

    resources: this FMU's resources folder (pythonfmu's ``resources``); instance_name: for the
    message."""
    if not resources:
        return None
    own = Path(resources).resolve()
    info = _build_info(own)
    mine = info.get("modules_sha256") or {}
    for name, digest in mine.items():
        loaded = sys.modules.get(name)
        origin = _origin(loaded) if loaded is not None else None
        if origin is None or origin.parent == own:
            continue  # not loaded yet, or from this very FMU
        other = _build_info(origin.parent)
        theirs = (other.get("modules_sha256") or {}).get(name)
        if theirs is None:  # loaded from a folder that is not an FMU's: digest the files
            theirs = _DIGESTS.get(str(origin))
            if theirs is None:
                try:
                    theirs = _DIGESTS[str(origin)] = module_digest(origin)
                except OSError:
                    continue
        if theirs != digest:
            first = other.get("block") or "another FMU"
            return (f"module clash: instance {instance_name!r} of {info.get('block', 'this FMU')} "
                    f"({own}) brings Python module {name!r} in another version than the one "
                    f"this process imported first, from {first} ({origin.parent}): pythonfmu "
                    f"FMUs share one sys.modules, so this instance would run that FMU's code; "
                    f"run the two FMUs in separate processes or rebuild them from one source "
                    f"tree")
    return None


_INTERNAL = "__gptc_internal__"  # the FMU state's entry beyond the variables


def _plain_like(value):
    """A reference for :func:`_same_shape` that admits ``value`` if it is a finite number, a
    text or a list of such (the entries of a delay line, the names of the limited servos)."""
    if isinstance(value, (list, tuple)):
        return [_plain_like(v) for v in value]
    return "" if isinstance(value, str) else 0.0


def _same_shape(reference, value, where: str) -> None:
    """Raise ValueError unless ``value`` has the shape of ``reference`` (an internal state of
    the built model): the same dict keys, lists whose entries are like the reference's first,
    numbers (finite, not booleans, or None: a value not known yet) where it has numbers or None,
    booleans and strings where it has them.  The lengths of lists are checked by the blocks'
    restore_internal."""
    def bad(what):
        raise ValueError(f"not an FMU state of this block: {where} {what}")

    if isinstance(reference, dict):
        if not isinstance(value, dict) or set(value) != set(reference):
            bad(f"has entries {sorted(value) if isinstance(value, dict) else value!r}")
        for k in reference:
            _same_shape(reference[k], value[k], f"{where}.{k}")
    elif isinstance(reference, (list, tuple)):
        # (lengths are the blocks' to check: a delay line fills up; entries like the first)
        if not isinstance(value, (list, tuple)):
            bad("is not a list")
        for i, v in enumerate(value):
            _same_shape(reference[0] if reference else _plain_like(v), v, f"{where}[{i}]")
    elif isinstance(reference, bool):
        if not isinstance(value, bool):
            bad(f"= {value!r} is not a boolean")
    elif isinstance(reference, (int, float)) or reference is None:
        if value is None:  # (a value not known yet: an interval before the first sample)
            return
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            bad(f"= {value!r} is not a finite number")
    elif isinstance(reference, str):
        if not isinstance(value, str):
            bad(f"= {value!r} is not text")


def chain_unit(i: int) -> str:
    """Unit of the chain state x_i = d^(i-1) x1 / dt^(i-1) when x1 is dimensionless."""
    return "1" if i == 1 else "1/s" if i == 2 else f"1/s{i - 1}"


class UnitReal(Real):
    """A pythonfmu Real that writes its unit into the XML: ``name`` and the other keywords are
    pythonfmu's Real's, ``unit`` one of the units in the table above (those the FMUs use), or
    None: no unit declared (it depends on the parameters or the connections)."""

    def __init__(self, name: str, unit: Optional[str], **kwargs):
        if unit is not None and unit not in _UNITS:
            raise ValueError(f"unit {unit!r} of {name} is not in the unit table")
        super().__init__(name, **kwargs)
        self.unit = unit

    def to_xml(self) -> Element:
        """pythonfmu's ScalarVariable element, with the unit on its Real."""
        node = super().to_xml()
        if self.unit is not None:
            node.find("Real").set("unit", self.unit)
        return node


class GptcSlave(Fmi2Slave):
    """pythonfmu slave with unit-annotated variables and exact output start values.

    Subclasses implement :meth:`initialize` (build the core model from the parameters) and
    :meth:`step`.  The FMU's front library (fmu_front/) checks every call before it reaches the
    slave (the FMI 2.0 state machine, value references and their types, what may be set when)
    and turns an exception into fmi2Error with its message.  The slave reports the failures of
    the model itself by logging them with status Error, which the front library returns as
    fmi2Error: a module clash at fmi2Instantiate (which then returns NULL), a failure while
    initialising at fmi2ExitInitializationMode, an exception in a step at fmi2DoStep (do_step
    returns False), a non-finite input at fmi2SetReal, a non-finite value read at fmi2GetReal.

    FMU state: the registered variables, the start time and time reached, whether the model is
    built and, if so, the internal state of the model (:meth:`internal_state`).  Restoring one
    (:meth:`_set_fmu_state`) is all or nothing: a state that is not one of this block (another
    block's variables, values of the wrong type or shape) raises ValueError and leaves the
    instance as it was.
    """

    author = "gptc project"
    license = "MIT"
    #: timing rules written into modelDescription.xml for masters (see :data:`TIMING_TOOL`)
    timing: tuple = ()

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._in_init = False     # between fmi2EnterInitializationMode and ...Exit...
        self.initialized = False  # the model is built (fmi2ExitInitializationMode succeeded)
        self._built_for: tuple = ()  # the parameter values it was built with
        self.t0 = 0.0     # the start time (fmi2SetupExperiment)
        self._time = 0.0  # the current communication point (for messages)
        try:
            clash = module_clash(self.resources, self.instance_name)
        except Exception as exc:
            clash = f"module check failed: {type(exc).__name__}: {exc}"
        if clash:
            self.log(clash, Fmi2Status.error)

    def initialize(self) -> None:
        """Build the core model from the parameters (at fmi2ExitInitializationMode)."""

    def step(self, current_time: float, step_size: float) -> None:
        """One communication step from ``current_time`` over ``step_size`` (s), the inputs set
        (subclasses; called by :meth:`do_step`, which logs an exception as Error)."""
        raise NotImplementedError

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        """fmi2SetupExperiment (pythonfmu's Fmi2Slave.setup_experiment): the start time."""
        self.t0 = self._time = float(start_time)

    def enter_initialization_mode(self):
        """fmi2EnterInitializationMode (pythonfmu's Fmi2Slave.enter_initialization_mode)."""
        self._in_init = True

    def exit_initialization_mode(self):
        """fmi2ExitInitializationMode (pythonfmu's Fmi2Slave.exit_initialization_mode):
        :meth:`initialize`, or its exception logged as Error."""
        self._in_init = False
        try:
            self.initialize()
        except Exception as exc:
            self._fail(exc)
            return
        self.initialized = True
        self._built_for = self._parameter_values()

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
        """fmi2DoStep (pythonfmu's Fmi2Slave.do_step): :meth:`step`; False (its exception
        logged as Error) when it failed."""
        try:
            self.step(current_time, step_size)
        except Exception as exc:
            self._fail(exc)
            return False
        self._time = current_time + step_size
        return True

    # -- fast value access (pythonfmu's get_real/set_real check each variable's class: ~40 % of
    #    the adapter's cost per step in the aircraft loop, measured with cProfile); the front
    #    library has checked that every value reference is a Real that may be set now --------
    def _accessors(self):
        if getattr(self, "_real_get", None) is None:
            reals = {vr: v for vr, v in self.vars.items() if isinstance(v, Real)}
            self._real_get = {vr: v.getter for vr, v in reals.items()}
            self._real_set = {vr: v.setter for vr, v in reals.items() if v.setter is not None}
        return self._real_get, self._real_set

    def get_real(self, vrs):
        """fmi2GetReal (pythonfmu's Fmi2Slave.get_real) through the value-reference table."""
        getters = self._accessors()[0]
        if self._in_init:
            self._initial_outputs()
        values = [float(getters[vr]()) for vr in vrs]
        if not _isfinite(sum(values)):  # fast path (a sum overflowing is checked one by one)
            self._not_finite_read(vrs, values)
        return values

    def set_real(self, vrs, values):
        """fmi2SetReal (pythonfmu's Fmi2Slave.set_real) through the value-reference table."""
        setters = self._accessors()[1]
        for vr, value in zip(vrs, values):
            setters[vr](value)
        if not _isfinite(sum(values)):
            self._not_finite_set(vrs, values)

    def _not_finite_read(self, vrs, values) -> None:
        """fmi2GetReal of a NaN or infinite value: an Error naming the first such variable (so the
        call returns fmi2Error, never OK with NaN)."""
        bad = [(self.vars[vr], v) for vr, v in zip(vrs, values) if not _isfinite(v)]
        if not bad:
            return
        var, value = bad[0]
        more = f" (also {', '.join(v.name for v, _ in bad[1:])})" if len(bad) > 1 else ""
        self.log(f"{var.causality.name} {var.name} is {value!r} at t = {self._time:.6g}{more}: "
                 f"not finite, the simulation diverged", Fmi2Status.error)

    def _not_finite_set(self, vrs, values) -> None:
        """fmi2SetReal of a NaN or infinite input: an Error naming it.  (Parameters are checked
        at initialisation.)"""
        for vr, value in zip(vrs, values):
            var = self.vars[vr]
            if not _isfinite(value) and var.causality == Fmi2Causality.input:
                self.log(f"input {var.name} is not finite: {value!r}", Fmi2Status.error)
                return

    # -- FMU state (fmi2GetFMUstate / SetFMUstate / Serialize): pythonfmu saves only the
    #    registered variables; the internal state of the core model goes along -------------
    def internal_state(self) -> dict:
        """JSON-serialisable internal state of the built model beyond the registered variables
        (subclasses; called only when the model is built)."""
        return {}

    def restore_internal(self, state: dict) -> None:
        """Inverse of :meth:`internal_state`: ``state`` is the dict it returned (subclasses;
        the model is built, from the restored parameters, before this is called)."""

    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state[_INTERNAL] = {"initialized": self.initialized, "in_init": self._in_init,
                            "t0": self.t0, "time": self._time,
                            "model": self.internal_state() if self.initialized else None}
        return state

    def _set_fmu_state(self, state):
        backup = self._get_fmu_state()
        try:
            self._restore(state)
        except Exception:
            self._restore(backup)
            raise

    def _restore(self, state) -> None:
        if not isinstance(state, dict) or not isinstance(state.get(_INTERNAL), dict):
            raise ValueError("not an FMU state of this block (no internal state)")
        by_name = {v.name: v for v in self.vars.values()}
        unknown = sorted(set(state) - set(by_name) - {_INTERNAL})
        if unknown:
            raise ValueError(f"not an FMU state of this block: it has variable(s) "
                             f"{', '.join(unknown[:5])} that {type(self).__name__} does not")
        internal = state[_INTERNAL]
        if set(internal) != {"initialized", "in_init", "t0", "time", "model"}:
            raise ValueError(f"not an FMU state of this block: internal entries "
                             f"{sorted(internal)}")

        def set_variables():
            for name, value in state.items():
                var = by_name.get(name)
                if var is not None and var.setter is not None:
                    var.setter(value)

        set_variables()
        self.t0, self._time = float(internal["t0"]), float(internal["time"])
        self._in_init = bool(internal["in_init"])
        built = self.initialized and self._built_for == self._parameter_values()
        self.initialized = bool(internal["initialized"])
        if self.initialized:
            if not built:  # the model of the restored parameters (it publishes its outputs)
                self.initialize()
                self._built_for = self._parameter_values()
                set_variables()
            _same_shape(self.internal_state(), internal["model"], "model")
            self.restore_internal(internal["model"])

    def _parameter_values(self) -> tuple:
        """The values of the parameters, which the built model depends on."""
        return tuple(v.getter() for v in self.vars.values()
                     if v.causality == Fmi2Causality.parameter)

    def _fail(self, exc: Exception) -> None:
        self.log(f"{type(exc).__name__}: {exc}", Fmi2Status.error)

    # -- declaration helpers ------------------------------------------------------------
    def parameter(self, name: str, start: float, unit: Optional[str], description: str) -> None:
        """Register the fixed Real parameter ``name`` (an attribute) with its ``start`` value,
        ``unit`` (None: none declared) and ``description``."""
        setattr(self, name, float(start))
        self.register_variable(UnitReal(
            name, unit, start=float(start), description=description,
            causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
            initial=Fmi2Initial.exact))

    def int_parameter(self, name: str, start: int, description: str) -> None:
        """Register the fixed Integer parameter ``name`` (an attribute) with its ``start`` value
        and ``description``."""
        setattr(self, name, int(start))
        self.register_variable(Integer(
            name, start=int(start), description=description,
            causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
            initial=Fmi2Initial.exact))

    def input(self, name: str, start: float, unit: Optional[str], description: str,
              used_from: Optional[tuple] = None, optional: bool = False) -> None:
        """Register the continuous Real input ``name`` (an attribute) with its ``start`` value,
        ``unit`` (None: none declared) and ``description``; ``used_from``: (P, K) when the
        block uses the input only if its Integer parameter P is >= K (None: always);
        ``optional``: its start value is a default the block runs with (both written under
        :data:`INPUTS_TOOL`)."""
        if used_from is not None or optional:
            rule = {"name": name}
            if used_from is not None:
                rule.update(parameter=used_from[0], minimum=str(int(used_from[1])))
            if optional:
                rule["optional"] = "true"
            self.input_rules = getattr(self, "input_rules", []) + [rule]
        setattr(self, name, float(start))
        self.register_variable(UnitReal(
            name, unit, start=float(start), description=description,
            causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))

    def output(self, name: str, start: float, unit: Optional[str], description: str,
               getter: Optional[Callable[[], float]] = None) -> None:
        """Register the continuous Real output ``name`` with its exact ``start`` value, ``unit``
        (None: none declared) and ``description``; ``getter``: the function that reads it (None:
        the attribute)."""
        if getter is None:
            setattr(self, name, float(start))
        self.register_variable(UnitReal(
            name, unit, start=float(start), description=description,
            causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
            initial=Fmi2Initial.exact, getter=getter))

    # -- checks shared by the blocks --------------------------------------------------------
    def finite_inputs(self, *names: str) -> None:
        """Raise ValueError naming the first input of ``names`` (attributes) that is NaN or
        infinite."""
        for name in names:
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"input {name} is not finite: {value!r}")

    # -- modelDescription.xml -------------------------------------------------------------
    def to_xml(self, model_options: Dict[str, str] = dict()) -> Element:
        """pythonfmu's modelDescription.xml (``model_options`` passed on) with the additions of
        the module docstring: units, output dependencies and the timing annotations."""
        root = super().to_xml(model_options)
        used = sorted({v.unit for v in self.vars.values()
                       if isinstance(v, UnitReal) and v.unit is not None})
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
        input_rules = getattr(self, "input_rules", [])
        if self.timing or input_rules:
            annotations = Element("VendorAnnotations")
            if self.timing:
                tool = SubElement(annotations, "Tool", {"name": TIMING_TOOL})
                for rule in self.timing:
                    SubElement(tool, "Delay", rule)
            if input_rules:  # (the schema allows a Tool one child element: a list of them)
                tool = SubElement(SubElement(annotations, "Tool", {"name": INPUTS_TOOL}),
                                  "Inputs")
                for rule in input_rules:
                    SubElement(tool, "Input", rule)
            root.insert(list(root).index(root.find("ModelVariables")), annotations)
        return root
