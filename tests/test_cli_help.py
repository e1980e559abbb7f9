"""The command line: one ``gptc`` command whose subcommands are contributed by their modules,
``--help`` of every subcommand and script showing the module docstring whole, as plain text (no
reST markup), every option stating its default, and one option name per concept."""

import argparse
import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from gptc_studies import cli as gptc_cli
from master import cli
from runs import GPTC

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = ["master/run.py"] + [f"benchmarks/{b}.py" for b in (
    "bench_cosim_vs_monolithic", "bench_hosts", "bench_laws", "bench_long_run", "bench_scaling",
    "bench_sweep", "bench_codegen", "bench_isolation")]


def _script(script):
    path = ROOT / script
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


def _subparsers(parser):
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices


@pytest.fixture(params=[f"gptc {c}" for c in gptc_cli.COMMANDS] + SCRIPTS)
def helped(request, monkeypatch, capsys):
    """(name, module, its parser, the --help text)."""
    name = request.param
    if name.startswith("gptc "):
        command = name.split()[1]
        module = importlib.import_module(gptc_cli.COMMANDS[command])
        parser = _subparsers(gptc_cli.build_parser())[command]
        with pytest.raises(SystemExit) as stop:
            gptc_cli.main([command, "--help"])
        assert stop.value.code == 0
        return name, module, parser, capsys.readouterr().out
    module = _script(name)
    made = []
    original = cli.parser

    def recording(doc, **kwargs):
        made.append(original(doc, **kwargs))
        return made[-1]

    monkeypatch.setattr(cli, "parser", recording)
    monkeypatch.setattr(sys, "argv", [name, "--help"])
    with pytest.raises(SystemExit) as stop:
        try:
            module.main(["--help"])
        except TypeError:  # a benchmark's main() reads sys.argv
            module.main()
    assert stop.value.code == 0
    assert made, f"{name} does not build its parser with master.cli.parser"
    return name, module, made[0], capsys.readouterr().out


def test_help_shows_the_whole_docstring_as_plain_text(helped):
    name, module, _, text = helped
    for line in cli.plain(module.__doc__).splitlines():
        assert line.strip() in text, (name, line)
    assert "``" not in text and ":func:" not in text and ":mod:" not in text, name


def _actions(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _actions(sub)
        elif action.help != argparse.SUPPRESS and not isinstance(action, argparse._HelpAction):
            yield action


def test_every_option_is_described_with_its_default(helped):
    name, _, parser, _ = helped
    for action in _actions(parser):
        assert action.help, (name, action.dest)
        if action.option_strings or action.nargs in ("?", "*"):
            assert "default" in action.help, (name, action.dest, action.help)


def test_gptc_help_lists_every_subcommand_with_its_summary():
    """``gptc --help`` (the console script's module run as python -m gptc_studies, in a
    process of its own) names every subcommand with the first sentence of its docstring."""
    proc = subprocess.run([*GPTC, "--help"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    flat = " ".join(proc.stdout.split())
    for command, module_name in gptc_cli.COMMANDS.items():
        summary = cli.summary(importlib.import_module(module_name).__doc__)
        assert f"{command} {summary}" in flat, (command, summary)


def test_the_console_script_is_declared_for_the_cli_main():
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["scripts"] == {"gptc": "gptc_studies.cli:main"}


def test_a_subcommand_usage_error_is_exit_2_naming_the_option(capsys):
    """An invalid combination found after parsing (a UsageError in execute) is argparse's
    usage error of that subcommand: exit 2, its usage line, the message."""
    with pytest.raises(SystemExit) as stop:
        gptc_cli.main(["global", "--docs"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: gptc global") and "--docs" in err.splitlines()[-1]


def test_one_option_name_per_concept():
    """Every subcommand names a result file --output (metavar FILE) and a folder --output-dir
    (metavar DIR); none has --out or --out-dir."""
    for command, sub in _subparsers(gptc_cli.build_parser()).items():
        for action in _actions(sub):
            for opt in action.option_strings:
                assert opt not in ("--out", "--out-dir"), (command, opt)
                if opt == "--output-dir":
                    assert action.metavar == "DIR", (command, action.metavar)
                if opt == "--output":
                    assert action.metavar == "FILE", (command, action.metavar)


def test_an_abbreviated_option_is_refused(capsys):
    """``--out`` is not taken for ``--output-dir`` (nor ``--out`` for ``--output``): one name
    per concept, spelt out."""
    for argv in (["sweep", "s.json", "--out", "d"], ["run", "s.json", "--out", "r.csv"]):
        with pytest.raises(SystemExit) as stop:
            gptc_cli.main(argv)
        assert stop.value.code == 2
        assert "unrecognized arguments: --out" in capsys.readouterr().err, argv


def test_plain_removes_the_markup():
    assert cli.plain("See :func:`master.run.main` and ``x = 1``.") == \
        "See master.run.main and x = 1."
