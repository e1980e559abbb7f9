"""An FMU worker process:  python -m master.isolate.worker REQUEST_FD REPLY_FD PAGE_FD PARENT

Started by master.isolate.proxy, one per isolated component: it loads the component's FMU (an
extracted folder the master made) with fmpy, an FMI 2.0 or an FMI 3.0 one, and answers the
master's frames (master.isolate.protocol) until ``QUIT`` or the end of the request pipe, then
ends normally.

The methods a ``CALL`` frame names: ``load`` (guid, unzipdir, modelIdentifier, instanceName,
fmi_logging, fmiVersion), ``instantiate`` (loggingOn, instanceName), ``setupExperiment``
(start, stop; FMI 2.0), ``set`` (type, value references, values), ``enterConfigurationMode``
and ``exitConfigurationMode`` (FMI 3.0), ``enterInitializationMode`` (FMI 3.0: start, stop),
``exitInitializationMode``, ``bind`` (input value references, output value references, and for
FMI 3.0 the numbers of values they hold), ``setInputs`` (values), ``getOutputs``,
``terminate``, ``free``.  Each answers ``{"status": s}`` (and ``"value"``), ``{"status": null}``
for an fmi2Instantiate (fmi3InstantiateCoSimulation) that returned NULL, or ``{"error":
text}`` when fmpy raised (a library that does not load).  The FMI functions are the FMU's
version's (``api``, "fmi2" or "fmi3"): fmi2SetReal / fmi3SetFloat64, fmi2Set<Type> /
fmi3Set<Type>, and so on; the master's side (master.isolate.proxy) follows master.instance3
for FMI 3.0 (what it sets when, the arrays whole).

The worker dies with the master (PR_SET_PDEATHSIG, and the end of the request pipe), runs in a
session of its own (a Ctrl-C in the terminal reaches only the master, which decides), and
sends the FMU's log messages as soon as they are logged.
"""

from __future__ import annotations

import ctypes
import json
import mmap
import os
import signal
import struct
import sys
import threading

from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real,
                       fmi2ValueReference)

from master.isolate.protocol import (ANSWER, CALL, CALL_INDEX, HEADER, LOG, QUIT, STEP,
                                     STEPPED, TERMINATED, TRACE, frame, json_frame, write_all)

#: the FMI functions of the step loop (set, get, step) by the FMU's ``api``
_STEP_FUNCTIONS = {"fmi2": ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep"),
                   "fmi3": ("fmi3SetFloat64", "fmi3GetFloat64", "fmi3DoStep")}

_PR_SET_PDEATHSIG = 1


