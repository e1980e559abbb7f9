"""Run a scenario of this project in a third-party FMI host and write the result CSV.

    gptc hosts HOST SCENARIO.json [--stop T] [--output out.csv]

HOST is one of

- ``libcosim``          libcosim (PyPI ``libcosimpy``), fixed-step algorithm: Jacobi;
- ``ecos``              ecos (PyPI ``ecospy``), every FMU in this process: Jacobi;
- ``ecos-proxy``        ecos, every FMU in its own ``proxyfmu`` process (a non-Python host
                        process, where the FMUs' front library loads libpython itself);
- ``container``         an FMU container built by fmu-manipulation-toolbox (``fmucontainer``)
                        in sequential mode, i.e. Gauss-Seidel in the scenario's order, simulated
                        by ``fmpy.simulate_fmu``;
- ``container-jacobi``  the same container in its default (parallel, mono-thread) mode: Jacobi;
- ``fmpy-container``    fmpy's own container FMU (``fmpy.container_fmu``, a Rust binary shipped
                        with fmpy) built from the scenario and simulated by ``fmpy.simulate_fmu``:
                        Jacobi (every FMU steps, then all connections are updated; in
                        initialisation mode it copies them once, before
                        fmi2ExitInitializationMode, not after it);
- ``fmpy-ssp``          ``fmpy.ssp.simulation.simulate_ssp`` on the scenario exported by
                        ``master.ssp``: Jacobi, every connector starts at 0.0 (see run_fmpy_ssp);
- ``omsimulator``       OMSimulator (``OMSimulator`` on PATH; see ../shared/tools for a build) on
                        the scenario exported by ``master.ssp``: its fixed-step master (Jacobi),
                        a last step shortened to land on the stop time;
- ``omsimulator-variable``  OMSimulator's variable-step master (``oms_solver_wc_mav``: each
                        step tried, the FMUs put back with fmi2SetFMUstate and the step shrunk
                        while a connection's value changes by more than the tolerance over it),
                        steps between 1e-6 s and the scenario's step.

The scenario is read and validated by ``master.scenario`` (components, parameters, connections,
record, step); the CSV has the layout of ``master/run.py``'s (``time``, then
``component.variable``), so results compare column by column with the master's.  Host messages
are printed on stderr (set GPTC_HOST_DEBUG=1 for the hosts' debug logging).

Run every host in a process of its own (the tests do): several pythonfmu FMUs share one Python
interpreter per process (so one sys.modules), and each host sets up its FMUs its own way.
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import List, Optional

ROOT = Path(__file__).resolve().parents[2]

import numpy as np

from master import cli, results, scenario, ssp
from master.results import Result

HOSTS = ("libcosim", "ecos", "ecos-proxy", "container", "container-jacobi", "fmpy-container",
         "fmpy-ssp", "omsimulator", "omsimulator-variable")
#: How each host steps; the scenario is loaded with it, so that the blocks' timing parameters
#: (master/timing_rules.py) are derived for that stepping (None: the scenario's own Gauss-Seidel order)
HOST_ALGORITHM = {"libcosim": "jacobi", "ecos": "jacobi", "ecos-proxy": "jacobi",
                  "container": None, "container-jacobi": "jacobi", "fmpy-container": "jacobi",
                  "fmpy-ssp": "jacobi", "omsimulator": "jacobi",
                  "omsimulator-variable": "jacobi"}


# -- scenario helpers ---------------------------------------------------------------------------

def load(path: Path, stop: Optional[float] = None, algorithm: Optional[str] = None
         ) -> scenario.Scenario:
    """The scenario, with the experiment's stop and the stepping the host uses (so that the
    timing parameters are derived for it).

    path: the scenario JSON file; stop: the stop time instead of the scenario's (None: its own);
    algorithm: "jacobi" or "gauss-seidel", the host's stepping (None: the scenario's)."""
    data = json.loads(Path(path).read_text())
    if stop is not None:
        data["experiment"]["stop"] = stop
    if algorithm is not None:
        data["algorithm"] = algorithm
    return scenario.from_dict(data, base=Path(path).resolve().parent, path=Path(path))


def _vr(sc: scenario.Scenario, comp: str, var: str) -> int:
    return sc.components[comp].variables[var].valueReference


def _typed(sc: scenario.Scenario, comp: str, var: str, value):
    kind = sc.components[comp].variables[var].type
    return int(value) if kind in ("Integer", "Enumeration") else \
        bool(value) if kind == "Boolean" else float(value)


def _names(sc: scenario.Scenario) -> List[str]:
    return ["time"] + [f"{c}.{v}" for c, v in sc.record]


# -- libcosim -----------------------------------------------------------------------------------

def run_libcosim(sc: scenario.Scenario) -> Result:
    """The scenario in libcosim (libcosimpy; Jacobi stepping) and its recorded variables
    as a Result.  sc: the scenario."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    from libcosimpy._internal import libcosimc

    log_output_level(CosimLogLevel.DEBUG if os.environ.get("GPTC_HOST_DEBUG") else
                     CosimLogLevel.WARNING)
    if sc.start != 0.0:
        raise ValueError("libcosimpy's CosimExecution.from_step_size starts at t = 0")
    step_ns = round(sc.step * 1e9)
    if abs(step_ns * 1e-9 - sc.step) > 1e-15:
        raise ValueError(f"libcosim counts time in ns: step {sc.step} is not a whole number of ns")
    ex = CosimExecution.from_step_size(step_ns)
    slaves, index = [], {}
    for name, comp in sc.components.items():
        slaves.append(CosimLocalSlave(str(comp.fmu), name))
        index[name] = ex.add_local_slave(slaves[-1])
        if index[name] < 0:
            raise RuntimeError(f"libcosim could not add {name}: {_libcosim_error()}")
    for name, comp in sc.components.items():
        for var, value in comp.start_values().items():
            v = _typed(sc, name, var, value)
            set_initial = ex.integer_initial_value if isinstance(v, int) else ex.real_initial_value
            if not set_initial(index[name], _vr(sc, name, var), v):
                raise RuntimeError(f"libcosim: initial value {name}.{var}: {_libcosim_error()}")
    for c1, v1, c2, v2 in sc.connections:
        # (returns libcosimc's status code: 0 on success)
        if ex.connect_real_variables(index[c1], _vr(sc, c1, v1), index[c2], _vr(sc, c2, v2)) != 0:
            raise RuntimeError(f"libcosim: connection {c1}.{v1} -> {c2}.{v2}: "
                               f"{_libcosim_error()}")
    obs = CosimObserver.create_time_series(buffer_size=sc.n_steps + 10)
    ex.add_observer(obs)
    for c, v in sc.record:
        obs.start_time_series(index[c], _vr(sc, c, v), CosimVariableType.REAL)
    for k in range(sc.n_steps):  # one at a time: a failing step is reported with its time
        if not ex.step(1):
            raise RuntimeError(f"libcosim step {k + 1} (t = {sc.start + k * sc.step:.6g}) "
                               f"failed: {_libcosim_error()}")
    # cosim_observer_slave_get_real_samples, called directly: libcosimpy's wrapper drops the
    # sample of step 0 (the values after initialisation)
    get = libcosimc().cosim_observer_slave_get_real_samples
    n = sc.n_steps + 1
    get.restype = ctypes.c_int64
    get.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint32, ctypes.c_int64, ctypes.c_size_t,
                    ctypes.c_double * n, ctypes.c_int64 * n, ctypes.c_int64 * n]
    data = np.empty((n, 1 + len(sc.record)))
    for j, (c, v) in enumerate(sc.record, start=1):
        values, steps, times = (ctypes.c_double * n)(), (ctypes.c_int64 * n)(), (ctypes.c_int64 * n)()
        got = get(ctypes.cast(obs.ptr(), ctypes.c_void_p), index[c], _vr(sc, c, v), 0, n, values,
                  steps, times)
        if got != n or list(steps) != list(range(n)):
            raise RuntimeError(f"libcosim observer returned {got} samples of {c}.{v}, expected {n}")
        data[:, j] = values[:]
        data[:, 0] = [sc.start + t * 1e-9 for t in times]
    del ex, obs, slaves
    return Result(_names(sc), data)


