"""The FMI 3.0 adapter of the project's blocks (pythonfmu3 0.3): :class:`GptcSlave3`.

A block (:class:`gptc_fmi.block.Block`) declares its variables once; this adapter registers
them as pythonfmu3 variables: a Real as a Float64, an Integer parameter as an Int32, the chain
order n as a UInt64 structural parameter and a chain array ``x`` as one Float64 array
``<Dimension valueReference=`` n ``/>`` of n values (the array has one unit: its elements'
when they share one, else none, the description stating them).  It adds what pythonfmu3 leaves
out of modelDescription.xml, as the FMI 2.0 adapter does: the units (``<UnitDefinitions>`` with
BaseUnit exponents, and a DisplayUnit in degrees of the units in radians, :data:`DISPLAY`),
the independent variable ``time``, ``initial="exact"`` output start values,
``dependencies=""`` on every ``<Output>`` (no direct feedthrough) and the vendor annotations as ``<Annotations><Annotation type=...>`` with the same
content as FMI 2.0's ``<Tool>`` (a chain element named in them, x1, becomes its array, x).

Errors: this adapter raises none (pythonfmu3's own binary turns a Python exception into
fmi3Fatal and frees the instance's Python objects): it logs the failures with status Error, as
GptcSlave does, and the FMUs' binary, the FMI 3.0 front library (fmu_front/fmi3_front.c, in
place of pythonfmu3's), returns fmi3Error from the call that logged one: a failure at
fmi3ExitInitializationMode (a bad parameter, a module clash), a non-finite input at
fmi3SetFloat64 (the input keeps its value), a structural parameter outside 1..N_MAX, an
exception in a step.  The front library passes fmi3EnterInitializationMode's startTime on
(:meth:`GptcSlave3.setup_experiment`).
"""

from __future__ import annotations

import math
from typing import Callable, Dict, Optional
from xml.etree.ElementTree import Element, SubElement

from pythonfmu3 import (Dimension, Fmi3Causality, Fmi3Initial, Fmi3Slave, Fmi3Status,
                        Fmi3StepResult, Fmi3Variability, Float64, Int32, UInt64)

from .block import N_MAX, UNITS, Block, Chain, unit_definitions

_isfinite = math.isfinite
_DEG = 180.0 / math.pi
#: the DisplayUnit (name, factor: display value = factor * value) of the units in radians
DISPLAY = {"rad": ("deg", _DEG), "rad/s": ("deg/s", _DEG), "rad/s2": ("deg/s2", _DEG),
           "rad/s3": ("deg/s3", _DEG)}

_CAUSALITY = {"parameter": Fmi3Causality.parameter, "int_parameter": Fmi3Causality.parameter,
              "input": Fmi3Causality.input, "output": Fmi3Causality.output}
_MODE = {"parameter": dict(variability=Fmi3Variability.fixed, initial=Fmi3Initial.exact),
         "int_parameter": dict(variability=Fmi3Variability.fixed, initial=Fmi3Initial.exact),
         "input": dict(variability=Fmi3Variability.continuous),
         "output": dict(variability=Fmi3Variability.continuous, initial=Fmi3Initial.exact)}


class _Array(Float64):
    """A pythonfmu3 Float64 array of one dimension, the structural parameter of value reference
    ``size_vr``; ``name`` and the keywords are Float64's.  (Its getter and setter are the
    block's, on a list: pythonfmu3's own would need numpy, which the FMUs do not bring.)"""

    def __init__(self, name: str, size_vr: int, **kwargs):
        super().__init__(name, **kwargs)
        self._dimensions = [Dimension(valueReference=str(size_vr))]


