"""One FMI 3.0 co-simulation FMU instance as the step loop of master.cosim drives it.

:class:`LocalInstance3` has the methods of master.instance.LocalInstance (the FMI 2.0 one), so
the step loop drives FMI 2.0 and FMI 3.0 components alike; master.cosim picks the class by the
FMU's ``fmiVersion``.  The FMI 3.0 calls, through fmpy's FMU3Slave:

- ``instantiate``: fmi3InstantiateCoSimulation (logging on, no event mode, no early return);
  the FMU's messages go to :meth:`Instance.log` through a callback of this instance;
- ``set_start_values``: the structural parameters the scenario sets (or derives) in
  configuration mode (fmi3EnterConfigurationMode, the sets, fmi3ExitConfigurationMode: FMI 3.0
  sets them after instantiation, before initialisation), then every other start value, one set
  call per type (an array: one call with all its elements);
- ``setup_experiment``: only remembers start and stop, which FMI 3.0 passes to
  fmi3EnterInitializationMode;
- the step loop: one fmi3SetFloat64 of every bound input variable (an array whole: FMI 3.0
  sets an array at once, so the elements no connection feeds keep their start values), one
  fmi3DoStep, one fmi3GetFloat64 of every bound output variable, ctypes arrays allocated once;
  a step that sets ``terminateSimulation`` ends the run with a SimulationError quoting the FMU;
- ``close`` (master.instance.LocalInstance's): fmi3Terminate only after a run that ended well,
  fmi3FreeInstance unless the FMU returned fmi3Fatal (after it no call at all); never
  fmi3Terminate after fmi3Error.

The variables are bound by the names the scenario uses: a scalar's name, or an element of a
one-dimensional array, ``x[1]`` ... ``x[n]`` (1-based, master.scenario.Component.locate).  A
call that returns Discard, Error or Fatal raises fmpy's FMICallException (``function``,
``status``), as the FMI 2.0 instance does.
"""

from __future__ import annotations

import ctypes
from typing import Dict, List

from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64, fmi3ValueReference

from .errors import SimulationError
from .instance import OK_STATUS, Instance, LocalInstance, status_name

#: fmpy's set method (set<Type>) of each FMI 3.0 type the master sets
SETTERS = {"Float64": "Float64", "Float32": "Float32", "Int8": "Int8", "UInt8": "UInt8",
           "Int16": "Int16", "UInt16": "UInt16", "Int32": "Int32", "UInt32": "UInt32",
           "Int64": "Int64", "UInt64": "UInt64", "Boolean": "Boolean", "String": "String",
           "Enumeration": "Int64"}