def _libcosim_error() -> str:
    from libcosimpy._internal import get_last_error_message

    return get_last_error_message()


# -- ecos ---------------------------------------------------------------------------------------

def _proxyfmu_workdir() -> Path:
    """ecos starts ``./proxyfmu`` from the current folder (or next to the executable, i.e. the
    Python interpreter): a temporary folder with an executable copy of the one ecospy ships
    (its wheel installs the binaries without the execute bit)."""
    from gptc_studies.interop.native_deps import import_ecospy
    ecospy = import_ecospy()  # (libtbb.so.12 from the tbb wheel first)

    src = Path(ecospy.__file__).parent / "binaries" / "proxyfmu"
    work = Path(tempfile.mkdtemp(prefix="gptc_ecos_"))
    shutil.copy2(src, work / "proxyfmu")
    (work / "proxyfmu").chmod(0o755)
    return work


def run_ecos(sc: scenario.Scenario, proxy: bool = False) -> Result:
    """The scenario in ecos (ecospy; Jacobi stepping) and its recorded variables as a
    Result.  sc: the scenario; proxy: each FMU in an ecos proxy process of its own."""
    from gptc_studies.interop.native_deps import preload_tbb
    preload_tbb()  # libecosc.so needs libtbb.so.12: the tbb wheel's (see native_deps)
    from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure

    EcosLib.set_log_level("debug" if os.environ.get("GPTC_HOST_DEBUG") else "warn")
    cwd, work = os.getcwd(), None
    if proxy:  # the proxyfmu processes load our FMUs as they are (no libpython preload)
        work = _proxyfmu_workdir()
        os.chdir(work)
    try:
        ss = EcosSimulationStructure()
        params = {}
        for name, comp in sc.components.items():
            uri = f"proxyfmu://localhost?file={comp.fmu}" if proxy else str(comp.fmu)
            ss.add_model(name, uri)
            params.update({f"{name}::{var}": _typed(sc, name, var, value)
                           for var, value in comp.start_values().items()})
        if params:
            ss.add_parameter_set("scenario", params)
        for c1, v1, c2, v2 in sc.connections:
            ss.make_real_connection(f"{c1}::{v1}", f"{c2}::{v2}")
        sim = EcosSimulation(structure=ss, step_size=sc.step)
        ids = [f"{c}::{v}" for c, v in sc.record]
        data = np.empty((sc.n_steps + 1, 1 + len(ids)))
        sim.init(sc.start, "scenario" if params else None)
        data[0] = [sim.get_time()] + [sim.get_real(i) for i in ids]
        for k in range(sc.n_steps):
            sim.step(1)
            data[k + 1] = [sim.get_time()] + [sim.get_real(i) for i in ids]
            if not np.all(np.isfinite(data[k + 1])):
                raise RuntimeError(f"ecos: non-finite output at t = {data[k + 1, 0]:.6g}")
        sim.terminate()
        sim.free()
        ss.free()
    finally:
        os.chdir(cwd)
        if work is not None:
            shutil.rmtree(work, ignore_errors=True)
    return Result(_names(sc), data)


