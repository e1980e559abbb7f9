"""The measured tables of the documentation pages are what the code gives today: every cheap
section of gptc report, recomputed here, equals the text between its markers in its page of
docs/; every section has exactly one block in the pages and is named by ``gptc report --help``;
the marker machinery replaces exactly the marked block and nothing else; --check exits 0 when
the deterministic sections agree and reports a timing without comparing it."""

import subprocess
import sys

import pytest

from gptc_studies import markers, report
from runs import cosim_run, mono_run

CHEAP = [name for name, s in report.SECTIONS.items() if s.cheap]


def test_the_cheap_sections_include_sec41_and_sec42():
    assert {"sec41", "sec42"} <= set(CHEAP)


def test_every_section_has_exactly_one_block_in_the_pages():
    for name in report.SECTIONS:
        page = markers.page_of(name)  # raises KeyError otherwise
        markers.extract(page.read_text(), name)


def test_help_names_every_section():
    proc = subprocess.run([sys.executable, "-m", "gptc_studies", "report", "--help"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0
    description, options = proc.stdout.split("positional arguments:")
    for name in report.SECTIONS:
        assert f"    {name} " in description, name  # the table of the docstring
        assert name in options, name  # SECTION's help


@pytest.mark.parametrize("name", CHEAP)
def test_page_section_equals_a_fresh_computation(name, built_fmus, monkeypatch):
    """If this fails, the code's figures changed: run .venv/bin/gptc report and check the
    diff of docs/.  The runs of the scenario files as they are (report._run: cosim.simulate of
    the file) and their monolithic references (gptc_studies.monolithic's loop of that scenario)
    are this session's shared ones (runs.cosim_run and runs.mono_run: the same calls on the same
    files), so the aircraft's 20 s are not simulated once more here."""
    from gptc_studies import monolithic

    names = {}

    def run(scenario):
        sc = report._load(scenario)
        names[id(sc)] = scenario
        return sc, cosim_run(scenario)

    monkeypatch.setattr(report, "_run", run)
    for loop in ("run_chain_loop", "run_aircraft_loop"):
        original = getattr(monolithic, loop)  # what mono_run computes with, when first asked
        monkeypatch.setattr(monolithic, loop, lambda sc, original=original:
                            mono_run(names[id(sc)]) if id(sc) in names else original(sc))
    assert markers.extract(markers.page_of(name).read_text(), name) == report.render(name)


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
    new = markers.replace(DOC, "demo", "| a |\n|---|\n| 2 |")
    assert markers.extract(new, "demo") == "| a |\n|---|\n| 2 |"
    assert new == DOC.replace("| 1 |", "| 2 |")
    assert markers.replace(new, "demo", markers.extract(DOC, "demo")) == DOC  # round trip


@pytest.mark.parametrize("text", ["no markers", DOC + DOC, DOC.replace("<!-- /report:demo -->",
                                                                        "")])
def test_a_missing_or_repeated_block_is_an_error(text):
    with pytest.raises(KeyError, match="report:demo"):
        markers.extract(text, "demo")


def test_a_block_in_two_pages_is_an_error(tmp_path):
    (tmp_path / "a.md").write_text(DOC)
    (tmp_path / "b.md").write_text(DOC)
    with pytest.raises(KeyError, match="found 2"):
        markers.page_of("demo", tmp_path)


def test_check_reports_a_stale_block_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setitem(report.SECTIONS, "demo",
                        report.Section("demo", lambda: "| a |\n|---|\n| 2 |", True, "test"))
    (tmp_path / "sub").mkdir()
    page = tmp_path / "sub" / "page.md"
    page.write_text(DOC)
    other = tmp_path / "other.md"
    other.write_text("no markers here\n")
    assert report.main(["demo", "--check", "--output-dir", str(tmp_path)]) == 1
    assert page.read_text() == DOC
    assert report.main(["demo", "--output-dir", str(tmp_path)]) == 0
    assert page.read_text() == DOC.replace("| 1 |", "| 2 |")
    assert other.read_text() == "no markers here\n"
    assert report.main(["demo", "--check", "--output-dir", str(tmp_path)]) == 0


def test_check_reports_a_timing_and_does_not_compare_it(tmp_path, monkeypatch, capsys):
    """A timing section that differs from its page leaves --check at exit 0; its fresh
    measurement is printed, and the page is not written."""
    monkeypatch.setitem(report.SECTIONS, "demo",
                        report.Section("demo", lambda: "measured 1.23 s", False, "test",
                                       timing=True))
    (tmp_path / "page.md").write_text(DOC)
    assert report.main(["demo", "--check", "--output-dir", str(tmp_path)]) == 0
    out = capsys.readouterr()
    assert "measured 1.23 s" in out.out + out.err
    assert "1 timing(s) reported, not compared" in out.out
    assert (tmp_path / "page.md").read_text() == DOC


def test_speed_is_the_timing_section():
    assert [n for n, s in report.SECTIONS.items() if s.timing] == ["speed"]


def test_a_section_name_is_registered_once():
    with pytest.raises(ValueError, match="twice"):
        report.section("sec41", cheap=True, summary="again")(lambda: "")
