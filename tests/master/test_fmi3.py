"""FMI 3.0 components: FMI 2.0 and FMI 3.0 FMUs mixed in one scenario, with array connections.

The FMI 3.0 FMU is Integrator3 (tests/fmi3_fmus.py, C, compiled per session): x' = k u over
arrays sized by the structural parameter n, integrated exactly for the held input.  The FMI 2.0
one is the project's C chain plant (cplant_fmu).  Properties: a mixed loop (plant.x1, plant.x2
-> a.u[1], a.u[2]; a.x -> b.u whole; b.x[1] -> plant.u) gives, under Gauss-Seidel and Jacobi,
the values an independent recomputation from the recorded inputs predicts, and x = x_0 + k u t
for constant inputs with n set in configuration mode; every bad array reference is one line
naming the field and the value; an fmi3Error of a step is reported with the FMU's words and no
fmi3Terminate follows (after fmi3Fatal no call at all); the FMI 3.0 vendor annotations are read;
an SSP export -> import gives the same scenario and the same results; the module-clash check
covers pythonfmu3 FMUs.  Isolated FMI 3.0 components: tests/master/test_fmi3_isolation.py."""

import numpy as np
import pytest
from fmpy.ssp.ssd import read_ssd

import fmi3_fmus
from master import cosim, fmu_modules, scenario, ssp, timing_rules
from master.errors import SimulationError
from master.run import load as run_load
from master.scenario import ScenarioError

H = 0.1


@pytest.fixture(scope="module")
def fmus():
    """(Integrator3.fmu, CChainPlant.fmu), built once per session."""
    return fmi3_fmus.mixed_fmus()