# -- FMU container (fmu-manipulation-toolbox) -------------------------------------------------

def container_description(sc: scenario.Scenario, sequential: bool = True) -> dict:
    """The fmucontainer JSON of the scenario: FMUs in the scenario's (Gauss-Seidel) order, its
    links, start values and the recorded variables as container outputs ``comp.var``.

    sc: the scenario; sequential: the container steps its FMUs in order (else Jacobi)."""
    files = {name: f"{name}_fmu.fmu" for name in sc.components}  # not {name}.fmu: the container
    # names its link variables after the file stem, which would clash with outputs "comp.var"
    return {
        "name": "Sec41Loop.fmu",
        "step_size": sc.step,
        "sequential": sequential,
        "mt": False,
        "auto_link": False, "auto_input": False, "auto_output": False,
        "auto_parameter": False, "auto_local": False,
        "fmu": [files[name] for name in sc.components],
        "link": [[files[c1], v1, files[c2], v2] for c1, v1, c2, v2 in sc.connections],
        "output": [[files[c], v, f"{c}.{v}"] for c, v in sc.record],
        "start": [[files[name], var, value] for name, comp in sc.components.items()
                  for var, value in comp.start_values().items()],
    }


def build_container(sc: scenario.Scenario, folder: Path, sequential: bool = True):
    """Build the container FMU in folder (copies of the scenario's FMUs go there too); returns
    its path and fmucontainer's messages (which report loops of links, for instance).

    sc: the scenario; folder: where the container is built; sequential: as in
    container_description."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, comp in sc.components.items():
        shutil.copyfile(comp.fmu, folder / f"{name}_fmu.fmu")
    desc = container_description(sc, sequential)
    (folder / "loop.json").write_text(json.dumps(desc, indent=1))
    exe = Path(sys.executable).parent / "fmucontainer"
    cmd = [str(exe) if exe.exists() else "fmucontainer", "-container", "loop.json",
           "-fmu-directory", str(folder)]
    proc = subprocess.run(cmd, cwd=folder, capture_output=True, text=True)
    fmu, log = folder / desc["name"], proc.stdout + proc.stderr
    if proc.returncode != 0 or not fmu.is_file():
        raise RuntimeError(f"fmucontainer failed ({proc.returncode}): {log}")
    return fmu, log


def run_container(sc: scenario.Scenario, sequential: bool = True) -> Result:
    """The scenario as an fmu-manipulation-toolbox container FMU run by fmpy; its
    recorded variables as a Result.  sc: the scenario; sequential: as in container_description."""
    from fmpy import simulate_fmu

    with tempfile.TemporaryDirectory(prefix="gptc_container_") as tmp:
        fmu, log = build_container(sc, Path(tmp), sequential)
        sys.stderr.write(log)
        names = [f"{c}.{v}" for c, v in sc.record]
        r = simulate_fmu(str(fmu), start_time=sc.start, stop_time=sc.stop,
                         output_interval=sc.step, output=names, validate=False)
    return Result(["time"] + names, np.column_stack([r[n] for n in ["time"] + names]))


# -- fmpy's own container FMU (fmpy.container_fmu) ------------------------------------------------

FMPY_CONTAINER_TOKEN = "{gptc-sec41-fmpy-container}"
_CONTAINER_TYPES = {"Real": "Float64", "Integer": "Int32", "Enumeration": "Int32",
                    "Boolean": "Boolean", "String": "String"}


def fmpy_container_configuration(sc: scenario.Scenario):
    """The fmpy.container_fmu Configuration of the scenario: its components, its connections,
    its start values as container parameters ``comp.var`` (set by the container right after it
    instantiates the components) and the recorded variables as container outputs ``comp.var``.

    fmpy's configuration writer copies a connection's variable type verbatim, and its Rust
    reader knows only the FMI 3 names (Float64, Int32, ...): the connectors are passed as copies
    with the FMI 3 type name (an FMI 2 "Real" would make the container fail to instantiate).

    sc: the scenario."""
    import attrs
    from fmpy import read_model_description
    from fmpy.container_fmu.config import Component, Configuration, Connection
    from fmpy.model_description import (CoSimulation, DefaultExperiment, ModelDescription,
                                        ModelVariable)

    comps, variables = {}, {}
    for name, comp in sc.components.items():
        md = read_model_description(str(comp.fmu), validate=False)
        comps[name] = Component(name=name, filename=Path(comp.fmu), modelDescription=md)
        variables[name] = {v.name: v for v in md.modelVariables}

    def connector(comp: str, var: str):
        v = variables[comp][var]
        return attrs.evolve(v, type=_CONTAINER_TYPES[v.type])

    connections = [Connection(comps[c1], [connector(c1, v1)], comps[c2], [connector(c2, v2)])
                   for c1, v1, c2, v2 in sc.connections]
    mappings = {}
    for name, comp in sc.components.items():
        for var, value in comp.start_values().items():
            mv = ModelVariable(name=f"{name}.{var}", type=variables[name][var].type,
                               causality="parameter", variability="fixed", initial="exact",
                               start=ssp._text(_typed(sc, name, var, value)))
            mappings[mv] = [(comps[name], variables[name][var])]
    taken = {mv.name for mv in mappings}
    for c, v in sc.record:
        if f"{c}.{v}" in taken:
            raise ValueError(f"fmpy-container: {c}.{v} is both a start value and recorded")
        mv = ModelVariable(name=f"{c}.{v}", type=variables[c][v].type, causality="output",
                           variability="continuous", initial="calculated")
        mappings[mv] = [(comps[c], variables[c][v])]
    # value reference 0 is the container's time; variable i (1, 2, ...) is mapping i - 1
    time = ModelVariable(name="time", type="Real", causality="independent",
                         variability="continuous")
    md = ModelDescription(
        fmiVersion="2.0", modelName="Sec41LoopFmpyContainer",
        instantiationToken=FMPY_CONTAINER_TOKEN,
        coSimulation=CoSimulation(modelIdentifier="container_fmu",
                                  fixedInternalStepSize=sc.step),
        defaultExperiment=DefaultExperiment(startTime=repr(sc.start), stopTime=repr(sc.stop),
                                            stepSize=repr(sc.step)),
        modelVariables=[time, *mappings])
    # parallelDoStep=True: fmpy 0.3.32's binary panics ("not yet implemented") in fmi2DoStep and
    # aborts the process; both modes update the connections only after every FMU has stepped
    return Configuration(parallelDoStep=False, modelDescription=md,
                         components=list(comps.values()), connections=connections,
                         variableMappings=mappings)


def build_fmpy_container(sc: scenario.Scenario, folder: Path) -> Path:
    """The fmpy container FMU of the scenario (fmpy_container_configuration), built in
    ``folder``; returns its path.  sc: the scenario; folder: where it is built."""
    from fmpy.container_fmu.cli import create_container_fmu

    folder.mkdir(parents=True, exist_ok=True)
    work, fmu = folder / "container", folder / "Sec41LoopFmpyContainer.fmu"
    work.mkdir(exist_ok=True)  # (create_container_fmu empties and refills it)
    create_container_fmu(fmpy_container_configuration(sc), work, fmu)
    return fmu


@contextlib.contextmanager
def _temp_in(folder: str):
    """fmpy's temporary folders (FMUs extracted by simulate_fmu and simulate_ssp, which leave
    them behind when a step fails) go into folder for the duration."""
    saved, tempfile.tempdir = tempfile.tempdir, folder
    try:
        yield
    finally:
        tempfile.tempdir = saved


def run_fmpy_container(sc: scenario.Scenario) -> Result:
    """Debug logging stays off (a nested FMU's messages then do not reach the host; before the
    FMUs' front library kept its own copy of the callbacks, the first message a nested pythonfmu
    FMU logged with logging on crashed the process: pythonfmu kept a pointer to the callback
    struct the container passed, and called through it after it was gone).

    sc: the scenario; returns its recorded variables as a Result."""
    from fmpy import simulate_fmu
    from fmpy.fmi1 import FMICallException

    if sc.start != 0.0:
        raise ValueError("fmpy-container runs from t = 0 only (the container's clock starts "
                         "at 0)")
    done = [sc.start]

    def step_finished(time, recorder):
        done[0] = time
        return True

    with tempfile.TemporaryDirectory(prefix="gptc_fmpy_container_") as tmp, _temp_in(tmp):
        fmu = build_fmpy_container(sc, Path(tmp))
        names = [f"{c}.{v}" for c, v in sc.record]
        try:
            r = simulate_fmu(str(fmu), start_time=sc.start, stop_time=sc.stop,
                             output_interval=sc.step, output=names, validate=False,
                             step_finished=step_finished)
        except FMICallException as exc:
            # (the nested FMUs' messages do not reach the host with logging off)
            raise RuntimeError(f"container step from t = {done[0]:.6g} failed: {exc}") from None
    return Result(["time"] + names, np.column_stack([r[n] for n in ["time"] + names]))


# -- fmpy.ssp.simulation.simulate_ssp -----------------------------------------------------------

def scenario_dict(sc: scenario.Scenario) -> dict:
    """The scenario as the JSON dict master.ssp exports (FMU paths absolute).

    sc: the scenario."""
    return {
        "description": sc.description or "scenario",
        "components": {name: {"fmu": str(Path(comp.fmu).resolve()),
                              "parameters": dict(comp.parameters)}
                       for name, comp in sc.components.items()},
        "connections": [[f"{c1}.{v1}", f"{c2}.{v2}"] for c1, v1, c2, v2 in sc.connections],
        "experiment": {"start": sc.start, "stop": sc.stop, "step": sc.step},
        "algorithm": sc.algorithm,
        "order": list(sc.components),
        "record": [f"{c}.{v}" for c, v in sc.record],
    }


def export_fmpy_ssp(sc: scenario.Scenario, folder: Path) -> Path:
    """The scenario exported by master.ssp, with the recorded variables that are not connected
    added to the SSD as (unconnected) output connectors: simulate_ssp returns connector values
    only, and master.ssp declares only the connected variables as connectors.

    sc: the scenario; folder: where the package is written; returns its path."""
    import xml.etree.ElementTree as ET
    import zipfile

    folder.mkdir(parents=True, exist_ok=True)
    (folder / "scenario.json").write_text(json.dumps(scenario_dict(sc)))
    exported = ssp.export(folder / "scenario.json", folder / "exported.ssp")
    with zipfile.ZipFile(exported) as z:
        items = {n: z.read(n) for n in z.namelist()}
    root = ET.fromstring(items["SystemStructure.ssd"])
    for c, v in sc.record:
        el = root.find(f"ssd:System/ssd:Elements/ssd:Component[@name='{c}']", ssp.NS)
        conns = el.find("ssd:Connectors", ssp.NS)
        if conns is None:
            conns = ET.Element(ssp._q("ssd:Connectors"))
            el.insert(0, conns)
        if conns.find(f"ssd:Connector[@name='{v}']", ssp.NS) is None:
            kind = sc.components[c].variables[v]
            con = ET.SubElement(conns, ssp._q("ssd:Connector"), {"name": v, "kind": "output"})
            ET.SubElement(con, ssp._q(f"ssc:{kind.type}"))
    ET.indent(root)
    items["SystemStructure.ssd"] = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    out = folder / "recorded.ssp"
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in items.items():
            z.writestr(name, data)
    return out


def fmpy_ssp_parameter_set(ssp_path: Path):
    """The SSD's own inline parameter bindings as the one parameter_set simulate_ssp applies
    (it ignores the bindings otherwise); its set_parameters wants names prefixed with the
    component's path ("observer.alpha1").

    ssp_path: the SSP package."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, find_components, read_ssd

    ssd = read_ssd(str(ssp_path))
    params = [Parameter(name=f"{comp.name}.{p.name}", type=p.type, value=p.value)
              for comp in find_components(ssd.system)
              for binding in comp.parameterBindings
              for values in binding.parameterValues
              for p in values.parameters]
    return ParameterSet(name="scenario", parameters=params)


