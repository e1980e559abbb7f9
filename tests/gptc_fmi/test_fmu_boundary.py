"""The calls issue 18 saw crash a host or answered OK, one by one, on every FMU (the fuzzer,
tests/gptc_fmi/test_boundary_fuzz.py, tries them in any order): each is made through ctypes in a child
process (tests/boundary_child.py), and the child survives it.  A misuse returns fmi2Error (or
NULL from fmi2Instantiate) with one logged message that names the function and what is wrong;
after it fmi2Reset (or a new instance) works again.

The serialised states are taken apart and forged here from the layout the front library
documents (fmu_front/state_blob.c: header, GUID, payload, CRC-32) and the C plant's
(cplant_fmu/cchainplant.c), not with the FMUs' code."""

import json
import math
import os
import struct
import sys
import zlib

import pytest
import boundary_fuzz as bf

from gptc_studies import build

PYTHON = [b.name for b in build.BLOCKS]

pytestmark = pytest.mark.skipif(sys.platform != "linux" or os.uname().machine != "x86_64",
                                reason="the FMUs' binaries are built for linux64 only")


def instantiate(m, uri_kind="fmpy", **changes):
    call = {"f": "Instantiate", "store": "a", "name": "inst", "type": 1, "guid": m.guid,
            "uri_kind": uri_kind, "uri": m.uris()[uri_kind], "callbacks": True, "logging": 0}
    return {**call, **changes}


def started(m, setup=True):
    """Instantiate, set up, initialise: an instance in the stepping state."""
    return [instantiate(m)] + ([{"f": "SetupExperiment", "i": "a", "tol_def": 0, "tol": 0.0,
                                 "start": 0.0, "stop_def": 0, "stop": 0.0}] if setup else []) \
        + [{"f": "EnterInitializationMode", "i": "a"}, {"f": "ExitInitializationMode", "i": "a"}]


def step(t, h):
    return {"f": "DoStep", "i": "a", "t": t, "h": h}


def error_of(answer):
    """The one Error message of a call's answer."""
    status, log, _ = answer
    errors = [msg for s, _, msg in log if s == bf.ERROR]
    assert status in (bf.ERROR, "null") and len(errors) == 1, answer
    return errors[0]


@pytest.mark.parametrize("name", PYTHON)
@pytest.mark.parametrize("kind", bf.LEGAL_URIS)
def test_every_form_of_resource_location_a_host_uses_works(name, kind, models, children):
    """The FMU's folder is named with 'é', '#', '%20' and a space: fmpy's percent-encoded URI,
    file://localhost, file:/, OMSimulator's "file:///" + the raw path and a trailing slash all
    name it (they crashed the Python FMUs in fmi2Instantiate, exit 139)."""
    m = models[name]
    answers = bf.check_calls(m, children(name), started(m) + [step(0.0, m.step)])
    assert [a[0] for a in answers] == ["ok", 0, 0, 0, 0], answers


BAD_LOCATIONS = [("http", "the scheme http: is not supported"),
                 ("other host", "it names the host 'server'"),
                 ("relative", "its path is not absolute"), ("missing", "does not exist"),
                 ("null", "fmuResourceLocation is NULL")]
BAD_ARGUMENTS = [({"name": None}, "instanceName is NULL"), ({"name": ""}, "non-empty"),
                 ({"guid": "{wrong}"}, "wrong GUID {wrong}"),
                 ({"guid": None}, "wrong GUID (NULL)"), ({"type": 0}, "co-simulation only")]


@pytest.mark.parametrize("name, change, words", [
    *[(n, {"uri_kind": kind}, words) for n in PYTHON for kind, words in BAD_LOCATIONS],
    *[(n, change, words) for n in bf.NAMES for change, words in BAD_ARGUMENTS]])
def test_bad_instantiate_arguments_return_null_with_a_message(name, change, words, models,
                                                               children):
    """(a nonexistent or http: location segfaulted, a NULL location or name aborted, a wrong or
    NULL GUID and a ModelExchange instantiate returned an instance).  The C plant has no
    resources and does not look at the location."""
    m = models[name]
    call = instantiate(m, **change)
    call["uri"] = m.uris()[call["uri_kind"]]
    answers = bf.check_calls(m, children(name), [call, instantiate(m)])
    assert words in error_of(answers[0]) and answers[1][0] == "ok"


def test_callbacks_null_returns_null(models, children):
    """No callbacks: no logger to tell why, NULL all the same."""
    for name in ("PTObserver", "CChainPlant"):
        answers = bf.check_calls(models[name], children(name),
                                 [instantiate(models[name], callbacks=False)])
        assert answers[0][0] == "null" and answers[0][1] == []


