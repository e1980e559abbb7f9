"""The master's side of an isolated component: :class:`ProxyInstance`.

It starts the worker process (master.isolate.worker) at construction, in a session and
process group of its own, and asks it to load the FMU; :meth:`ProxyInstance.wait_loaded`
collects the answer, so the workers of all isolated components start at once.  Every FMI call
is a frame to the worker and a wait for its answer (master.isolate.protocol); the wait is a
``poll`` in slices of at most 0.25 s of the worker's pipe and of its process (a pidfd,
``os.pidfd_open``; where there is none, ``waitpid`` after every slice) that checks

- the worker's process: when it has ended (whether or not a process the FMU forked still holds
  the pipe open) the call page says in which FMI function it died, ``waitpid`` how (a signal or
  an exit status);
- the bound of the call: loading the FMU :data:`LOAD_TIMEOUT`; every FMI call ``timeout``
  (from ``--step-timeout``; None: no limit); fmi2Terminate and fmi2FreeInstance ``timeout`` or
  else :data:`CLOSE_TIMEOUT`; past it the worker is killed;
- the stop request of a signal (``stop.signum``, see master.signals): StopRequested.

Each becomes one SimulationError (or StopRequested) naming the component, the call and the
time; afterwards the proxy makes no further FMI call through that worker: :meth:`close` kills
it.  A healthy worker is closed with fmi2Terminate (after a run that ended well) and
fmi2FreeInstance (never after fmi2Fatal), and then kept, idle, for the next instance of the same
FMU in this process (at most :data:`POOL_SIZE` per FMU): the cases of a sweep reuse the workers
with the FMU loaded instead of starting a process per component and case (about 0.3 s of CPU
each).  A crash, an error or a hang in fmi2Terminate or fmi2FreeInstance is a warning naming
the component and its FMU (the run's results are written before the FMUs are freed,
master.cosim).  Idle workers end with the process (``QUIT`` at exit, the end of their pipe, or
PR_SET_PDEATHSIG), or at once when :func:`close_idle_workers` is called.  A worker is never
just ended: its whole process group is killed, so that no process the FMU started outlives it
(one that made a session of its own escapes this).
"""

from __future__ import annotations

import atexit
import json
import math
import mmap
import os
import select
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path
from typing import Dict, List, Optional

from fmpy.fmi1 import FMICallException

from master.errors import SimulationError, StopRequested, signal_name
from master.instance import FATAL, OK_STATUS, Instance, start_values_by_type, status_name
from master.instance3 import LocalInstance3, layout, start_values3, terminate_error
from master.isolate.placement import pin
from master.isolate.protocol import (ANSWER, CALL, CALLS, HEADER, LOG, MAX_FRAME, QUIT, STEP,
                                     STEPPED, STEPPED_HEAD, TERMINATED, TRACE, frame, json_frame,
                                     write_all)

ROOT = Path(__file__).resolve().parent.parent.parent
#: Python code that starts a worker (the project appended to sys.path: the FMU's own bundled
#: modules, put first by pythonfmu, win)
_BOOT = (f"import sys; sys.path.append({str(ROOT)!r}); "
         f"from master.isolate.worker import main; main()")
SLICE = 0.25           # s between checks of the stop request while waiting
LOAD_TIMEOUT = 120.0   # s to start the worker and load the FMU (not --step-timeout's)
CLOSE_TIMEOUT = 5.0    # s for fmi2Terminate / fmi2FreeInstance without --step-timeout, and
                       # for the worker's exit at the end
_POLL_IN = select.POLLIN | select.POLLPRI | select.POLLHUP | select.POLLERR
POOL_SIZE = 8          # idle workers kept per FMU
#: (extracted FMU, fmi_logging) -> idle workers: (process, request fd, reply fd, page, pidfd)
_IDLE: Dict[tuple, List[tuple]] = {}


class WorkerFailure(SimulationError):
    """The worker process died, hung past the timeout or broke the protocol."""