class GptcSlave3(Block, Fmi3Slave):
    """The pythonfmu3 (FMI 3.0) adapter: the block's declarations as FMI 3.0 variables, FMI
    3.0's calls on the block's neutral ones, errors logged (module docstring).  Keyword
    arguments: pythonfmu3's."""

    def __init__(self, **kwargs):
        self._last_error = ""
        super().__init__(**kwargs)
        for key in ("description", "author", "license", "default_experiment"):
            setattr(self, key, getattr(type(self), key, None))  # (pythonfmu3 sets them None)
        self._floats: Optional[dict] = None  # vr -> (getter, setter, is an array)
        self.register_variable(Float64(  # (FMI 3.0 wants exactly one independent variable)
            "time", unit="s", description="simulation time (the last communication point)",
            causality=Fmi3Causality.independent, variability=Fmi3Variability.continuous,
            getter=lambda: self._time))

    # -- registering the declarations (gptc_fmi.block.Block) ------------------------------
    def _declare(self, kind: str, name: str, start, unit: Optional[str], description: str,
                 getter: Optional[Callable] = None) -> None:
        if unit is not None and unit not in UNITS:
            raise ValueError(f"unit {unit!r} of {name} is not in the unit table")
        if kind == "int_parameter":
            var = Int32(name, start=start, description=description, causality=_CAUSALITY[kind],
                        **_MODE[kind])
        else:
            var = Float64(name, start=start, unit=unit, description=description,
                          causality=_CAUSALITY[kind], getter=getter, **_MODE[kind])
        self.register_variable(var)

    def _declare_structural(self, name: str, start: int, description: str) -> None:
        def setter(value):
            if 1 <= int(value) <= N_MAX:
                setattr(self, name, int(value))
            else:
                self._error(f"structural parameter {name} must lie in 1..{N_MAX}, got {value}: "
                            f"refused, {name} stays {getattr(self, name)}")

        var = UInt64(name, start=start, description=description,
                     causality=Fmi3Causality.structuralParameter,
                     variability=Fmi3Variability.fixed, initial=Fmi3Initial.exact,
                     getter=lambda: getattr(self, name), setter=setter)
        self.register_variable(var)
        self._size_vr = var.value_reference

    def _declare_chain(self, chain: Chain) -> None:
        units = {chain.unit(i) for i in range(1, N_MAX + 1)}

        def setter(values):
            if len(values) != self.n:
                raise ValueError(f"{len(values)} values for {chain.name}, n is {self.n}")
            getattr(self, chain.name)[:self.n] = [float(v) for v in values]

        if chain.kind == "input":
            self.input_rule(chain.name, None, chain.optional)
        self.register_variable(_Array(
            chain.name, self._size_vr, start=chain.starts[:self.n],
            unit=units.pop() if len(units) == 1 else None, description=chain.summary,
            causality=_CAUSALITY[chain.kind], getter=lambda: self.first_n(chain.name),
            setter=setter, **_MODE[chain.kind]))

    def _element_name(self, chain: Chain, i: int) -> str:
        return f"{chain.name}[{i}]"

    def _annotation_name(self, name: str) -> str:
        for chain in self.chains.values():
            if name in {chain.element(i) for i in range(1, N_MAX + 1)}:
                return chain.name
        return name

    def _is_parameter(self, var) -> bool:
        return var.causality in (Fmi3Causality.parameter, Fmi3Causality.structuralParameter)

    def _error(self, message: str) -> None:
        self._last_error = message
        self.log(message, Fmi3Status.error)

    def warn(self, message: str) -> None:
        """Log ``message`` with status Warning."""
        self.log(message, Fmi3Status.warning)

    # -- the FMI 3.0 calls ----------------------------------------------------------------
    def setup_experiment(self, start_time):
        """``start_time``: the start time of fmi3EnterInitializationMode (the FMI 3.0 front
        library calls pythonfmu3's Fmi3Slave.setup_experiment with it)."""
        self.t0 = self._time = float(start_time)

    def exit_initialization_mode(self):
        """fmi3ExitInitializationMode (pythonfmu3's Fmi3Slave.exit_initialization_mode): the
        block's, refused (an Error) after a module clash."""
        if self.clash:
            self._in_init = False
            self._error(self.clash)
            return
        super().exit_initialization_mode()

    def do_step(self, current_time, step_size):
        """fmi3DoStep (pythonfmu3's Fmi3Slave.do_step): the block's step from ``current_time``
        over ``step_size``; status Error (its exception logged) when it failed or the instance
        is not initialised."""
        if not self.initialized:
            self._error(f"not initialised: {self._last_error or 'no fmi3ExitInitializationMode'}")
            return Fmi3StepResult(status=Fmi3Status.error)
        ok = self.stepped(current_time, step_size)
        return Fmi3StepResult(status=Fmi3Status.ok if ok else Fmi3Status.error)

    def _set_fmu_state(self, state):
        try:
            super()._set_fmu_state(state)
        except Exception as exc:  # (an exception would be fmi3Fatal: see the module docstring)
            self._fail(exc)

    # -- value access through a value-reference table -------------------------------------
    def _float_table(self) -> dict:
        if self._floats is None:
            self._floats = {vr: (v.getter, v.setter, bool(v.dimensions))
                            for vr, v in self.vars.items() if isinstance(v, Float64)}
        return self._floats

    def get_float64(self, vrs):
        """fmi3GetFloat64 (pythonfmu3's Fmi3Slave.get_float64): the values of ``vrs``, an array's
        n values in order; a non-finite one logged as an Error."""
        table = self._float_table()
        if self._in_init:
            self.initial_outputs()
        values = []
        for vr in vrs:
            getter, _, array = table[vr]
            if array:
                values.extend(getter())
            else:
                values.append(float(getter()))
        if not _isfinite(sum(values)):  # fast path (a sum overflowing is checked one by one)
            bad = [v for v in values if not _isfinite(v)]
            if bad:
                self._error(f"a value of {', '.join(self.vars[vr].name for vr in vrs)} is "
                            f"{bad[0]!r} at t = {self._time:.6g}: not finite, the simulation "
                            f"diverged")
        return values

    def set_float64(self, vrs, values):
        """fmi3SetFloat64 (pythonfmu3's Fmi3Slave.set_float64): ``values`` to ``vrs`` (an
        array's n values in order); a non-finite input is refused (an Error)."""
        table = self._float_table()
        offset = 0
        for vr in vrs:
            _, setter, array = table[vr]
            size = self.n if array else 1
            chunk = values[offset:offset + size]
            offset += size
            var = self.vars[vr]
            bad = [] if _isfinite(sum(chunk)) else [k for k, v in enumerate(chunk)
                                                    if not _isfinite(v)]
            if bad and var.causality == Fmi3Causality.input:
                i = bad[0]
                name = f"{var.name}[{i + 1}]" if array else var.name
                self._error(f"input {name} is not finite: {chunk[i]!r}: refused, the input "
                            f"keeps its value")
                continue
            setter(chunk if array else chunk[0])

    # -- modelDescription.xml -------------------------------------------------------------
    def to_xml(self, model_options: Dict[str, str] = dict()) -> Element:
        """pythonfmu3's modelDescription.xml (``model_options`` passed on) with the additions of
        the module docstring: units, output dependencies and the vendor annotations."""
        root = super().to_xml(model_options)
        units = {v.name: v.unit for v in self.vars.values()
                 if isinstance(v, Float64) and v.unit}
        root.insert(list(root).index(root.find("CoSimulation")) + 1,
                    unit_definitions(set(units.values()), DISPLAY))
        for node in root.find("ModelVariables"):
            if units.get(node.get("name")) in DISPLAY:
                node.set("displayUnit", DISPLAY[units[node.get("name")]][0])
        for unknown in root.find("ModelStructure").findall("Output"):
            unknown.set("dependencies", "")
        content = self.annotation_content()
        if content:
            annotations = SubElement(root, "Annotations")
            for kind, children in content:
                SubElement(annotations, "Annotation", {"type": kind}).extend(children)
        return root
