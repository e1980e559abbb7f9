"""Outputs that cannot destroy an input or lose a finished result (master/outputs.py, run.py).

Properties checked:
- an output path that is an input of the run (the scenario, an FMU, the SSP package), or another
  output (--log = --output, --plot = the partial file), is refused before the run: exit 2, one
  line naming the option and the path, every input byte for byte as it was;
- an output that cannot be written (a directory, '', /proc, /dev/null, a file used as a folder,
  a name too long for the temporary file next to it, a bad plot extension) is refused before the
  run, exit 2, nothing written;
- temporary files have unique names: somebody's ``<name>.tmp`` next to the output survives a run
  and an SSP export;
- a write that fails after the run (a full disk, simulated) keeps the result in a fallback file
  and names it (exit 1);
- result, partial, plot, log and SSP files get the permissions of the user's umask;
- without --output the result goes to out/<scenario stem>.csv, and the terminal says so;
- the run summary has a unit column taken from the modelDescription;
- ``--help`` of run.py and sweep.py shows the whole module docstring and every option's default.
"""

import errno
import importlib
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from master import outputs, results, run, ssp
from runs import GPTC

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


def scenario_file(tmp_path, name="s.json", stop=0.02):
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    for comp in data["components"].values():
        comp["fmu"] = str(ROOT / "fmus" / Path(comp["fmu"]).name)
    data["experiment"]["stop"] = stop
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


def digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def run_main(capsys, *argv):
    code = run.main([str(a) for a in argv])
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err + captured.out
    return code, captured.err.strip().splitlines(), captured.out


def inputs_of(path: Path):
    data = json.loads(path.read_text())
    return [path] + [Path(c["fmu"]) for c in data["components"].values()]


@pytest.mark.parametrize("case", ["output is the scenario", "output is an FMU",
                                  "log is the scenario", "plot is the scenario",
                                  "log is the output", "plot is the output",
                                  "partial file is the scenario",
                                  "output is a hard link to the scenario"])
def test_an_output_that_is_an_input_or_another_output_is_refused(tmp_path, capsys, built_fmus,
                                                                  case):
    sc = scenario_file(tmp_path)
    fmu = built_fmus / "PTObserver.fmu"
    out = tmp_path / "out.csv"
    args = {
        "output is the scenario": ["--output", sc],
        "output is an FMU": ["--output", fmu],
        "log is the scenario": ["--output", out, "--log", sc],
        "plot is the scenario": ["--output", out, "--plot", tmp_path / "s.png"],
        "log is the output": ["--output", out, "--log", out],
        "plot is the output": ["--output", tmp_path / "r.png", "--plot", tmp_path / "r.png"],
        "partial file is the scenario": ["--output", tmp_path / "s.json.csv"],
        "output is a hard link to the scenario": ["--output", tmp_path / "link.csv"],
    }[case]
    if case == "partial file is the scenario":  # s.json.csv's partial file is s.json.partial.csv
        sc = scenario_file(tmp_path, name="s.json.partial.csv")
        args = ["--output", tmp_path / "s.json.csv"]
    if case == "plot is the scenario":
        sc = scenario_file(tmp_path, name="s.png")
    if case == "output is a hard link to the scenario":
        os.link(sc, tmp_path / "link.csv")
    before = {p: digest(p) for p in inputs_of(sc)}
    code, err, _ = run_main(capsys, sc, *args)
    assert code == 2 and len(err) == 1, err
    assert "an input of the run" in err[0] or "is also" in err[0], err[0]
    assert {p: digest(p) for p in inputs_of(sc)} == before
    assert not out.exists() and not (tmp_path / "r.png").exists()


