"""The co-simulation master: instantiate, initialise and step FMI 2.0 and FMI 3.0
co-simulation FMUs (master.instance3 for FMI 3.0; the FMI 2.0 names below have FMI 3.0 twins).

Stepping (fixed communication step h, t_k = start + k h):

- ``gauss-seidel`` (default): in the scenario's order, each component gets its inputs from the
  latest outputs (of components already stepped in this sweep: their new values; of the others:
  the values at t_k), takes fmi2DoStep(t_k, h), and publishes its outputs at once.  For the
  Sec. 4.1 loop in the order observer, controller, plant this is the sampled-data loop "sample
  x(t_k), estimate, compute u_k, hold u_k while the plant integrates": the observer reads x_n(t_k)
  and the u applied over [t_(k-1), t_k], the controller reads x(t_k) and d_hat_k, the plant
  integrates with u_k.
- ``jacobi``: every component gets its inputs from the outputs at t_k, then all step; one extra
  step of delay per connection compared with the ordered sweep.  Isolated components step at
  the same time (each in its process).

Initialisation: start values are set after fmi2Instantiate; in initialisation mode the connected
outputs are propagated to the inputs (one pass per component, in order), again after
fmi2ExitInitializationMode.  The first result row (t = start) holds every output then; row k + 1
holds every output after the sweep that advanced to t_(k+1), i.e. what each FMU reports at that
communication point (a discrete block's output there is the value it held over the last step).

Where each FMU runs: in this process (master.instance.LocalInstance: the C functions fmpy loaded,
called directly, value references batched into one fmi2SetReal / fmi2GetReal per component and
step), or, for the components the scenario or the caller isolates, in a worker process of its own
(master.isolate: the same calls, one round trip per component and step), so that a crash, an
``exit`` or a hang of the FMU ends only that process (FMI 2.0 and FMI 3.0 components alike).  Nothing here
is specific to pythonfmu: the master uses only the FMI 2.0 and FMI 3.0 APIs.  Before anything
is loaded, the FMUs that will share this process are checked for Python modules of one name in
two versions (master.fmu_modules).

Failures raise SimulationError naming the component, the call or variable, the status and the
time; its ``partial`` attribute holds the rows computed before the failure (every value finite),
or None when the run failed before the first communication point.  A stop signal (see
master.signals) raises Interrupted with the rows so far.  After a failure every instance is
freed without fmi2Terminate, an instance that returned fmi2Fatal not even freed (FMI 2.0 allows
no further call, for any instance of that FMU in the process).

End of a run: the result (or the rows so far and the error) goes to the caller's ``on_end``
first, and only then are the FMUs terminated and freed, so that an FMU that crashes the master
in fmi2Terminate or fmi2FreeInstance cannot take the written result with it; a failure there is
a warning (isolated: a crash or a hang too, master.isolate.proxy).
"""

from __future__ import annotations

import math
import signal
import time as _time
from contextlib import contextmanager
from typing import Callable, Dict, Iterable, List, Optional

import numpy as np
from fmpy.fmi1 import FMICallException

from . import archive, fmu_modules
from .errors import Interrupted, SimulationError, StopRequested, signal_name
from .instance import _LOG_TARGETS, LocalInstance, log  # noqa: F401 (_LOG_TARGETS re-exported)
from .instance3 import LocalInstance3
from .results import Result
from .scenario import Scenario
from .signals import Stop, stop_on_signals

# Older names, kept for the tests and benchmarks that drive single instances.
_Instance = LocalInstance
_extracted = archive.extracted

__all__ = ["Result", "SimulationError", "Interrupted", "simulate"]



def simulate(scenario: Scenario, progress: Optional[Callable[[float], None]] = None,
             fmi_logging: bool = False, isolate=None, step_timeout: Optional[float] = None,
             stop: Optional[Stop] = None,
             on_end: Optional[Callable[[Optional[Result], Optional[Exception]], None]] = None
             ) -> Result:
    """Run the scenario and return the recorded trajectories; raises SimulationError (with the
    rows computed so far in ``partial``) or Interrupted.

    progress: called with the fraction done about once a second; fmi_logging: trace every FMI
    call (logger ``gptc.fmi``, level INFO); isolate: components to run in worker processes of
    their own besides those the scenario isolates (True: all, an iterable: those names);
    step_timeout: seconds any one FMI call of an isolated component may take (None: no limit);
    stop: the stop request of the caller's signal handlers (master.signals, e.g. for SIGINT,
    SIGTERM and SIGHUP as master/run.py has it); by default the run installs its own in the
    main thread for SIGINT only; on_end: called once the step loop has ended and before the
    FMUs are freed (module docstring), with (the Result, None), or with (the rows so far or
    None, the SimulationError or Interrupted then raised) when the run failed after its FMUs
    were loaded; a signal meanwhile waits (``stop.running`` is off)."""
    isolated = _isolated_names(scenario, isolate)
    for note in scenario.notes:
        log.warning("[WARNING] master: %s", note)
    shared = [c for n, c in scenario.components.items() if n not in isolated]
    clashes = fmu_modules.clashes(shared)
    if clashes:
        name, problem = clashes[0]
        raise SimulationError(f"component {name!r}: {problem}")
    with _stop_guard(stop) as stop:
        stop.running, stop.in_process = True, bool(shared)
        try:
            return _simulate(scenario, isolated, shared, progress, fmi_logging, step_timeout,
                             stop, on_end)
        finally:
            stop.running = False


