"""Folders named as users' folders are (issue 18): a temporary folder and an FMU folder whose
names hold 'é', '#', '%' and a space.  master/run.py extracts its FMUs into the temporary
folder, fmpy (``python -m fmpy simulate``) too, and hands the FMUs a percent-encoded URI
("%C3%A9", "%23", "%25"); the C host (native_fmu/native_host.c) hands them the raw path.  Every Python
FMU crashed there (SIGSEGV in fmi2Instantiate, exit 139): pythonfmu decoded "%20" only."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

from master import results


ROOT = Path(__file__).resolve().parents[2]
ODD = "tmp_é#%20x y"
from boundary_fuzz import NAMES  # every FMU of the project


@pytest.fixture
def odd(tmp_path):
    folder = tmp_path / ODD
    folder.mkdir()
    return folder


def test_run_py_with_a_temporary_folder_and_fmus_in_odd_folders(odd, built_fmus, tmp_path):
    fmus = odd / "fmus é#%"
    shutil.copytree(built_fmus, fmus)
    data = json.loads((ROOT / "scenarios" / "sec41_case_a.json").read_text())
    data["experiment"]["stop"] = 0.2
    for comp in data["components"].values():
        comp["fmu"] = str(fmus / Path(comp["fmu"]).name)
    scenario = odd / "s é#%.json"
    scenario.write_text(json.dumps(data))
    out = odd / "o é#%.csv"
    proc = subprocess.run([sys.executable, str(ROOT / "master" / "run.py"), str(scenario),
                           "--output", str(out)], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "TMPDIR": str(odd)})
    assert proc.returncode == 0, proc.stderr
    assert results.read_csv(out).data.shape[0] == 201
    assert sorted(p.name for p in odd.iterdir()) == sorted(["fmus é#%", "s é#%.json",
                                                           "o é#%.csv"])  # nothing left


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_simulate_with_an_odd_temporary_folder(name, odd, built_fmus, tmp_path):
    out = tmp_path / "out.csv"
    proc = subprocess.run([sys.executable, "-m", "fmpy", "simulate",
                           str(built_fmus / f"{name}.fmu"), "--stop-time", "0.01",
                           "--output-file", str(out)], capture_output=True, text=True,
                          timeout=300, env={**os.environ, "TMPDIR": str(odd)})
    assert proc.returncode == 0 and out.is_file(), proc.stdout + proc.stderr


def test_the_c_host_with_fmus_in_an_odd_folder(odd, built_fmus, tmp_path):
    """The raw path in the URI ("file://" + the folder, as native_fmu/native_host.c writes it)."""
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    host = tmp_path / "native_host"
    subprocess.run([cc, "-O1", "-o", str(host), str(ROOT / "native_fmu" / "native_host.c"), "-ldl"],
                   check=True)
    specs = []
    for name in NAMES:
        folder = Path(extract(str(built_fmus / f"{name}.fmu"), str(odd / name)))
        md = read_model_description(str(folder / "modelDescription.xml"))
        specs.append(f"{folder}:{md.coSimulation.modelIdentifier}:{md.guid}")
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH")}
    proc = subprocess.run([str(host), "-r", "2", "-s", "20", *specs], capture_output=True,
                          text=True, timeout=300, env=env)
    assert proc.returncode == 0 and proc.stdout.splitlines()[-1] == "ok", proc.stderr
