"""The child process of the FMI 3.0 front library's tests (tests/gptc_fmi/test_fmi3_boundary.py):
it loads one FMI 3.0 FMU's binary with ctypes, as a C host does, runs the named scenarios of
:data:`SCENARIOS` (misuse included: NULL pointers, wrong tokens and counts, calls in the wrong
state, foreign state pointers, garbage blobs) and prints one JSON object: for each scenario the
list of its calls, each ``[function, status, [[status, category, message], ...]]`` (the
messages the FMU logged during the call; status None for a call returning a pointer, then
``1`` if it is not NULL).  A crash ends the process (the parent sees the signal).

    python tests/fmi3_child.py EXTRACTED_DIR MODEL_IDENTIFIER TOKEN [SCENARIO ...]

The probe's variables (tests/data/gptc_front3_probe.py): 0 time, 1 n, 2 x0, 3 x, 4 u, 5 y,
6 fail_at, 7 k, 8 big, 9 flag, 10 label.
"""

import ctypes
import json
import sys
from ctypes import (CFUNCTYPE, POINTER, c_bool, c_char_p, c_double, c_int, c_int32, c_int64,
                    c_size_t, c_uint32, c_uint64, c_void_p)

TIME, N, X0, X, U, Y, FAIL_AT, K, BIG, FLAG, LABEL = range(11)
LOGGER = CFUNCTYPE(None, c_void_p, c_int, c_char_p, c_char_p)


class Host:
    """The FMU's library, its logger and the calls made, per scenario."""

    def __init__(self, folder, model_id, token):
        self.folder, self.token = folder, token.encode()
        self.lib = ctypes.CDLL(f"{folder}/binaries/x86_64-linux/{model_id}.so")
        self.pending, self.calls = [], []
        self.logger = LOGGER(self._log)
        lib = self.lib
        lib.fmi3InstantiateCoSimulation.restype = c_void_p
        lib.fmi3InstantiateCoSimulation.argtypes = [
            c_char_p, c_char_p, c_char_p, c_bool, c_bool, c_bool, c_bool, c_void_p, c_size_t,
            c_void_p, LOGGER, c_void_p]
        lib.fmi3InstantiateModelExchange.restype = c_void_p
        lib.fmi3InstantiateModelExchange.argtypes = [c_char_p, c_char_p, c_char_p, c_bool,
                                                     c_bool, c_void_p, LOGGER]
        lib.fmi3FreeInstance.restype = None
        lib.fmi3FreeInstance.argtypes = [c_void_p]
        lib.fmi3EnterInitializationMode.argtypes = [c_void_p, c_bool, c_double, c_double,
                                                    c_bool, c_double]
        lib.fmi3DoStep.argtypes = [c_void_p, c_double, c_double, c_bool, c_void_p, c_void_p,
                                   c_void_p, c_void_p]
        for name in ("EnterConfigurationMode", "ExitConfigurationMode", "ExitInitializationMode",
                     "Terminate", "Reset", "EnterEventMode"):
            getattr(lib, "fmi3" + name).argtypes = [c_void_p]
        for name in ("GetFMUState", "SetFMUState", "FreeFMUState"):
            getattr(lib, "fmi3" + name).argtypes = [c_void_p, c_void_p]
        lib.fmi3SerializedFMUStateSize.argtypes = [c_void_p, c_void_p, c_void_p]
        lib.fmi3SerializeFMUState.argtypes = [c_void_p, c_void_p, c_void_p, c_size_t]
        lib.fmi3DeserializeFMUState.argtypes = [c_void_p, c_void_p, c_size_t, c_void_p]
        lib.fmi3SetDebugLogging.argtypes = [c_void_p, c_bool, c_size_t, c_void_p]
        lib.fmi3GetVersion.restype = c_char_p

    def _log(self, env, status, category, message):
        self.pending.append([status, (category or b"").decode(), message.decode("utf-8",
                                                                                "replace")])

    def call(self, name, *args):
        """fmi3<name>(*args): its status, the call recorded."""
        self.pending = []
        result = getattr(self.lib, "fmi3" + name)(*args)
        status = int(result) if isinstance(result, int) and name[:11] != "Instantiate" else None
        if name.startswith("Instantiate"):
            status = None if not result else 1
        self.calls.append([name, status, self.pending])
        return result

    def instantiate(self, name=b"probe", token=None, path="default", event=False, early=False):
        resources = f"{self.folder}/resources/".encode() if path == "default" else path
        return self.call("InstantiateCoSimulation", name, self.token if token is None else token,
                         resources, False, False, event, early, None, 0, None, self.logger,
                         None)

    def values(self, kind, vrs, n=None, values=None):
        """(get or set) arrays: vr array, value array of n (default len(vrs)) values."""
        ctype = {"Float64": c_double, "Int32": c_int32, "Int64": c_int64, "UInt64": c_uint64,
                 "Boolean": c_bool, "String": c_char_p, "Float32": ctypes.c_float}[kind]
        n = len(vrs) if n is None else n
        vr = (c_uint32 * max(len(vrs), 1))(*vrs)
        buf = (ctype * max(n, 1))(*(values or []))
        return vr, buf, n

    def get(self, inst, kind, vrs, n=None):
        vr, buf, n = self.values(kind, vrs, n)
        self.call("Get" + kind, c_void_p(inst), vr, c_size_t(len(vrs)), buf, c_size_t(n))
        return list(buf)[:n]

    def set(self, inst, kind, vrs, values, n=None):
        vr, buf, n = self.values(kind, vrs, len(values) if n is None else n, values)
        return self.call("Set" + kind, c_void_p(inst), vr, c_size_t(len(vrs)), buf, c_size_t(n))

    def step(self, inst, t, h):
        flags = [c_bool(), c_bool(), c_bool(), c_double()]
        return self.call("DoStep", c_void_p(inst), t, h, False, *map(ctypes.byref, flags))

    def ready(self, n=None):
        """An instance in Step Mode (n set in configuration mode first if given)."""
        inst = self.instantiate()
        if n is not None:
            self.call("EnterConfigurationMode", inst)
            self.set(inst, "UInt64", [N], [n])
            self.call("ExitConfigurationMode", inst)
        self.call("EnterInitializationMode", inst, False, 0.0, 0.0, False, 0.0)
        self.call("ExitInitializationMode", inst)
        return inst


