"""The FMI-version-neutral layer of the project's Python blocks.

A block (``gptc_fmi/chain_plant.py``, ...) subclasses :class:`Block`: it declares its variables
once with :meth:`Block.parameter`, :meth:`Block.int_parameter`, :meth:`Block.input`,
:meth:`Block.output`, the structural parameter :meth:`Block.structural` (the chain order n) and
the chain arrays :meth:`Block.chain` (N_MAX values each, of which the first n are used), and
implements :meth:`Block.initialize`, :meth:`Block.step` and its internal state on plain
attributes (a chain array is a list: :meth:`Block.first_n`).  What the standards spell
differently is an adapter's:

- FMI 2.0 (:mod:`gptc_fmi.slave`, pythonfmu): a chain array ``x`` of template ``x{i}`` is the
  ScalarVariables x1..x5, n an Integer parameter;
- FMI 3.0 (:mod:`gptc_fmi.slave3`, pythonfmu3): it is one Float64 array ``x`` with
  ``<Dimension valueReference=`` n ``/>``, n a UInt64 structural parameter.

Both adapters write the same units (:data:`UNITS`) and the same vendor annotations
(:meth:`Block.annotation_content`: :data:`TIMING_TOOL`, :data:`INPUTS_TOOL`), save the same FMU
state (the variables, the times, the model's :meth:`Block.internal_state`) and run the module
clash check (:func:`module_clash`): all pythonfmu and pythonfmu3 FMUs in one process share one
interpreter and one ``sys.modules``, so an instance of this FMU whose modules (its script,
``gptc``, ``gptc_fmi``) were imported first from *another* FMU of a different build would
silently run that FMU's code.  At instantiation the digests the build recorded for this FMU
(``resources/gptc_build_info.json``, field ``modules_sha256``) are compared with those of the FMU
the loaded modules came from (or, for modules loaded from elsewhere, the digest of their files); a
clash is logged as an Error naming both FMUs and the module, and the instance refuses to
initialise.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from pathlib import Path
from typing import Callable, Dict, NamedTuple, Optional
from xml.etree.ElementTree import Element, SubElement

#: the largest chain order of the chain blocks: a chain array holds N_MAX values
N_MAX = 5

#: Vendor annotation under which a block declares its timing parameters: each
#: ``<Delay kind="computation" parameter=P sample=S output=O/>`` (P = steps between the sample
#: read on input S and the step from which output O acts on S's source) or
#: ``<Delay kind="input" parameter=P input=I sample=S/>`` (P = steps between reading input I
#: and the step it acts over on S's source); master/timing_rules.py derives P from its stepping.
#: (FMI 2.0: a VendorAnnotations Tool of this name; FMI 3.0: an Annotation of this type.)
TIMING_TOOL = "org.gptc.timing"

#: Vendor annotation under which a block declares how it uses its inputs: in its one
#: ``<Inputs>`` element, each ``<Input name=I parameter=P minimum=K/>`` (input I is used only when the Integer parameter P
#: is >= K) or ``<Input name=I optional="true"/>`` (I's start value is a default the block runs
#: with, e.g. a constant reference); an input not named is used and needs a value.
INPUTS_TOOL = "org.gptc.inputs"

#: BaseUnit exponents (kg, m, s, A, K, mol, cd, rad) of every unit the FMUs use.
UNITS: Dict[str, Dict[str, int]] = {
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


def unit_definitions(names, display: Dict[str, tuple] = {}) -> Element:
    """The ``<UnitDefinitions>`` element (the same in FMI 2.0 and 3.0) of the unit ``names``
    (keys of :data:`UNITS`), sorted; ``display``: {unit: (display unit name, factor)} of the
    units that get a ``<DisplayUnit>``."""
    units = Element("UnitDefinitions")
    for name in sorted(names):
        unit = SubElement(units, "Unit", {"name": name})
        SubElement(unit, "BaseUnit", {k: str(e) for k, e in UNITS[name].items()})
        if name in display:
            SubElement(unit, "DisplayUnit", {"name": display[name][0],
                                             "factor": repr(display[name][1])})
    return units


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


class Experiment(NamedTuple):
    """A block's DefaultExperiment (either standard's): start_time, stop_time and step_size in
    s, tolerance (None: none)."""

    start_time: float
    stop_time: float
    step_size: float
    tolerance: Optional[float] = None


class Chain:
    """A declared chain array (:meth:`Block.chain`): ``kind`` "parameter", "input" or
    "output"; ``name`` the array's (FMI 3.0) name, ``template`` the FMI 2.0 name of element i
    (``name`` is ``template`` without "{i}"); ``starts`` the N_MAX start values; ``unit(i)``
    element i's unit (None: none declared); ``description(i)`` element i's FMI 2.0
    description, ``summary`` the array's (FMI 3.0); ``used_from(i)``: (P, K) when the block uses
    input element i only if its Integer parameter P is >= K, else None (FMI 2.0; an FMI 3.0
    array has n elements, all used); ``optional``: the input's start values are defaults."""

    def __init__(self, kind: str, template: str, starts, unit: Callable, description: Callable,
                 summary: str, used_from: Optional[Callable] = None, optional: bool = False):
        self.kind, self.template, self.name = kind, template, template.replace("{i}", "")
        self.starts = [float(s) for s in starts]
        self.unit, self.description, self.summary = unit, description, summary
        self.used_from, self.optional = used_from, optional

    def element(self, i: int) -> str:
        """The FMI 2.0 name of element ``i`` (1-based)."""
        return self.template.format(i=i)


