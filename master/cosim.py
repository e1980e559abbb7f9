"""The co-simulation master: instantiate, initialise and step FMI 2.0 co-simulation FMUs.

Stepping (fixed communication step h, t_k = start + k h):

- ``gauss-seidel`` (default): in the scenario's order, each component gets its inputs from the
  latest outputs (of components already stepped in this sweep: their new values; of the others:
  the values at t_k), takes fmi2DoStep(t_k, h), and publishes its outputs at once.  For the
  Sec. 4.1 loop in the order observer, controller, plant this is the sampled-data loop "sample
  x(t_k), estimate, compute u_k, hold u_k while the plant integrates": the observer reads x_n(t_k)
  and the u applied over [t_(k-1), t_k], the controller reads x(t_k) and d_hat_k, the plant
  integrates with u_k.
- ``jacobi``: every component gets its inputs from the outputs at t_k, then all step; one extra
  step of delay per connection compared with the ordered sweep.

Initialisation: start values are set after fmi2Instantiate; in initialisation mode the connected
outputs are propagated to the inputs (one pass per component, in order), again after
fmi2ExitInitializationMode.  The first result row (t = start) holds every output then; row k + 1
holds every output after the sweep that advanced to t_(k+1), i.e. what each FMU reports at that
communication point (a discrete block's output there is the value it held over the last step).

Nothing here is specific to pythonfmu: the master uses only the FMI 2.0 API through fmpy, with
value references batched into one fmi2GetReal / fmi2SetReal per component and step.  In the step
loop the master calls the C functions fmpy loaded (fmpy's per-call Python wrapper costs about a
third of the master's time per call) and checks each status itself; with ``fmi_logging`` it goes
through fmpy's wrappers, which trace every call to the ``gptc.fmi`` logger.

Failures raise SimulationError naming the component, the call or variable and the time; its
``partial`` attribute holds the rows computed before the failure (every value finite), or None
when the run failed before the first communication point.
"""

from __future__ import annotations

import atexit
import ctypes
import logging
import math
import shutil
import signal
import tempfile
import threading
import time as _time
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional, Sequence

import numpy as np
from fmpy import extract
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real,
                       fmi2ValueReference)
from fmpy.fmi1 import calloc, free

from .scenario import Component, Scenario

log = logging.getLogger("gptc.master")
_STATUS = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"]


fmi_log = logging.getLogger("gptc.fmi")
_OK_STATUS = 1  # fmi2OK, fmi2Warning; Discard, Error, Fatal, Pending stop the run


class SimulationError(Exception):
    """A run failed; the message names the component, the FMI call or variable and the time.
    ``partial``: the Result up to the last communication point reached (None if none)."""

    partial: Optional["Result"] = None


@dataclass
class Result:
    names: List[str]        # "time", then "component.variable"
    data: np.ndarray        # one row per communication point

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.names.index(name)]


class _Instance:
    """One FMU instance with its batched value references."""

    def __init__(self, comp: Component, unzipdir: str, fmi_logging: bool = False):
        md = comp.model_description
        self.name = comp.name
        self.comp = comp
        self.messages: List[str] = []
        self.errors = 0  # messages logged with status Error or Fatal
        self.warnings: List[str] = []
        self.time = float("nan")
        tracer = self._trace if fmi_logging else None
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, instanceName=comp.name,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             fmiCallLogger=tracer)
        self.instantiated = False
        raw = getattr(self.fmu, "_functions", None) if not fmi_logging else None
        names = ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep")
        if raw and all(n in raw for n in names):  # the C functions, argtypes set by fmpy
            self._set_real, self._get_real, self._do_step = (raw[n] for n in names)
        else:  # fmpy's wrappers (they raise FMICallException themselves)
            self._set_real, self._get_real, self._do_step = (getattr(self.fmu, n) for n in names)

    def log(self, status: int, message: str) -> None:
        label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
        lines = [ln.strip() for ln in message.splitlines() if ln.strip()]
        line = f"[{label}] {self.name} t={self.time:.6g}: {' | '.join(lines)}"
        self.messages.append(lines[-1] if lines else label)
        self.errors += status >= 3
        if status in (1, 2):
            self.warnings.append(f"{self.name}: {lines[-1] if lines else label}")
        log.log(logging.WARNING if status in (1, 2) else logging.DEBUG, line)

    def _trace(self, message: str) -> None:
        fmi_log.info("[FMI] %s t=%.6g: %s", self.name, self.time, message)

    def instantiate(self):
        _LOG_TARGETS[self.name.encode()] = self
        self.fmu.instantiate(callbacks=_callbacks(), loggingOn=True)
        self.instantiated = True

    def set_start_values(self):
        by_type: Dict[str, List] = {"Real": [], "Integer": [], "Boolean": [], "String": []}
        for name, value in self.comp.start_values().items():
            v = self.comp.variables[name]
            by_type["Integer" if v.type == "Enumeration" else v.type].append(
                (v.valueReference, value))
        for kind, pairs in by_type.items():
            if pairs:
                vrs, values = zip(*pairs)
                getattr(self.fmu, f"set{kind}")(list(vrs), list(values))

    def bind(self, inputs: List[str], fetch: List[str]):
        """Prepare ctypes arrays for the inputs written and the variables read every step."""
        var = self.comp.variables
        self.n_in, self.n_out = len(inputs), len(fetch)
        self.in_vr = (fmi2ValueReference * self.n_in)(*[var[n].valueReference for n in inputs])
        self.in_val = (fmi2Real * self.n_in)()
        self.out_vr = (fmi2ValueReference * self.n_out)(*[var[n].valueReference for n in fetch])
        self.out_val = (fmi2Real * self.n_out)()
        self.fetch_names = fetch
        self.c = self.fmu.component  # the fmi2Component, after fmi2Instantiate

    def set_inputs(self, values: List[float]):
        if self.n_in:
            self.in_val[:] = values
            status = self._set_real(self.c, self.in_vr, self.n_in, self.in_val)
            if status > _OK_STATUS:
                raise FMICallException(function="fmi2SetReal", status=status)

    def get_outputs(self) -> List[float]:
        if not self.n_out:
            return []
        status = self._get_real(self.c, self.out_vr, self.n_out, self.out_val)
        if status > _OK_STATUS:
            raise FMICallException(function="fmi2GetReal", status=status)
        return self.out_val[:]

    def do_step(self, t: float, h: float):
        status = self._do_step(self.c, t, h, 1)  # noSetFMUStatePriorToCurrentPoint
        if status > _OK_STATUS:
            raise FMICallException(function="fmi2DoStep", status=status)

    def failure(self, what: str, exc: Optional[Exception],
                warnings: Sequence[str] = ()) -> SimulationError:
        detail = "; ".join(self.messages[-3:]) or str(exc)
        note = f" (earlier warnings: {'; '.join(warnings[:4])})" if warnings else ""
        return SimulationError(f"component {self.name!r}: {what} at t = {self.time:.6g} failed: "
                               f"{detail}{note}")


