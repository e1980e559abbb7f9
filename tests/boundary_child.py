"""The child process of the FMI boundary fuzzer (tests/gptc_fmi/test_boundary_fuzz.py,
benchmarks/fuzz_boundary.py): it loads one FMU's binary with ctypes, as a C host does, and makes
the FMI calls it is sent, with any arguments, NULL pointers and garbage included.

    python tests/boundary_child.py EXTRACTED_DIR MODEL_IDENTIFIER

Reads one JSON sequence of calls per line on stdin and answers one JSON line: the status of
each call, the messages the FMU logged during it (``[[status, category, message], ...]``) and
what the call asked to be sent back (``"reply": true`` on fmi2SerializeFMUstate: the blob in
hex), then frees the instances the sequence left.  A crash ends the process (the parent sees the
signal); nothing here catches one.  Buffers the FMU writes into are followed by a canary of 64
bytes, checked after each call: an FMU that writes past the size it was given is reported as
"overflow".

A call is a dict with ``f`` (the function without "fmi2"), ``i`` (the instance slot, or None
for a NULL component) and the arguments of that function (see :func:`call`); ``store`` names a
slot for what a call returns (an instance, an FMU state, a serialised state).
"""

import ctypes
import json
import os
import sys

from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, \
    fmi2CallbackFreeMemoryTYPE, fmi2StepFinishedTYPE
from fmpy.logging import addLoggerProxy

c_void_p, c_int, c_size_t, c_double, c_uint, c_char_p = (
    ctypes.c_void_p, ctypes.c_int, ctypes.c_size_t, ctypes.c_double, ctypes.c_uint,
    ctypes.c_char_p)
CANARY = bytes(range(64))

SIGNATURES = {
    "Instantiate": (c_void_p, [c_char_p, c_int, c_char_p, c_char_p, c_void_p, c_int, c_int]),
    "FreeInstance": (None, [c_void_p]),
    "SetDebugLogging": (c_int, [c_void_p, c_int, c_size_t, c_void_p]),
    "SetupExperiment": (c_int, [c_void_p, c_int, c_double, c_double, c_int, c_double]),
    "EnterInitializationMode": (c_int, [c_void_p]),
    "ExitInitializationMode": (c_int, [c_void_p]),
    "Terminate": (c_int, [c_void_p]),
    "Reset": (c_int, [c_void_p]),
    "CancelStep": (c_int, [c_void_p]),
    "DoStep": (c_int, [c_void_p, c_double, c_double, c_int]),
    "GetFMUstate": (c_int, [c_void_p, c_void_p]),
    "SetFMUstate": (c_int, [c_void_p, c_void_p]),
    "FreeFMUstate": (c_int, [c_void_p, c_void_p]),
    "SerializedFMUstateSize": (c_int, [c_void_p, c_void_p, c_void_p]),
    "SerializeFMUstate": (c_int, [c_void_p, c_void_p, c_void_p, c_size_t]),
    "DeSerializeFMUstate": (c_int, [c_void_p, c_void_p, c_size_t, c_void_p]),
    "GetDirectionalDerivative": (c_int, [c_void_p, c_void_p, c_size_t, c_void_p, c_size_t,
                                         c_void_p, c_void_p]),
    "SetRealInputDerivatives": (c_int, [c_void_p, c_void_p, c_size_t, c_void_p, c_void_p]),
    "GetRealOutputDerivatives": (c_int, [c_void_p, c_void_p, c_size_t, c_void_p, c_void_p]),
}
for _t in ("Real", "Integer", "Boolean", "String"):
    SIGNATURES[f"Get{_t}"] = (c_int, [c_void_p, c_void_p, c_size_t, c_void_p])
    SIGNATURES[f"Set{_t}"] = (c_int, [c_void_p, c_void_p, c_size_t, c_void_p])
for _t in ("", "Real", "Integer", "Boolean", "String"):
    SIGNATURES[f"Get{_t}Status"] = (c_int, [c_void_p, c_int, c_void_p])

ELEMENT = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int,
           "String": ctypes.c_char_p}


def number(x):
    """A float from JSON, where "nan", "inf" and "-inf" stand for the non-finite ones."""
    return float(x) if isinstance(x, str) else x