@pytest.mark.parametrize("name", bf.NAMES)
@pytest.mark.parametrize("case", ["negative step", "zero step", "NaN step", "infinite step",
                                  "another time", "step after terminate", "second init",
                                  "fixed parameter after init", "output while stepping"])
def test_state_machine_misuse_is_an_error(name, case, models, children):
    """(all returned OK before)  Then fmi2Reset brings the instance back, and it steps."""
    m = models[name]
    h = m.step
    fixed = next(v for v in m.variables.values()
                 if v.causality == "parameter" and v.type == "Real")
    output = next(v for v in m.variables.values() if v.causality == "output")
    misuse = {
        "negative step": [step(0.0, -h)], "zero step": [step(0.0, 0.0)],
        "NaN step": [step(0.0, "nan")], "infinite step": [step(0.0, "inf")],
        "another time": [step(0.0, h), step(5 * h, h)],
        "step after terminate": [{"f": "Terminate", "i": "a"}, step(0.0, h)],
        "second init": [{"f": "EnterInitializationMode", "i": "a"}],
        "fixed parameter after init": [{"f": "SetReal", "i": "a", "vr": [fixed.vr], "nvr": 1,
                                        "values": [float(fixed.start)]}],
        "output while stepping": [{"f": "SetReal", "i": "a", "vr": [output.vr], "nvr": 1,
                                   "values": [0.0]}],
    }[case]
    again = [{"f": "Reset", "i": "a"}] + started(m)[1:] + [step(0.0, h)]
    answers = bf.check_calls(m, children(name), started(m) + misuse + again)
    bad = answers[len(started(m)) + len(misuse) - 1]
    message = error_of(bad)
    assert message.startswith(f"fmi2{misuse[-1]['f']}"), message
    assert [a[0] for a in answers[-len(again):]] == [0] * len(again), answers


def serialised(m, child):
    """A state of a stepping instance, serialised (hex)."""
    answers = bf.check_calls(m, child, started(m) + [
        step(0.0, m.step), {"f": "GetFMUstate", "i": "a", "store": "s0"},
        {"f": "SerializeFMUstate", "i": "a", "state": "s0", "size": "exact", "reply": True}])
    assert answers[-1][0] == 0
    return bytes.fromhex(answers[-1][2])


def deserialise(m, child, blob: bytes, forged: bool = False):
    """fmi2DeSerializeFMUstate of ``blob`` in a stepping instance, then fmi2Reset and a run:
    the answers of the first and the last (``forged``: a blob whose checksum passes, judged by
    the test, not the oracle)."""
    answers = bf.check_calls(m, child, started(m) + [
        {"f": "DeSerializeFMUstate", "i": "a", "blob": {"hex": blob.hex()}, "store": "s1",
         "unjudged": forged},
        {"f": "Reset", "i": "a"}] + started(m)[1:] + [step(0.0, m.step)])
    return answers[len(started(m))], answers[-1]


def reframed(blob: bytes, payload: bytes) -> bytes:
    """A Python FMU's blob with another payload and a CRC that matches (state_blob.c)."""
    head = bytearray(blob[:96])
    head[88:96] = struct.pack("<Q", len(payload))
    body = bytes(head) + payload
    return body + struct.pack("<I", zlib.crc32(body))


