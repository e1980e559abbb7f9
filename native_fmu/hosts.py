"""The C hosts of native_fmu/ and their command lines.

``native_host.c`` runs FMUs each on its own (start values, a state feedback, outputs printed as
``ID VR VALUE``); ``loop_host.c`` runs a scenario's loop (Jacobi, one value per call, outputs
printed as ``K:VR=VALUE``), with the arguments :func:`loop_args` derives from a scenario.json.
Both build for linux64 (:func:`compile_linux64`) and for win64
(:func:`native_fmu.cross.compile_hosts`); :func:`outputs` reads what they print.
"""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path
from typing import Callable, Dict, List, Mapping

from fmu_front.build_front import BuildError, compiler, fmi2_headers

HERE = Path(__file__).resolve().parent
NATIVE_HOST = HERE / "native_host.c"
LOOP_HOST = HERE / "loop_host.c"
#: the hosts' warnings: they compile cleanly
WARNINGS = ["-Wall", "-Wextra"]
#: a printed value: native_host's "ID VR VALUE" (not its "round N done"), loop_host's "K:VR=VALUE"
_VALUE_LINE = re.compile(r"((?!round )\S+ \d+|\d+:\d+)[ =](\S+)")


def compile_linux64(source: Path, out: Path) -> Path:
    """Compile the host ``source`` with the system C compiler into the program ``out``;
    returns ``out``; BuildError with the compiler's output when it fails."""
    cmd = [compiler(), "-O2", *WARNINGS, f"-I{fmi2_headers()}", "-o", str(out), str(source),
           "-ldl"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
    return Path(out)


def loop_args(data: dict, folders: Mapping[str, Path],
              spell: Callable[[Path], str] = str) -> List[str]:
    """loop_host's -f, -p/-n, -o and -c arguments for the scenario ``data`` (its parameters and
    connections; every Real output of every FMU printed), its FMUs extracted into ``folders``
    (component name -> folder); ``spell``: how the host names a folder (e.g.
    :func:`native_fmu.cross.windows_path`)."""
    from fmpy import read_model_description

    names = list(data["components"])
    mds = {name: read_model_description(str(Path(folders[name]) / "modelDescription.xml"))
           for name in names}
    by_name = {name: {v.name: v for v in md.modelVariables} for name, md in mds.items()}
    args = []
    for name in names:
        md = mds[name]
        args += ["-f", f"{spell(Path(folders[name]))}:{md.coSimulation.modelIdentifier}:{md.guid}"]
    for k, name in enumerate(names):
        for p, value in data["components"][name].get("parameters", {}).items():
            v = by_name[name][p]
            args += ["-n" if v.type == "Integer" else "-p", f"{k}:{v.valueReference}={value}"]
        args += [a for v in by_name[name].values() if v.causality == "output" and v.type == "Real"
                 for a in ("-o", f"{k}:{v.valueReference}")]
    for src, dst in data["connections"]:
        (a, x), (b, y) = src.split("."), dst.split(".")
        args += ["-c", f"{names.index(a)}:{by_name[a][x].valueReference}>"
                       f"{names.index(b)}:{by_name[b][y].valueReference}"]
    return args


def outputs(proc: subprocess.CompletedProcess) -> Dict[str, float]:
    """The values a host printed (the stdout of ``proc``, a run that must have ended with
    status 0 and "ok"): {"ID VR" or "K:VR": value} of native_host's ``ID VR VALUE`` and loop_host's
    ``K:VR=VALUE`` lines, a value that is not a number (Windows prints ``-nan(ind)``) as NaN;
    BuildError when the run failed."""
    lines = proc.stdout.splitlines()
    if proc.returncode != 0 or not lines or lines[-1] != "ok":
        raise BuildError(f"{proc.args[0]} exited {proc.returncode}: "
                         f"{(proc.stdout + proc.stderr)[-2000:]}")
    found = {}
    for m in filter(None, map(_VALUE_LINE.fullmatch, lines)):
        try:
            found[m.group(1)] = float(m.group(2))
        except ValueError:
            found[m.group(1)] = math.nan
    return found


def max_difference(a: Mapping[str, float], b: Mapping[str, float]) -> float:
    """max |a - b| over the outputs of two runs, which must print the same outputs, all
    finite; BuildError otherwise."""
    if a.keys() != b.keys() or not a:
        raise BuildError(f"the runs printed different outputs: {sorted(a)} and {sorted(b)}")
    bad = sorted(k for k in a if not (math.isfinite(a[k]) and math.isfinite(b[k])))
    if bad:
        raise BuildError(f"outputs not finite: {', '.join(bad)}")
    return max(abs(a[k] - b[k]) for k in a)