def run_fmpy_ssp(sc: scenario.Scenario) -> Result:
    """simulate_ssp applies the SSD's inline parameters only as its parameter_set argument (passed
    here); it steps every FMU with its inputs set from the connector values, then copies the
    connections (Jacobi); every connector starts at 0.0, so the first step's inputs are 0.0
    whatever the FMUs' initial outputs (input start values in the parameter set are overwritten
    by them too); its time is accumulated (t += h) and it stops when t >= stop; its row labelled t
    holds the values after the step from t (written here at t + h), and it has no row at the
    start time.  Its FMUs are unloaded at the end; the time of a failing step is noted by a
    wrapper of fmpy.ssp.simulation.do_step that only records its argument.

    sc: the scenario; returns its recorded variables as a Result."""
    from fmpy.fmi1 import FMICallException
    from fmpy.ssp import simulation as fmpy_ssp

    last = [None, sc.start]
    do_step = fmpy_ssp.do_step

    def noted(component, time, step_size):
        last[:] = component.name, time
        return do_step(component, time, step_size)

    fmpy_ssp.do_step = noted
    try:
        with tempfile.TemporaryDirectory(prefix="gptc_fmpy_ssp_") as tmp, _temp_in(tmp):
            path = export_fmpy_ssp(sc, Path(tmp))
            try:
                r = fmpy_ssp.simulate_ssp(str(path), start_time=sc.start, stop_time=sc.stop,
                                          step_size=sc.step,
                                          parameter_set=fmpy_ssp_parameter_set(path))
            except FMICallException as exc:
                raise RuntimeError(f"simulate_ssp: {last[0]}'s step from t = {last[1]:.6g} "
                                   f"failed: {exc}") from None
    finally:
        fmpy_ssp.do_step = do_step
    names = [f"{c}.{v}" for c, v in sc.record]
    data = np.column_stack([r["time"] + sc.step] + [r[n] for n in names])
    return Result(["time"] + names, data)