@pytest.mark.parametrize("name", bf.NAMES)
def test_foreign_and_corrupt_blobs_are_refused(name, models, children):
    """Bytes it never wrote (garbage, a header without a body, truncated, one byte flipped,
    another FMU's state): fmi2Error naming what is wrong, and the instance works after
    fmi2Reset (fmi2DeSerializeFMUstate on garbage returned fmi2Fatal, and the next call
    segfaulted)."""
    m, child = models[name], children(name)
    blob = serialised(m, child)
    other = serialised(models["ChainPlant" if name != "ChainPlant" else "PTObserver"],
                       children("ChainPlant" if name != "ChainPlant" else "PTObserver"))
    flipped = bytearray(blob)
    flipped[len(blob) // 2] ^= 0x40
    for bad, words in ((b"\x00" * 120, ""), (blob[:100], ""), (blob[:-1], ""),
                       (bytes(flipped), "checksum"), (other, "")):
        refused, after = deserialise(m, child, bad)
        assert error_of(refused).startswith("fmi2DeSerializeFMUstate: ") and \
            words in error_of(refused), refused
        assert after[0] == 0


@pytest.mark.parametrize("name", bf.NAMES)
def test_serialising_into_a_short_buffer_is_an_error(name, models, children):
    """(a 1-byte buffer was accepted, and written past)"""
    m = models[name]
    for size in ("short", 1, 0):
        answers = bf.check_calls(m, children(name), started(m) + [
            {"f": "GetFMUstate", "i": "a", "store": "s0"},
            {"f": "SerializeFMUstate", "i": "a", "state": "s0", "size": size}])
        assert "the buffer has" in error_of(answers[-1])


@pytest.mark.parametrize("name", PYTHON)
@pytest.mark.parametrize("case", ["NaN value", "string value", "unknown variable",
                                  "invalid parameter", "no internal state", "not JSON"])
def test_a_forged_python_blob_with_a_right_checksum_is_refused(name, case, models, children):
    """The checksum guards against corruption, not forgery: a blob made to pass it is checked
    for what it holds (values finite and of the variables' types, only this block's variables,
    a model that can be built from its parameters), and a refused one changes nothing."""
    m, child = models[name], children(name)
    blob = serialised(m, child)
    state = json.loads(blob[96:-4])
    real = next(v.name for v in m.variables.values() if v.type == "Real")
    if case == "NaN value":
        payload = json.dumps({**state, real: math.nan}).encode()  # (JSON's NaN)
    elif case == "string value":
        payload = json.dumps({**state, real: "1.0"}).encode()
    elif case == "unknown variable":
        payload = json.dumps({**state, "no_such_variable": 1.0}).encode()
    elif case == "invalid parameter":  # n = 0, or a time constant or gain < 0
        params = {v.name for v in m.variables.values() if v.causality == "parameter"}
        key = next(k for k in ("n", "tau", "beta") if k in params)
        payload = json.dumps({**state, key: 0 if key == "n" else -1.0}).encode()
    elif case == "no internal state":
        payload = json.dumps({k: v for k, v in state.items() if not k.startswith("__")}).encode()
    else:
        payload = b"\xff{not json"
    refused, after = deserialise(m, child, reframed(blob, payload), forged=True)
    if refused[0] == 0:  # taken: then restoring it is refused, and changes nothing
        get = {"f": "GetReal", "i": "a", "vr": [v.vr for v in m.variables.values()
                                                if v.type == "Real"]}
        get["nvr"] = len(get["vr"])
        answers = bf.check_calls(m, child, started(m) + [step(0.0, m.step), get, {
            "f": "DeSerializeFMUstate", "i": "a", "blob": {"hex": reframed(blob, payload).hex()},
            "store": "s1", "unjudged": True}, {"f": "SetFMUstate", "i": "a", "state": "s1",
                                                "unjudged": True}, {"f": "Reset", "i": "a"}])
        assert error_of(answers[-2]).startswith("fmi2SetFMUstate: "), answers[-2]
    else:
        assert error_of(refused).startswith("fmi2DeSerializeFMUstate: ")
    assert after[0] == 0


#: offsets in cchainplant.c's State (x86-64, natural alignment): real[38] (b = real[1]), then n,
#: substeps, du_eq, du[10] (from 320), kicked, x[5] (from 408), start_time, time, mode (464)
C_OFFSETS = {"b": 8, "n": 304, "substeps": 308, "x1": 408, "mode": 464}
C_FORMAT = {"b": "<d", "x1": "<d", "n": "<i", "substeps": "<i", "mode": "<i"}


@pytest.mark.parametrize("field, value, words", [
    ("n", 0, "parameter n must lie in 1..5"), ("substeps", 0, "parameter substeps"),
    ("substeps", -3, "parameter substeps"), ("x1", math.nan, "out of range"),
    ("mode", 99, "out of range"), ("b", math.nan, "parameter b")])
def test_a_forged_c_plant_state_with_a_right_checksum_is_refused(field, value, words, models,
                                                                  children):
    """n = 0, substeps <= 0 or NaN values in a state of the C plant (which it accepted)."""
    m, child = models["CChainPlant"], children("CChainPlant")
    blob = bytearray(serialised(m, child)[:-4])  # header (64 bytes), State; the CRC off
    struct.pack_into(C_FORMAT[field], blob, 64 + C_OFFSETS[field], value)
    forged = bytes(blob) + struct.pack("<I", zlib.crc32(blob))
    refused, after = deserialise(m, child, forged, forged=True)
    log = " ".join(msg for _, _, msg in refused[1])
    assert refused[0] == bf.ERROR and words in log, refused
    assert after[0] == 0
