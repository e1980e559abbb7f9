"""The README's measured tables are what the code gives today: every cheap section of
gptc report, recomputed here, equals the text between its markers in README.md; and the
marker machinery replaces exactly the marked block and nothing else."""

import pytest

from gptc_studies import report
from runs import cosim_run

CHEAP = [name for name, s in report.SECTIONS.items() if s.cheap]


def test_the_cheap_sections_include_sec41_and_sec42():
    assert {"sec41", "sec42"} <= set(CHEAP)


def test_every_section_has_exactly_one_block_in_the_readme():
    text = report.README.read_text()
    for name in report.SECTIONS:
        report.extract(text, name)  # raises KeyError otherwise


@pytest.mark.parametrize("name", CHEAP)
def test_readme_section_equals_a_fresh_computation(name, built_fmus, monkeypatch):
    """If this fails, the code's figures changed: run .venv/bin/gptc report and
    check the diff of README.md.  The runs of the scenario files as they are (report._run:
    cosim.simulate of the file) are this session's shared ones (runs.cosim_run: the same
    call on the same file), so the aircraft's 20 s are not simulated once more here."""
    monkeypatch.setattr(report, "_run", lambda scenario: (report._load(scenario),
                                                          cosim_run(scenario)))
    assert report.extract(report.README.read_text(), name) == report.render(name)


DOC = """intro
<!-- report:demo -->

| a |
|---|
| 1 |

<!-- /report:demo -->
outro, with a table of its own:
| b |
"""


def test_replace_changes_only_the_marked_block():
    new = report.replace(DOC, "demo", "| a |\n|---|\n| 2 |")
    assert report.extract(new, "demo") == "| a |\n|---|\n| 2 |"
    assert new == DOC.replace("| 1 |", "| 2 |")
    assert report.replace(new, "demo", report.extract(DOC, "demo")) == DOC  # round trip


@pytest.mark.parametrize("text", ["no markers", DOC + DOC, DOC.replace("<!-- /report:demo -->",
                                                                        "")])
def test_a_missing_or_repeated_block_is_an_error(text):
    with pytest.raises(KeyError, match="report:demo"):
        report.extract(text, "demo")


def test_check_reports_a_stale_block_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setitem(report.SECTIONS, "demo",
                        report.Section("demo", lambda: "| a |\n|---|\n| 2 |", True, "test"))
    readme = tmp_path / "README.md"
    readme.write_text(DOC)
    assert report.main(["demo", "--check", "--readme", str(readme)]) == 1
    assert readme.read_text() == DOC
    assert report.main(["demo", "--readme", str(readme)]) == 0
    assert readme.read_text() == DOC.replace("| 1 |", "| 2 |")
    assert report.main(["demo", "--check", "--readme", str(readme)]) == 0


def test_a_section_name_is_registered_once():
    with pytest.raises(ValueError, match="twice"):
        report.section("sec41", cheap=True, summary="again")(lambda: "")