# -- OMSimulator --------------------------------------------------------------------------------

#: the Lua script run_omsimulator gives OMSimulator (fixed-step master: the lines of the
#: variable-step one left out)
OMS_SCRIPT = """model, status = oms_importFile("{ssp}")
if status ~= 0 then error("oms_importFile failed") end
oms_setResultFile(model, "{csv}", 1)
oms_setStopTime(model, {stop!r})
{variable}if oms_instantiate(model) ~= 0 then error("oms_instantiate failed") end
if oms_initialize(model) ~= 0 then error("oms_initialize failed") end
if oms_simulate(model) ~= 0 then error("oms_simulate failed") end
oms_terminate(model)
oms_delete(model)
"""
OMS_VARIABLE = """oms_setSolver(model .. ".root", oms_solver_wc_mav)
oms_setVariableStepSize(model .. ".root", 1e-6, 1e-6, {step!r})
"""


def omsimulator() -> Optional[str]:
    """The OMSimulator executable on PATH, or None."""
    return shutil.which("OMSimulator")


def run_omsimulator(sc: scenario.Scenario, variable: bool = False,
                    stop: Optional[float] = None) -> Result:
    """OMSimulator on the scenario exported by master.ssp (timing parameters for Jacobi), run by
    a Lua script (OMS_SCRIPT); ``variable``: its variable-step master; ``stop``: the stop time
    (default the scenario's; any, OMSimulator shortens its last step to land on it).  Its CSV
    has a row before and one after the update of the inputs at every communication point (the
    same outputs): the last of each time is kept.

    sc: the scenario."""
    exe = omsimulator()
    if exe is None:
        raise RuntimeError("OMSimulator is not on PATH (../shared/tools/build_omsimulator.sh "
                           "builds it)")
    with tempfile.TemporaryDirectory(prefix="gptc_oms_") as tmp:
        folder = Path(tmp)
        (folder / "scenario.json").write_text(json.dumps(scenario_dict(sc)))
        ssp.export(folder / "scenario.json", folder / "s.ssp")
        script = OMS_SCRIPT.format(ssp="s.ssp", csv="r.csv", stop=float(stop or sc.stop),
                                   variable=OMS_VARIABLE.format(step=float(sc.step))
                                   if variable else "")
        (folder / "run.lua").write_text(script)
        proc = subprocess.run([exe, "run.lua"], cwd=folder, capture_output=True, text=True)
        errors = [ln for ln in (proc.stdout + proc.stderr).splitlines()
                  if ln.startswith("error:")]
        if proc.returncode != 0 or errors or not (folder / "r.csv").is_file():
            raise RuntimeError(f"OMSimulator exit status {proc.returncode}: "
                               f"{' | '.join(errors) or proc.stderr.strip()[-500:]}")
        data = np.genfromtxt(folder / "r.csv", delimiter=",", names=True, deletechars="",
                             dtype=float)
    columns = {n.strip('"').split(".root.", 1)[-1]: n for n in data.dtype.names}
    time = data[columns["time"]]
    last = np.append(np.diff(time) > 0, True)  # the last row of every time
    names = [f"{c}.{v}" for c, v in sc.record]
    return Result(["time"] + names,
                  np.column_stack([time[last]] + [data[columns[n]][last] for n in names]))