def _isolated_names(sc: Scenario, isolate) -> set:
    names = set(sc.isolated)
    if isolate is True:
        names |= set(sc.components)
    elif isolate:
        unknown = set(isolate) - set(sc.components)
        if unknown:
            raise SimulationError(f"isolate: unknown component(s) {', '.join(sorted(unknown))}")
        names |= set(isolate)
    return names


@contextmanager
def _stop_guard(stop: Optional[Stop]):
    """The caller's stop request, else one for Ctrl-C (SIGINT) as the master always had: other
    signals keep their meaning for a program that calls simulate (run.py handles them)."""
    if stop is not None:
        yield stop
    else:
        with stop_on_signals(signals=(signal.SIGINT,)) as own:
            yield own


def _simulate(sc: Scenario, isolated: set, shared, progress, fmi_logging, step_timeout,
              stop: Stop, on_end) -> Result:
    from .isolate.placement import one_cpu

    instances: Dict[str, object] = {}
    ok = False
    # isolated components: the master and its workers on one CPU (master.isolate.placement)
    with one_cpu(bool(isolated)) as cpus:
        try:
            for name, comp in sc.components.items():
                instances[name] = _make_instance(comp, name in isolated, fmi_logging,
                                                 step_timeout, stop, cpus)
            fmu_modules.remember(shared)
            for name in isolated:
                try:
                    instances[name].wait_loaded()
                except StopRequested as exc:
                    raise _interrupted(stop, exc.signum, sc.start, None, exc.doing) from None
            try:
                result = _run(sc, instances, progress, stop)
            except (SimulationError, Interrupted) as exc:
                _ended(stop, on_end, exc.partial, exc)
                raise
            ok = True
            _ended(stop, on_end, result, None)
            return result
        finally:
            _close_all(instances.values(), ok)


def _ended(stop: Stop, on_end, rows, error) -> None:
    """``on_end(rows, error)`` (see simulate) with the signals waiting meanwhile."""
    if on_end is None:
        return
    running, stop.running = stop.running, False
    try:
        on_end(rows, error)
    finally:
        stop.running = running


def _make_instance(comp, isolated: bool, fmi_logging: bool, step_timeout, stop, cpus=None):
    try:
        unzipdir = archive.extracted(comp.fmu)
    except archive.ArchiveError as exc:  # the message names the archive
        raise SimulationError(f"component {comp.name!r}: {exc}") from None
    if isolated:
        from .isolate.proxy import ProxyInstance

        return ProxyInstance(comp, unzipdir, fmi_logging, step_timeout, stop, cpus)
    try:
        if comp.fmi3:
            return LocalInstance3(comp, unzipdir, fmi_logging)
        return LocalInstance(comp, unzipdir, fmi_logging)
    except Exception as exc:  # fmpy: an unloadable library, a missing symbol, ...
        raise SimulationError(f"component {comp.name!r}: cannot load {comp.fmu.name}: "
                              f"{' | '.join(str(exc).split(chr(10)))}") from None


def _close_all(instances: Iterable, ok: bool) -> None:
    """Free every instance (see the module docstring); a failure here is only a warning."""
    instances = list(instances)
    # after fmi2Fatal no call to any instance of that FMU in this process
    dead = {inst.comp.fmu for inst in instances
            if inst.fatal and isinstance(inst, LocalInstance)}  # (LocalInstance3 too)
    for inst in instances:
        if isinstance(inst, LocalInstance) and inst.comp.fmu in dead:
            inst.fatal = True
        try:
            inst.close(ok)
        except Exception as exc:  # pragma: no cover - report, keep cleaning up
            log.warning("component %r: cleanup failed: %s", inst.name, exc)


def _interrupted(stop: Stop, signum: int, t: float, partial, doing: Optional[str] = None
                 ) -> Interrupted:
    """The Interrupted of a stop by ``signum`` at ``t`` with the rows ``partial`` (doing: the
    call an isolated component was stopped in); the stop request is acknowledged (or parked,
    master.signals)."""
    stop.acknowledge() or stop.park()
    doing = f" ({doing}: its worker process was stopped)" if doing else ""
    error = Interrupted(f"interrupted by {signal_name(signum)} at t = {t:.6g}{doing}", signum)
    error.partial = partial
    return error


