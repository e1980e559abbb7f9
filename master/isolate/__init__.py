"""The isolated mode: each chosen component's FMU in a worker process of its own.

``master/run.py --isolate`` (or ``"isolate": true`` / a list of components in the scenario, and
every case of a sweep by default) runs a component's FMU in a worker process
(``python -m master.isolate.worker``) that loads it with fmpy, an FMI 2.0 or an FMI 3.0 one, and
answers the master's FMI calls over a pair of pipes; the master's step loop drives it through
:class:`master.isolate.proxy.ProxyInstance`, which has the methods of an in-process
:class:`master.instance.LocalInstance` (FMI 3.0: of :class:`master.instance3.LocalInstance3`,
whose calls and rules it follows).  Whatever the FMU does to its process (a NULL
dereference, ``abort()``, ``exit(0)``, an endless loop, a Python-level crash of pythonfmu) ends
only that process: the master reports one line naming the component, the FMI call and the time,
keeps the rows computed so far, and frees the other components.

Modules:

- :mod:`master.isolate.protocol`: the frames on the pipes and the shared "current call" page;
- :mod:`master.isolate.worker`: the worker process;
- :mod:`master.isolate.proxy`: the master's side (spawning, calls with a timeout, what a death
  or a timeout means).

Protocol in short: one round trip per component and macro-step (``STEP``: t, h and the input
values in; the status, the failed call if any and the output values out, as raw doubles), the
value references batched as in the in-process loop; the calls before and after the step loop
are JSON frames.  The FMU's log messages travel as frames of their own as they are logged, so
the messages logged before a crash are not lost.  Waiting for an answer is a ``poll`` in slices
of at most 0.25 s, so a stop signal (Ctrl-C, SIGTERM, SIGHUP) and the per-call timeout
(``--step-timeout``) are seen even while an FMU hangs.
"""