class LocalInstance3(LocalInstance):
    """An FMI 3.0 FMU instance in the master's own process (see the module docstring); the FMI
    2.0 instance's ``end_step`` and ``close`` serve (they call fmi3Terminate and
    fmi3FreeInstance by ``api``), the rest is FMI 3.0's.

    comp: the scenario's Component; unzipdir: the extracted FMU; fmi_logging: trace every FMI
    call through fmpy's wrappers (logger ``gptc.fmi``)."""

    api = "fmi3"
    FUNCTIONS = {"instantiate": "fmi3InstantiateCoSimulation",
                 "setup": "fmi3EnterInitializationMode", "enter": "fmi3EnterInitializationMode",
                 "exit": "fmi3ExitInitializationMode", "step": "fmi3DoStep"}

    def __init__(self, comp, unzipdir: str, fmi_logging: bool = False):
        Instance.__init__(self, comp)  # (not the FMI 2.0 instance's FMU2Slave)
        md = comp.model_description
        self.fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir, instanceName=comp.name,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             fmiCallLogger=self.trace if fmi_logging else None)
        raw = self.fmu._functions if not fmi_logging else {}
        names = ("fmi3SetFloat64", "fmi3GetFloat64", "fmi3DoStep")
        if all(n in raw for n in names):  # the C functions, argtypes set by fmpy
            self._set, self._get, self._do_step = (raw[n] for n in names)
        else:  # fmpy's wrappers (they raise FMICallException themselves)
            self._set, self._get, self._do_step = (getattr(self.fmu, n) for n in names)
        self._flags = [fmi3Boolean() for _ in range(3)]  # eventHandlingNeeded, terminate, early
        self._last = fmi3Float64()
        self._refs = [ctypes.byref(f) for f in self._flags] + [ctypes.byref(self._last)]
        self.start_time = self.stop_time = 0.0
        self.n_in = self.n_out = 0

    # -- before the step loop -------------------------------------------------------------
    def instantiate(self) -> None:
        """fmi3InstantiateCoSimulation (logging on); SimulationError when it returns NULL."""
        self.begin_call()

        def log_message(env, status, category, message):
            self.log(status, message.decode("utf-8", "replace") if message else "")
        try:
            self.fmu.instantiate(loggingOn=True, logMessage=log_message)
        except Exception:  # fmpy: "Failed to instantiate FMU" (NULL)
            raise self.null_failure() from None
        self.instantiated = True

    def setup_experiment(self, start: float, stop: float) -> None:
        """Remember the ``start`` and ``stop`` time for fmi3EnterInitializationMode."""
        self.start_time, self.stop_time = start, stop

    def set_start_values(self) -> None:
        """The structural parameters in configuration mode, then the other start values (see
        the module docstring)."""
        self.begin_call()
        structural, others = start_values3(self.comp)
        if structural:
            self.fmu.enterConfigurationMode()
            self._set_values(structural)
            self.fmu.exitConfigurationMode()
        self._set_values(others)

    def _set_values(self, by_type: Dict[str, tuple]) -> None:
        """One set<Type> call per type: ``by_type`` as :func:`start_values3` gives it."""
        for kind, (vrs, flat) in by_type.items():
            getattr(self.fmu, f"set{kind}")(vrs, flat)

    def enter_initialization_mode(self) -> None:
        """fmi3EnterInitializationMode with the start and stop time, no tolerance."""
        self.begin_call()
        self.fmu.enterInitializationMode(startTime=self.start_time, stopTime=self.stop_time)

    def exit_initialization_mode(self) -> None:
        """fmi3ExitInitializationMode (then the FMU is in step mode)."""
        self.begin_call()
        self.fmu.exitInitializationMode()

    def bind(self, inputs: List[str], fetch: List[str]) -> None:
        """Prepare ctypes arrays for the ``inputs`` written and the variables read (``fetch``)
        every step: element names are mapped to their variable and place (module
        docstring)."""
        self.in_vr, self.in_val, self.in_pos = _ctypes(*layout(self.comp, inputs, True))
        self.out_vr, self.out_val, self.out_pos = _ctypes(*layout(self.comp, fetch, False))
        self.n_in, self.n_out = len(inputs), len(fetch)
        self.fetch_names = fetch
        self.c = self.fmu.component

    # -- the step loop ----------------------------------------------------------------------
    def _transfer(self, function: str, call, vrs, values) -> None:
        """``call`` (the C function or fmpy's wrapper of ``function``, fmi3SetFloat64 or
        fmi3GetFloat64) of the value references ``vrs`` and the value array ``values``."""
        self.mark = self.seq
        status = call(self.c, vrs, len(vrs), values, len(values))
        if status > OK_STATUS:
            raise FMICallException(function=function, status=status)

    def set_inputs(self, values: List[float]) -> None:
        """fmi3SetFloat64 of the bound input variables, the elements ``values`` (in the order
        of the bound inputs) put in their places."""
        if self.n_in:
            buf = self.in_val
            for i, value in zip(self.in_pos, values):
                buf[i] = value
            self._transfer("fmi3SetFloat64", self._set, self.in_vr, buf)

    def get_outputs(self) -> List[float]:
        """fmi3GetFloat64 of the bound variables: the values of the bound names."""
        if self.n_out:
            self._transfer("fmi3GetFloat64", self._get, self.out_vr, self.out_val)
        buf = self.out_val
        return [buf[i] for i in self.out_pos]

    def step(self, t: float, h: float, values: List[float]) -> List[float]:
        """fmi3SetFloat64(inputs = ``values``), fmi3DoStep(t, h), fmi3GetFloat64(outputs): the
        outputs."""
        self.begin_step(t, h, values)
        return self.get_outputs()

    def begin_step(self, t: float, h: float, values: List[float]) -> None:
        """The first half of :meth:`step`: set the inputs (``values``) and fmi3DoStep(t, h)
        (communication point and step, s); SimulationError when the FMU asks to terminate."""
        self.time = t
        self.set_inputs(values)
        self.mark = self.seq
        status = self._do_step(self.c, t, h, True, *self._refs)
        if status > OK_STATUS:
            raise FMICallException(function="fmi3DoStep", status=status)
        if self._flags[1].value:
            raise terminate_error(self, t, status)