def mixed(fmus, algorithm="gauss-seidel", **extra):
    """The mixed loop of the module docstring as a scenario dict."""
    return fmi3_fmus.mixed_loop(fmus, algorithm, **extra)


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_mixed_loop_gives_the_values_an_independent_recomputation_predicts(fmus, algorithm):
    r = cosim.simulate(scenario.from_dict(mixed(fmus, algorithm)))
    assert r.names == ["time", "plant.x1", "plant.x2", "plant.u", "a.x[1]", "a.x[2]",
                       "b.x[1]", "b.x[2]", "b.sum"]
    col = {n: r.column(n) for n in r.names}
    plant_x = np.stack([col["plant.x1"], col["plant.x2"]], axis=1)
    # Gauss-Seidel in the order plant, a, b: a reads the plant of this sweep (row k + 1), b the
    # a of this sweep; Jacobi: every one reads row k
    lag = 1 if algorithm == "gauss-seidel" else 0
    a, b = [np.array([1.0, 2.0])], [np.zeros(2)]
    for k in range(len(r.data) - 1):
        a.append(a[-1] + (H * 2.0) * plant_x[k + lag])
        b.append(b[-1] + (H * 0.5) * (a[-1] if lag else a[-2]))
    a, b = np.array(a), np.array(b)
    np.testing.assert_allclose(np.stack([col["a.x[1]"], col["a.x[2]"]], axis=1), a,
                               rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(np.stack([col["b.x[1]"], col["b.x[2]"]], axis=1), b,
                               rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(col["b.sum"], b.sum(axis=1), rtol=1e-14, atol=1e-14)
    # the plant (stepped first) holds over step k what b.x[1] was at t_k
    assert np.array_equal(col["plant.u"][1:], col["b.x[1]"][:-1])
    assert abs(col["a.x[2]"][-1] - a[-1][1]) < 1e-12 and np.ptp(col["plant.x1"]) > 0.1


def test_structural_parameter_sizes_the_arrays_and_constant_inputs_integrate_exactly(fmus):
    data = {"components": {"a": {"fmu": str(fmus[0]), "parameters": {
                "n": 4, "k": 0.5, "x_0": [1.0, -1.0, 0.0, 3.0], "u[3]": 2.0,
                "u": [1.0, 2.0, 4.0, -8.0]}}},
            "connections": [], "experiment": {"stop": 1.0, "step": 0.125}}
    with pytest.raises(ScenarioError, match=r"components\.a\.parameters\.u\[3\]: 'u' is given "
                                            r"whole too"):
        scenario.from_dict(data)
    del data["components"]["a"]["parameters"]["u[3]"]
    sc = scenario.from_dict(data)
    assert [v for _, v in sc.record] == ["x[1]", "x[2]", "x[3]", "x[4]", "sum"]
    r = cosim.simulate(sc)
    t = r.column("time")[:, None]
    expected = np.array([1.0, -1.0, 0.0, 3.0]) + 0.5 * np.array([1.0, 2.0, 4.0, -8.0]) * t
    assert np.array_equal(r.data[:, 1:5], expected)  # (sums of multiples of 1/16: exact)


def test_an_element_parameter_merges_into_the_array_with_the_start_values(fmus):
    data = {"components": {"a": {"fmu": str(fmus[0]), "parameters": {"x_0[2]": 5.0}}},
            "connections": [], "experiment": {"stop": 1.0, "step": 0.5}}
    sc = scenario.from_dict(data)
    assert sc.components["a"].parameters == {"x_0": [0.0, 5.0, 0.0]}
    assert cosim.simulate(sc).column("a.x[2]")[-1] == 5.0


def _with(data, path, value):
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


BAD = [
    ("unknown element", ["connections", 0], ["plant.x1", "a.z[1]"],
     ["connections.0:", "a (Integrator3.fmu) has no variable 'z[1]'"]),
    ("index out of range", ["connections", 0], ["plant.x1", "a.u[3]"],
     ["connections.0:", "index 3 of 'u[3]' is out of range: 'u' has 2 elements", "u[1] .. u[2]"]),
    ("index 0", ["connections", 0], ["plant.x1", "a.u[0]"],
     ["connections.0:", "index 0 of 'u[0]' is out of range"]),
    ("an index of a scalar", ["connections", 0], ["plant.x1[1]", "a.u[1]"],
     ["connections.0:", "'x1' is a scalar, not an array: 'x1[1]' names no element"]),
    ("array to scalar without index", ["connections", 3], ["b.x", "plant.u"],
     ["connections.3:", "'b.x' is an array and 'plant.u' a scalar: connect one element"]),
    ("size mismatch", ["components", "b", "parameters", "n"], 3,
     ["connections.2:", "size mismatch: 'a.x' has 2 elements (for n = 2), 'b.u' 3 elements "
      "(for n = 3)"]),
    ("list of the wrong length", ["components", "a", "parameters", "x_0"], [1.0, 2.0, 3.0],
     ["components.a.parameters.x_0:", "expected 2 values (the size of 'x_0': 2 elements (for "
      "n = 2)), got 3 values"]),
    ("a scalar for an array", ["components", "a", "parameters", "x_0"], 1.0,
     ["components.a.parameters.x_0:", "'x_0' is an array of 2 elements (for n = 2): expected a "
      "list of 2 values, got 1.0"]),
    ("a list for a scalar", ["components", "a", "parameters", "k"], [1.0],
     ["components.a.parameters.k:", "'k' is a scalar: expected one value, got [1.0]"]),
    ("an element of the wrong type", ["components", "a", "parameters", "x_0"], [1.0, "2"],
     ["components.a.parameters.x_0.1:", "expected a finite number, got '2'"]),
    ("a structural parameter out of range", ["components", "a", "parameters", "n"], -1,
     ["components.a.parameters.n:", "expected an integer of UInt64 (0..18446744073709551615), "
      "got -1"]),
    ("record an element out of range", ["record", 0], "a.x[7]",
     ["record.0:", "index 7 of 'x[7]' is out of range: 'x' has 2 elements"]),
    ("record a column twice", ["record", 1], "a.x[2]",
     ["record.1:", "'a.x[2]' records a.x[2] again (record.0 has it)"]),
    ("a partly fed array of unknown start values", ["components", "a", "parameters", "n"], 2,
     ["components.a.parameters.u:", "connections feed only some elements of 'u'",
      "start value of 'u' has 3 values, the array has 2", "give its start values as a list of "
      "2 values"]),
]


@pytest.mark.parametrize("label,path,value,words", BAD, ids=[b[0] for b in BAD])
def test_a_bad_array_reference_is_one_line_naming_the_field_and_the_value(fmus, label, path,
                                                                          value, words):
    data = mixed(fmus)
    if path[0] == "record":
        data["record"] = ["a.x", "a.x[1]"]
    if label.startswith("a partly"):
        data["connections"] = data["connections"][1:]  # a.u[1] no longer fed
    with pytest.raises(ScenarioError) as info:
        scenario.from_dict(_with(data, path, value))
    assert len(info.value.problems) == 1, info.value.problems
    assert all(w in info.value.problems[0] for w in words), info.value.problems[0]


def _trace(tmp_path, monkeypatch):
    path = tmp_path / "calls.txt"
    monkeypatch.setenv("INTEGRATOR3_TRACE", str(path))
    return path


@pytest.mark.parametrize("status,name", [(3, "fmi3Error"), (4, "fmi3Fatal")])
def test_an_error_of_a_step_quotes_the_fmu_and_no_terminate_follows(fmus, tmp_path,
                                                                    monkeypatch, status, name):
    calls = _trace(tmp_path, monkeypatch)
    data = mixed(fmus)
    data["components"]["b"]["parameters"].update(fail_at=0.25, fail_status=status)
    with pytest.raises(SimulationError) as info:
        cosim.simulate(scenario.from_dict(data))
    assert str(info.value).startswith(
        f"component 'b': fmi3DoStep at t = 0.3 failed ({name}): Integrator3: InjectedFault: "
        f"refusing the step at t = 0.3")
    assert info.value.partial.data.shape[0] == 4  # t = 0, 0.1, 0.2, 0.3 (plant and a stepped)
    lines = calls.read_text().split("\n")
    b_calls = [ln.split()[1] for ln in lines if ln.startswith("b ")]
    assert b_calls[-1] == ("fmi3DoStep" if status == 4 else "fmi3FreeInstance")
    assert "fmi3Terminate" not in b_calls
    # a failed run terminates no instance; after fmi3Fatal no instance of that FMU is called
    a_calls = [ln.split()[1] for ln in lines if ln.startswith("a ")]
    assert a_calls[-1] == ("fmi3DoStep" if status == 4 else "fmi3FreeInstance")
    assert "fmi3Terminate" not in a_calls


def test_a_run_that_ends_well_terminates_and_frees_and_sets_n_in_configuration_mode(
        fmus, tmp_path, monkeypatch):
    calls = _trace(tmp_path, monkeypatch)
    cosim.simulate(scenario.from_dict(mixed(fmus)))
    a_calls = [ln.split()[1] for ln in calls.read_text().split("\n") if ln.startswith("a ")]
    assert a_calls[:5] == ["fmi3InstantiateCoSimulation", "fmi3EnterConfigurationMode",
                           "fmi3SetUInt64", "fmi3ExitConfigurationMode",
                           "fmi3EnterInitializationMode"]
    assert a_calls[-2:] == ["fmi3Terminate", "fmi3FreeInstance"]


def test_terminate_simulation_ends_the_run_with_the_fmus_words(fmus):
    data = mixed(fmus)
    data["components"]["a"]["parameters"]["stop_at"] = 1.0
    with pytest.raises(SimulationError, match=r"component 'a': fmi3DoStep at t = 1 set "
                                              r"terminateSimulation \(fmi3OK\): Integrator3: "
                                              r"the end is reached"):
        cosim.simulate(scenario.from_dict(data))


def test_the_fmi3_annotations_are_read_and_rules_on_arrays_see_the_element_connections(fmus):
    import zipfile

    with zipfile.ZipFile(fmus[0]) as z, z.open("modelDescription.xml") as f:
        assert timing_rules.read_rules(f) == [timing_rules.Rule("computation", "delay", "u",
                                                                output="x")]
    # delay = lag(C -> source of C.u) + lag(source -> C.u) - 1 (master/timing_rules.py), the
    # rule naming the array u, the connections its elements.  a (source: the plant, reached
    # through b): Gauss-Seidel plant, a, b: (0 + 1) + 0 - 1; Jacobi: (1 + 1) + 1 - 1.
    # b (source: a, reached through the plant): (1 + 0) + 0 - 1; Jacobi: (1 + 1) + 1 - 1
    for algorithm, delay in (("gauss-seidel", 0), ("jacobi", 2)):
        sc = scenario.from_dict(mixed(fmus, algorithm))
        assert sc.components["a"].derived == {"delay": delay}
        assert sc.components["b"].derived == {"delay": delay}
        assert sc.notes == []  # (u is optional by its input rule)


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_ssp_export_then_import_gives_the_same_scenario_and_results(fmus, tmp_path, algorithm):
    import json

    (tmp_path / "m.json").write_text(json.dumps(mixed(fmus, algorithm)))
    package = ssp.export(tmp_path / "m.json", tmp_path / "m.ssp", timing_for=algorithm)
    ssd = read_ssd(str(package), validate=True)  # the SSP 1.0 schema
    pairs = {(c.startElement, c.startConnector, c.endElement, c.endConnector)
             for c in ssd.system.connections}
    assert ("a", "x[2]", "b", "u[2]") in pairs and len(pairs) == 5
    a = next(e for e in ssd.system.elements if e.name == "a")
    assert {p.name: p.value for p in a.parameterBindings[0].parameterValues[0].parameters} \
        == {"n": "2", "k": "2.0", "x_0[1]": "1.0", "x_0[2]": "2.0",
            "delay": "0" if algorithm == "gauss-seidel" else "2"}
    imported, original = run_load(package), scenario.load(tmp_path / "m.json")
    for sc in (imported, original):
        assert sc.components["a"].parameters["x_0"] == [1.0, 2.0]
    summary = [(sc.connections, sc.record, sc.algorithm,
                {n: (c.fmu.read_bytes(), c.parameters, c.derived)
                 for n, c in sc.components.items()}) for sc in (imported, original)]
    assert summary[0] == summary[1]
    r1, r2 = cosim.simulate(imported), cosim.simulate(original)
    assert r1.names == r2.names and np.array_equal(r1.data, r2.data)


def test_the_module_clash_check_covers_pythonfmu3_fmus(tmp_path):
    from pythonfmu3.builder import FmuBuilder

    slave = ("from pythonfmu3 import Fmi3Slave, Fmi3Causality, Float64\n"
             "import clash_helper\n"
             "class {name}(Fmi3Slave):\n"
             "    def __init__(self, **kw):\n"
             "        super().__init__(**kw)\n"
             "        self.y = clash_helper.VALUE\n"
             "        self.register_variable(Float64('y', causality=Fmi3Causality.output))\n"
             "    def do_step(self, t, dt):\n"
             "        return True\n")
    built = []
    for name, value in (("First", 1), ("Second", 2)):
        folder = tmp_path / name
        folder.mkdir()
        (folder / f"{name.lower()}.py").write_text(slave.format(name=name))
        (folder / "clash_helper.py").write_text(f"VALUE = {value}\n")
        built.append(FmuBuilder.build_FMU(folder / f"{name.lower()}.py", dest=tmp_path,
                                          project_files=[folder / "clash_helper.py"]))

    class Comp:
        def __init__(self, name, fmu):
            self.name, self.fmu = name, fmu
    assert "clash_helper" in fmu_modules.module_digests(built[0])
    problems = fmu_modules.clashes([Comp("one", built[0]), Comp("two", built[1])], imported={})
    assert [name for name, _ in problems] == ["two"]
    assert "brings Python module 'clash_helper' in another version than component 'one'" \
        in problems[0][1]
    assert not fmu_modules.clashes([Comp("one", built[0]), Comp("again", built[0])],
                                   imported={})
