"""The FMI boundary fuzzer: hypothesis-generated sequences of FMI 2.0 calls, any order and any
arguments, made on an FMU through ctypes in a child process (tests/boundary_child.py), checked
against a model of what FMI 2.0 allows.  Used by tests/gptc_fmi/test_boundary_fuzz.py (a bounded budget)
and benchmarks/fuzz_boundary.py (longer runs that print what was tried).

What is checked, for every call of every sequence:

- the child never crashes (a signal, an exit) nor hangs (``TIMEOUT`` seconds per sequence);
- a buffer the FMU writes into is not overrun (the child's canaries);
- no call returns fmi2Fatal (the FMUs have nothing that would justify it);
- a call that FMI 2.0 does not allow here (:class:`Oracle`) returns fmi2Error (fmi2Instantiate:
  NULL) and logs a message with status Error that names the function (when there is a logger
  to log to: a NULL instance or callbacks have none);
- a legal fmi2Instantiate returns an instance.

The oracle is written from the FMI 2.0 standard (section 4.2.4's state machine of co-simulation
and the rules of fmi2Set<Type> of section 2.2.7), the model description of the FMU (variables,
log categories, GUID, capability flags) and the statuses the FMU returned to legal calls (a
legal call may fail: an invalid parameter fails fmi2ExitInitializationMode with Error, and the
instance is then in the error state).  It is independent of the FMUs' code.
"""

from __future__ import annotations

import json
import math
import os
import select
import signal
import subprocess
import sys
import time
import urllib.parse
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional

from hypothesis import strategies as st

from gptc_studies import build
from native_fmu import catalog

HERE = Path(__file__).resolve().parent
#: the project's FMUs: the Python blocks, the C plant and the native blocks (paths under fmus/)
NAMES = [b.name for b in build.BLOCKS] + ["CChainPlant"] + [f"native/{b.name}"
                                                            for b in catalog.BLOCKS]
TIMEOUT = 120.0  # seconds per sequence: a hang, not a loaded machine (a sequence takes < 1 s)

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
INSTANTIATED, INIT, STEP, FAILED, TERMINATED, ERRORED = (
    "instantiated", "initialization mode", "stepping", "step failed", "terminated", "error")
ALL = {INSTANTIATED, INIT, STEP, FAILED, TERMINATED, ERRORED}
TYPES = ("Real", "Integer", "Boolean", "String")

#: where FMI 2.0 allows each call (co-simulation, section 4.2.4); the functions these FMUs do
#: not provide (capability flags false, no asynchronous step) are allowed nowhere
ALLOWED = {
    "SetDebugLogging": ALL, "FreeInstance": ALL, "Reset": ALL,
    "SetupExperiment": {INSTANTIATED}, "EnterInitializationMode": {INSTANTIATED},
    "ExitInitializationMode": {INIT}, "Terminate": {STEP, FAILED}, "DoStep": {STEP},
    "GetFMUstate": ALL, "SetFMUstate": ALL, "FreeFMUstate": ALL,
    "SerializedFMUstateSize": ALL, "SerializeFMUstate": ALL, "DeSerializeFMUstate": ALL,
    "CancelStep": set(), "GetDirectionalDerivative": set(), "SetRealInputDerivatives": set(),
    "GetRealOutputDerivatives": set(),
    **{f"Get{t}": {INIT, STEP, FAILED, TERMINATED, ERRORED} for t in TYPES},
    **{f"Set{t}": {INSTANTIATED, INIT, STEP} for t in TYPES},
    **{f"Get{t}Status": {STEP, FAILED, TERMINATED} for t in ("", "Real", "Integer", "Boolean",
                                                             "String")},
}