class ProxyInstance(Instance):
    """An FMU instance in a worker process of its own (see the module docstring).

    comp: the scenario's Component; unzipdir: the extracted FMU; fmi_logging: trace every FMI
    call (the worker sends the lines); timeout: seconds any one FMI call may take (None: no
    limit); stop: an object whose ``signum`` becomes non-zero when a signal asks the run to
    stop (master.signals.Stop), or None; cpus: the CPUs the worker runs on
    (master.isolate.placement; None: wherever the master may run)."""

    def __init__(self, comp, unzipdir: str, fmi_logging: bool = False,
                 timeout: Optional[float] = None, stop=None, cpus=None):
        super().__init__(comp)
        if comp.fmi3:  # the FMI 3.0 calls and their names (master.instance3)
            self.api, self.FUNCTIONS = LocalInstance3.api, LocalInstance3.FUNCTIONS
        self.start_time = self.stop_time = 0.0
        self.in_pos = self.out_pos = None  # FMI 3.0: the bound names' places in the arrays
        self.timeout, self.stop = timeout, stop
        self.alive = False
        self.busy: Optional[str] = None   # the call in flight (fmi2DoStep: begin_step sent,
                                          # end_step not yet read)
        self.closing = False
        self.interrupted = False
        self.buf = b""
        self.n_in = self.n_out = 0
        self.key = (unzipdir, bool(fmi_logging))
        self.reused = self._adopt_idle()
        if self.reused:
            pin(self.proc.pid, cpus)
            return
        md = comp.model_description
        page_fd = os.memfd_create("gptc-fmu-call")
        os.ftruncate(page_fd, mmap.PAGESIZE)
        self.page = mmap.mmap(page_fd, mmap.PAGESIZE)
        req_r, self.wfd = os.pipe()
        self.rfd, rep_w = os.pipe()
        try:
            self.proc = subprocess.Popen(
                [sys.executable, "-c", _BOOT, str(req_r), str(rep_w), str(page_fd),
                 str(os.getpid())], pass_fds=(req_r, rep_w, page_fd),
                stdin=subprocess.DEVNULL, stdout=_stdout_for_fmus(), start_new_session=True)
        except OSError as exc:
            for fd in (self.wfd, self.rfd):
                os.close(fd)
            raise SimulationError(f"component {self.name!r}: cannot start its worker process: "
                                  f"{exc.strerror or exc}") from None
        finally:
            for fd in (req_r, rep_w, page_fd):
                os.close(fd)
        pin(self.proc.pid, cpus)
        self.pidfd = _pidfd(self.proc.pid)
        self._watch()
        self._send_call("loading the FMU", ["load", md.guid, unzipdir,
                                            md.coSimulation.modelIdentifier, comp.name,
                                            bool(fmi_logging), md.fmiVersion])

    def _adopt_idle(self) -> bool:
        """Take an idle worker of the same FMU (the FMU loaded) if one is still alive."""
        idle = _IDLE.get(self.key, [])
        while idle:
            worker = idle.pop()
            if worker[0].poll() is None:
                self.proc, self.wfd, self.rfd, self.page, self.pidfd = worker
                self._watch()
                return True
            _release(worker)
        return False

    def _watch(self) -> None:
        """The worker is this proxy's: poll its pipe and its process."""
        self.alive = True
        self.poller = select.poll()
        self.poller.register(self.rfd, _POLL_IN)
        if self.pidfd is not None:
            self.poller.register(self.pidfd, select.POLLIN)

    # -- frames -------------------------------------------------------------------------
    def _send_call(self, function: str, message: list) -> None:
        self.busy = function
        self.mark = self.seq
        self.t_call = time.monotonic()
        try:
            write_all(self.wfd, json_frame(CALL, message))
        except OSError:  # the worker is gone: its answer will tell
            pass

    def _answer(self) -> dict:
        """The ANSWER to the call in flight (LOG and TRACE frames handled on the way)."""
        kind, payload = self._receive()
        if kind != ANSWER:
            raise self._broken(f"a frame of kind {kind} instead of an answer")
        self.busy = None
        try:
            return json.loads(payload)
        except ValueError:
            raise self._broken("an answer that is not JSON") from None

    def _call(self, function: str, *message) -> dict:
        """One CALL and its answer; raises FMICallException for a status worse than
        Warning, SimulationError when fmpy raised in the worker."""
        self._send_call(function, list(message))
        answer = self._answer()
        if "error" in answer:
            raise SimulationError(f"component {self.name!r}: {function} failed: "
                                  f"{answer['error']}")
        status = answer.get("status")
        if status is not None and status > OK_STATUS:
            raise FMICallException(function=function, status=status)
        return answer

    def _receive(self):
        """The next ANSWER or STEPPED frame as (kind, payload)."""
        while True:
            buf = self.buf
            while len(buf) >= HEADER.size:
                n, kind = HEADER.unpack_from(buf)
                if n > MAX_FRAME:
                    raise self._broken(f"a frame of {n} bytes")
                end = HEADER.size + n
                if len(buf) < end:
                    break
                payload, buf = buf[HEADER.size:end], buf[end:]
                self.buf = buf
                if kind == LOG:
                    self.log(payload[0], payload[1:].decode("utf-8", "replace"))
                elif kind == TRACE:
                    self.trace(payload.decode("utf-8", "replace"))
                elif kind in (ANSWER, STEPPED):
                    return kind, payload
                else:
                    raise self._broken(f"a frame of unknown kind {kind}")
            self._wait()
            chunk = os.read(self.rfd, 1 << 16)
            if not chunk:
                raise self._died()
            self.buf = self.buf + chunk if self.buf else chunk

    def _bound(self) -> Optional[float]:
        """Seconds the call in flight may take (see the module docstring), None: no limit."""
        if self.busy == "loading the FMU":
            return LOAD_TIMEOUT
        if self.closing:
            return self.timeout if self.timeout is not None else CLOSE_TIMEOUT
        return self.timeout

    def _readable(self, ms: int) -> bool:
        """True when the worker's pipe is readable within ``ms`` milliseconds, False when not;
        WorkerFailure when the worker's process has ended and nothing is left to read (a
        process the FMU forked may hold the pipe open: its end is not awaited)."""
        events = self.poller.poll(ms)
        if not events and (self.pidfd is not None or self.proc.poll() is None):
            return False
        if any(fd == self.rfd for fd, _ in events):
            return True
        # the process ended: what it wrote before comes first
        if select.select([self.rfd], [], [], 0)[0]:
            return True
        raise self._died()

    def _wait(self) -> None:
        """Until the worker's pipe is readable: raises when the worker died, on the call's
        bound or on a stop request."""
        timeout = self._bound()
        while True:
            wait = SLICE
            if timeout is not None:
                left = self.t_call + timeout - time.monotonic()
                if left <= 0:
                    raise self._timed_out(timeout)
                wait = min(wait, left)
            if self._readable(math.ceil(wait * 1000)):
                return
            if self.stop is not None and self.stop.signum and not self.closing:
                self.interrupted = True  # in a call: close() kills the worker
                raise StopRequested(self.stop.signum,
                                    f"component {self.name!r} was in {self._doing()}")

    # -- what went wrong ------------------------------------------------------------------
    def _doing(self) -> str:
        return CALLS[self.page[0]] if 0 < self.page[0] < len(CALLS) else \
            (self.busy or "a call")

    def _said(self) -> str:
        said = self.said_in_call()
        return f" (the FMU logged: {'; '.join(said[-3:])})" if said else ""

    def _failure(self, doing: str, how: str) -> WorkerFailure:
        """The WorkerFailure of the call ``doing`` (``how``: what happened, also kept as the
        attribute ``how``)."""
        where = f"{doing} at t = {self.time:.6g}" if math.isfinite(self.time) else doing
        error = WorkerFailure(f"component {self.name!r}: {where} failed: {how}")
        error.function, error.how = doing, how
        return error

    def _died(self) -> WorkerFailure:
        doing = self._doing()
        try:
            code = self.proc.wait(timeout=CLOSE_TIMEOUT)
        except subprocess.TimeoutExpired:  # the pipe closed, the process lingers
            self.proc.kill()
            code = self.proc.wait()
        self._gone()
        if code < 0:
            how = f"the FMU crashed its worker process ({signal_name(-code)}: " \
                  f"{signal.strsignal(-code) or 'signal'})"
        else:
            how = f"the FMU ended its worker process (exit status {code})"
        return self._failure(doing, how + self._said())

    def _timed_out(self, timeout: float) -> WorkerFailure:
        doing = self._doing()
        self._kill()
        option = " (the bound of loading an FMU)" if doing == "loading the FMU" else \
            "" if self.closing and self.timeout is None else " (--step-timeout)"
        return self._failure(doing, f"no answer within {timeout:g} s{option}, its worker "
                                    f"process was killed{self._said()}")

    def _broken(self, what: str) -> WorkerFailure:
        doing = self._doing()
        self._kill()
        return self._failure(doing, f"its worker process sent {what}, it was killed")

    def _kill(self) -> None:
        if self.alive:
            _kill_group(self.proc)
            self.proc.wait()
        self._gone()

    def _gone(self) -> None:
        """The worker is dead (what the FMU started in its group killed too): no further FMI
        call can be made."""
        if self.alive:
            self.alive = False
            self.fatal = True
            _kill_group(self.proc)
            _release((self.proc, self.wfd, self.rfd, self.page, self.pidfd))

    # -- before the step loop -------------------------------------------------------------
    def wait_loaded(self) -> None:
        """The answer to the load request sent at construction."""
        if self.reused:
            return
        answer = self._answer()
        if "error" in answer:
            raise SimulationError(f"component {self.name!r}: cannot load "
                                  f"{self.comp.fmu.name}: {answer['error']}")

    def instantiate(self) -> None:
        """fmi2Instantiate (fmi3InstantiateCoSimulation) in the worker (logging on);
        SimulationError when it returns NULL."""
        self._send_call(self.FUNCTIONS["instantiate"], ["instantiate", True, self.name])
        if self._answer().get("status") is None:
            raise self.null_failure()
        self.instantiated = True

    def setup_experiment(self, start: float, stop: float) -> None:
        """fmi2SetupExperiment with the ``start`` and ``stop`` time (FMI 3.0: remembered for
        fmi3EnterInitializationMode)."""
        self.start_time, self.stop_time = start, stop
        if self.api == "fmi2":
            self._call("fmi2SetupExperiment", "setupExperiment", start, stop)

    def set_start_values(self) -> None:
        """The component's start values, one set call per type; FMI 3.0: the structural
        parameters first, in configuration mode (as master.instance3 sets them)."""
        if self.api == "fmi2":
            self._set_values(start_values_by_type(self.comp))
            return
        structural, others = start_values3(self.comp)
        if structural:
            self._call("fmi3EnterConfigurationMode", "enterConfigurationMode")
            self._set_values(structural)
            self._call("fmi3ExitConfigurationMode", "exitConfigurationMode")
        self._set_values(others)

    def _set_values(self, by_type: dict) -> None:
        """One set call per type: {type: (value references, values)}."""
        for kind, (vrs, values) in by_type.items():
            self._call(f"{self.api}Set{kind}", "set", kind, vrs, values)

    def enter_initialization_mode(self) -> None:
        """fmi2EnterInitializationMode (fmi3EnterInitializationMode with the start and stop
        time) in the worker."""
        times = (self.start_time, self.stop_time) if self.api == "fmi3" else ()
        self._call(self.FUNCTIONS["enter"], "enterInitializationMode", *times)

    def exit_initialization_mode(self) -> None:
        """fmi2ExitInitializationMode (fmi3ExitInitializationMode) in the worker."""
        self._call(self.FUNCTIONS["exit"], "exitInitializationMode")

    def bind(self, inputs: List[str], fetch: List[str]) -> None:
        """The value references of the ``inputs`` written and the variables read (``fetch``)
        every step, sent to the worker once; the frames' layouts prepared.  FMI 3.0: the
        variables whole (master.instance3.layout), the input values kept here, in which the
        bound names' values are put in their places."""
        self.fetch_names = fetch
        if self.api == "fmi3":
            in_vrs, self.in_buf, self.in_pos = layout(self.comp, inputs, True)
            out_vrs, out_buf, self.out_pos = layout(self.comp, fetch, False)
            self.n_in, self.n_out = len(self.in_buf), len(out_buf)
            self._call("bind", "bind", in_vrs, out_vrs, self.n_in, self.n_out)
        else:
            var = self.comp.variables
            self.n_in, self.n_out = len(inputs), len(fetch)
            self._call("bind", "bind", [var[n].valueReference for n in inputs],
                       [var[n].valueReference for n in fetch])
        self._step_frame = struct.Struct(f"<IBdd{self.n_in}d")
        self._step_size = self._step_frame.size - HEADER.size
        self._small_step = self._step_frame.size <= select.PIPE_BUF
        self._stepped = struct.Struct(f"<IBBB{self.n_out}d")
        self._slice_ms = int(SLICE * 1000)

    # -- the step loop ----------------------------------------------------------------------
    def _inputs(self, values: List[float]) -> List[float]:
        """What the worker sets: the bound inputs' ``values``; FMI 3.0: the input variables'
        values whole, ``values`` put in their places."""
        if self.in_pos is None:
            return values
        buf = self.in_buf
        for i, value in zip(self.in_pos, values):
            buf[i] = value
        return buf

    def _outputs(self, out: List[float]) -> List[float]:
        """The bound names' values among those the worker read, ``out``."""
        return out if self.out_pos is None else [out[i] for i in self.out_pos]

    def set_inputs(self, values: List[float]) -> None:
        """fmi2SetReal (fmi3SetFloat64) of the bound inputs (``values`` in their order)."""
        if self.n_in:
            self._call(_TRANSFER[self.api][0], "setInputs", list(self._inputs(values)))

    def get_outputs(self) -> List[float]:
        """fmi2GetReal (fmi3GetFloat64) of the bound variables."""
        if not self.n_out:
            return []
        return self._outputs(self._call(_TRANSFER[self.api][1], "getOutputs")["value"])

    def begin_step(self, t: float, h: float, values: List[float]) -> None:
        """Send the step (the inputs ``values``, fmi2DoStep(t, h), the outputs) without waiting
        for the answer."""
        self.time = t
        self.mark = self.seq
        self.busy = self.FUNCTIONS["step"]
        if self.timeout is not None:
            self.t_call = time.monotonic()
        if self.in_pos is not None:
            values = self._inputs(values)
        try:
            if self._small_step:
                os.write(self.wfd, self._step_frame.pack(self._step_size, STEP, t, h, *values))
            else:
                write_all(self.wfd, self._step_frame.pack(self._step_size, STEP, t, h, *values))
        except OSError:  # the worker is gone: the answer's wait will tell
            pass

    def end_step(self) -> List[float]:
        """The answer to :meth:`begin_step`: the outputs."""
        if not self.buf:  # the usual case: one read, one STEPPED frame
            if self.timeout is not None or not self._readable(self._slice_ms):
                self._wait()
            data = os.read(self.rfd, 1 << 16)
            if not data:
                raise self._died()
            if len(data) == self._stepped.size and data[4] == STEPPED:
                _, _, status, call, *out = self._stepped.unpack(data)
                self.busy = None
                if status > OK_STATUS:
                    raise FMICallException(function=_call_name(call), status=status)
                if call & TERMINATED:
                    raise terminate_error(self, self.time, status)
                return out if self.out_pos is None else self._outputs(out)
            self.buf = data
        kind, payload = self._receive()
        if kind != STEPPED:
            raise self._broken(f"a frame of kind {kind} instead of a step's answer")
        self.busy = None
        status, call = STEPPED_HEAD.unpack_from(payload)
        if status > OK_STATUS:
            raise FMICallException(function=_call_name(call), status=status)
        if call & TERMINATED:
            raise terminate_error(self, self.time, status)
        if len(payload) != STEPPED_HEAD.size + 8 * self.n_out:
            raise self._broken("a step's answer of the wrong length")
        return self._outputs(list(struct.unpack_from(f"<{self.n_out}d", payload,
                                                     STEPPED_HEAD.size)))

    def step(self, t: float, h: float, values: List[float]) -> List[float]:
        """fmi2SetReal(inputs = ``values``), fmi2DoStep(t, h), fmi2GetReal(outputs) in one
        round trip: the outputs."""
        self.begin_step(t, h, values)
        return self.end_step()

    # -- after the run ----------------------------------------------------------------------
    def close(self, ok: bool) -> None:
        """fmi2Terminate (after a run that ended well, ``ok``), fmi2FreeInstance (not after
        fmi2Fatal) and the worker kept for reuse or ended; a worker that is in a call, dead or
        unresponsive is killed.  A failure of fmi2Terminate or fmi2FreeInstance is a warning
        (:meth:`cleanup_warning`)."""
        if not self.alive:
            return
        self.closing = True
        self.t_call = time.monotonic()
        try:
            if self.interrupted:
                return  # stopped while in a call: killed below
            if self.busy == self.FUNCTIONS["step"]:
                self.end_step()  # a Jacobi step of this component that another one cut short
            if self.busy is None:
                if self.instantiated and not self.fatal:
                    if ok:
                        self._cleanup_call(f"{self.api}Terminate", "terminate")
                    if not self.fatal:
                        self._cleanup_call(f"{self.api}FreeInstance", "free")
                        self.instantiated = False
                if not self.fatal and not self.buf and self._keep_idle():
                    return
                self.instantiated = False
                write_all(self.wfd, frame(QUIT))
                self.proc.wait(timeout=CLOSE_TIMEOUT)
        except (SimulationError, FMICallException, StopRequested, OSError,
                subprocess.TimeoutExpired):
            pass
        self._kill()

    def _cleanup_call(self, function: str, method: str) -> None:
        """fmi2Terminate or fmi2FreeInstance (``function``, the worker's ``method``); a
        status worse than Warning, a crash or a hang is a warning, and raises on after a crash
        or a hang (the worker is gone)."""
        self.t_call = time.monotonic()
        try:
            self._call(function, method)
        except FMICallException as exc:
            self.fatal = exc.status >= FATAL
            self.cleanup_warning(function, status_name(exc.status, self.api))
        except SimulationError as exc:  # a crash, a hang (the worker is gone), fmpy raised
            self.cleanup_warning(function, getattr(exc, "how", None) or str(exc))
            raise

    def _keep_idle(self) -> bool:
        """Hand the healthy worker (its instance freed) to the idle pool; False when full."""
        idle = _IDLE.setdefault(self.key, [])
        if len(idle) >= POOL_SIZE:
            return False
        if not _IDLE_CLEANUP:
            atexit.register(close_idle_workers)
            _IDLE_CLEANUP.append(True)
        idle.append((self.proc, self.wfd, self.rfd, self.page, self.pidfd))
        self.alive = False  # this proxy is done with it
        return True