class Guarded:
    """A ctypes buffer of n elements followed by a canary (an overflow check)."""

    def __init__(self, ctype, n, init=None):
        self.size = ctypes.sizeof(ctype) * n
        self.raw = ctypes.create_string_buffer(self.size + len(CANARY))
        if init is not None:
            ctypes.memmove(self.raw, init, min(len(init), self.size))
        ctypes.memmove(ctypes.addressof(self.raw) + self.size, CANARY, len(CANARY))
        self.ptr = ctypes.cast(self.raw, ctypes.POINTER(ctype))

    def intact(self):
        return self.raw.raw[self.size:] == CANARY

    def bytes(self):
        return self.raw.raw[:self.size]


class Child:
    def __init__(self, folder, model_identifier):
        self.folder = folder
        lib = ctypes.CDLL(os.path.join(folder, "binaries", "linux64", model_identifier + ".so"),
                          mode=os.RTLD_NOW | os.RTLD_LOCAL)
        self.fn = {}
        for name, (restype, argtypes) in SIGNATURES.items():
            f = getattr(lib, "fmi2" + name)
            f.restype, f.argtypes = restype, argtypes
            self.fn[name] = f
        self.log = []
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(0)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(0)
        self.callbacks.stepFinished = fmi2StepFinishedTYPE(0)
        self.callbacks.componentEnvironment = None
        addLoggerProxy(ctypes.byref(self.callbacks))
        self.garbage = ctypes.create_string_buffer(bytes((i * 37 + 11) % 256 for i in range(512)))
        self.reset_slots()

    def reset_slots(self):
        self.instances, self.states, self.blobs, self.freed = {}, {}, {}, {}

    def _log(self, env, name, status, category, message):
        self.log.append([int(status), (category or b"").decode(errors="replace"),
                         (message or b"").decode(errors="replace")])

    def component(self, call):
        i = call.get("i")
        return None if i is None else self.instances.get(i)

    def state_pointer(self, ref):
        """An FMUstate argument: a slot's state, a freed one's old address, garbage or NULL."""
        if ref == "garbage":
            return ctypes.addressof(self.garbage) + 64
        if isinstance(ref, str) and ref.startswith("freed:"):  # (a live one if never freed)
            return self.freed.get(ref[6:], self.states.get(ref[6:]))
        if ref is None:
            return None
        if ref in self.states or ref in self.freed:
            return self.states.get(ref, self.freed.get(ref))
        return ctypes.addressof(self.garbage) + 128  # a slot whose state was never made

    def call(self, call):
        f = call["f"]
        fn = self.fn[f]
        c = self.component(call)
        if f == "Instantiate":
            cb = ctypes.byref(self.callbacks) if call.get("callbacks", True) else None
            text = lambda k: None if call.get(k) is None else call[k].encode("utf-8", "surrogateescape")
            inst = fn(text("name"), call.get("type", 1), text("guid"), text("uri"), cb,
                      0, call.get("logging", 0))
            if inst:
                self.instances[call["store"]] = inst
            return "ok" if inst else "null"
        if f == "FreeInstance":
            fn(c)
            self.instances.pop(call.get("i"), None)
            return None
        if f == "SetupExperiment":
            return fn(c, call["tol_def"], number(call["tol"]), number(call["start"]),
                      call["stop_def"], number(call["stop"]))
        if f in ("EnterInitializationMode", "ExitInitializationMode", "Terminate", "Reset",
                 "CancelStep"):
            return fn(c)
        if f == "DoStep":
            return fn(c, number(call["t"]), number(call["h"]), call.get("no_set", 0))
        if f == "SetDebugLogging":
            cats = call.get("cats")
            arr = None
            if cats is not None:
                arr = (c_char_p * max(1, len(cats)))(*[None if s is None else s.encode() for s in cats])
            return fn(c, call["on"], call["n"], arr)
        if f.startswith(("Get", "Set")) and f[3:] in ELEMENT:
            return self.values(fn, c, f[:3], f[3:], call)
        if f.endswith("Status"):
            out = Guarded(c_double, 1)
            return self.guarded(fn(c, call["kind"], None if call.get("null_value") else out.ptr),
                                out)
        return self.states_call(fn, c, f, call)

    def values(self, fn, c, verb, kind, call):
        vrs = call.get("vr")
        n = call["nvr"]
        vr = None if vrs is None else (c_uint * max(1, len(vrs)))(*vrs)
        et = ELEMENT[kind]
        if call.get("null_values"):
            return fn(c, vr, n, None)
        count = max(n, len(vrs or []), 1)
        if verb == "Get":
            buf = Guarded(et, count)
            return self.guarded(fn(c, vr, n, buf.ptr), buf)
        values = call.get("values", [])
        if kind == "Real":
            arr = (et * count)(*[number(v) for v in values][:count])
        elif kind == "String":
            arr = (et * count)(*[None if v is None else bytes.fromhex(v) for v in values][:count])
        else:
            arr = (et * count)(*[int(v) for v in values][:count])
        return fn(c, vr, n, arr)

    def guarded(self, status, buf):
        return status if buf.intact() else "overflow"

    def states_call(self, fn, c, f, call):
        if f == "GetFMUstate":
            if call.get("null_ptr"):
                return fn(c, None)
            cell = c_void_p(self.state_pointer(call.get("into")))
            status = fn(c, ctypes.byref(cell))
            if status <= 1 and cell.value:
                self.states[call["store"]] = cell.value
            return status
        if f == "SetFMUstate":
            return fn(c, self.state_pointer(call.get("state")))
        if f == "FreeFMUstate":
            if call.get("null_ptr"):
                return fn(c, None)
            ref = call.get("state")
            cell = c_void_p(self.state_pointer(ref))
            status = fn(c, ctypes.byref(cell))
            if status <= 1 and isinstance(ref, str) and ref in self.states:
                self.freed[ref] = self.states.pop(ref)
            return status
        if f == "SerializedFMUstateSize":
            size = Guarded(c_size_t, 1)
            status = fn(c, self.state_pointer(call.get("state")),
                        None if call.get("null_size") else size.ptr)
            return self.guarded(status, size)
        if f == "SerializeFMUstate":
            state = self.state_pointer(call.get("state"))
            size = call["size"]  # "exact", "big" (+100), "short" (-1) or a number of bytes
            if isinstance(size, str):
                cell = c_size_t(0)
                self.fn["SerializedFMUstateSize"](c, state, ctypes.byref(cell))
                size = {"exact": cell.value, "big": cell.value + 100,
                        "short": max(cell.value - 1, 0)}[size]
            if call.get("null_buffer"):
                return fn(c, state, None, size)
            buf = Guarded(ctypes.c_char, size)
            status = fn(c, state, buf.ptr, size)
            if status <= 1 and call.get("store") is not None:
                self.blobs[call["store"]] = buf.bytes()
            if call.get("reply"):  # the blob, for the caller to take apart
                self.extra = buf.bytes().hex()
            return self.guarded(status, buf)
        if f == "DeSerializeFMUstate":
            blob = call.get("blob")
            if isinstance(blob, dict) and "slot" in blob:
                data = bytearray(self.blobs.get(blob["slot"], b""))
                for offset, xor in blob.get("mutate", []):
                    if data:
                        data[offset % len(data)] ^= xor
                data = bytes(data)
            elif isinstance(blob, dict):
                data = bytes.fromhex(blob["hex"])
            else:
                data = None
            size = len(data or b"") if call.get("size", "exact") == "exact" else call["size"]
            src = None if data is None else Guarded(ctypes.c_char, max(size, len(data), 1), data)
            if call.get("null_ptr"):
                return fn(c, None if src is None else src.ptr, size, None)
            cell = c_void_p(self.state_pointer(call.get("into")))
            status = fn(c, None if src is None else src.ptr, size, ctypes.byref(cell))
            if status <= 1 and cell.value:
                self.states[call["store"]] = cell.value
            return status
        if f in ("GetDirectionalDerivative",):
            return fn(c, None, 0, None, 0, None, None)
        return fn(c, None, 0, None, None)

    def run(self, sequence):
        out = []
        for call in sequence:
            self.log, self.extra = [], None
            status = self.call(call)
            out.append([status, self.log, self.extra])
        for inst in self.instances.values():  # what the sequence left
            self.fn["FreeInstance"](inst)
        self.reset_slots()
        return out


def main():
    child = Child(sys.argv[1], sys.argv[2])
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        sequence = json.loads(line)
        print(json.dumps(child.run(sequence)), flush=True)


if __name__ == "__main__":
    main()
