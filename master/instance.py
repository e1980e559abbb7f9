"""One FMU instance as the step loop of master.cosim drives it.

:class:`Instance` holds what every instance has, wherever its FMU runs: the component, the
messages the FMU logged (with the time and a sequence number, so that a failure quotes what the
FMU said *during the failed call*, never an older line), the warnings, and the failure message
(``component 'plant': fmi2DoStep at t = 0.5 failed (fmi2Error): <the FMU's words>``).

:class:`LocalInstance` runs the FMU in the master's own process through fmpy.  Its step loop
methods call the C functions fmpy loaded (fmpy's per-call Python wrapper costs about a third of
the master's time per call) with value references batched into one fmi2SetReal / fmi2GetReal
per step and ctypes arrays allocated once; with ``fmi_logging`` they go through fmpy's wrappers,
which trace every call.  master.isolate.proxy.ProxyInstance has the same methods and runs the
FMU in a worker process.

The methods the step loop uses (both kinds): ``instantiate``, ``setup_experiment``,
``set_start_values``, ``bind``, ``enter_initialization_mode``, ``exit_initialization_mode``,
``set_inputs``, ``get_outputs``, ``step`` (set the inputs, fmi2DoStep, read the outputs),
``begin_step`` / ``end_step`` (the same in two halves, so that isolated components step at once
under Jacobi) and ``close``.  A call that returns Discard, Error or Fatal raises fmpy's
FMICallException (``function``, ``status``).
"""

from __future__ import annotations

import ctypes
import logging
from collections import deque
from typing import Dict, List, Optional, Sequence

from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real,
                       fmi2ValueReference)

from .errors import SimulationError

log = logging.getLogger("gptc.master")
fmi_log = logging.getLogger("gptc.fmi")

STATUS_NAMES = ("fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending")
_LABELS = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")
OK_STATUS = 1   # fmi2OK and fmi2Warning go on; Discard, Error, Fatal, Pending stop the run
FATAL = 4       # after fmi2Fatal no call at all (FMI 2.0), not even fmi2FreeInstance
_MESSAGE_CHARS = 600


def status_name(status: int, api: str = "fmi2") -> str:
    """fmi2OK ... fmi2Pending (``api`` "fmi3": fmi3OK ... fmi3Fatal, FMI 3.0 has no Pending),
    or the number of an illegal status."""
    known = len(STATUS_NAMES) if api == "fmi2" else FATAL + 1
    return f"{api}{STATUS_NAMES[status][4:]}" if 0 <= status < known else f"status {status}"


class Instance:
    """What every instance has (see the module docstring); ``comp``: the scenario's
    Component.  ``api``: the prefix of the FMI functions ("fmi2"; master.instance3's FMI 3.0
    instance: "fmi3"), ``FUNCTIONS``: the names of the calls before the step loop, for the
    messages."""

    api = "fmi2"
    FUNCTIONS = {"instantiate": "fmi2Instantiate", "setup": "fmi2SetupExperiment",
                 "enter": "fmi2EnterInitializationMode", "exit": "fmi2ExitInitializationMode",
                 "step": "fmi2DoStep"}

    def __init__(self, comp):
        self.name = comp.name
        self.comp = comp
        self.records: deque = deque(maxlen=64)  # (sequence number, status, text)
        self.seq = 0          # messages logged so far
        self.mark = 0         # seq when the current call began
        self.errors = 0       # messages logged with status Error or Fatal
        self.warnings: List[str] = []
        self.time = float("nan")
        self.instantiated = False
        self.fatal = False    # returned fmi2Fatal: no further call
        self.fetch_names: List[str] = []

    @property
    def messages(self) -> List[str]:
        """The texts of the last messages the FMU logged, oldest first."""
        return [text for _, _, text in self.records]

    def log(self, status: int, message: str) -> None:
        """A message the FMU logged (``message``, with the FMI ``status``): to the master's log
        (Error and Fatal at ERROR, Warning and Discard at WARNING, the rest at DEBUG) with the
        component and the time."""
        label = _LABELS[status] if 0 <= status < len(_LABELS) else str(status)
        text = " | ".join(ln.strip() for ln in message.splitlines() if ln.strip()) or label
        if len(text) > _MESSAGE_CHARS:
            text = text[:_MESSAGE_CHARS] + " ..."
        self.seq += 1
        self.records.append((self.seq, status, text))
        self.errors += status >= 3
        if status in (1, 2) and len(self.warnings) < 20:
            self.warnings.append(f"{self.name}: {text}")
        level = logging.ERROR if status >= 3 else logging.WARNING if status in (1, 2) \
            else logging.DEBUG
        log.log(level, "[%s] %s t=%.6g: %s", label, self.name, self.time, text)

    def trace(self, message: str) -> None:
        """One traced FMI call (``message``, --fmi-logging)."""
        fmi_log.info("[FMI] %s t=%.6g: %s", self.name, self.time, message)

    def begin_call(self) -> None:
        """Messages logged from now on belong to the call that starts."""
        self.mark = self.seq

    def said_in_call(self) -> List[str]:
        """What the FMU logged during the current call: its Error/Fatal messages if any, else
        all of them."""
        said = [(status, text) for seq, status, text in self.records if seq > self.mark]
        errors = [text for status, text in said if status >= 3]
        return errors or [text for _, text in said]

    def failure(self, function: str, status: Optional[int],
                warnings: Sequence[str] = ()) -> SimulationError:
        """The error of a call of ``function`` that returned ``status`` (None: returned OK after
        logging an error), quoting what the FMU logged during it; ``warnings``: earlier warnings
        of the run to add (the first four)."""
        if status is not None and status >= FATAL:
            self.fatal = True
        said = self.said_in_call()
        detail = "; ".join(said[-3:]) if said else "the FMU logged no message"
        how = status_name(status, self.api) if status is not None else \
            f"{self.api}OK after logging an error"
        note = f" (earlier warnings: {'; '.join(warnings[:4])})" if warnings else ""
        return SimulationError(f"component {self.name!r}: {function} at t = {self.time:.6g} "
                               f"failed ({how}): {detail}{note}")

    def cleanup_warning(self, function: str, how: str) -> None:
        """Warn that ``function`` (fmi2Terminate or fmi2FreeInstance, fmi3...) failed after the run:
        ``how`` (a status, a crash, no answer), naming the component and its FMU."""
        log.warning("[WARNING] %s t=%.6g: %s of %s failed after the run: %s", self.name,
                    self.time, function, self.comp.fmu.name, how)

    def null_failure(self) -> SimulationError:
        """fmi2Instantiate (fmi3InstantiateCoSimulation) returned NULL."""
        said = self.said_in_call()
        detail = "; ".join(said[-3:]) if said else "the FMU logged no message"
        return SimulationError(f"component {self.name!r}: {self.FUNCTIONS['instantiate']} "
                               f"failed (returned NULL): {detail}")


