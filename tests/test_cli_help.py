"""--help of the command-line scripts: the module docstring shown whole, as plain text (no reST
markup), and every option that takes a value or is a flag states its default."""

import argparse
import importlib.util
import sys
from pathlib import Path

import pytest

from master import cli

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = ["master/build.py", "master/compare.py", "master/sensitivity.py", "master/ssp.py",
           "master/report.py", "master/run.py", "master/global_study.py", "master/sweep.py",
           "master/guarantee.py", "master/tune.py", "interop/hosts.py"] + [
               f"benchmarks/{b}.py" for b in (
               "bench_cosim_vs_monolithic", "bench_hosts", "bench_laws", "bench_long_run",
               "bench_scaling", "bench_sweep", "bench_codegen", "bench_isolation")]
#: scripts that only launch the command line of a package of the same name
LAUNCHERS = {"master/sweep.py": "master.sweep.cli", "master/guarantee.py": "master.guarantee.cli",
             "master/tune.py": "master.tune.cli"}


def _module(script):
    path = ROOT / script
    if script in LAUNCHERS:
        return importlib.import_module(LAUNCHERS[script])
    if script.startswith("master/"):
        return importlib.import_module(f"master.{path.stem}")
    sys.path.insert(0, str(path.parent))  # bench_scaling imports bench_long_run
    try:
        spec = importlib.util.spec_from_file_location(f"_help_{path.stem}", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(path.parent))
    return module


@pytest.fixture(params=SCRIPTS)
def helped(request, monkeypatch, capsys):
    """(script, module, its parser, the --help text)."""
    module = _module(request.param)
    made = []
    original = cli.parser

    def recording(doc, **kwargs):
        made.append(original(doc, **kwargs))
        return made[-1]

    monkeypatch.setattr(cli, "parser", recording)
    monkeypatch.setattr(sys, "argv", [request.param, "--help"])
    with pytest.raises(SystemExit) as stop:
        try:
            module.main(["--help"])
        except TypeError:  # a benchmark's main() reads sys.argv
            module.main()
    assert stop.value.code == 0
    assert made, f"{request.param} does not build its parser with master.cli.parser"
    return request.param, module, made[0], capsys.readouterr().out


def test_help_shows_the_whole_docstring_as_plain_text(helped):
    script, module, _, text = helped
    for line in cli.plain(module.__doc__).splitlines():
        assert line.strip() in text, (script, line)
    assert "``" not in text and ":func:" not in text and ":mod:" not in text, script


def _actions(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _actions(sub)
        elif action.help != argparse.SUPPRESS and not isinstance(action, argparse._HelpAction):
            yield action


def test_every_option_is_described_with_its_default(helped):
    script, _, parser, _ = helped
    for action in _actions(parser):
        assert action.help, (script, action.dest)
        if action.option_strings or action.nargs in ("?", "*"):
            assert "default" in action.help, (script, action.dest, action.help)


def test_plain_removes_the_markup():
    assert cli.plain("See :func:`master.run.main` and ``x = 1``.") == \
        "See master.run.main and x = 1."