def _run(sc: Scenario, instances: Dict[str, object], progress, stop: Stop) -> Result:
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
    plan = [(inst, sources[inst.name], out_slots[inst.name]) for inst in order]  # the step loop's
    values = [0.0] * len(slot)
    rec = [slot[key] for key in sc.record]

    stage = "instantiate"
    inst = order[0]
    try:
        for inst in order:
            inst.time = sc.start
            stage = "instantiate"
            inst.instantiate()
            stage = "setup"
            inst.setup_experiment(sc.start, sc.stop)
            stage = "setting start values"
            inst.set_start_values()
            inst.bind(inputs[inst.name], fetch[inst.name])
        for stage, call in (("enter", "enter_initialization_mode"),
                            ("exit", "exit_initialization_mode")):
            for inst in order:
                getattr(inst, call)()
                if inst.errors:  # an FMU may log an error and still return OK here
                    raise inst.failure(inst.FUNCTIONS[stage], None)
            for _ in order:  # propagate along chains of connections
                for inst in order:
                    _publish(inst, values, out_slots[inst.name], sc.start, inst.get_outputs())
                    inst.set_inputs([values[i] for i in sources[inst.name]])
    except FMICallException as exc:
        function = exc.function if stage != "setting start values" else \
            f"{exc.function} of the start values"
        raise inst.failure(function, exc.status) from None
    except StopRequested as exc:
        raise _interrupted(stop, exc.signum, sc.start, None, exc.doing) from None

    data = np.empty((sc.n_steps + 1, 1 + len(rec)))
    data[:, 0] = np.nan  # a row is complete once its time is set (_complete_rows)
    data[0, 1:] = [values[i] for i in rec]
    data[0, 0] = sc.start
    names = ["time"] + [f"{c}.{v}" for c, v in sc.record]
    stop.rows = lambda: Result(names, data[:_complete_rows(data)].copy())
    jacobi = sc.algorithm == "jacobi"
    wall0 = last_report = _time.monotonic()
    h = sc.step
    for k in range(sc.n_steps):
        t = sc.start + k * h
        try:
            if jacobi:
                for inst, src, dst in plan:
                    inst.begin_step(t, h, [values[i] for i in src])
                for inst, src, dst in plan:
                    _publish(inst, values, dst, t + h, inst.end_step())
            else:
                for inst, src, dst in plan:
                    _publish(inst, values, dst, t + h, inst.step(t, h, [values[i] for i in src]))
        except FMICallException as exc:
            error = inst.failure(exc.function, exc.status,
                                 [w for i in order for w in i.warnings])
            error.partial = Result(names, data[:k + 1].copy())
            raise error from None
        except SimulationError as error:
            error.partial = Result(names, data[:k + 1].copy())
            raise error from None
        except StopRequested as exc:
            raise _interrupted(stop, exc.signum, t, Result(names, data[:k + 1].copy()),
                               exc.doing) from None
        data[k + 1, 1:] = [values[i] for i in rec]
        data[k + 1, 0] = t + h
        if stop.signum:  # a signal only sets the flag (master.signals)
            raise _interrupted(stop, stop.signum, t + h, Result(names, data[:k + 2].copy()))
        if progress is not None and _time.monotonic() - last_report > 1.0:
            last_report = _time.monotonic()
            progress((k + 1) / sc.n_steps)
    if progress is not None and _time.monotonic() - wall0 > 1.0:
        progress(1.0)
    for inst in order:
        inst.time = sc.stop  # fmi2Terminate's messages
    return Result(names, data)


def _complete_rows(data: np.ndarray) -> int:
    """The number of leading rows whose time is set (values first, then the time)."""
    missing = np.isnan(data[:, 0])
    return int(missing.argmax()) if missing.any() else data.shape[0]


def _publish(inst, values: List[float], slots: List[int], t: float, out) -> None:
    """Store the instance's outputs in the slots; stop on a non-finite value."""
    for i, v in zip(slots, out):
        values[i] = v
    if not all(map(math.isfinite, out)):
        bad = [n for n, v in zip(inst.fetch_names, out) if not math.isfinite(v)]
        getter = "fmi3GetFloat64" if inst.api == "fmi3" else "fmi2GetReal"
        raise SimulationError(f"component {inst.name!r}: variable {bad[0]!r} read by {getter} "
                              f"is {out[inst.fetch_names.index(bad[0])]!r} at "
                              f"t = {t:.6g}: the simulation diverged")
