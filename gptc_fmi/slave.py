"""The FMI 2.0 adapter of the project's blocks (pythonfmu 0.7): :class:`GptcSlave`.

A block (:class:`gptc_fmi.block.Block`) declares its variables once; this adapter registers
them as pythonfmu ScalarVariables (a chain array ``x`` of template ``x{i}`` as x1..x5, the chain
order n as an Integer parameter) and adds what pythonfmu 0.7 leaves out of
modelDescription.xml:

- a ``unit`` on every Real variable whose unit the block knows statically, and the matching
  ``<UnitDefinitions>``; a variable whose unit depends on a parameter or on what the block is
  connected to (a chain quantity of order n, a controller's chain units) declares none and
  states its unit in its description (README, Modelling choices: units);
- the vendor annotations (VendorAnnotations tools ``org.gptc.timing`` and ``org.gptc.inputs``,
  read by master/timing_rules.py and master/inputs.py);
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

from .block import N_MAX, UNITS, Block, Chain, unit_definitions
from .block import chain_unit, module_digest  # noqa: F401  (also imported from here)

_isfinite = math.isfinite


class UnitReal(Real):
    """A pythonfmu Real that writes its unit into the XML: ``name`` and the other keywords are
    pythonfmu's Real's, ``unit`` one of the units in :data:`gptc_fmi.block.UNITS` (those the
    FMUs use), or None: no unit declared (it depends on the parameters or the connections)."""

    def __init__(self, name: str, unit: Optional[str], **kwargs):
        if unit is not None and unit not in UNITS:
            raise ValueError(f"unit {unit!r} of {name} is not in the unit table")
        super().__init__(name, **kwargs)
        self.unit = unit

    def to_xml(self) -> Element:
        """pythonfmu's ScalarVariable element, with the unit on its Real."""
        node = super().to_xml()
        if self.unit is not None:
            node.find("Real").set("unit", self.unit)
        return node


_CAUSALITY = {"parameter": Fmi2Causality.parameter, "int_parameter": Fmi2Causality.parameter,
              "input": Fmi2Causality.input, "output": Fmi2Causality.output}


class GptcSlave(Block, Fmi2Slave):
    """The pythonfmu (FMI 2.0) adapter: the block's declarations as ScalarVariables (module
    docstring), FMI 2.0's calls on the block's neutral ones.

    The FMU's front library (fmu_front/) checks every call before it reaches the slave (the FMI
    2.0 state machine, value references and their types, what may be set when) and turns an
    exception into fmi2Error with its message.  The slave reports the failures of the model
    itself by logging them with status Error, which the front library returns as fmi2Error: a
    module clash at fmi2Instantiate (which then returns NULL), a failure while initialising at
    fmi2ExitInitializationMode, an exception in a step at fmi2DoStep (do_step returns False), a
    non-finite input at fmi2SetReal, a non-finite value read at fmi2GetReal.
    """

    # -- registering the declarations (gptc_fmi.block.Block) ------------------------------
    def _declare(self, kind: str, name: str, start, unit: Optional[str], description: str,
                 getter: Optional[Callable] = None, setter: Optional[Callable] = None) -> None:
        causality = _CAUSALITY[kind]
        if kind == "int_parameter":
            var = Integer(name, start=start, description=description, causality=causality,
                          variability=Fmi2Variability.fixed, initial=Fmi2Initial.exact)
        else:
            extra = {"parameter": dict(variability=Fmi2Variability.fixed,
                                       initial=Fmi2Initial.exact),
                     "input": dict(variability=Fmi2Variability.continuous),
                     "output": dict(variability=Fmi2Variability.continuous,
                                    initial=Fmi2Initial.exact)}[kind]
            var = UnitReal(name, unit, start=start, description=description, causality=causality,
                           getter=getter, setter=setter, **extra)
        self.register_variable(var)

    def _declare_structural(self, name: str, start: int, description: str) -> None:
        self._declare("int_parameter", name, start, None, description)

    def _declare_chain(self, chain: Chain) -> None:
        for i in range(1, N_MAX + 1):
            def setter(value, k=i - 1):
                getattr(self, chain.name)[k] = value

            name = chain.element(i)
            if chain.kind == "input":
                self.input_rule(name, chain.used_from and chain.used_from(i), chain.optional)
            self._declare(chain.kind, name, chain.starts[i - 1], chain.unit(i),
                          chain.description(i), getter=lambda k=i - 1: getattr(self, chain.name)[k],
                          setter=setter)

    def _element_name(self, chain: Chain, i: int) -> str:
        return chain.element(i)

    def _is_parameter(self, var) -> bool:
        return var.causality == Fmi2Causality.parameter

    def _error(self, message: str) -> None:
        self.log(message, Fmi2Status.error)

    def warn(self, message: str) -> None:
        """Log ``message`` with status Warning."""
        self.log(message, Fmi2Status.warning)

    # -- the FMI 2.0 calls ----------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        """fmi2SetupExperiment (pythonfmu's Fmi2Slave.setup_experiment): the start time."""
        self.t0 = self._time = float(start_time)

    def do_step(self, current_time, step_size):
        """fmi2DoStep (pythonfmu's Fmi2Slave.do_step): the block's step; False (its exception
        logged as Error) when it failed."""
        return self.stepped(current_time, step_size)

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
            self.initial_outputs()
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

    # -- modelDescription.xml -------------------------------------------------------------
    def to_xml(self, model_options: Dict[str, str] = dict()) -> Element:
        """pythonfmu's modelDescription.xml (``model_options`` passed on) with the additions of
        the module docstring: units, output dependencies and the vendor annotations."""
        root = super().to_xml(model_options)
        used = {v.unit for v in self.vars.values() if isinstance(v, UnitReal) and v.unit}
        position = list(root).index(root.find("CoSimulation")) + 1
        root.insert(position, unit_definitions(used))
        outputs = root.find("ModelStructure/Outputs")
        if outputs is not None:
            for unknown in outputs:
                unknown.set("dependencies", "")
        content = self.annotation_content()
        if content:
            annotations = Element("VendorAnnotations")
            for tool, children in content:
                SubElement(annotations, "Tool", {"name": tool}).extend(children)
            root.insert(list(root).index(root.find("ModelVariables")), annotations)
        return root
