"""Where a Python FMU finds libpython in a host process that has no Python (issue 21, item 4;
fmu_front/find_libpython.c): beyond the build's recorded path and soname, in the lib folder of
``python3.X`` on PATH (and pyenv, conda and uv folders), never running it; and when there is
none, one message naming the version and every place looked at.

The C host (native_fmu/native_host.c) runs a copy of ChainPlant.fmu whose record names a libpython
path and a soname that exist nowhere (the machine's own libpython3.11 is in the ld.so cache: a
private cache is not possible, so the soname lookup is made to fail by recording a soname no
library has), with HOME an empty folder (no ~/.pyenv), LD_LIBRARY_PATH, PYTHONHOME and the
conda/pyenv/uv variables unset.  Skipped when the build's Python has no shared libpython."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

from gptc_studies import build

ROOT = Path(__file__).resolve().parents[2]
RECORD = build.build_front.RECORD
VERSION = f"{sys.version_info.major}.{sys.version_info.minor}"
UNSET = ("LD_PRELOAD", "LD_LIBRARY_PATH", "PYTHONPATH", "PYTHONHOME", "GPTC_LIBPYTHON",
         "PYENV_ROOT", "CONDA_PREFIX", "UV_PYTHON_INSTALL_DIR", "XDG_DATA_HOME")


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    exe = tmp_path_factory.mktemp("host") / "native_host"
    subprocess.run([cc, "-O1", "-o", str(exe), str(ROOT / "native_fmu" / "native_host.c"), "-ldl"],
                   check=True)
    return exe


@pytest.fixture(scope="module")
def plant(built_fmus, tmp_path_factory):
    """(extracted ChainPlant with a record naming no existing libpython, its host spec, the
    build's libpython, its home)."""
    folder = Path(extract(str(built_fmus / "ChainPlant.fmu"),
                          str(tmp_path_factory.mktemp("portable") / "ChainPlant")))
    record = folder / RECORD
    text = record.read_text()
    libpython = Path(re.search(r"^libpython=(.*)$", text, re.M).group(1))
    home = Path(re.search(r"^home=(.*)$", text, re.M).group(1))
    if not libpython.is_file():
        pytest.skip(f"the build's Python ({home}) has no shared libpython")
    text = re.sub(r"^libpython=.*$", f"libpython={folder}/gone/{libpython.name}", text, flags=re.M)
    text = re.sub(r"^soname=.*$", f"soname=libpython{VERSION}-nowhere.so.1.0", text, flags=re.M)
    record.write_text(text)
    md = read_model_description(str(folder / "modelDescription.xml"))
    return folder, f"{folder}:{md.coSimulation.modelIdentifier}:{md.guid}", libpython, home


def prefix_tree(root: Path, libpython: Path = None, stdlib: Path = None) -> Path:
    """root/bin/python3.X (a script that fails if run: it must not be), root/lib/<libpython>
    (a copy) and root/lib/python3.X (a link to the standard library); returns root/bin."""
    (root / "bin").mkdir(parents=True)
    (root / "lib").mkdir()
    exe = root / "bin" / f"python{VERSION}"
    exe.write_text(f"#!/bin/sh\necho ran >> {root}/ran\nexit 1\n")
    exe.chmod(0o755)
    if libpython is not None:
        shutil.copyfile(libpython, root / "lib" / libpython.name)
    if stdlib is not None:
        (root / "lib" / f"python{VERSION}").symlink_to(stdlib)
    return root / "bin"


def run(host, spec, tmp_path, path, *args, **env):
    (tmp_path / "home").mkdir(exist_ok=True)
    env = {**{k: v for k, v in os.environ.items() if k not in UNSET},
           "PATH": path, "HOME": str(tmp_path / "home"), **env}
    proc = subprocess.run([str(host), *args, spec], capture_output=True, text=True, timeout=120,
                          env=env)
    return proc, proc.stderr.splitlines()


def test_libpython_is_found_through_python_on_path(host, plant, tmp_path):
    """The build's libpython and soname gone, ~/.pyenv hidden: the FMU runs (2 rounds of 20
    steps) with the libpython of the prefix of python3.X on PATH, which is not run, and no
    other libpython is loaded (ld.so's LD_DEBUG=files: a link map for each file it loads)."""
    folder, spec, libpython, home = plant
    bin_dir = prefix_tree(tmp_path / "py", libpython, home / "lib" / f"python{VERSION}")
    proc, err = run(host, spec, tmp_path, f"{bin_dir}:/usr/bin:/bin", "-r", "2", "-s", "20",
                    LD_DEBUG="files")
    assert proc.returncode == 0 and proc.stdout.splitlines()[-1] == "ok", proc.stderr[-3000:]
    link_map = re.compile(r"file=(\S*/libpython[^/\s]*) \[0\];  generating link map")
    loaded = {m.group(1) for m in map(link_map.search, err) if m}
    assert loaded == {str(tmp_path / "py" / "lib" / libpython.name)}, loaded
    assert not (tmp_path / "py" / "ran").exists()


def test_no_libpython_anywhere_is_one_message_naming_every_place(host, plant, tmp_path):
    """Nothing usable: python3.X on PATH whose prefix has a libpython but no standard library
    (Py_InitializeEx would abort the host: it is refused), nothing under HOME.
    fmi2Instantiate returns NULL after one message: the version, the recorded path and soname
    with the loader's errors, the prefix of python3.X on PATH and the file refused there, the
    pyenv, conda and uv folders, and GPTC_LIBPYTHON."""
    folder, spec, libpython, home = plant
    bin_dir = prefix_tree(tmp_path / "py", libpython)
    proc, err = run(host, spec, tmp_path, str(bin_dir), "-r", "1", "-e", "instantiate")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert len(err) == 1 and err[0].startswith("[ERROR] "), err
    h = tmp_path / "home"
    for part in (f"the Python {VERSION} this FMU was built with", f"{folder}/gone/",
                 f"libpython{VERSION}-nowhere.so.1.0", "cannot open shared object file",
                 f"python{VERSION} on PATH: {tmp_path / 'py'}/{{lib,",
                 f"'{tmp_path / 'py' / 'lib' / libpython.name}' (no standard library",
                 f"{h}/.pyenv/versions/{VERSION}.*/lib", f"{h}/miniconda3/lib",
                 f"{h}/anaconda3/lib", f"{h}/.local/share/uv/python/cpython-{VERSION}.*/lib",
                 "GPTC_LIBPYTHON"):
        assert part in err[0], (part, err[0])
    assert not (tmp_path / "py" / "ran").exists()