@dataclass
class Variable:
    vr: int
    name: str
    type: str
    causality: str
    variability: str
    initial: Optional[str]
    start: object

    def settable(self, mode: str) -> bool:
        """fmi2Set<Type> on this variable in ``mode`` (FMI 2.0 section 2.2.7 with section
        4.2.4's footnotes; inputs also before initialisation, as FMI 3.0 states and every host
        does)."""
        if self.variability == "constant":
            return False
        if mode == INSTANTIATED:
            return self.initial in ("exact", "approx") or self.causality == "input"
        if mode == INIT:
            return self.initial == "exact" or self.causality == "input"
        if mode == STEP:
            return self.causality == "input" or (self.causality == "parameter"
                                                  and self.variability == "tunable")
        return False


@dataclass
class Model:
    """What the oracle knows of an FMU: its model description, extracted in ``folder``."""

    name: str
    folder: Path
    model_identifier: str
    guid: str
    variables: Dict[int, Variable]
    categories: List[str]
    step: float

    @classmethod
    def read(cls, name: str, folder: Path) -> "Model":
        from fmpy import read_model_description

        md = read_model_description(str(folder / "modelDescription.xml"))
        variables = {}
        for v in md.modelVariables:
            initial = v.initial
            if initial is None and v.causality == "parameter":
                initial = "exact"
            variables[v.valueReference] = Variable(v.valueReference, v.name, v.type,
                                                   v.causality or "local",
                                                   v.variability or "continuous", initial,
                                                   v.start)
        step = (md.defaultExperiment.stepSize if md.defaultExperiment and
                md.defaultExperiment.stepSize else 1e-3)
        return cls(name, folder, md.coSimulation.modelIdentifier, md.guid, variables,
                   [c.name for c in md.logCategories or []], float(step))

    @property
    def resources(self) -> Path:
        return self.folder / "resources"

    def uris(self) -> Dict[str, Optional[str]]:
        """Resource locations: the legal forms of hosts (fmpy's percent-encoded one, localhost,
        one slash, OMSimulator's "file:///" + the raw path, a trailing slash) and illegal ones."""
        path = str(self.resources)
        quoted = urllib.parse.quote(path)
        return {"fmpy": self.resources.as_uri(), "localhost": "file://localhost" + quoted,
                "one slash": "file:" + quoted, "raw (OMSimulator)": "file:///" + path,
                "trailing slash": "file://" + quoted + "/",
                "http": "http://example.org" + quoted, "other host": "file://server" + quoted,
                "relative": "file:resources", "missing": (self.folder / "nothere").as_uri(),
                "bad escape": "file://" + quoted + "%zz", "empty": "", "null": None}


LEGAL_URIS = ("fmpy", "localhost", "one slash", "raw (OMSimulator)", "trailing slash")


@dataclass
class Instance:
    mode: str = INSTANTIATED
    time: float = 0.0