def s_instantiate(h):
    """Wrong arguments of fmi3InstantiateCoSimulation, then good ones (NULL resource path)."""
    h.instantiate(name=None)
    h.instantiate(name=b"   ")
    h.instantiate(token=b"{wrong}")
    h.instantiate(token=None or c_char_p(None))
    h.instantiate(event=True)
    h.instantiate(early=True)
    h.instantiate(path=b"/nonexistent/resources/")
    h.instantiate(path=b"")
    h.call("InstantiateModelExchange", b"me", h.token, None, False, False, None, h.logger)
    for path in (None, f"{h.folder}/resources".encode(), f"{h.folder}/resources//".encode()):
        inst = h.instantiate(path=path)
        h.call("FreeInstance", inst)


def s_null(h):
    """NULL and foreign instances: fmi3Error, nothing logged, no crash."""
    junk = ctypes.create_string_buffer(4096)
    for inst in (None, ctypes.addressof(junk)):
        h.call("EnterInitializationMode", c_void_p(inst), False, 0.0, 0.0, False, 0.0)
        h.call("DoStep", c_void_p(inst), 0.0, 0.1, False, None, None, None, None)
        h.get(inst, "Float64", [Y])
        h.call("GetFMUState", c_void_p(inst), None)
        h.call("Terminate", c_void_p(inst))
        h.call("FreeInstance", c_void_p(inst))


def s_state_machine(h):
    """Calls in the wrong state, each fmi3Error; after an error the getters still answer."""
    inst = h.instantiate()
    h.step(inst, 0.0, 0.1)                                      # Instantiated
    h.call("Reset", inst)
    h.call("ExitInitializationMode", inst)                      # not in Initialization
    h.call("Reset", inst)
    h.set(inst, "UInt64", [N], [3])                             # n outside configuration mode
    h.call("Reset", inst)
    h.call("EnterConfigurationMode", inst)
    h.get(inst, "Float64", [X], 2)                              # no getter in configuration
    h.call("Reset", inst)
    h.call("EnterInitializationMode", inst, False, 0.0, 0.0, False, 0.0)
    h.set(inst, "UInt64", [N], [3])                             # (Initialization Mode)
    h.call("Reset", inst)
    h.call("EnterInitializationMode", inst, False, 0.0, 0.0, False, 0.0)
    h.call("ExitInitializationMode", inst)
    h.call("EnterConfigurationMode", inst)                      # no tunable structural parameter
    h.get(inst, "Float64", [Y])                                 # after the error: allowed
    h.call("Terminate", inst)                                   # not after an error
    h.call("FreeInstance", inst)
    inst = h.ready()
    h.call("EnterEventMode", inst)                              # not provided
    h.call("FreeInstance", inst)


