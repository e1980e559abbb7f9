"""The frames between the master and an FMU worker process, and the shared call page.

Every frame is a header ``<IB`` (payload length, kind) and the payload.

Master -> worker:

- ``CALL``: JSON ``[method, arg, ...]`` (the calls before and after the step loop, see
  master.isolate.worker);
- ``STEP``: ``<dd`` t, h, then the bound inputs as doubles: fmi2SetReal (if there are
  inputs), fmi2DoStep(t, h), fmi2GetReal (if there are outputs); for an FMI 3.0 FMU the values
  of the bound input variables whole (an array: all its elements), fmi3SetFloat64,
  fmi3DoStep, fmi3GetFloat64 of the bound output variables whole;
- ``QUIT``: no payload; the worker ends its process normally (no further FMI call).

Worker -> master:

- ``ANSWER`` to a CALL: JSON ``{"status": s, "value": v}`` or ``{"error": text}``;
- ``STEPPED`` to a STEP: ``<BB`` the worst status and the call it came from (an index into
  :data:`CALLS`, with :data:`TERMINATED` set when an FMI 3.0 FMU set terminateSimulation),
  then the outputs as doubles;
- ``LOG``: ``<B`` status, then UTF-8 text: a message the FMU logged, sent at once;
- ``TRACE``: UTF-8 text: one traced FMI call (``--fmi-logging``).

The call page is one shared memory page (a memfd both processes map): byte 0 is the index in
:data:`CALLS` of the FMI function the worker is in, 0 between calls.  When the worker dies, the
master reads there which call it died in.
"""

from __future__ import annotations

import json
import os
import struct

HEADER = struct.Struct("<IB")
STEPPED_HEAD = struct.Struct("<BB")
MAX_FRAME = 64 * 2**20  # a longer frame is a broken or hostile worker

CALL, STEP, QUIT = 1, 2, 3
ANSWER, STEPPED, LOG, TRACE = 10, 11, 12, 13

#: FMI functions by the index the call page and STEPPED frames use (0: none): FMI 2.0's, then
#: FMI 3.0's (the set<Type> of every type master.instance3 sets)
CALLS = ("", "loading the FMU", "fmi2Instantiate", "fmi2SetupExperiment", "fmi2SetReal",
         "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString", "fmi2EnterInitializationMode",
         "fmi2ExitInitializationMode", "fmi2GetReal", "fmi2DoStep", "fmi2Terminate",
         "fmi2FreeInstance", "fmi3InstantiateCoSimulation", "fmi3EnterConfigurationMode",
         "fmi3ExitConfigurationMode", "fmi3EnterInitializationMode",
         "fmi3ExitInitializationMode", "fmi3GetFloat64", "fmi3DoStep", "fmi3Terminate",
         "fmi3FreeInstance") + tuple(
    f"fmi3Set{kind}" for kind in ("Float64", "Float32", "Int8", "UInt8", "Int16", "UInt16",
                                  "Int32", "UInt32", "Int64", "UInt64", "Boolean", "String"))
CALL_INDEX = {name: i for i, name in enumerate(CALLS)}
#: set in a STEPPED frame's call byte: the FMU set terminateSimulation in fmi3DoStep
TERMINATED = 0x80


def frame(kind: int, payload: bytes = b"") -> bytes:
    """One frame of the ``kind`` with the ``payload``."""
    return HEADER.pack(len(payload), kind) + payload


def json_frame(kind: int, value) -> bytes:
    """A frame of the ``kind`` with ``value`` as JSON payload."""
    return frame(kind, json.dumps(value, allow_nan=True).encode())


def write_all(fd: int, data: bytes) -> None:
    """Write every byte of ``data`` to ``fd`` (a pipe may take a long frame in parts)."""
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]