class Block:
    """The version-neutral part of every block (module docstring).

    Subclasses declare their variables in ``__init__`` (after ``super().__init__``) and
    implement :meth:`initialize` (build the core model from the parameters) and :meth:`step`.
    An adapter (GptcSlave, GptcSlave3) registers the declared variables (``_declare``,
    ``_declare_chain``, ``_declare_structural``), logs (``_error``, :meth:`warn`) and names
    chain elements (``_element_name``); it comes after the block and before the pythonfmu base
    in the method resolution order.

    FMU state: the registered variables, the start time and time reached, whether the model is
    built and, if so, the internal state of the model (:meth:`internal_state`).  Restoring one
    (``_set_fmu_state``) is all or nothing: a state that is not one of this block (another
    block's variables, values of the wrong type or shape) raises ValueError and leaves the
    instance as it was.
    """

    author = "gptc project"
    license = "MIT"
    #: timing rules written into modelDescription.xml for masters (see :data:`TIMING_TOOL`)
    timing: tuple = ()

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._in_init = False     # in initialisation mode
        self.initialized = False  # the model is built (exit initialisation mode succeeded)
        self._built_for: tuple = ()  # the parameter values it was built with
        self.t0 = 0.0     # the start time
        self._time = 0.0  # the current communication point (for messages)
        self.input_rules: list = []  # the INPUTS_TOOL rules
        self.chains: Dict[str, Chain] = {}  # the chain arrays by name
        try:
            self.clash = module_clash(self.resources, self.instance_name)
        except Exception as exc:
            self.clash = f"module check failed: {type(exc).__name__}: {exc}"
        if self.clash:
            self._error(self.clash)

    # -- what the block implements ---------------------------------------------------------
    def initialize(self) -> None:
        """Build the core model from the parameters (at exit initialisation mode)."""

    def step(self, current_time: float, step_size: float) -> None:
        """One communication step from ``current_time`` over ``step_size`` (s), the inputs set
        (subclasses; called by :meth:`stepped`, which logs an exception as Error)."""
        raise NotImplementedError

    def internal_state(self) -> dict:
        """JSON-serialisable internal state of the built model beyond the registered variables
        (subclasses; called only when the model is built)."""
        return {}

    def restore_internal(self, state: dict) -> None:
        """Inverse of :meth:`internal_state`: ``state`` is the dict it returned (subclasses;
        the model is built, from the restored parameters, before this is called)."""

    # -- declarations ------------------------------------------------------------------------
    def parameter(self, name: str, start: float, unit: Optional[str], description: str) -> None:
        """Declare the fixed Real parameter ``name`` (an attribute) with its ``start`` value,
        ``unit`` (None: none declared) and ``description``."""
        setattr(self, name, float(start))
        self._declare("parameter", name, float(start), unit, description)

    def int_parameter(self, name: str, start: int, description: str) -> None:
        """Declare the fixed Integer parameter ``name`` (an attribute) with its ``start`` value
        and ``description``."""
        setattr(self, name, int(start))
        self._declare("int_parameter", name, int(start), None, description)

    def structural(self, name: str, start: int, description: str) -> None:
        """Declare the chain order ``name`` (an attribute, 1..N_MAX, ``start`` its default, with
        its ``description``) that sizes the chain arrays: an Integer parameter in FMI 2.0, a
        UInt64 structural parameter in FMI 3.0.  Declared before the chains."""
        setattr(self, name, int(start))
        self._declare_structural(name, int(start), description)

    def input(self, name: str, start: float, unit: Optional[str], description: str,
              used_from: Optional[tuple] = None, optional: bool = False) -> None:
        """Declare the continuous Real input ``name`` (an attribute) with its ``start`` value,
        ``unit`` (None: none declared) and ``description``; ``used_from``: (P, K) when the
        block uses the input only if its Integer parameter P is >= K (None: always);
        ``optional``: its start value is a default the block runs with (both written under
        :data:`INPUTS_TOOL`)."""
        self.input_rule(name, used_from, optional)
        setattr(self, name, float(start))
        self._declare("input", name, float(start), unit, description)

    def input_rule(self, name: str, used_from: Optional[tuple], optional: bool) -> None:
        """Add the :data:`INPUTS_TOOL` rule of input ``name`` (``used_from``, ``optional``: as
        :meth:`input`'s), if it has one."""
        if used_from is not None or optional:
            rule = {"name": name}
            if used_from is not None:
                rule.update(parameter=used_from[0], minimum=str(int(used_from[1])))
            if optional:
                rule["optional"] = "true"
            self.input_rules.append(rule)

    def output(self, name: str, start: float, unit: Optional[str], description: str,
               getter: Optional[Callable[[], float]] = None) -> None:
        """Declare the continuous Real output ``name`` with its exact ``start`` value, ``unit``
        (None: none declared) and ``description``; ``getter``: the function that reads it (None:
        the attribute)."""
        if getter is None:
            setattr(self, name, float(start))
        self._declare("output", name, float(start), unit, description, getter)

    def chain(self, chain: Chain) -> None:
        """Declare the chain array ``chain`` (an attribute of its name: a list of N_MAX values,
        of which the first n are used, n the structural parameter)."""
        setattr(self, chain.name, list(chain.starts))
        self.chains[chain.name] = chain
        self._declare_chain(chain)

    def first_n(self, name: str) -> list:
        """The first n values (n the chain order) of the chain array ``name``."""
        return getattr(self, name)[:self.n]

    # -- the calls (the adapters' FMI functions end here) ---------------------------------
    def enter_initialization_mode(self):
        """Enter initialisation mode (pythonfmu's and pythonfmu3's call)."""
        self._in_init = True

    def exit_initialization_mode(self):
        """Exit initialisation mode (pythonfmu's and pythonfmu3's call): :meth:`initialize`,
        or its exception logged as Error."""
        self._in_init = False
        try:
            self.initialize()
        except Exception as exc:
            self._fail(exc)
            return
        self.initialized = True
        self._built_for = self._parameter_values()

    def initial_outputs(self) -> None:
        """In initialisation mode the outputs report what the values set so far give (a plant's
        x_i = x_i_0, its d(t0)): FMI lets a host read them there, and some hosts copy their
        connections only then (fmpy's container FMU).  The model is built again, quietly, on
        every read there (a few reads per instance); a failure is reported at
        exit initialisation mode, where the model is built with the final values."""
        try:
            self.initialize()
        except Exception:
            pass

    def stepped(self, current_time: float, step_size: float) -> bool:
        """:meth:`step` from ``current_time`` over ``step_size`` (s); False (its exception
        logged as Error) when it failed."""
        try:
            self.step(current_time, step_size)
        except Exception as exc:
            self._fail(exc)
            return False
        self._time = current_time + step_size
        return True

    def warn(self, message: str) -> None:
        """Log ``message`` as a Warning (the adapters)."""
        raise NotImplementedError

    def _fail(self, exc: Exception) -> None:
        self._error(f"{type(exc).__name__}: {exc}")

    # -- FMU state: pythonfmu(3) saves only the registered variables; the internal state of
    #    the core model goes along ---------------------------------------------------------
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
        return tuple(v.getter() for v in self.vars.values() if self._is_parameter(v))

    # -- checks shared by the blocks --------------------------------------------------------
    def finite_inputs(self, *names: str) -> None:
        """Raise ValueError naming the first input of ``names`` (attributes; a chain array's
        first n values) that is NaN or infinite."""
        for name in names:
            if name in self.chains:
                for i, value in enumerate(self.first_n(name), start=1):
                    if not math.isfinite(value):
                        raise ValueError(f"input {self._element_name(self.chains[name], i)} "
                                         f"is not finite: {value!r}")
                continue
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"input {name} is not finite: {value!r}")

    # -- modelDescription.xml ---------------------------------------------------------------
    def annotation_content(self) -> list:
        """[(annotation name, [its child elements])] of the vendor annotations
        (:data:`TIMING_TOOL`, :data:`INPUTS_TOOL`), with the adapter's names of chain
        elements (``_annotation_name``): the same content under either standard's wrapper."""
        content = []
        if self.timing:
            content.append((TIMING_TOOL, [Element("Delay", {
                k: self._annotation_name(v) if k in ("sample", "input", "output") else v
                for k, v in rule.items()}) for rule in self.timing]))
        if self.input_rules:  # (the schema allows a Tool one child element: a list of them)
            inputs = Element("Inputs")
            for rule in self.input_rules:
                SubElement(inputs, "Input", rule)
            content.append((INPUTS_TOOL, [inputs]))
        return content

    def _annotation_name(self, name: str) -> str:
        """The name of variable ``name`` (FMI 2.0's) in this adapter's annotations."""
        return name