# fmpy's logger proxy (which formats the variadic FMI message) keeps one Python callback per
# process, so the master installs one callback and dispatches on the instance name.
_LOG_TARGETS: Dict[bytes, "_Instance"] = {}
_CALLBACKS: List[fmi2CallbackFunctions] = []


def _dispatch_log(env, instance_name, status, category, message):
    target = _LOG_TARGETS.get(instance_name)
    text = message.decode("utf-8", "replace") if message else ""
    if target is not None:
        target.log(status, text)
    else:
        log.debug("[%s] %s: %s", status, (instance_name or b"?").decode(errors="replace"), text)


def _callbacks() -> fmi2CallbackFunctions:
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


# FMU archives are extracted once per process and their shared libraries never unloaded:
# unloading a pythonfmu library (dlclose) leaves Python objects behind whose code was in it, and
# the next garbage collection crashes the process (pythonfmu 0.7; reproduced here by running two
# co-simulations and an fmpy.simulate_fmu in one process).  The folders go at exit.
_EXTRACTED: Dict[tuple, str] = {}


def _extracted(path) -> str:
    st = path.stat()
    key = (str(path), st.st_mtime_ns, st.st_size)
    if key not in _EXTRACTED:
        if not _EXTRACTED:
            atexit.register(lambda: [shutil.rmtree(d, ignore_errors=True)
                                     for d in _EXTRACTED.values()])
        _EXTRACTED[key] = extract(str(path), unzipdir=tempfile.mkdtemp(prefix="gptc_fmu_"))
    return _EXTRACTED[key]


def simulate(scenario: Scenario, progress: Optional[Callable[[float], None]] = None,
             fmi_logging: bool = False) -> Result:
    """Run the scenario and return the recorded trajectories; raises SimulationError (with the
    rows computed so far in ``partial``).  fmi_logging: trace every FMI call (logger
    ``gptc.fmi``, level INFO)."""
    instances: Dict[str, _Instance] = {}
    ok = False
    for note in scenario.notes:
        log.warning("[WARNING] master: %s", note)
    try:
        for name, comp in scenario.components.items():
            try:
                instances[name] = _Instance(comp, _extracted(comp.fmu), fmi_logging)
            except Exception as exc:  # fmpy: an unloadable library, a missing symbol, ...
                raise SimulationError(f"component {name!r}: cannot load {comp.fmu.name}: "
                                      f"{' | '.join(str(exc).split(chr(10)))}") from None
        with _sigint_between_steps() as interrupted:
            result = _run(scenario, instances, progress, interrupted)
        ok = True
        return result
    finally:
        for inst in instances.values():
            if inst.instantiated:
                try:
                    if ok:  # never fmi2Terminate an instance that returned Error or Fatal
                        inst.fmu.terminate()
                    inst.fmu.fmi2FreeInstance(inst.fmu.component)  # library stays loaded
                except Exception as exc:  # pragma: no cover - report, keep cleaning up
                    log.warning("component %r: cleanup failed: %s", inst.name, exc)
            if _LOG_TARGETS.get(inst.name.encode()) is inst:
                del _LOG_TARGETS[inst.name.encode()]


