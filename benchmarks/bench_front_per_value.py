"""The Python boundary's cost in a host that moves one value per call (issue 21, item 5), for
the front library of this tree and that of an earlier commit, side by side in one run:

    python benchmarks/bench_front_per_value.py [SCENARIO] [--before REV] [--repeat 3]

OMSimulator reads each output with its own fmi2GetReal call and sets each input with its own
fmi2SetReal call.  native_fmu/loop_host.c does the same over the scenario's FMUs (Jacobi,
every output read each step, every connection set), once with the front library compiled from
this tree's fmu_front/ and once with it compiled from ``git show REV:fmu_front/`` (default
:data:`BEFORE`, the library before the per-step output cache), the FMUs otherwise the same
(fmus/, from ``gptc build``).  Then our master (master/cosim.py, through fmpy) runs the scenario
with each library (benchmarks/bench_boundary.py's measure: the seconds of its second run).
Each measurement is a fresh process; the two libraries alternate and the least CPU time (user +
system) of the C host, the least seconds of the master, of ``--repeat`` count.  Prints them, the
ratios after : before, and whether the two libraries' final outputs are bit-identical.  SCENARIO:
scenarios/sec41_case_a.json (default; 10 s, h = 1 ms)."""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import bench_boundary  # noqa: E402  (its measure: a fresh process, the second run timed)
from fmu_front import build_front  # noqa: E402
from master import cli  # noqa: E402
from native_fmu import hosts  # noqa: E402  (the C host of a loop, loop_args)

#: the commit whose front library is the "before" (main before issue 21's output cache)
BEFORE = "0dfe97f"


def old_library(rev: str, out: Path) -> Path:
    """The front library of commit ``rev`` (its fmu_front/ sources, this tree's flags)."""
    src = out.parent / f"fmu_front_{rev}"
    src.mkdir()
    names = subprocess.run(["git", "-C", str(ROOT), "ls-tree", "--name-only", rev, "fmu_front/"],
                           capture_output=True, text=True, check=True).stdout.split()
    for name in names:
        (src / Path(name).name).write_bytes(subprocess.run(
            ["git", "-C", str(ROOT), "show", f"{rev}:{name}"], capture_output=True,
            check=True).stdout)
    (src / "bridge_source.h").write_text(build_front.bridge_header((src / "bridge.py").read_text()))
    return build_front.compile_shared(f"the front library of {rev}",
                                      [*build_front.CFLAGS, f"-I{src}",
                                       *map(str, sorted(src.glob("*.c"))), "-ldl", "-lm"], out)


def with_library(fmu: Path, library: Path, dest: Path) -> Path:
    """dest: a copy of the Python FMU ``fmu`` whose binary is ``library``."""
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            binary = info.filename.startswith("binaries/linux64/")
            zout.writestr(info, library.read_bytes() if binary else zin.read(info))
    return dest


def host_environment() -> dict:
    """This environment without what would help a C host load Python (LD_PRELOAD,
    PYTHONPATH): what a host a user runs has."""
    return {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH")}


def macro_steps(experiment: dict) -> int:
    """The number of communication steps of a scenario's ``experiment``."""
    return round((experiment["stop"] - experiment["start"]) / experiment["step"])


def cpu_of(cmd: list, env: dict) -> tuple:
    """(CPU seconds, stdout) of the process cmd (user + system, from wait4)."""
    with tempfile.TemporaryFile() as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.PIPE, env=env)
        err = proc.stderr.read().decode()
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        text = out.read().decode()
    if proc.returncode != 0:
        raise RuntimeError(f"{cmd[0]} exited {proc.returncode}: {err[-2000:]}")
    return usage.ru_utime + usage.ru_stime, text


def main() -> None:
    parser = cli.parser(__doc__)
    parser.add_argument("scenario", nargs="?", type=Path,
                        default=ROOT / "scenarios" / "sec41_case_a.json",
                        help="the scenario (default: scenarios/sec41_case_a.json)")
    parser.add_argument("--before", default=BEFORE, metavar="REV",
                        help=f"the commit of the front library to compare with (default {BEFORE})")
    parser.add_argument("--repeat", type=int, default=3, metavar="N",
                        help="measurements of each, alternating; the least counts (default: 3)")
    args = parser.parse_args()
    data = json.loads(args.scenario.read_text())
    exp = data["experiment"]
    steps = macro_steps(exp)
    env = host_environment()
    with tempfile.TemporaryDirectory(prefix="gptc_bench_front_") as tmp:
        tmp = Path(tmp)
        libs = {"before": old_library(args.before, tmp / "before.so"),
                "after": build_front.compile_library(tmp / "after.so")}
        host = hosts.compile_linux64(hosts.LOOP_HOST, tmp / "loop_host")
        runs = {}
        for which, lib in libs.items():
            folders, scenario = {}, json.loads(json.dumps(data))
            (tmp / which).mkdir()
            for name, comp in data["components"].items():
                fmu = (args.scenario.parent / comp["fmu"]).resolve()
                copy = with_library(fmu, lib, tmp / which / fmu.name)
                scenario["components"][name]["fmu"] = str(copy)
                folders[name] = tmp / which / name
                with zipfile.ZipFile(copy) as z:
                    z.extractall(folders[name])
                shutil.copymode(lib, folders[name] / "binaries" / "linux64" /
                                os.listdir(folders[name] / "binaries" / "linux64")[0])
            path = tmp / which / "scenario.json"
            path.write_text(json.dumps(scenario))
            runs[which] = ([str(host), str(steps), repr(exp["step"]),
                            *hosts.loop_args(data, folders)], path)
        best = {(w, what): float("inf") for w in runs for what in ("host", "master")}
        finals = {}
        for _ in range(args.repeat):
            for which, (host_cmd, path) in runs.items():
                cpu, finals[which] = cpu_of(host_cmd, env)
                best[which, "host"] = min(best[which, "host"], cpu)
                seconds = bench_boundary.measure(path)["seconds"]
                best[which, "master"] = min(best[which, "master"], seconds)
    print(f"{args.scenario.name}: {steps} steps, least of {args.repeat}; before = fmu_front/ of "
          f"{args.before}, after = this tree's")
    for what, label in (("host", "C host, one value per call (CPU s)"),
                        ("master", "our master, fmpy (s)")):
        b, a = best["before", what], best["after", what]
        print(f"  {label:36s} before {b:7.3f}  after {a:7.3f}  ratio after : before {a / b:.3f}")
    same = finals["before"] == finals["after"]
    print(f"  C host's final outputs bit-identical before/after: {same}")


if __name__ == "__main__":
    main()
