"""The master warns, naming them, about inputs a block uses that are neither connected nor given
a start value by the scenario (master/inputs.py)."""

import io
import json
import logging
from pathlib import Path

import pytest

from master import cosim, inputs, scenario

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
MISSING = (["plant.x2", "controller.x2"], ["plant.x3", "controller.x3"])


def sec41(stop=0.002, drop=()):
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    data["experiment"]["stop"] = stop
    data["connections"] = [c for c in data["connections"] if c not in drop]
    return data


def run_warnings(caplog, data):
    """The gptc.master warnings of a run of ``data``, and whether each came before the first
    FMU was instantiated."""
    with caplog.at_level(logging.WARNING, logger="gptc.master"):
        cosim.simulate(scenario.from_dict(data, base=SCENARIOS))
    return [r.getMessage() for r in caplog.records if r.name == "gptc.master"]


def test_the_readme_example_without_x2_and_x3_warns_about_them_by_name(caplog, built_fmus):
    lines = run_warnings(caplog, sec41(drop=MISSING))
    assert lines == [
        f"[WARNING] master: component 'controller': input {v} is not connected and the scenario "
        f"sets no start value for it (used for n = 3 >= {i}): it keeps the FMU's start value 0 "
        f"for the whole run" for i, v in ((2, "x2"), (3, "x3"))]


def test_the_full_sec41_scenario_gives_no_warning(caplog, built_fmus):
    assert run_warnings(caplog, sec41()) == []


def test_the_inputs_a_block_does_not_use_for_its_parameters_are_not_reported(built_fmus):
    data = sec41(drop=MISSING)
    data["components"]["controller"]["parameters"]["n"] = 1  # x1 alone
    assert scenario.from_dict(data, base=SCENARIOS).notes == []
    data = sec41(drop=MISSING)
    data["components"]["controller"]["parameters"]["x2"] = 0.0  # a start value: meant
    notes = scenario.from_dict(data, base=SCENARIOS).notes
    assert [n.split(":")[1].strip() for n in notes] == ["input x3 is not connected and the "
                                                         "scenario sets no start value for it "
                                                         "(used for n = 3 >= 3)"]


def test_an_unannotated_input_is_used(built_fmus):
    data = sec41(drop=(["controller.u_cmd", "plant.u"],))  # the plant names no input rule
    notes = scenario.from_dict(data, base=SCENARIOS).notes
    assert len(notes) == 1 and notes[0].startswith("component 'plant': input u is not connected")


@pytest.mark.parametrize("rule", ['<Input parameter="n" minimum="2"/>',
                                  '<Input name="x" parameter="n"/>',
                                  '<Input name="x" optional="yes"/>',
                                  '<Input name="x" parameter="n" minimum="two"/>'])
def test_a_malformed_rule_is_refused_naming_it(rule):
    xml = (f'<fmiModelDescription><VendorAnnotations><Tool name="{inputs.TOOL}"><Inputs>{rule}'
           f'</Inputs></Tool></VendorAnnotations><ModelVariables/></fmiModelDescription>')
    with pytest.raises(ValueError, match="malformed org.gptc.inputs rule"):
        inputs.read_rules(io.BytesIO(xml.encode()))