@dataclass
class Oracle:
    """The FMI 2.0 state of the instances and FMU states of one sequence."""

    model: Model
    instances: Dict[str, Instance] = field(default_factory=dict)
    states: Dict[str, bool] = field(default_factory=dict)   # slot -> live (by handle)
    blobs: Dict[str, bool] = field(default_factory=dict)    # slot -> a blob this FMU wrote

    def legal(self, call: dict) -> Optional[bool]:
        """Whether FMI 2.0 allows the call now (None: cannot tell, e.g. a time within
        rounding of the FMU's)."""
        f = call["f"]
        m = self.model
        if call.get("unjudged"):  # a call the test judges itself (a forged state blob)
            return None
        if f == "Instantiate":  # (an FMU without resources need not look at the location)
            return (call.get("callbacks", True) and bool(call.get("name"))
                    and call.get("type") == 1 and call.get("guid") == m.guid
                    and (call.get("uri_kind") in LEGAL_URIS or not m.resources.is_dir()))
        inst = self.instances.get(call.get("i"))
        if inst is None:
            return False  # a NULL component
        if inst.mode not in ALLOWED[f]:
            return False
        if f in ("FreeInstance", "Reset", "EnterInitializationMode", "ExitInitializationMode",
                 "Terminate"):
            return True
        if f == "SetupExperiment":
            start, stop, tol = (_num(call[k]) for k in ("start", "stop", "tol"))
            return (math.isfinite(start) and (not call["stop_def"] or (math.isfinite(stop)
                                                                       and stop >= start))
                    and (not call["tol_def"] or (math.isfinite(tol) and tol > 0)))
        if f == "DoStep":
            t, h = _num(call["t"]), _num(call["h"])
            if not (math.isfinite(t) and math.isfinite(h) and h > 0):
                return False
            off = abs(t - inst.time) / max(1.0, abs(inst.time))
            return True if off <= 1e-12 else False if off > 1e-6 else None
        if f == "SetDebugLogging":
            cats = call.get("cats")
            return call["n"] == 0 or (cats is not None and all(c in m.categories for c in cats))
        if f[:3] in ("Get", "Set") and f[3:] in TYPES:
            return self._values_legal(call, f[:3], f[3:], inst)
        if f.endswith("Status"):
            return not call.get("null_value")
        return self._states_legal(call, f)

    def _values_legal(self, call, verb, kind, inst):
        if call["nvr"] == 0:
            return True
        if call.get("vr") is None or call.get("null_values"):
            return False
        for k, vr in enumerate(call["vr"]):
            var = self.model.variables.get(vr)
            if var is None or var.type != kind:
                return False
            if verb == "Set" and not var.settable(inst.mode):
                return False
            if kind == "String" and call["values"][k] is None:
                return False
        return True

    def _live(self, ref) -> bool:
        return isinstance(ref, str) and self.states.get(self.handle.get(ref, ref), False)

    def _states_legal(self, call, f):
        if f == "GetFMUstate":
            return not call.get("null_ptr") and (call.get("into") is None
                                                 or self._live(call["into"]))
        if f in ("SetFMUstate",):
            return self._live(call.get("state"))
        if f == "FreeFMUstate":
            return not call.get("null_ptr") and (call.get("state") is None
                                                 or self._live(call["state"]))
        if f == "SerializedFMUstateSize":
            return self._live(call.get("state")) and not call.get("null_size")
        if f == "SerializeFMUstate":
            return (self._live(call.get("state")) and not call.get("null_buffer")
                    and call["size"] in ("exact", "big"))
        if f == "DeSerializeFMUstate":
            blob = call.get("blob")
            # (*FMUstate on entry: FMI 2.0 says only that a new state is returned; a live one
            # given is reused, anything else is not looked at)
            return (isinstance(blob, dict) and self.blobs.get(blob.get("slot"), False)
                    and not blob.get("mutate") and call.get("size", "exact") == "exact"
                    and not call.get("null_ptr"))
        return False  # the derivative functions

    def after(self, call: dict, legal: Optional[bool], status) -> None:
        """Follow the FMU through the call: the transition of a legal call with the status it
        returned, the error state after an illegal one."""
        f = call["f"]
        if f == "Instantiate":
            if status == "ok":
                self.instances[call["store"]] = Instance()
            return
        inst = self.instances.get(call.get("i"))
        if inst is None:
            return
        if f == "FreeInstance":  # (FMI 2.0: it frees all the instance's memory, its states too)
            del self.instances[call["i"]]
            for handle, owner in self.owner.items():
                if owner is inst:
                    self.states[handle] = False
            return
        if legal is False or status in (ERROR, FATAL) or status == "overflow":
            inst.mode = ERRORED
            return
        if status == DISCARD:
            if f == "DoStep":
                inst.mode = FAILED
            return
        if f == "SetupExperiment":
            inst.time = _num(call["start"])
        elif f == "EnterInitializationMode":
            inst.mode = INIT
        elif f == "ExitInitializationMode":
            inst.mode = STEP
        elif f == "Terminate":
            inst.mode = TERMINATED
        elif f == "Reset":
            inst.mode, inst.time = INSTANTIATED, 0.0
        elif f == "DoStep":
            inst.time = _num(call["t"]) + _num(call["h"])
        elif f in ("GetFMUstate", "DeSerializeFMUstate"):
            # a state given as "into" is overwritten and returned again: one handle, two slots
            handle = self.handle.get(call["into"], call["into"]) if self._live(call.get("into")) \
                else call["store"]
            self.handle[call["store"]] = handle
            self.states[handle] = True
            self.owner.setdefault(handle, inst)
            self.snapshots[handle] = (inst.mode, inst.time) if f == "GetFMUstate" \
                else self.blob_snapshots.get(call["blob"].get("slot"), (inst.mode, inst.time))
        elif f == "SetFMUstate":
            inst.mode, inst.time = self.snapshots[self.handle.get(call["state"], call["state"])]
        elif f == "FreeFMUstate" and call.get("state") is not None:
            self.states[self.handle.get(call["state"], call["state"])] = False
        elif f == "SerializeFMUstate" and call.get("store"):
            self.blobs[call["store"]] = True
            self.blob_snapshots[call["store"]] = \
                self.snapshots[self.handle.get(call["state"], call["state"])]

    def __post_init__(self):
        self.handle: Dict[str, str] = {}            # state slot -> the handle it holds
        self.owner: Dict[str, Instance] = {}        # handle -> the instance that made it
        self.snapshots: Dict[str, tuple] = {}       # handle -> (mode, time) when taken
        self.blob_snapshots: Dict[str, tuple] = {}  # blob slot -> the same of its state