def s_values(h):
    """Wrong references, types, counts, NULL arrays; n = 4 resizes x."""
    inst = h.instantiate()
    h.call("EnterConfigurationMode", inst)
    h.set(inst, "UInt64", [N], [4])
    h.call("ExitConfigurationMode", inst)
    for call in (lambda: h.get(inst, "Float64", [X], 4), lambda: h.get(inst, "Float64", [X, Y], 5),
                 lambda: h.get(inst, "Float64", [X], 2), lambda: h.get(inst, "Float64", [X, Y], 2),
                 lambda: h.get(inst, "Int32", [Y]), lambda: h.get(inst, "Float64", [99]),
                 lambda: h.call("GetFloat64", c_void_p(inst), None, c_size_t(1), None,
                                c_size_t(1)),
                 lambda: h.get(inst, "Float32", [Y]), lambda: h.set(inst, "Float64", [Y], [1.0]),
                 lambda: h.set(inst, "String", [LABEL], [None]),
                 lambda: h.get(inst, "Int32", [K]), lambda: h.get(inst, "Int64", [BIG]),
                 lambda: h.get(inst, "UInt64", [N]), lambda: h.get(inst, "Boolean", [FLAG]),
                 lambda: h.get(inst, "String", [LABEL])):
        h.call("Reset", inst)
        h.call("EnterConfigurationMode", inst)
        h.set(inst, "UInt64", [N], [4])
        h.call("ExitConfigurationMode", inst)
        result = call()
        if isinstance(result, list):
            h.calls[-1].append([v.decode() if isinstance(v, bytes) else v for v in result])
    h.call("FreeInstance", inst)


def s_step(h):
    """fmi3DoStep's arguments; a Python exception in the step; the stop time."""
    inst = h.ready()
    h.call("DoStep", c_void_p(inst), 0.0, 0.1, False, None, None, None, None)
    for t, dt in ((0.5, 0.1), (0.0, 0.0), (0.0, float("nan"))):
        h.call("Reset", inst)
        h.call("EnterInitializationMode", inst, False, 0.0, 0.0, False, 0.0)
        h.call("ExitInitializationMode", inst)
        h.step(inst, t, dt)
    h.call("Reset", inst)
    h.set(inst, "Float64", [FAIL_AT], [0.05])
    h.call("EnterInitializationMode", inst, False, 0.0, 0.0, True, 1.0)
    h.call("ExitInitializationMode", inst)
    h.set(inst, "Float64", [U], [2.0])
    h.step(inst, 0.0, 0.1)
    values = h.get(inst, "Float64", [X, Y], 3)
    h.calls[-1].append(values)
    h.step(inst, 0.1, 0.1)                                       # raises
    h.call("Reset", inst)
    h.call("EnterInitializationMode", inst, False, 0.0, 0.0, True, 1.0)
    h.call("ExitInitializationMode", inst)
    h.step(inst, 0.0, 1.5)                                       # past the stop time
    h.call("FreeInstance", inst)


def s_states(h):
    """FMU states: a round trip through a blob (n = 3), foreign pointers, garbage blobs."""
    inst = h.ready(n=3)
    h.set(inst, "Float64", [U], [1.0])
    h.step(inst, 0.0, 0.5)
    state, size = c_void_p(), c_size_t()
    h.call("GetFMUState", inst, ctypes.byref(state))
    h.call("SerializedFMUStateSize", inst, state, ctypes.byref(size))
    blob = (ctypes.c_uint8 * size.value)()
    h.call("SerializeFMUState", inst, state, blob, size.value - 1)   # too small
    h.call("Reset", inst)
    inst2 = h.ready(n=1)
    h.call("SerializeFMUState", inst2, state, blob, size.value)      # another instance's: ok
    copy = c_void_p()
    h.call("DeserializeFMUState", inst2, blob, size.value, ctypes.byref(copy))
    h.call("SetFMUState", inst2, copy)
    values = h.get(inst2, "Float64", [X], 3)
    h.calls[-1].append(values)
    junk = ctypes.create_string_buffer(256)
    h.call("SetFMUState", inst2, ctypes.addressof(junk))              # foreign pointer
    h.call("Reset", inst2)
    garbage = (ctypes.c_uint8 * size.value)(*bytes(blob))
    garbage[size.value // 2] ^= 0xFF
    bad = c_void_p()
    h.call("DeserializeFMUState", inst2, garbage, size.value, ctypes.byref(bad))   # CRC
    h.call("Reset", inst2)
    h.call("DeserializeFMUState", inst2, blob, 40, ctypes.byref(bad))              # truncated
    h.call("Reset", inst2)
    h.call("DeserializeFMUState", inst2, junk, 256, ctypes.byref(bad))             # garbage
    h.call("Reset", inst2)
    h.call("FreeFMUState", inst2, ctypes.byref(copy))
    h.call("FreeFMUState", inst2, ctypes.byref(copy))                 # NULL now: ok
    stale = c_void_p(state.value)
    h.call("FreeFMUState", inst, ctypes.byref(state))
    h.call("SetFMUState", inst2, stale)                               # freed
    h.call("FreeInstance", inst)
    h.call("FreeInstance", inst2)


SCENARIOS = {name[2:]: fn for name, fn in globals().items() if name.startswith("s_")}


def main():
    folder, model_id, token, *names = sys.argv[1:]
    host = Host(folder, model_id, token)
    out = {}
    for name in names or SCENARIOS:
        host.calls = []
        SCENARIOS[name](host)
        out[name] = host.calls
    print(json.dumps(out))


if __name__ == "__main__":
    main()
