"""The shared native runtime (native_fmu/) end to end on a demonstration block: the variables
header and model description derived from the Python PTObserver FMU, a trivial glue (d_hat =
x_n at the end of each step, e_tilde = the step count), built once per module into a temporary
folder and run through fmpy."""

import math
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from fmu_slaves import logging_callbacks
from native_pairs import variables_of
from fmpy.validation import validate_fmu

from native_fmu import build_native, variables

ROOT = Path(__file__).resolve().parents[2]

GLUE = r'''
#include <math.h>
#include "ptobserver_variables.h"

typedef struct { int steps; } Memory;

#include "runtime.h"

static int block_validate(const Instance *c, const State *s) {
    if (!(s->real[VR_T1] > 0.0)) {
        log_error(c, "ValueError: parameter T1 must be > 0, got %g", s->real[VR_T1]);
        return 1;
    }
    return 0;
}

static void block_initial_outputs(State *s) { s->real[VR_d_hat] = s->real[VR_x_n]; }

static void block_initialize(State *s) {
    s->m.steps = 0;
    block_initial_outputs(s);
}

static int block_step(const Instance *c, State *s, double t, double h) {
    (void)t;
    (void)h;
    if (s->real[VR_x_n] > 1e6) {
        log_error(c, "demo: x_n = %g is too large", s->real[VR_x_n]);
        return -1;
    }
    s->real[VR_d_hat] = s->real[VR_x_n];
    s->real[VR_e_tilde] = ++s->m.steps;
    return 0;
}

static int block_valid_state(const State *s) { return s->m.steps >= 0; }

#include "runtime.c"
'''


@pytest.fixture(scope="module")
def python_fmu(built_fmus):
    return built_fmus / "PTObserver.fmu"


@pytest.fixture(scope="module")
def demo(tmp_path_factory, python_fmu):
    """The demonstration FMU, PTObserver.fmu in its own folder."""
    work = tmp_path_factory.mktemp("native_demo")
    glue = work / "demo_observer.c"
    glue.write_text(GLUE)
    return build_native.build("PTObserver", glue, work / "fmus", python_fmu=python_fmu)


def _slave(fmu, tmp_path, guid=None):
    """(model description, an FMU2Slave of the extracted FMU; guid: the one it is given)."""
    md = read_model_description(str(fmu))
    folder = tmp_path / "x"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    return md, FMU2Slave(guid=guid or md.guid, unzipDirectory=str(folder),
                         modelIdentifier=md.coSimulation.modelIdentifier, instanceName="demo")


def _instantiated(fmu, tmp_path):
    """(model description, an instantiated FMU2Slave, the list its log messages go to)."""
    md, s = _slave(fmu, tmp_path)
    messages = []
    s._keep = logging_callbacks(messages)  # (the callbacks live as long as the instance)
    s.instantiate(callbacks=s._keep)
    return md, s, messages


def test_variables_units_and_annotations_equal_the_python_fmus(demo, python_fmu):
    """Names, value references, types, causality, variability, initial, start, units and
    descriptions, the unit definitions, the vendor annotations and dependencies="" of the
    native FMU are the Python FMU's; its own: the GUID, the tool and the capability flags."""
    native, py = (read_model_description(str(f)) for f in (demo, python_fmu))
    assert variables_of(native) == variables_of(py)
    assert [u.name for u in native.unitDefinitions] == [u.name for u in py.unitDefinitions]
    assert [o.variable.name for o in native.outputs] == [o.variable.name for o in py.outputs]
    assert all(o.dependencies == [] for o in native.outputs)
    texts = [build_native.python_model_description(f) for f in (demo, python_fmu)]
    start = [t.index("<UnitDefinitions>") for t in texts]
    assert texts[0][start[0]:] == texts[1][start[1]:]
    assert native.guid != py.guid and native.generationTool == "gptc native"
    assert native.coSimulation.modelIdentifier == py.coSimulation.modelIdentifier
    assert native.coSimulation.needsExecutionTool is False


def test_fmpy_validate_finds_no_problem(demo):
    """fmpy's validation of the model description and fmpy validate's command line: clean."""
    assert validate_fmu(str(demo)) == []
    proc = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(demo)],
                          capture_output=True, text=True)
    assert proc.returncode == 0 and "No problems found" in proc.stdout, proc.stdout + proc.stderr