def _num(x) -> float:
    return float(x) if isinstance(x, str) else x


# -- the strategies ----------------------------------------------------------------------------

EXTREME_REALS = ["nan", "inf", "-inf", 1e308, -1e308, 5e-324, -0.0, 0.0, 1e-300]
EXTREME_INTS = [0, -1, 1, 2**31 - 1, -2**31, 6, 1000000]
SLOTS = ("a", "b")


def _real(rng, typical):
    if _rarely(rng, 4):
        return rng.choice(EXTREME_REALS)
    return float(typical) * rng.choice([1.0, 1.0, 0.5, 2.0, -1.0])


def _rarely(rng, n: int = 10) -> bool:
    """True once in n draws (about)."""
    return rng.randrange(n) == 0


#: what a host does next in each state, most often the call that gets further
HOST_NEXT = {
    INSTANTIATED: ["EnterInitializationMode"] * 3 + ["SetupExperiment", "SetReal", "SetInteger"],
    INIT: ["ExitInitializationMode"] * 3 + ["SetReal", "GetReal"],
    STEP: ["DoStep"] * 8 + ["GetFMUstate"] * 2 + ["SetFMUstate", "SerializeFMUstate",
                                                   "DeSerializeFMUstate", "FreeFMUstate",
                                                   "SetReal", "GetReal", "Terminate"],
    FAILED: ["GetBooleanStatus", "GetRealStatus", "Terminate", "Reset", "SetFMUstate"],
    TERMINATED: ["Reset", "FreeInstance", "GetReal", "SetFMUstate"],
    ERRORED: ["Reset", "FreeInstance", "SetFMUstate", "GetReal"],
    None: ["DoStep", "GetReal", "FreeInstance"],
}