# fmpy's logger proxy (which formats the variadic FMI message) keeps one Python callback per
# process, so the master installs one callback and dispatches on the instance name.
_LOG_TARGETS: Dict[bytes, Instance] = {}
_CALLBACKS: List[fmi2CallbackFunctions] = []


def _dispatch_log(env, instance_name, status, category, message):
    target = _LOG_TARGETS.get(instance_name)
    text = message.decode("utf-8", "replace") if message else ""
    if target is not None:
        target.log(status, text)
    else:
        log.debug("[%s] %s: %s", status, (instance_name or b"?").decode(errors="replace"), text)


def callbacks() -> fmi2CallbackFunctions:
    """The process's fmi2CallbackFunctions (logger dispatching to the instances)."""
    if not _CALLBACKS:
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(_dispatch_log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy
            addLoggerProxy(ctypes.byref(cb))
        except Exception:  # pragma: no cover - without the proxy messages stay unformatted
            pass
        _CALLBACKS.append(cb)
    return _CALLBACKS[0]


class LocalInstance(Instance):
    """An FMU instance in the master's own process (see the module docstring).

    comp: the scenario's Component; unzipdir: the extracted FMU; fmi_logging: trace every
    FMI call through fmpy's wrappers (logger ``gptc.fmi``)."""

    def __init__(self, comp, unzipdir: str, fmi_logging: bool = False):
        super().__init__(comp)
        md = comp.model_description
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, instanceName=comp.name,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             fmiCallLogger=self.trace if fmi_logging else None)
        raw = getattr(self.fmu, "_functions", None) if not fmi_logging else None
        names = ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep")
        if raw and all(n in raw for n in names):  # the C functions, argtypes set by fmpy
            self._set_real, self._get_real, self._do_step = (raw[n] for n in names)
        else:  # fmpy's wrappers (they raise FMICallException themselves)
            self._set_real, self._get_real, self._do_step = (getattr(self.fmu, n) for n in names)
        self.n_in = self.n_out = 0

    # -- before the step loop -------------------------------------------------------------
    def instantiate(self) -> None:
        """fmi2Instantiate (logging on); SimulationError when it returns NULL."""
        _LOG_TARGETS[self.name.encode()] = self
        self.begin_call()
        try:
            self.fmu.instantiate(callbacks=callbacks(), loggingOn=True)
        except Exception:  # fmpy: "Failed to instantiate model" (NULL)
            raise self.null_failure() from None
        self.instantiated = True

    def setup_experiment(self, start: float, stop: float) -> None:
        """fmi2SetupExperiment with the ``start`` and ``stop`` time."""
        self.begin_call()
        self.fmu.setupExperiment(startTime=start, stopTime=stop)

    def set_start_values(self) -> None:
        """The component's start values, one set call per type."""
        self.begin_call()
        for kind, (vrs, values) in start_values_by_type(self.comp).items():
            getattr(self.fmu, f"set{kind}")(vrs, values)

    def enter_initialization_mode(self) -> None:
        """fmi2EnterInitializationMode (fmpy's FMU2Slave.enterInitializationMode)."""
        self.begin_call()
        self.fmu.enterInitializationMode()

    def exit_initialization_mode(self) -> None:
        """fmi2ExitInitializationMode (fmpy's FMU2Slave.exitInitializationMode)."""
        self.begin_call()
        self.fmu.exitInitializationMode()

    def bind(self, inputs: List[str], fetch: List[str]) -> None:
        """Prepare ctypes arrays for the ``inputs`` written and the variables read (``fetch``)
        every step."""
        var = self.comp.variables
        self.n_in, self.n_out = len(inputs), len(fetch)
        self.in_vr = (fmi2ValueReference * self.n_in)(*[var[n].valueReference for n in inputs])
        self.in_val = (fmi2Real * self.n_in)()
        self.out_vr = (fmi2ValueReference * self.n_out)(*[var[n].valueReference for n in fetch])
        self.out_val = (fmi2Real * self.n_out)()
        self.fetch_names = fetch
        self.c = self.fmu.component  # the fmi2Component, after fmi2Instantiate

    # -- the step loop ----------------------------------------------------------------------
    def set_inputs(self, values: List[float]) -> None:
        """fmi2SetReal of the bound inputs (``values`` in their order)."""
        if self.n_in:
            self.mark = self.seq
            self.in_val[:] = values
            status = self._set_real(self.c, self.in_vr, self.n_in, self.in_val)
            if status > OK_STATUS:
                raise FMICallException(function="fmi2SetReal", status=status)

    def get_outputs(self) -> List[float]:
        """fmi2GetReal of the bound variables."""
        if not self.n_out:
            return []
        self.mark = self.seq
        status = self._get_real(self.c, self.out_vr, self.n_out, self.out_val)
        if status > OK_STATUS:
            raise FMICallException(function="fmi2GetReal", status=status)
        return self.out_val[:]

    def step(self, t: float, h: float, values: List[float]) -> List[float]:
        """fmi2SetReal(inputs = ``values``), fmi2DoStep(t, h), fmi2GetReal(outputs): the
        outputs."""
        self.time = t
        self.mark = self.seq
        c = self.c
        if self.n_in:
            self.in_val[:] = values
            status = self._set_real(c, self.in_vr, self.n_in, self.in_val)
            if status > OK_STATUS:
                raise FMICallException(function="fmi2SetReal", status=status)
        status = self._do_step(c, t, h, 1)  # noSetFMUStatePriorToCurrentPoint
        if status > OK_STATUS:
            raise FMICallException(function="fmi2DoStep", status=status)
        if not self.n_out:
            return []
        status = self._get_real(c, self.out_vr, self.n_out, self.out_val)
        if status > OK_STATUS:
            raise FMICallException(function="fmi2GetReal", status=status)
        return self.out_val[:]

    def begin_step(self, t: float, h: float, values: List[float]) -> None:
        """The first half of :meth:`step`: set the inputs (``values``) and fmi2DoStep(t, h)
        (communication point and step, s)."""
        self.time = t
        self.set_inputs(values)
        self.mark = self.seq
        status = self._do_step(self.c, t, h, 1)
        if status > OK_STATUS:
            raise FMICallException(function="fmi2DoStep", status=status)

    def end_step(self) -> List[float]:
        """The second half of :meth:`step`: the outputs."""
        return self.get_outputs()

    # -- after the run ----------------------------------------------------------------------
    def close(self, ok: bool) -> None:
        """fmi2Terminate (only after a run that ended well, ``ok``) and fmi2FreeInstance (never
        after fmi2Fatal; the fmi3 ones for master.instance3's subclass); the library stays
        loaded (see master.cosim)."""
        try:
            if self.instantiated and not self.fatal and ok:
                # never fmi2Terminate an instance that returned Error or Fatal
                self.begin_call()
                try:
                    self.fmu.terminate()
                except FMICallException as exc:
                    self.fatal = exc.status >= FATAL
                    self.cleanup_warning(f"{self.api}Terminate",
                                         status_name(exc.status, self.api))
            if self.instantiated and not self.fatal:
                getattr(self.fmu, f"{self.api}FreeInstance")(self.fmu.component)
            self.instantiated = False
        finally:
            if _LOG_TARGETS.get(self.name.encode()) is self:
                del _LOG_TARGETS[self.name.encode()]


def start_values_by_type(comp) -> Dict[str, tuple]:
    """{"Real": (value references, values), "Integer": ..., ...} of the start values of the
    scenario's Component ``comp`` (Enumerations are set as Integers)."""
    by_type: Dict[str, List] = {"Real": [], "Integer": [], "Boolean": [], "String": []}
    for name, value in comp.start_values().items():
        v = comp.variables[name]
        by_type["Integer" if v.type == "Enumeration" else v.type].append(
            (v.valueReference, value))
    return {kind: tuple(map(list, zip(*pairs))) for kind, pairs in by_type.items() if pairs}
