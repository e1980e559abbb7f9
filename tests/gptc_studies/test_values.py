"""Values a user reads (issue 19, part 4): units that follow n and the block's real unit, the
outputs at t = 0 computed from the parameters, and one convention for when a peak happens."""

import json
import math
from pathlib import Path

import pytest

from gptc_studies import run as gptc_run
from gptc_studies.guarantee import analyse
from master import cosim, run as master_run, scenario

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


def scenario_data(name, stop):
    data = json.loads((SCENARIOS / f"{name}.json").read_text())
    for comp in data["components"].values():
        comp["fmu"] = str(ROOT / "fmus" / Path(comp["fmu"]).name)
    data["experiment"]["stop"] = stop
    return data


def chain_of_order_2(stop=0.05, rho0=5.0):
    """Sec. 4.1 case (a) with n = 2: plant and controller of order 2, the observer on x2."""
    data = scenario_data("sec41_case_a", stop)
    comps = data["components"]
    comps["controller"]["parameters"].update(n=2, rho0=rho0)
    comps["plant"]["parameters"]["n"] = 2
    del comps["plant"]["parameters"]["x3_0"]
    data["connections"] = [c for c in data["connections"] if c != ["plant.x3", "controller.x3"]]
    data["connections"] = [["plant.x2", "observer.x_n"] if c == ["plant.x3", "observer.x_n"]
                           else c for c in data["connections"]]
    data["record"] = ["plant.x1", "plant.x2", "plant.d", "observer.d_hat", "observer.e_tilde",
                      "controller.u", "controller.u_cmd", "controller.delta1", "controller.rho",
                      "controller.e1"]
    return data


def summary_units(capsys, main, data, tmp_path):
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    code = main([str(path), "--output", str(tmp_path / "o.csv")])
    out = capsys.readouterr().out
    assert code == 0, out
    lines = out.splitlines()
    header = next(i for i, ln in enumerate(lines) if ln.startswith("variable"))
    assert lines[header - 1].startswith("# at t: the time of the result row")
    rows = {ln.split()[0]: ln.split() for ln in lines[header + 1:] if not ln.startswith("wrote")}
    return {name: row[2] for name, row in rows.items()}, rows


def test_an_order_2_run_reports_its_chain_quantities_in_units_of_order_2(capsys, tmp_path,
                                                                         built_fmus):
    units, _ = summary_units(capsys, gptc_run.main, chain_of_order_2(), tmp_path)
    assert units == {"plant.x1": "1", "plant.x2": "1/s", "plant.d": "1/s2",
                     "observer.d_hat": "1/s2", "observer.e_tilde": "1/s",
                     "controller.u": "1/s2", "controller.u_cmd": "1/s2",
                     "controller.delta1": "1", "controller.rho": "1", "controller.e1": "1"}
    # the generic master prints what the FMUs declare: no unit that depends on n, never 1/s3
    units, _ = summary_units(capsys, master_run.main, chain_of_order_2(), tmp_path)
    assert units["plant.x2"] == "1/s" and units["controller.e1"] == "1"
    assert {units[c] for c in ("plant.d", "controller.u", "controller.u_cmd",
                               "observer.d_hat", "controller.rho")} == {"-"}


def test_the_aircraft_reports_its_chains_in_degrees(capsys, tmp_path, built_fmus):
    data = scenario_data("sec42_aircraft", 0.002)
    data["record"] = ["plant.alpha", "plant.alpha_d2", "ctl_alpha.delta1", "ctl_alpha.rho",
                      "ctl_alpha.u", "ctl_alpha.u_cmd", "obs_alpha.d_hat", "obs_alpha.e_tilde",
                      "fl.dx_c"]
    units, _ = summary_units(capsys, gptc_run.main, data, tmp_path)
    assert units == {"plant.alpha": "rad", "plant.alpha_d2": "rad/s2",
                     "ctl_alpha.delta1": "deg", "ctl_alpha.rho": "deg",
                     "ctl_alpha.u": "deg/s3", "ctl_alpha.u_cmd": "rad/s3",
                     "obs_alpha.d_hat": "deg/s3", "obs_alpha.e_tilde": "deg/s2",
                     "fl.dx_c": "rad"}


def test_the_first_row_holds_what_the_parameters_give(built_fmus):
    data = chain_of_order_2(stop=0.002, rho0=4.0)
    data["components"]["plant"]["parameters"].update(x1_0=1.5, x2_0=-0.5)
    data["components"]["observer"]["parameters"]["e_hat0"] = 0.25
    r = cosim.simulate(scenario.from_dict(data, base=SCENARIOS))
    first = dict(zip(r.names, r.data[0]))
    assert first["time"] == 0.0
    assert first["controller.rho"] == 4.0  # rho(0) = rho0, not the start value 5
    assert first["controller.delta1"] == 1.5  # x1(0) - x1d
    assert first["controller.e1"] == pytest.approx(math.tan(math.pi * 1.5 / (2 * 4.0)))
    assert (first["plant.x1"], first["plant.x2"]) == (1.5, -0.5)
    assert first["observer.d_hat"] == 0.0 and first["observer.e_tilde"] == -0.25
    assert first["controller.u"] == 0.0  # the control in flight before the first law
    # the first sample's values are those the first step reports for it
    second = dict(zip(r.names, r.data[1]))
    for name in ("controller.rho", "controller.delta1", "observer.e_tilde"):
        assert second[name] == first[name]


def test_the_c_plant_reports_its_initial_state_at_t0(built_fmus):
    data = scenario_data("sec41_case_a_cplant", 0.002)
    data["components"]["plant"]["parameters"].update(x1_0=0.75, x2_0=0.5, x3_0=-0.25)
    data["record"] = ["plant.x1", "plant.x2", "plant.x3", "controller.delta1"]
    r = cosim.simulate(scenario.from_dict(data, base=SCENARIOS))
    assert list(r.data[0]) == [0.0, 0.75, 0.5, -0.25, 0.75]


def test_another_host_sees_the_initial_outputs(built_fmus):
    import fmpy

    r = fmpy.simulate_fmu(str(built_fmus / "GPTController.fmu"), stop_time=0.002,
                          output_interval=0.001, start_values={"rho0": 4.0, "x1": 0.5},
                          output=["rho", "delta1"])
    assert (r["time"][0], r["rho"][0], r["delta1"][0]) == (0.0, 4.0, 0.5)


def test_the_run_summary_and_the_guarantee_report_put_a_peak_at_one_time(capsys, tmp_path,
                                                                          built_fmus):
    data = scenario_data("sec41_case_a", 0.05)
    data["record"] = data["record"] + ["controller.delta1"]
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    sc = scenario.from_dict(data, base=SCENARIOS)
    r = cosim.simulate(sc)
    _, at = master_run.peak(r, "controller.u")
    rep = analyse(path, result=r)
    ctl = next(c for c in rep.channels if c.name == "controller")
    assert ctl.achieved["peak_u_at"] == at
    row = next(a for a in rep.actuators if a.name == "controller.u")
    assert row.at == at
    master_run.print_summary(r, sc)
    line = next(ln for ln in capsys.readouterr().out.splitlines()
                if ln.startswith("controller.u "))
    assert float(line.split()[-1]) == pytest.approx(at)