def draw_call(rng, oracle: Oracle, counter) -> dict:
    """One call (``rng``: a random.Random): mostly what a host would do next, with plausible
    arguments (so that sequences get far), else any call with any arguments."""
    m = oracle.model
    live = list(oracle.instances)
    if not live or _rarely(rng, 12):
        free = [slot for slot in SLOTS if slot not in oracle.instances]
        if free:
            return _instantiate(rng, m, rng.choice(free))
        return {"f": "FreeInstance", "i": rng.choice(live)}
    i = None if _rarely(rng, 16) else rng.choice(live)
    inst = oracle.instances.get(i)
    plausible = not _rarely(rng, 10)
    f = rng.choice(HOST_NEXT[inst.mode if inst else None] if plausible else sorted(ALLOWED))
    if plausible:  # a host uses the states it has: first take one, serialise it
        has_state = any(oracle._live(s) for s in oracle.handle)
        if f == "DeSerializeFMUstate" and not oracle.blobs:
            f = "SerializeFMUstate"
        if f in ("SetFMUstate", "SerializeFMUstate", "FreeFMUstate") and not has_state:
            f = "GetFMUstate"
    call = {"f": f, "i": i}
    odd = not plausible or _rarely(rng, 8)
    if f == "SetupExperiment":
        call.update(tol_def=rng.randint(0, 1),
                    tol=rng.choice([1e-6, 0.0, -1.0, "nan"]) if odd else 1e-6,
                    start=rng.choice([0.0, 1.5, -2.0, "nan", "inf"]) if odd else 0.0,
                    stop_def=rng.randint(0, 1),
                    stop=rng.choice([10.0, 1.0, -5.0, "nan", "inf"]) if odd else 10.0)
    elif f == "DoStep":
        t = inst.time if inst else 0.0
        h = m.step
        call.update(t=rng.choice([t + 1.0, t - h, "nan", t * (1 + 1e-15)]) if odd else t,
                    h=rng.choice([1e-15, 0.0, -h, "nan", "inf", 10.0, 1e300]) if odd
                    else rng.choice([h, h, 0.5 * h, 1.5 * h]))
    elif f[:3] in ("Get", "Set") and f[3:] in TYPES:
        _values(rng, call, m, f[:3], f[3:], inst, odd)
    elif f == "SetDebugLogging":
        cats = None if _rarely(rng, 4) else [rng.choice(m.categories + ["bogus"])
                                             for _ in range(rng.randint(0, 3))]
        call.update(on=rng.randint(0, 1), cats=cats,
                    n=len(cats) if cats is not None else rng.choice([0, 1, 3]))
    elif f.endswith("Status"):
        call.update(kind=rng.choice([0, 1, 2, 3, 99, -1]), null_value=_rarely(rng, 6))
    else:
        _states(rng, call, oracle, f, counter, odd)
    return call


def _instantiate(rng, m: Model, slot: str) -> dict:
    uris = m.uris()
    kind = rng.choice(list(uris) if _rarely(rng, 4) else LEGAL_URIS)
    return {"f": "Instantiate", "store": slot,
            "name": rng.choice(["", None]) if _rarely(rng) else rng.choice(["inst", "é%s#"]),
            "type": rng.choice([0, 7]) if _rarely(rng) else 1,
            "guid": rng.choice(["{wrong}", None]) if _rarely(rng) else m.guid,
            "uri_kind": kind, "uri": uris[kind],
            "callbacks": not _rarely(rng, 20), "logging": rng.randint(0, 1)}


def _values(rng, call, m: Model, verb, kind, inst, odd):
    of_kind = [v.vr for v in m.variables.values() if v.type == kind] or [0]
    if verb == "Set" and inst is not None and not odd:
        of_kind = [v.vr for v in m.variables.values()
                   if v.type == kind and v.settable(inst.mode)] or of_kind
    vrs = [rng.choice(of_kind) if not odd or rng.random() < 0.7 else rng.randint(0, 100000)
           for _ in range(rng.randint(0, 4))]
    call.update(vr=None if odd and _rarely(rng, 6) else vrs, nvr=len(vrs),
                null_values=odd and _rarely(rng, 6))
    if verb == "Set":
        values = []
        for vr in vrs:
            var = m.variables.get(vr)
            start = _float(var.start if var is not None else 0.0)
            if kind == "Real":
                values.append(_real(rng, start) if odd else start)
            elif kind == "String":
                values.append(rng.choice([b"text".hex(), b"\xff\xfe".hex(), None]))
            elif kind == "Boolean":
                values.append(rng.choice([0, 1, 2, -1]))
            else:
                values.append(rng.choice(EXTREME_INTS) if odd else int(start))
        call["values"] = values