def _die_with(parent: int) -> None:
    """SIGKILL this process when the master's thread that started it ends (Linux)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):  # pragma: no cover - not Linux: the pipe's end remains
        pass
    if os.getppid() != parent:  # the master ended before prctl took effect
        sys.exit(1)


class Worker:
    """The loop answering the master's frames (see the module docstring).

    request_fd, reply_fd: the pipes' ends the frames are read from and written to; page_fd: the
    memfd of the shared call page (master.isolate.protocol)."""

    def __init__(self, request_fd: int, reply_fd: int, page_fd: int):
        self.rfd, self.wfd = request_fd, reply_fd
        self.page = mmap.mmap(page_fd, mmap.PAGESIZE)
        self.lock = threading.Lock()  # LOG frames may come from an FMU's own threads
        self.buf = b""
        self.fmu = None
        self.api = "fmi2"
        self.raw = None
        self.pages = (0, 0, 0)  # the call page's values of the set, the step and the get
        self.terminate = None   # FMI 3.0: fmi3DoStep's terminateSimulation flag
        self.n_in = self.n_out = 0
        self.callbacks = None
        self.step_frame = None  # struct of a whole STEP frame, after bind

    # -- frames ---------------------------------------------------------------------------
    def send(self, data: bytes) -> None:
        """Write the frame ``data`` to the master (whole, one writer at a time)."""
        with self.lock:
            write_all(self.wfd, data)

    def answer(self, **value) -> None:
        """The ANSWER frame to a CALL: the keywords ``value`` as a JSON object."""
        self.send(json_frame(ANSWER, value))

    def read_frame(self):
        """(kind, payload), or None when the master closed the pipe.  A STEP frame that
        arrives alone is handled at once (kind None)."""
        if not self.buf and self.step_frame is not None:  # the step loop: one frame per read
            data = os.read(self.rfd, 1 << 16)
            if not data:
                return None
            if len(data) == self.step_frame.size and data[4] == STEP:
                self.step(data)
                return (None, None)
            self.buf = data
        while True:
            if len(self.buf) >= HEADER.size:
                n, kind = HEADER.unpack_from(self.buf)
                if len(self.buf) >= HEADER.size + n:
                    payload = self.buf[HEADER.size:HEADER.size + n]
                    self.buf = self.buf[HEADER.size + n:]
                    return kind, payload
            chunk = os.read(self.rfd, 1 << 16)
            if not chunk:
                return None
            self.buf = self.buf + chunk if self.buf else chunk

    def serve(self) -> None:
        """Answer the frames (STEP: :meth:`step`; CALL: the do_<method> it names, an exception
        answered as ``{"error": text}``) until QUIT or the end of the request pipe."""
        while True:
            got = self.read_frame()
            if got is None or got[0] == QUIT:
                return
            kind, payload = got
            if kind == STEP:
                self.step(HEADER.pack(len(payload), STEP) + payload)
            elif kind == CALL:
                method, *args = json.loads(payload)
                try:
                    getattr(self, f"do_{method}")(*args)
                except Exception as exc:  # fmpy: a library that does not load, ...
                    self.page[0] = 0
                    self.answer(error=f"{type(exc).__name__}: {exc}")

    # -- the FMU's messages -------------------------------------------------------------
    def _log(self, env, instance_name, status, category, message) -> None:
        text = message.decode("utf-8", "replace") if message else ""
        self.send(frame(LOG, bytes([min(max(int(status), 0), 255)]) + text.encode()))

    def _log3(self, env, status, category, message) -> None:
        """An FMI 3.0 FMU's message (its logMessage callback has no instance name)."""
        self._log(env, None, status, category, message)

    def _trace(self, message: str) -> None:
        self.send(frame(TRACE, message.encode("utf-8", "replace")))

    def _enter(self, function: str) -> None:
        self.page[0] = CALL_INDEX[function]

    def _status(self, function: str, call) -> None:
        """Run an fmpy wrapper and answer with its status."""
        self._enter(function)
        try:
            result = call()
            status = result if isinstance(result, int) else 0
        except FMICallException as exc:
            status = exc.status
        self.page[0] = 0
        self.answer(status=status)

    # -- calls ------------------------------------------------------------------------------
    def do_load(self, guid, unzipdir, model_identifier, instance_name, fmi_logging,
                fmi_version="2.0") -> None:
        """Load the FMU extracted in ``unzipdir`` (fmpy's FMU2Slave, or FMU3Slave for an
        ``fmi_version`` 3.x, with the ``guid`` (the instantiation token), ``model_identifier``
        and ``instance_name``; ``fmi_logging``: trace every call)."""
        self._enter("loading the FMU")
        self.api = "fmi3" if str(fmi_version).startswith("3.") else "fmi2"
        if self.api == "fmi3":
            from fmpy.fmi3 import FMU3Slave

            slave = FMU3Slave
        else:
            slave = FMU2Slave
        self.fmu = slave(guid=guid, unzipDirectory=unzipdir, instanceName=instance_name,
                         modelIdentifier=model_identifier,
                         fmiCallLogger=self._trace if fmi_logging else None)
        if self.api == "fmi2":
            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(self._log)
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            try:
                from fmpy.logging import addLoggerProxy
                addLoggerProxy(ctypes.byref(cb))
            except Exception:  # pragma: no cover - messages stay unformatted
                pass
            self.callbacks = cb
        names = _STEP_FUNCTIONS[self.api]
        self.pages = tuple(CALL_INDEX[n] for n in names)
        raw = getattr(self.fmu, "_functions", None) if not fmi_logging else None
        if raw and all(n in raw for n in names):
            self.raw = tuple(raw[n] for n in names)
        else:
            self.raw = tuple(getattr(self.fmu, n) for n in names)
        self.page[0] = 0
        self.answer(status=0)

    def do_instantiate(self, logging_on, instance_name=None) -> None:
        """fmi2Instantiate (fmpy's FMU2Slave.instantiate, loggingOn = ``logging_on``; FMI 3.0:
        fmi3InstantiateCoSimulation, no event mode, no early return), renamed
        ``instance_name`` first when given (a worker reused for another component)."""
        if instance_name is not None:  # a worker reused for another component
            self.fmu.instanceName = instance_name
        try:
            if self.api == "fmi3":
                self._enter("fmi3InstantiateCoSimulation")
                self.fmu.instantiate(loggingOn=bool(logging_on), logMessage=self._log3)
            else:
                self._enter("fmi2Instantiate")
                self.fmu.instantiate(callbacks=self.callbacks, loggingOn=bool(logging_on))
            status = 0
        except Exception:  # fmpy: "Failed to instantiate model" (NULL)
            status = None
        self.page[0] = 0
        self.answer(status=status)

    def do_setupExperiment(self, start, stop) -> None:
        """fmi2SetupExperiment (fmpy's FMU2Slave.setupExperiment) from ``start`` to ``stop``."""
        self._status("fmi2SetupExperiment",
                     lambda: self.fmu.setupExperiment(startTime=start, stopTime=stop))

    def do_set(self, kind, vrs, values) -> None:
        """fmi2Set<kind> (fmpy's FMU2Slave.setReal, ...; FMI 3.0: fmi3Set<kind>) of the value
        references ``vrs`` to ``values``; ``kind``: Real, Integer, Boolean or String (FMI 3.0:
        a type of master.instance3.SETTERS, an array's elements in ``values`` in order)."""
        if kind == "String":
            values = [str(v) for v in values]
        self._status(f"{self.api}Set{kind}",
                     lambda: getattr(self.fmu, f"set{kind}")(vrs, values))

    def do_enterConfigurationMode(self) -> None:
        """fmi3EnterConfigurationMode (the structural parameters are set in it)."""
        self._status("fmi3EnterConfigurationMode", self.fmu.enterConfigurationMode)

    def do_exitConfigurationMode(self) -> None:
        """fmi3ExitConfigurationMode."""
        self._status("fmi3ExitConfigurationMode", self.fmu.exitConfigurationMode)

    def do_enterInitializationMode(self, *times) -> None:
        """fmi2EnterInitializationMode (fmpy's FMU2Slave.enterInitializationMode); FMI 3.0:
        fmi3EnterInitializationMode with ``times`` (start, stop), no tolerance."""
        if self.api == "fmi3":
            start, stop = times
            self._status("fmi3EnterInitializationMode", lambda: self.fmu.enterInitializationMode(
                startTime=start, stopTime=stop))
        else:
            self._status("fmi2EnterInitializationMode", self.fmu.enterInitializationMode)

    def do_exitInitializationMode(self) -> None:
        """fmi2ExitInitializationMode (fmi3ExitInitializationMode)."""
        self._status(f"{self.api}ExitInitializationMode", self.fmu.exitInitializationMode)

    def do_bind(self, in_vrs, out_vrs, n_in=None, n_out=None) -> None:
        """The value references of the inputs written (``in_vrs``) and the variables read
        (``out_vrs``) every step: ctypes arrays and the STEP frame's layout prepared.  FMI
        3.0: ``n_in`` and ``n_out`` values (arrays whole) for them, and fmi3DoStep's flags."""
        self.n_in = len(in_vrs) if n_in is None else n_in
        self.n_out = len(out_vrs) if n_out is None else n_out
        self.in_vr = (fmi2ValueReference * len(in_vrs))(*in_vrs)
        self.in_val = (fmi2Real * self.n_in)()
        self.out_vr = (fmi2ValueReference * len(out_vrs))(*out_vrs)
        self.out_val = (fmi2Real * self.n_out)()
        self.set_args = (self.in_vr, len(in_vrs), self.in_val)
        self.get_args = (self.out_vr, len(out_vrs), self.out_val)
        if self.api == "fmi3":
            from fmpy.fmi3 import fmi3Boolean, fmi3Float64

            flags = [fmi3Boolean() for _ in range(3)]  # eventHandlingNeeded, terminate, early
            self.terminate = flags[1]
            self.set_args += (self.n_in,)
            self.get_args += (self.n_out,)
            self.step_args = (True, *(ctypes.byref(f) for f in flags),
                              ctypes.byref(fmi3Float64()))
        else:
            self.step_args = (1,)  # noSetFMUStatePriorToCurrentPoint
        self.c = self.fmu.component
        self.step_frame = struct.Struct(f"<IBdd{self.n_in}d")
        self.stepped_head = HEADER.pack(2 + 8 * self.n_out, STEPPED)
        self.answer(status=0)

    def do_setInputs(self, values) -> None:
        """fmi2SetReal (fmi3SetFloat64) of the bound inputs (``values`` in their order)."""
        status = 0
        if self.n_in:
            self.in_val[:] = values
            status = self._call_raw(0, *self.set_args)
        self.answer(status=status)

    def do_getOutputs(self) -> None:
        """fmi2GetReal (fmi3GetFloat64) of the bound variables (answered as ``"value"``)."""
        status = 0
        if self.n_out:
            status = self._call_raw(1, *self.get_args)
        self.answer(status=status, value=self.out_val[:] if status <= 1 else [])

    def do_terminate(self) -> None:
        """fmi2Terminate (fmi3Terminate; fmpy's terminate)."""
        self._status(f"{self.api}Terminate", self.fmu.terminate)

    def do_free(self) -> None:
        """fmi2FreeInstance (fmi3FreeInstance; the library stays loaded, for the next
        instance)."""
        function = f"{self.api}FreeInstance"
        self._enter(function)
        getattr(self.fmu, function)(self.fmu.component)  # the library stays loaded
        self.page[0] = 0
        self.answer(status=0)

    def _call_raw(self, which: int, *args) -> int:
        """The step loop's set (``which`` 0) or get (1) with ``args`` after the instance."""
        self.page[0] = self.pages[which]
        try:
            status = self.raw[which](self.c, *args)
        except FMICallException as exc:  # fmpy's wrappers (--fmi-logging)
            status = exc.status
        self.page[0] = 0
        return status

    # -- the step loop ----------------------------------------------------------------------
    def step(self, data: bytes) -> None:
        """A whole STEP frame (``data``): fmi2SetReal, fmi2DoStep, fmi2GetReal (FMI 3.0:
        fmi3SetFloat64, fmi3DoStep, fmi3GetFloat64); answers the worst status, the call it came
        from (with TERMINATED when an FMI 3.0 FMU set terminateSimulation, and then no get)
        and the outputs."""
        page, c = self.page, self.c
        set_real, get_real, do_step = self.raw
        _SET, _GET, _STEP = self.pages
        _, _, t, h, *inputs = self.step_frame.unpack(data)
        worst = where = 0
        try:
            if self.n_in:
                self.in_val[:] = inputs
                page[0] = _SET
                worst = set_real(c, *self.set_args)
                where = _SET
            if worst <= 1:
                page[0] = _STEP
                status = do_step(c, t, h, *self.step_args)
                if status > worst:
                    worst, where = status, _STEP
                if self.terminate is not None and self.terminate.value:
                    where = _STEP | TERMINATED
            if worst <= 1 and self.n_out and not where & TERMINATED:
                page[0] = _GET
                status = get_real(c, *self.get_args)
                if status > worst:
                    worst, where = status, _GET
        except FMICallException as exc:  # fmpy's wrappers (--fmi-logging)
            worst, where = exc.status, page[0]
        page[0] = 0
        if worst <= 1:
            reply = self.stepped_head + bytes((worst, where)) + bytes(self.out_val)
        else:
            reply = frame(STEPPED, bytes((min(worst, 255), where)))
        with self.lock:
            os.write(self.wfd, reply) if len(reply) <= 4096 else write_all(self.wfd, reply)


def main(argv=None) -> None:
    """The worker process; ``argv``: REQUEST_FD REPLY_FD PAGE_FD PARENT (default sys.argv)."""
    args = [int(a) for a in (argv if argv is not None else sys.argv[1:])]
    request_fd, reply_fd, page_fd, parent = args
    _die_with(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the master decides when to stop
    try:
        Worker(request_fd, reply_fd, page_fd).serve()
    except (BrokenPipeError, ConnectionError, OSError):
        pass  # the master has gone


if __name__ == "__main__":
    main()