_IDLE_CLEANUP: List[bool] = []


def close_idle_workers() -> None:
    """End every idle worker of this process (QUIT, then a kill if it lingers) and its process
    group."""
    for idle in _IDLE.values():
        while idle:
            worker = idle.pop()
            proc = worker[0]
            try:
                write_all(worker[1], frame(QUIT))
                proc.wait(timeout=CLOSE_TIMEOUT)
            except (OSError, subprocess.TimeoutExpired):
                proc.kill()
                proc.wait()
            _kill_group(proc)
            _release(worker)


def _pidfd(pid: int) -> Optional[int]:
    """A file descriptor that becomes readable when the process ``pid`` ends (Linux >= 5.3),
    or None."""
    try:
        return os.pidfd_open(pid)
    except (AttributeError, OSError):
        return None


def _kill_group(proc) -> None:
    """SIGKILL the process group of the worker ``proc`` (it leads its session): the worker, if
    alive, and every process the FMU started in it."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except OSError:  # the group is empty
        pass


def _release(worker: tuple) -> None:
    """Close a worker's file descriptors and call page: (process, request fd, reply fd, page,
    pidfd)."""
    _, wfd, rfd, page, pidfd = worker
    for fd in (wfd, rfd, pidfd):
        if fd is not None:
            try:
                os.close(fd)
            except OSError:
                pass
    page.close()


def _call_name(index: int) -> str:
    index &= ~TERMINATED
    return CALLS[index] if 0 < index < len(CALLS) else "a call"


#: the set and get of the step loop by the FMU's api
_TRANSFER = {"fmi2": ("fmi2SetReal", "fmi2GetReal"), "fmi3": ("fmi3SetFloat64", "fmi3GetFloat64")}


def _stdout_for_fmus():
    """Where an FMU's printf goes in a worker: the master's stderr (its stdout carries the
    results), or nowhere when the master has no stderr."""
    try:
        os.fstat(2)
        return 2
    except OSError:
        return subprocess.DEVNULL


__all__ = ["ProxyInstance", "WorkerFailure", "status_name"]