@pytest.mark.parametrize("option,value,words", [
    ("--output", "", "an empty file name"),
    ("--output", ".", "is not a file name"),
    ("--output", "DIR", "is a directory"),
    ("--output", "/proc/gptc_result.csv", "cannot create files in /proc"),
    ("--output", "/dev/null", "is not a regular file"),
    ("--output", "FILE/out.csv", "is not a folder"),
    ("--output", "x" * 250 + ".csv", "exceeds the limit of 255 bytes"),
    ("--output", "PARTIALDIR.csv", "is a directory"),
    ("--log", "/proc/gptc.log", "cannot create files in /proc"),
    ("--log", "DIR", "is a directory"),
    ("--plot", "out.txt", "has no plot file extension"),
    ("--plot", "/proc/p.png", "cannot create files in /proc"),
])
def test_an_output_that_cannot_be_written_is_refused_before_the_run(tmp_path, capsys,
                                                                     built_fmus, option, value,
                                                                     words):
    sc = scenario_file(tmp_path)
    (tmp_path / "DIR").mkdir()
    (tmp_path / "FILE").write_text("a file, not a folder\n")
    (tmp_path / "PARTIALDIR.partial.csv").mkdir()  # the partial file's path is a folder
    if value.startswith(("x", "PARTIAL", "out.txt")):
        value = str(tmp_path / value)
    elif value in ("DIR", "FILE/out.csv"):
        value = str(tmp_path / value)
    args = ["--output", str(tmp_path / "out.csv")] if option != "--output" else []
    before = sorted(p.name for p in tmp_path.iterdir())
    code, err, _ = run_main(capsys, sc, option, value, *args)
    assert code == 2 and len(err) == 1, err
    assert words in err[0], err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_somebodys_tmp_file_next_to_the_outputs_survives(tmp_path, capsys, built_fmus):
    sc = scenario_file(tmp_path)
    out = tmp_path / "out.csv"
    theirs = [tmp_path / "out.csv.tmp", tmp_path / ".out.csv.tmp", tmp_path / "a.ssp.tmp",
              tmp_path / ".a.ssp.tmp"]
    for f in theirs:
        f.write_text("somebody's file\n")
    code, _, _ = run_main(capsys, sc, "--output", out)
    assert code == 0
    ssp.export(sc, tmp_path / "a.ssp")
    assert all(f.read_text() == "somebody's file\n" for f in theirs)
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == \
        [".a.ssp.tmp", ".out.csv.tmp"]