def start_values3(comp) -> tuple:
    """The start values the master sets in the FMI 3.0 component ``comp``: (the structural
    parameters, the others), each {set<Type> name (master.instance3.SETTERS): (value references,
    values)} with one entry per type (an array: all its elements in order)."""
    values = comp.start_values()
    structural = {n: v for n, v in values.items()
                  if comp.variables[n].causality == "structuralParameter"}
    return (_by_type(comp, structural),
            _by_type(comp, {n: v for n, v in values.items() if n not in structural}))


def _by_type(comp, values: Dict[str, object]) -> Dict[str, tuple]:
    by_type: Dict[str, tuple] = {}
    for name, value in values.items():
        v = comp.variables[name]
        vrs, flat = by_type.setdefault(SETTERS[v.type], ([], []))
        vrs.append(v.valueReference)
        flat.extend(value if isinstance(value, list) else [value])
    return by_type


def layout(comp, names: List[str], initial: bool) -> tuple:
    """(value references, values, position of each name in the values) of the variables the
    ``names`` (scalars or array elements ``x[i]``) of the component ``comp`` belong to, each
    variable whole, as one fmi3SetFloat64 / fmi3GetFloat64 transfers them; ``initial``: the
    values are the start values (an input array's elements no connection feeds keep them),
    else zeros."""
    order: Dict[str, int] = {}  # variable -> its first place in the values
    values: List[float] = []
    for name in names:
        v, _ = comp.locate(name)
        if v.name not in order:
            order[v.name] = len(values)
            values.extend(_initial(comp, v) if initial else [0.0] * comp.size(v))
    positions = []
    for name in names:
        v, index = comp.locate(name)
        positions.append(order[v.name] + (index or 0))
    return [comp.variables[n].valueReference for n in order], values, positions


def _initial(comp, v) -> List[float]:
    """The start values of the input array ``v``; zeros when they are unknown for its size,
    which master.scenario allows only when connections feed every element."""
    try:
        return comp.start_list(v)
    except ValueError:
        return [0.0] * comp.size(v)


def _ctypes(vrs: List[int], values: List[float], positions: List[int]) -> tuple:
    """:func:`layout`'s lists as ctypes arrays (and the positions)."""
    return ((fmi3ValueReference * len(vrs))(*vrs), (fmi3Float64 * len(values))(*values),
            positions)


def terminate_error(inst, t: float, status: int) -> SimulationError:
    """The error of an fmi3DoStep at ``t`` that set terminateSimulation (returning ``status``),
    quoting what the FMU ``inst`` logged during it."""
    said = inst.said_in_call()
    return SimulationError(
        f"component {inst.name!r}: fmi3DoStep at t = {t:.6g} set terminateSimulation "
        f"({status_name(status, 'fmi3')}): "
        f"{'; '.join(said[-3:]) if said else 'the FMU logged no message'}")
