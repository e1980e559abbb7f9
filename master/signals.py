"""Stopping a run on SIGINT, SIGTERM and SIGHUP: at the next communication point, with the rows
computed so far, exit status 128 + the signal.

Python FMUs run their code in the master's interpreter, so an exception raised by a signal
handler while their code runs would be caught there as a failed step.  So during a run the handlers only record the signal
in a :class:`Stop`; the step loop (master.cosim) checks it after every communication point,
and a wait for an isolated component (master.isolate.proxy) every 0.25 s.

An FMU that never returns from a call in the master's own process cannot be interrupted from
Python.  :func:`stop_on_signals` with ``on_hang`` therefore also starts a watcher thread, woken
by the signal itself (``signal.set_wakeup_fd``, written by the C-level handler even while the
main thread is stuck in an FMU's C code): when the run has not reached a communication point
``grace`` seconds after the signal (or another signal arrives), the watcher calls ``on_hang``,
which saves what can be saved and ends the process (master/run.py writes the partial file and
ends by the signal itself, :func:`end_by_signal`, without freeing the FMUs: a shell sees the
exit status 128 + the signal, a Python parent a return code of minus the signal).  The watcher acts only while
``Stop.running`` is set (inside master.cosim.simulate) and ``Stop.in_process`` (some FMU runs in
this process: a wait for an isolated one sees the signal within 0.25 s itself); while the
result is being written the signal waits until the files are complete.

Duplicates: the same signal again within :data:`DUPLICATE` seconds of the first is the same
request (GNU ``timeout`` sends its signal to the process and then to its process group, so the
master gets it twice at once); only another signal, or the same one later, cuts the grace short.
"""

from __future__ import annotations

import atexit
import ctypes
import os
import select
import signal
import sys
import threading
import time
from contextlib import contextmanager
from typing import Callable, Optional

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
GRACE = 2.0  # s the run has to reach a communication point after a signal
DUPLICATE = 0.5  # s within which a repeat of the first signal counts as the same request


class Stop:
    """The stop request shared by the signal handlers, the step loop and the watcher.

    ``signum``: the first signal received (0: none); ``running``: the main thread is inside a
    run (it may be stuck in an FMU call); ``in_process``: some FMU of the run is in this
    process (only then can the main thread be stuck); ``rows``: set by the step loop, returns
    the rows so far (a master.cosim.Result)."""

    def __init__(self):
        self.signum = 0
        self.running = False
        self.in_process = True
        self.rows: Optional[Callable[[], object]] = None
        self._lock = threading.Lock()
        self._acknowledged = threading.Event()
        self._abandoned = False

    def request(self, signum: int) -> None:
        """Record the signal ``signum`` (the first one counts)."""
        if not self.signum:
            self.signum = signum

    def acknowledge(self) -> bool:
        """The main thread has seen the request and stops the run itself; False when the
        watcher has already taken over (the process is about to end)."""
        with self._lock:
            if self._abandoned:
                return False
            self._acknowledged.set()
            return True

    def abandon(self) -> bool:
        """The watcher takes over (the main thread did not answer); False when the main thread
        has acknowledged meanwhile."""
        with self._lock:
            if self._acknowledged.is_set():
                return False
            self._abandoned = True
            return True

    def wait_acknowledged(self, seconds: float) -> bool:
        """True once the main thread acknowledged, waiting at most ``seconds``."""
        return self._acknowledged.wait(seconds)

    def park(self) -> None:
        """The watcher has taken over: the main thread waits to be ended."""
        threading.Event().wait()


@contextmanager
def stop_on_signals(stop: Optional[Stop] = None,
                    on_hang: Optional[Callable[[Stop], None]] = None, grace: float = GRACE,
                    signals=STOP_SIGNALS):
    """Within the block, the signals set ``stop.signum`` instead of interrupting (main thread
    only; elsewhere the block does nothing).

    stop: the Stop to use (a new one by default); on_hang: called by the watcher thread when
    the run does not answer a signal within ``grace`` seconds or a second signal arrives (see
    the module docstring; None: no watcher); signals: the signals handled."""
    stop = stop or Stop()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def handler(signum, frame):
        stop.request(signum)

    previous = {s: signal.signal(s, handler) for s in signals}
    watcher = _Watcher(stop, on_hang, grace) if on_hang is not None else None
    try:
        yield stop
    finally:
        if watcher is not None:
            watcher.close()
        for s, h in previous.items():
            signal.signal(s, h)


def end_by_signal(signum: int) -> None:
    """End the process by the signal ``signum`` with its default action, after the atexit
    handlers (they remove the extracted FMUs) and with stdout and stderr flushed: the way out
    when the main thread is stuck in an FMU's code, where the interpreter cannot finalise (the
    shell's exit status is 128 + signum, as the normal stop's)."""
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    # the default action back (libc's signal(): Python's signal.signal works in the main thread
    # only, and this runs in the watcher's), then the signal itself
    ctypes.CDLL(None).signal(signum, ctypes.c_void_p(0))  # SIG_DFL
    signal.pthread_sigmask(signal.SIG_UNBLOCK, [signum])
    os.kill(os.getpid(), signum)
    threading.Event().wait()  # (the signal ends the process)


class _Watcher:
    """The thread that ends a run whose main thread is stuck in an FMU call."""

    def __init__(self, stop: Stop, on_hang, grace: float):
        self.stop, self.on_hang, self.grace = stop, on_hang, grace
        self.r, self.w = os.pipe()
        self.quit_r, self.quit_w = os.pipe()
        os.set_blocking(self.w, False)
        self.previous = signal.set_wakeup_fd(self.w, warn_on_full_buffer=False)
        self.thread = threading.Thread(target=self.run, name="gptc-stop-watcher", daemon=True)
        self.thread.start()

    def signals(self, timeout: Optional[float]) -> Optional[bytes]:
        """The signal numbers that arrived (b"" on close), None after the timeout."""
        ready, _, _ = select.select([self.r, self.quit_r], [], [], timeout)
        if self.quit_r in ready:
            return b""
        return os.read(self.r, 64) if ready else None

    def run(self) -> None:
        got = self.signals(None)
        while got is not None:
            if not got:
                return
            if not self.stop.running or not self.stop.in_process:
                # written results, or only isolated FMUs: the main thread handles it
                got = self.signals(None)
                continue
            self.stop.request(got[0])
            if len(set(got)) > 1 or not self.wait(got[0], self.grace):
                if self.stop.abandon():
                    self.on_hang(self.stop)
                    return
            return  # the main thread stops the run itself

    def wait(self, first: int, seconds: float) -> bool:
        """True when the main thread acknowledged the signal ``first`` within ``seconds``;
        another signal, or ``first`` again after :data:`DUPLICATE` seconds, ends the wait at
        once (False)."""
        t0 = time.monotonic()
        while not self.stop.wait_acknowledged(0):
            left = t0 + seconds - time.monotonic()
            more = self.signals(left) if left > 0 else None
            if more is None:
                return self.stop.wait_acknowledged(0)
            if more == b"":
                return True
            if set(more) != {first} or time.monotonic() - t0 > DUPLICATE:
                return self.stop.wait_acknowledged(0)
        return True

    def close(self) -> None:
        try:
            signal.set_wakeup_fd(self.previous)
        except (ValueError, OSError):  # pragma: no cover
            signal.set_wakeup_fd(-1)
        os.write(self.quit_w, b"q")
        self.thread.join(timeout=5)
        for fd in (self.r, self.w, self.quit_r, self.quit_w):
            os.close(fd)