def test_export_never_overwrites_its_inputs(tmp_path, capsys, built_fmus):
    sc = scenario_file(tmp_path)
    before = digest(sc)
    for target in (sc, built_fmus / "GPTController.fmu"):
        fmu_before = digest(built_fmus / "GPTController.fmu")
        assert ssp.main(["export", str(sc), str(target)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "is an input of the" in err[0], err
        assert digest(sc) == before and digest(built_fmus / "GPTController.fmu") == fmu_before


def test_a_write_that_fails_after_the_run_keeps_the_result_in_a_fallback_file(
        tmp_path, capsys, built_fmus, monkeypatch):
    """The disk fills up while the result is written (simulated: the first write raises
    ENOSPC): the result goes to a fallback file in the current folder, which is named."""
    sc = scenario_file(tmp_path)
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    original = outputs.atomic_write
    calls = []

    def full_disk_once(path, write, binary=False, suffix=".tmp"):
        calls.append(path)
        if len(calls) == 1:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return original(path, write, binary, suffix)
    monkeypatch.setattr(outputs, "atomic_write", full_disk_once)
    out = tmp_path / "out.csv"
    code, err, _ = run_main(capsys, sc, "--output", out)
    assert code == 1 and len(err) == 1, err
    fallback = list(cwd.glob("gptc_out_*.csv"))
    assert len(fallback) == 1
    assert f"cannot write {out}: No space left on device; the result (21 rows) is kept in " \
           f"{fallback[0]}" in err[0]
    assert not out.exists()
    monkeypatch.setattr(outputs, "atomic_write", original)
    code, _, _ = run_main(capsys, sc, "--output", out)
    a, b = results.read_csv(fallback[0]), results.read_csv(out)
    assert code == 0 and a.names == b.names and np.array_equal(a.data, b.data)


def test_files_get_the_permissions_of_the_umask(tmp_path, capsys, built_fmus):
    sc = scenario_file(tmp_path)
    old = os.umask(0o027)
    try:
        out = tmp_path / "out.csv"
        code, _, _ = run_main(capsys, sc, "--output", out, "--plot", tmp_path / "p.png",
                              "--log", tmp_path / "run.log")
        assert code == 0
        ssp.export(sc, tmp_path / "a.ssp")
        data = json.loads(sc.read_text())
        data["components"]["plant"]["parameters"]["x1_0"] = 6.0  # outside the envelope at t=0
        bad = tmp_path / "bad.json"
        bad.write_text(json.dumps(data))
        assert run_main(capsys, bad, "--output", tmp_path / "b.csv")[0] == 1
    finally:
        os.umask(old)
    for name in ("out.csv", "p.png", "run.log", "a.ssp", "b.partial.csv"):
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o640, name


@pytest.mark.parametrize("kind", ["json", "ssp"])
def test_the_default_output_is_out_slash_the_scenario_stem(tmp_path, capsys, built_fmus,
                                                            monkeypatch, kind):
    sc = scenario_file(tmp_path, name="case.json")
    if kind == "ssp":
        sc = ssp.export(sc, tmp_path / "pkg" / "case.ssp")
    monkeypatch.chdir(tmp_path)
    code, err, printed = run_main(capsys, sc)
    assert code == 0, err
    assert (tmp_path / "out" / "case.csv").is_file()
    assert "wrote out/case.csv (21 rows, 10 variables) (the default output; --output FILE to " \
           "choose)" in printed
    assert not (tmp_path / "case.csv").exists()


def test_the_summary_has_the_units_of_the_fmus(tmp_path, capsys, built_fmus):
    code, _, printed = run_main(capsys, scenario_file(tmp_path), "--output", tmp_path / "o.csv")
    assert code == 0
    lines = printed.splitlines()
    header = next(ln for ln in lines if ln.startswith("variable"))
    assert header.split() == ["variable", "max", "|value|", "unit", "at", "t", "/", "s"]
    rows = {ln.split()[0]: ln.split() for ln in lines[lines.index(header) + 1:]}
    assert rows["plant.x1"][2] == "1" and rows["plant.x2"][2] == "1/s"
    # u's unit is 1/s^n: n is a parameter, so the FMU declares none (never a wrong one)
    assert rows["plant.x3"][2] == "1/s2" and rows["controller.u"][2] == "-"
    data = json.loads((SCENARIOS / "sec42_aircraft.json").read_text())
    data["experiment"]["stop"] = 0.002
    data["record"] = ["plant.alpha", "plant.wx", "ctl_alpha.delta1"]
    path = tmp_path / "air.json"
    path.write_text(json.dumps(data).replace('"../fmus/', f'"{ROOT}/fmus/'))
    code, _, printed = run_main(capsys, path, "--output", tmp_path / "air.csv")
    assert code == 0
    units = {ln.split()[0]: ln.split()[2] for ln in printed.splitlines()
             if ln.startswith(("plant.", "ctl_"))}
    # delta1 is in the chain's units (deg here): the generic master shows none declared
    assert units == {"plant.alpha": "rad", "plant.wx": "rad/s", "ctl_alpha.delta1": "-"}


@pytest.mark.parametrize("command, module", [
    ([sys.executable, str(ROOT / "master" / "run.py")], "master.run"),
    ([*GPTC, "sweep"], "gptc_studies.sweep.cli")])
def test_help_shows_the_whole_docstring_and_every_default(command, module):
    proc = subprocess.run([*command, "--help"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0
    text = proc.stdout
    doc = importlib.import_module(module).__doc__
    last = [ln.strip() for ln in doc.strip().splitlines() if ln.strip()][-1]
    assert last.replace("``", "") in " ".join(text.split()) or last in text
    options = text.split("options:")[1]
    entries = [e for e in options.split("\n  -")[1:]]
    for entry in entries:
        flat = " ".join(entry.split())
        if flat.startswith(("h, --help", "-help")):
            continue
        assert "default" in flat, flat