def _float(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return 0.0


def _states(rng, call, oracle: Oracle, f, counter, odd):
    live = [s for s in oracle.handle if oracle._live(s)]  # the slots holding a live state
    others = [None, "garbage"] + [s for s in oracle.handle if s not in live] \
        + [f"freed:{s}" for s in oracle.handle if s not in live]
    ref = rng.choice(others if odd or not live else live)
    if f == "GetFMUstate":
        call.update(into=ref if _rarely(rng, 4) else None, store=f"s{next(counter)}",
                    null_ptr=odd and _rarely(rng, 4))
    elif f in ("SetFMUstate", "SerializedFMUstateSize"):
        call.update(state=ref, null_size=odd and _rarely(rng, 4))
    elif f == "FreeFMUstate":
        call.update(state=ref, null_ptr=odd and _rarely(rng, 4))
    elif f == "SerializeFMUstate":
        call.update(state=ref, size=rng.choice(["big", "short", 0, 1]) if odd else "exact",
                    null_buffer=odd and _rarely(rng, 4), store=f"b{next(counter)}")
    elif f == "DeSerializeFMUstate":
        blobs = list(oracle.blobs)
        if blobs and not (odd and _rarely(rng, 2)):
            blob = {"slot": rng.choice(blobs)}
            if odd:
                blob["mutate"] = [[rng.randint(0, 10**6), rng.randint(1, 255)]]
        else:
            blob = rng.choice([None, {"hex": ""}, {"hex": "00" * 120},
                               {"hex": b"GPTCFMU\0".hex() + "ff" * 100}])
        call.update(blob=blob, size=rng.choice([0, 3]) if odd and _rarely(rng, 3) else "exact",
                    into=ref if _rarely(rng, 4) else None, store=f"s{next(counter)}",
                    null_ptr=odd and _rarely(rng, 6))


# -- the child process ----------------------------------------------------------------------

class ChildDied(Exception):
    """The child crashed, exited or hung on a sequence."""


class ChildProcess:
    """tests/boundary_child.py on one extracted FMU; ``env``: extra environment (the sanitizer
    runs' LD_PRELOAD)."""

    def __init__(self, model: Model, env: Optional[dict] = None):
        self.model, self.env = model, env
        self.proc = None

    def start(self):
        env = {**os.environ, **(self.env or {})}
        self.proc = subprocess.Popen(
            [sys.executable, str(HERE / "boundary_child.py"), str(self.model.folder),
             self.model.model_identifier], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, env=env, text=True, start_new_session=True)
        line = self._read(TIMEOUT)
        if json.loads(line) != {"ready": True}:
            raise ChildDied(f"the child did not start: {line!r}")

    def _read(self, timeout):
        deadline = time.monotonic() + timeout
        out = self.proc.stdout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                self.kill()
                raise ChildDied(f"hang: no answer within {timeout:.0f} s")
            ready, _, _ = select.select([out], [], [], left)
            if ready:
                line = out.readline()
                if not line:
                    code = self.proc.wait()
                    err = self.proc.stderr.read()[-3000:]
                    how = (f"signal {signal.Signals(-code).name}" if code < 0
                           else f"exit status {code}")
                    self.proc = None
                    raise ChildDied(f"crash: the child ended with {how}\n{err}")
                return line

    def run(self, sequence: List[dict]) -> list:
        if self.proc is None:
            self.start()
        self.proc.stdin.write(json.dumps(sequence) + "\n")
        self.proc.stdin.flush()
        return json.loads(self._read(TIMEOUT))

    def kill(self):
        if self.proc is not None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait()
            self.proc = None

    def close(self):
        if self.proc is not None:
            self.proc.stdin.close()
            try:
                self.proc.wait(timeout=TIMEOUT)
            except subprocess.TimeoutExpired:
                self.kill()
            code = self.proc.returncode if self.proc else 0
            self.proc = None
            if code:
                raise ChildDied(f"the child ended with status {code} after its last sequence")


@dataclass
class Tally:
    """What a run tried: sequences, calls, illegal calls, and the calls by function."""

    sequences: int = 0
    calls: int = 0
    illegal: int = 0
    by_function: Dict[str, List[int]] = field(default_factory=dict)  # f -> [calls, illegal]


def draw_sequence(model: Model, rng, length: int = 40) -> List[dict]:
    """A sequence of 3 to ``length`` calls drawn with ``rng`` (a random.Random), each drawn
    knowing what the calls before it would do if the FMU answered as FMI 2.0 says."""
    import itertools

    counter = itertools.count()
    draft = Oracle(model)
    sequence = []
    for _ in range(rng.randint(3, length)):
        call = draw_call(rng, draft, counter)
        sequence.append(call)
        legal = draft.legal(call)  # a plausible future, for drawing the next call
        draft.after(call, legal, ("ok" if legal else "null") if call["f"] == "Instantiate"
                    else OK if legal else ERROR)
    return sequence


def check_sequence(model: Model, child: ChildProcess, data, tally: Tally,
                   length: int = 40) -> None:
    """Draw a sequence (``data``: hypothesis's st.data()), run it in the child and check every
    answer (module docstring); AssertionError or ChildDied on a failure."""
    rng = data.draw(st.randoms(use_true_random=True))  # (reproducible with derandomize)
    check_calls(model, child, draw_sequence(model, rng, length), tally)


def fuzz(model: Model, child: ChildProcess, examples: int) -> Tally:
    """``examples`` hypothesis-drawn sequences (derandomized: the same in every run) checked by
    :func:`check_sequence` in ``child``; pytest.fail on a crash or hang."""
    import pytest
    from hypothesis import HealthCheck, given, settings

    tally = Tally()

    @settings(max_examples=examples, deadline=None, derandomize=True, database=None,
              suppress_health_check=list(HealthCheck))
    @given(st.data())
    def run(data):
        try:
            check_sequence(model, child, data, tally)
        except ChildDied as exc:
            pytest.fail(f"{model.name}: {exc}")

    run()
    return tally


def check_calls(model: Model, child: ChildProcess, sequence: List[dict],
                tally: Optional[Tally] = None) -> list:
    """Run ``sequence`` in the child and check every answer (module docstring); returns the
    answers ([status, log] per call)."""
    tally = tally if tally is not None else Tally()
    answers = child.run(sequence)
    tally.sequences += 1
    oracle = Oracle(model)
    for k, (call, (status, log, _)) in enumerate(zip(sequence, answers)):
        legal = oracle.legal(call)
        where = f"call {k}, fmi2{call['f']}"
        context = f"\n  the call: {json.dumps(call)}\n  the sequence: {json.dumps(sequence)}"
        tally.calls += 1
        counts = tally.by_function.setdefault(call["f"], [0, 0])
        counts[0] += 1
        counts[1] += legal is False
        assert status != "overflow", f"{where} wrote past the buffer it was given{context}"
        assert status != FATAL, f"{where} returned fmi2Fatal; log {log}{context}"
        if call["f"] == "Instantiate":
            if legal:
                assert status == "ok", f"{where}: legal, but NULL; log {log}{context}"
            else:
                tally.illegal += 1
                assert status == "null", f"{where}: illegal, but an instance{context}"
                if call.get("callbacks", True):
                    assert any(s == ERROR for s, _, _ in log), \
                        f"{where}: no message; log {log}{context}"
        elif legal is False:
            tally.illegal += 1
            if call["f"] != "FreeInstance":
                assert status == ERROR, \
                    f"{where}: illegal, but it returned {status}; log {log}{context}"
            if oracle.instances.get(call.get("i")) is not None and call["f"] != "FreeInstance":
                assert any(s == ERROR and f"fmi2{call['f']}" in msg for s, _, msg in log), \
                    f"{where}: no Error message naming the function; log {log}{context}"
        oracle.after(call, legal, status)
    return answers