@contextmanager
def _sigint_between_steps():
    """Ctrl-C during a run: a KeyboardInterrupt raised inside an FMU's Python code (pythonfmu FMUs
    run in this interpreter) would be caught there as a failed step, or escape into pythonfmu.
    In the main thread the signal only sets a flag, and the step loop raises KeyboardInterrupt
    between communication points (with the rows so far as ``partial``)."""
    flag = [False]
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def handler(signum, frame):
        flag[0] = True

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous)


def _run(sc: Scenario, instances: Dict[str, _Instance], progress, interrupted) -> Result:
    order = list(instances.values())
    # Slots: one per distinct (component, variable) read each step.
    slot: Dict[tuple, int] = {}
    fetch: Dict[str, List[str]] = {n: [] for n in instances}
    for key in [(c1, v1) for c1, v1, _, _ in sc.connections] + list(sc.record):
        if key not in slot:
            slot[key] = len(slot)
            fetch[key[0]].append(key[1])
    inputs: Dict[str, List[str]] = {n: [] for n in instances}
    sources: Dict[str, List[int]] = {n: [] for n in instances}
    for c1, v1, c2, v2 in sc.connections:
        inputs[c2].append(v2)
        sources[c2].append(slot[(c1, v1)])
    out_slots = {n: [slot[(n, v)] for v in fetch[n]] for n in instances}
    values = [0.0] * len(slot)
    rec = [slot[key] for key in sc.record]

    stage = "fmi2Instantiate"
    inst = order[0]
    try:
        for inst in order:
            inst.time = sc.start
            stage = "fmi2Instantiate"
            inst.instantiate()
            stage = "fmi2SetupExperiment"
            inst.fmu.setupExperiment(startTime=sc.start, stopTime=sc.stop)
            stage = "setting start values"
            inst.set_start_values()
            inst.bind(inputs[inst.name], fetch[inst.name])
        for stage, call in (("fmi2EnterInitializationMode", "enterInitializationMode"),
                            ("fmi2ExitInitializationMode", "exitInitializationMode")):
            for inst in order:
                getattr(inst.fmu, call)()
                if inst.errors:  # an FMU may log an error and still return OK here
                    raise inst.failure(stage, None)
            for _ in order:  # propagate along chains of connections
                for inst in order:
                    _publish(inst, values, out_slots[inst.name], sc.start)
                    inst.set_inputs([values[i] for i in sources[inst.name]])
    except FMICallException as exc:
        raise inst.failure(stage, exc) from None

    data = np.empty((sc.n_steps + 1, 1 + len(rec)))
    data[0, 0] = sc.start
    data[0, 1:] = [values[i] for i in rec]
    names = ["time"] + [f"{c}.{v}" for c, v in sc.record]
    jacobi = sc.algorithm == "jacobi"
    wall0, last_report = _time.monotonic(), _time.monotonic()
    h = sc.step
    for k in range(sc.n_steps):
        t = sc.start + k * h
        try:
            if jacobi:
                for inst in order:
                    inst.set_inputs([values[i] for i in sources[inst.name]])
                for inst in order:
                    inst.time = t
                    inst.do_step(t, h)
                for inst in order:
                    _publish(inst, values, out_slots[inst.name], t + h)
            else:
                for inst in order:
                    inst.time = t
                    inst.set_inputs([values[i] for i in sources[inst.name]])
                    inst.do_step(t, h)
                    _publish(inst, values, out_slots[inst.name], t + h)
        except (FMICallException, SimulationError) as exc:
            error = inst.failure(exc.function, exc, [w for i in order for w in i.warnings]) \
                if isinstance(exc, FMICallException) else exc
            error.partial = Result(names, data[:k + 1].copy())
            raise error from None
        data[k + 1, 0] = t + h
        data[k + 1, 1:] = [values[i] for i in rec]
        if interrupted[0]:  # SIGINT only sets the flag (see _sigint_between_steps)
            stop = KeyboardInterrupt(f"interrupted at t = {t + h:.6g}")
            stop.partial = Result(names, data[:k + 2].copy())
            raise stop
        if progress is not None and _time.monotonic() - last_report > 1.0:
            last_report = _time.monotonic()
            progress((k + 1) / sc.n_steps)
    if progress is not None and _time.monotonic() - wall0 > 1.0:
        progress(1.0)
    return Result(names, data)


def _publish(inst: _Instance, values: List[float], slots: List[int], t: float) -> None:
    """Read the instance's outputs into the slots; stop on a non-finite value."""
    out = inst.get_outputs()
    for i, v in zip(slots, out):
        values[i] = v
    if not all(map(math.isfinite, out)):
        bad = [n for n, v in zip(inst.fetch_names, out) if not math.isfinite(v)]
        raise SimulationError(f"component {inst.name!r}: variable {bad[0]!r} is "
                              f"{out[inst.fetch_names.index(bad[0])]!r} at t = {t:.6g}: "
                              f"the simulation diverged")
