"""The Sec. 4.1 loop per macro-step with the native blocks and with the Python blocks, in our
master and in a C host, against the monolithic Python loop, side by side in one run:

    python benchmarks/bench_native.py [SCENARIO] [--repeat 3]

SCENARIO: scenarios/sec41_case_a.json (default; 10 s, h = 1 ms, 10 000 macro-steps).  Its
observer, controller and plant run as
- the Python FMUs of fmus/ (the scenario as it is);
- the native FMUs: fmus/native/PTObserver.fmu, fmus/native/GPTController.fmu and
  fmus/CChainPlant.fmu (``gptc build``);
each in our master (master/cosim.py through fmpy: a fresh process runs the scenario once to
load everything and times a second run, benchmarks/bench_boundary.py's measure) and in a C host
that moves one value per call as OMSimulator does (native_fmu/loop_host.c, Jacobi; its CPU
time, user + system, from wait4).  The monolithic Python loop (gptc_studies.monolithic, no FMI:
the same laws called directly) is timed the same way as the master.  The configurations
alternate; the least of ``--repeat`` counts.  Prints microseconds per macro-step, the ratio to
the monolithic loop, and whether the native and Python results are bit-identical in the C host.
"""

import json
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import bench_boundary  # noqa: E402  (measure: a fresh process, the second run timed)
import bench_front_per_value as per_value  # noqa: E402  (cpu_of, host_environment, macro_steps)
from master import cli  # noqa: E402
from native_fmu import hosts  # noqa: E402  (the C host of a loop, loop_args)

#: the native FMU of each component of the Sec. 4.1 loop, relative to the project
NATIVE = {"observer": "fmus/native/PTObserver.fmu", "controller": "fmus/native/GPTController.fmu",
          "plant": "fmus/CChainPlant.fmu"}

MONOLITHIC = """
import json, sys, time
sys.path.insert(0, {root!r})
from gptc_studies import monolithic
from master import scenario
sc = scenario.load({path!r})
monolithic.run_chain_loop(sc)
t0 = time.perf_counter()
monolithic.run_chain_loop(sc)
print(json.dumps({{"seconds": time.perf_counter() - t0}}))
"""


def monolithic_seconds(path: Path) -> float:
    """Seconds of the monolithic loop's second run of the scenario at ``path`` (fresh process)."""
    out = subprocess.run([sys.executable, "-c", MONOLITHIC.format(root=str(ROOT), path=str(path))],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out.splitlines()[-1])["seconds"]


def variants(scenario: Path, tmp: Path) -> dict:
    """{"python": path, "native": path} of the scenario and its native variant, with absolute
    FMU paths, written into ``tmp``."""
    data = json.loads(scenario.read_text())
    out = {}
    for kind in ("python", "native"):
        copy = json.loads(json.dumps(data))
        for name, comp in copy["components"].items():
            fmu = ROOT / NATIVE[name] if kind == "native" else \
                (scenario.parent / comp["fmu"]).resolve()
            comp["fmu"] = str(fmu)
        out[kind] = tmp / f"{kind}.json"
        out[kind].write_text(json.dumps(copy))
    return out


def host_command(host: Path, path: Path, tmp: Path) -> list:
    """The C host's command line for the scenario at ``path`` (its FMUs extracted into tmp)."""
    data = json.loads(path.read_text())
    exp = data["experiment"]
    folders = {}
    for name, comp in data["components"].items():
        folders[name] = tmp / path.stem / name
        with zipfile.ZipFile(comp["fmu"]) as z:
            z.extractall(folders[name])
        for lib in (folders[name] / "binaries" / "linux64").iterdir():
            lib.chmod(0o755)
    return [str(host), str(per_value.macro_steps(exp)), repr(exp["step"]),
            *hosts.loop_args(data, folders)]


def main() -> None:
    parser = cli.parser(__doc__)
    parser.add_argument("scenario", nargs="?", type=Path,
                        default=ROOT / "scenarios" / "sec41_case_a.json",
                        help="the Sec. 4.1 scenario (default: scenarios/sec41_case_a.json)")
    parser.add_argument("--repeat", type=int, default=3, metavar="N",
                        help="measurements of each, alternating; the least counts (default: 3)")
    args = parser.parse_args()
    steps = per_value.macro_steps(json.loads(args.scenario.read_text())["experiment"])
    env = per_value.host_environment()
    with tempfile.TemporaryDirectory(prefix="gptc_bench_native_") as tmp:
        tmp = Path(tmp)
        paths = variants(args.scenario.resolve(), tmp)
        host = hosts.compile_linux64(hosts.LOOP_HOST, tmp / "loop_host")
        commands = {kind: host_command(host, path, tmp) for kind, path in paths.items()}
        best, finals = {}, {}

        def keep(key, seconds):
            best[key] = min(best.get(key, float("inf")), seconds)

        for _ in range(args.repeat):
            keep(("monolithic", "python"), monolithic_seconds(paths["python"]))
            for kind, path in paths.items():
                keep(("master", kind), bench_boundary.measure(path)["seconds"])
                cpu, finals[kind] = per_value.cpu_of(commands[kind], env)
                keep(("C host", kind), cpu)
    mono = best["monolithic", "python"]
    print(f"{args.scenario.name}: {steps} macro-steps, least of {args.repeat}; per macro-step "
          f"(ratio to the monolithic Python loop)")
    for (where, kind), seconds in sorted(best.items(), key=lambda kv: -kv[1]):
        label = f"{where}, {kind} blocks" if where != "monolithic" else "monolithic Python loop"
        print(f"  {label:28s} {1e6 * seconds / steps:9.2f} us   {seconds / mono:7.3f}")
    print(f"  C host's final outputs, native vs Python blocks: "
          f"{'bit-identical' if finals['native'] == finals['python'] else 'DIFFERENT'}")


if __name__ == "__main__":
    main()
