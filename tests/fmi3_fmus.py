"""FMI 3.0 test FMUs: Integrator3 (tests/data/integrator3.c, compiled with the FMI 3.0 headers
fmpy ships in fmpy/c-code) and pythonfmu3 builds, made once per test session (tests/shared.py).

Integrator3: structural parameter ``n`` (UInt64, start 3) sizes the Float64 arrays ``x_0``
(parameter), ``u`` (input) and ``x`` (output, the state); each step integrates x' = k u for the
held input exactly (x <- x + h k u), ``sum`` is the sum of x; ``fail_at`` / ``fail_status``
make fmi3DoStep return fmi3Error or fmi3Fatal (with a logged message) from a time on (or
abort() its process, fail_status 6, or hang in pause(), 9),
``stop_at`` sets terminateSimulation; ``INTEGRATOR3_TRACE=<file>`` lists the FMI calls made.
Its modelDescription carries the FMI 3.0 form of the vendor annotations (a timing rule for the
Integer parameter ``delay``, an input rule marking ``u`` optional)."""

from __future__ import annotations

import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
from fmpy import platform_tuple, sharedLibraryExtension

import shared as _shared

DATA = Path(__file__).resolve().parent / "data"
HEADERS = Path(fmpy.__file__).parent / "c-code"
TOKEN = "{5f0c7b3e-1a2b-4c3d-9e8f-integrator3}"

MODEL_DESCRIPTION = f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Integrator3" instantiationToken="{TOKEN}"
    description="x' = k u for arrays of a structural size n (the master's FMI 3.0 tests)">
  <CoSimulation modelIdentifier="Integrator3" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed"
        start="3" min="1" max="64"/>
    <Float64 name="k" valueReference="2" causality="parameter" variability="fixed" start="1"/>
    <Float64 name="x_0" valueReference="3" causality="parameter" variability="fixed"
        start="0 0 0"><Dimension valueReference="1"/></Float64>
    <Float64 name="u" valueReference="4" causality="input" start="0 0 0">
      <Dimension valueReference="1"/></Float64>
    <Float64 name="x" valueReference="5" causality="output" variability="continuous"
        initial="calculated"><Dimension valueReference="1"/></Float64>
    <Float64 name="sum" valueReference="6" causality="output" variability="continuous"
        initial="calculated"/>
    <Float64 name="fail_at" valueReference="7" causality="parameter" variability="fixed"
        start="1e300"/>
    <Int32 name="fail_status" valueReference="8" causality="parameter" variability="fixed"
        start="3"/>
    <Float64 name="stop_at" valueReference="9" causality="parameter" variability="fixed"
        start="1e300"/>
    <Int32 name="delay" valueReference="10" causality="parameter" variability="fixed"
        start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="5"/>
    <Output valueReference="6"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/>
  </ModelStructure>
  <Annotations>
    <Annotation type="org.gptc.timing">
      <Delay kind="computation" parameter="delay" sample="u" output="x"/>
    </Annotation>
    <Annotation type="org.gptc.inputs">
      <Inputs><Input name="u" optional="true"/></Inputs>
    </Annotation>
  </Annotations>
</fmiModelDescription>
"""


def compiler() -> str:
    """The C compiler ($CC, gcc or cc)."""
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if not cc:
        raise RuntimeError("no C compiler (gcc or cc) found")
    return cc


def build_integrator3(dest: Path, model_description: str = MODEL_DESCRIPTION) -> Path:
    """dest/Integrator3.fmu compiled from tests/data/integrator3*.c with ``model_description``
    as its modelDescription.xml; returns its path."""
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    lib = dest / f"Integrator3{sharedLibraryExtension}"
    cmd = [compiler(), "-shared", "-fPIC", "-O1", "-Wall", "-Wextra", "-Werror",
           f"-I{HEADERS}", str(DATA / "integrator3.c"), str(DATA / "integrator3_stubs.c"),
           "-o", str(lib)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: {proc.stderr}")
    fmu = dest / "Integrator3.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", model_description)
        z.write(lib, f"binaries/{platform_tuple}/Integrator3{sharedLibraryExtension}")
        z.write(DATA / "integrator3.c", "sources/integrator3.c")
    lib.unlink()
    return fmu


def integrator3() -> Path:
    """Integrator3.fmu, built once per test session."""
    return _shared.folder("fmi3-integrator3", build_integrator3) / "Integrator3.fmu"


def mixed_fmus() -> tuple:
    """(Integrator3.fmu, the project's C chain plant CChainPlant.fmu), built once per session."""
    from cplant_fmu import build_cplant

    plant = _shared.folder("fmi3-cplant", build_cplant.build) / "CChainPlant.fmu"
    return integrator3(), plant


def mixed_loop(fmus: tuple, algorithm: str = "gauss-seidel", **extra) -> dict:
    """A loop of the FMI 2.0 C plant and two Integrator3 (``fmus``: :func:`mixed_fmus`) as a
    scenario dict: plant.x1, plant.x2 -> a.u[1], a.u[2]; a.x -> b.u whole; b.x[1] -> plant.u;
    2 s at h = 0.1 s; ``extra``: more fields."""
    integ, plant = fmus
    return {"components": {
                "plant": {"fmu": str(plant), "parameters": {"n": 2, "x1_0": 1.0, "x2_0": -0.5}},
                "a": {"fmu": str(integ), "parameters": {"n": 2, "k": 2.0, "x_0": [1.0, 2.0]}},
                "b": {"fmu": str(integ), "parameters": {"n": 2, "k": 0.5}}},
            "connections": [["plant.x1", "a.u[1]"], ["plant.x2", "a.u[2]"], ["a.x", "b.u"],
                            ["b.x[1]", "plant.u"]],
            "experiment": {"start": 0.0, "stop": 2.0, "step": 0.1}, "algorithm": algorithm,
            "record": ["plant.x1", "plant.x2", "plant.u", "a.x", "b.x[1]", "b.x[2]", "b.sum"],
            **extra}