# -- command line -------------------------------------------------------------------------------

def run(host: str, sc: scenario.Scenario) -> Result:
    """The scenario run by the named host; its recorded variables as a Result.

    host: one of HOSTS; sc: the scenario (load it with :func:`load` for the host's stepping)."""
    if host == "libcosim":
        return run_libcosim(sc)
    if host in ("ecos", "ecos-proxy"):
        return run_ecos(sc, proxy=host == "ecos-proxy")
    if host in ("container", "container-jacobi"):
        return run_container(sc, sequential=host == "container")
    if host == "fmpy-container":
        return run_fmpy_container(sc)
    if host == "fmpy-ssp":
        return run_fmpy_ssp(sc)
    if host in ("omsimulator", "omsimulator-variable"):
        return run_omsimulator(sc, variable=host == "omsimulator-variable")
    raise ValueError(f"unknown host {host!r}, expected one of {', '.join(HOSTS)}")


def add_arguments(parser) -> None:
    """The command line's arguments (see the module docstring), added to ``parser``."""
    parser.add_argument("host", choices=HOSTS, help="the host (see above)")
    parser.add_argument("scenario", type=Path, help="scenario JSON file")
    parser.add_argument("--stop", type=float,
                        help="override experiment.stop (default: the scenario's)")
    parser.add_argument("--output", type=Path, metavar="FILE", help="result CSV (default: <scenario>_<host>.csv)")


def execute(args) -> int:
    """Run the command (module docstring); returns the exit status.  args: the parsed
    arguments."""
    try:
        sc = load(args.scenario, stop=args.stop, algorithm=HOST_ALGORITHM[args.host])
    except scenario.ScenarioError as exc:
        for line in exc.problems:
            print(f"error: {args.scenario}: {line}", file=sys.stderr)
        return 2
    try:
        result = run(args.host, sc)
    except Exception as exc:  # report the host's failure as one line
        print(f"error: {args.host}: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    output = args.output or Path(f"{args.scenario.stem}_{args.host}.csv")
    results.write_csv(result, output)
    print(f"wrote {output} ({result.data.shape[0]} rows, {len(result.names) - 1} variables)")
    return 0


def main(argv=None) -> int:
    """Command line: see the module docstring.  argv: the arguments (default:
    sys.argv[1:]).  Returns the exit status."""
    return cli.command_main(sys.modules[__name__], argv)