def test_a_rebuild_of_the_same_sources_keeps_the_guid(demo, python_fmu, tmp_path):
    """The GUID is derived from the sources: the same glue built again gets the same one, the
    glue changed gets another; both are what the header compiles in."""
    glue = tmp_path / "demo_observer.c"
    glue.write_text(GLUE)
    same = build_native.sources("PTObserver", glue, python_fmu=python_fmu)
    glue.write_text(GLUE + "\n/* changed */\n")
    other = build_native.sources("PTObserver", glue, python_fmu=python_fmu)
    guids = [variables.guid_of(f["modelDescription.xml"]) for f in (same, other)]
    assert guids[0] == read_model_description(str(demo)).guid != guids[1]
    assert f'#define MODEL_GUID "{guids[0]}"' in same["demo_observer.c"]


def test_simulate_fmu_runs_the_glue(demo):
    """fmpy.simulate_fmu runs the glue: d_hat is the x_n set, e_tilde counts the steps."""
    result = simulate_fmu(str(demo), stop_time=0.01, output_interval=1e-3,
                          start_values={"x_n": 0.25}, output=["d_hat", "e_tilde"])
    assert len(result) == 11 and all(result["d_hat"] == 0.25)
    assert list(result["e_tilde"]) == list(range(11))


def test_boundary_rules_of_the_runtime(demo, tmp_path):
    """A parameter set after fmi2ExitInitializationMode, a NaN input: fmi2Error, one Error
    message naming the variable, and the instance in the error state (a step is refused)."""
    md, s, messages = _instantiated(demo, tmp_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr["T1"]], [2.0])
    s.exitInitializationMode()
    with pytest.raises(FMICallException):
        s.setReal([vr["T1"]], [3.0])
    assert messages[-1].startswith("fmi2SetReal: parameter T1 (value reference 1) cannot be "
                                   "set after fmi2ExitInitializationMode")
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    with pytest.raises(FMICallException):
        s.setReal([vr["x_n"]], [math.nan])
    assert messages[-1] == "fmi2SetReal: input x_n is not finite: nan"
    with pytest.raises(FMICallException):
        s.doStep(0.0, 1e-3)
    assert "not allowed after an error" in messages[-1]
    s.freeInstance()


def test_invalid_parameter_and_failing_step_give_fmi2error(demo, tmp_path):
    """block_validate's count fails fmi2ExitInitializationMode; block_step's -1 fails
    fmi2DoStep with the block's message."""
    md, s, messages = _instantiated(demo, tmp_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr["T1"]], [-1.0])
    with pytest.raises(FMICallException):
        s.exitInitializationMode()
    assert messages[-1] == "ValueError: parameter T1 must be > 0, got -1"
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.setReal([vr["x_n"]], [1e7])
    with pytest.raises(FMICallException):
        s.doStep(0.0, 1e-3)
    assert messages[-1] == "demo: x_n = 1e+07 is too large"
    s.freeInstance()


def test_fmu_state_get_set_and_serialise_round_trip(demo, tmp_path):
    """A state taken after two steps, serialised and deserialised, restores the outputs and the
    memory (the step count continues from it); a corrupted blob is refused."""
    md, s, messages = _instantiated(demo, tmp_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    out = [vr["d_hat"], vr["e_tilde"]]
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.setReal([vr["x_n"]], [0.5])
    s.doStep(0.0, 0.1)
    s.doStep(0.1, 0.1)
    state = s.getFMUstate()
    blob = s.serializeFMUstate(state)
    s.freeFMUstate(state)
    s.setReal([vr["x_n"]], [0.75])
    s.doStep(0.2, 0.1)
    assert s.getReal(out) == [0.75, 3.0]
    s.setFMUstate(s.deSerializeFMUstate(blob))
    assert s.getReal(out) == [0.5, 2.0]
    s.doStep(0.2, 0.1)
    assert s.getReal(out) == [0.5, 3.0]
    corrupted = bytearray(blob)
    corrupted[100] ^= 1
    with pytest.raises(FMICallException):
        s.deSerializeFMUstate(bytes(corrupted))
    assert "checksum does not match" in messages[-1]
    s.freeInstance()


def test_a_wrong_guid_gives_null(demo, tmp_path):
    """fmi2Instantiate with another GUID than the compiled-in one returns NULL."""
    md, s = _slave(demo, tmp_path, guid="{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate()
    assert not s.component


def test_a_name_that_is_no_c_identifier_is_refused(python_fmu):
    """VR_<name> must be a C macro name: a variable "x.n" is refused, naming it."""
    md = build_native.python_model_description(python_fmu).replace('name="x_n"', 'name="x.n"')
    with pytest.raises(variables.VariablesError, match="'x.n' is not a C identifier"):
        variables.header(md)
