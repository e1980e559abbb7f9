"""Master overhead per macro-step: our master against libcosim (libcosimpy), fmpy simulating
an FMU container (fmu-manipulation-toolbox) and fmpy's own multi-FMU runners (simulate_ssp on
our exported SSP; its container FMU, fmpy.container_fmu), on the same three FMUs and step, side
by side:

    python benchmarks/bench_hosts.py [--stop 10] [--repeat 3]

The Sec. 4.1 loop of case (a) (observer, controller, plant; all seven connections), with the
blocks' timing parameters derived for each host's stepping (master/timing_rules.py), so that every
host, Jacobi ones included, runs the whole horizon; one recorded variable.  Each host runs in its
own process.  "bare" is the three FMUs' fmi2DoStep calls alone, in a
Python loop through fmpy with no data exchange: the FMUs' own cost, the same in every host.
Overhead per macro-step = (host time - bare time) / steps.  Every host runs --repeat times, the
passes interleaved, and the fastest run of each counts (the machine is shared: single runs move
by +-30 %).  simulate_ssp accumulates its time (t += h) and takes one step more over 10 s
(10 001: its t is still below 10 after 10 000 steps); its overhead is computed with its own count
of steps.

Both containers' times include building them (fmucontainer / fmpy.container_fmu).  Needs the
test extras (libcosimpy, fmu-manipulation-toolbox).  7 hosts x 3 runs, each in a fresh process:
a few minutes here; a progress bar (on a terminal) counts the runs.
"""

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


from gptc_studies.interop.hosts import HOST_ALGORITHM  # noqa: E402

#: how each host steps (the timing parameters are derived for it): the third-party hosts as
#: gptc hosts has them (None: the scenario's Gauss-Seidel order), and our own runs
ALGORITHM = {"bare": "gauss-seidel", "master": "gauss-seidel", "master-jacobi": "jacobi",
             **{host: a or "gauss-seidel" for host, a in HOST_ALGORITHM.items()}}


def scenario_data(stop: float, algorithm: str) -> dict:
    data = json.loads((ROOT / "scenarios" / "sec41_case_a.json").read_text())
    data["experiment"]["stop"] = stop
    data["record"] = ["plant.x1"]
    data["algorithm"] = algorithm
    return data


def one(host: str, stop: float):
    from master import cosim, scenario

    sc = scenario.from_dict(scenario_data(stop, ALGORITHM[host]), base=ROOT / "scenarios")
    if host == "bare":
        from fmpy.fmi2 import FMU2Slave

        fmus = []
        for name, comp in sc.components.items():
            md = comp.model_description
            f = FMU2Slave(guid=md.guid, unzipDirectory=cosim._extracted(comp.fmu),
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
            f.instantiate()
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
            f.exitInitializationMode()
            fmus.append(f)
        t0 = time.perf_counter()
        for k in range(sc.n_steps):
            for f in fmus:
                f.doStep(k * sc.step, sc.step)
        return time.perf_counter() - t0
    if host in ("master", "master-jacobi"):
        t0 = time.perf_counter()
        cosim.simulate(sc)
        return time.perf_counter() - t0
    if host == "libcosim":
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimSlave import CosimLocalSlave

        from gptc_studies.interop import hosts

        ex = CosimExecution.from_step_size(round(sc.step * 1e9))
        slaves, index = [], {}
        for name, comp in sc.components.items():
            slaves.append(CosimLocalSlave(str(comp.fmu), name))
            index[name] = ex.add_local_slave(slaves[-1])
        for name, comp in sc.components.items():
            for var, value in comp.start_values().items():
                v = hosts._typed(sc, name, var, value)
                (ex.integer_initial_value if isinstance(v, int) else ex.real_initial_value)(
                    index[name], hosts._vr(sc, name, var), v)
        for c1, v1, c2, v2 in sc.connections:
            ex.connect_real_variables(index[c1], hosts._vr(sc, c1, v1), index[c2],
                                      hosts._vr(sc, c2, v2))
        t0 = time.perf_counter()
        ex.step(sc.n_steps)
        return time.perf_counter() - t0
    if host in ("container", "fmpy-container"):
        from gptc_studies.interop import hosts

        t0 = time.perf_counter()
        hosts.run_container(sc, sequential=True) if host == "container" else \
            hosts.run_fmpy_container(sc)
        return time.perf_counter() - t0
    if host == "fmpy-ssp":
        from fmpy.ssp.simulation import simulate_ssp

        from gptc_studies.interop import hosts

        with tempfile.TemporaryDirectory(prefix="gptc_bench_ssp_") as tmp:
            path = hosts.export_fmpy_ssp(sc, Path(tmp))
            pset = hosts.fmpy_ssp_parameter_set(path)
            t0 = time.perf_counter()
            r = simulate_ssp(str(path), start_time=sc.start, stop_time=sc.stop,
                             step_size=sc.step, parameter_set=pset)
            return {"time": time.perf_counter() - t0, "steps": len(r)}
    raise ValueError(host)


def main() -> None:
    from master import cli, progress

    parser = cli.parser(__doc__)
    parser.add_argument("--stop", type=float, default=10.0, metavar="SECONDS",
                        help="simulated time of each run, h = 1 ms (default: 10.0, i.e. 10000 "
                             "macro-steps)")
    parser.add_argument("--repeat", type=int, default=3, metavar="N",
                        help="runs of every host, interleaved; the fastest counts (default: 3)")
    parser.add_argument("--one", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(one(args.one, args.stop)))
        return
    steps = round(args.stop / 1e-3)
    runs = {}
    hosts_ = ("bare", "master", "master-jacobi", "libcosim", "container", "fmpy-container",
              "fmpy-ssp")
    bar = progress.bar(args.repeat * len(hosts_), "hosts", leave=False)
    for _ in range(args.repeat):
        for host in hosts_:
            bar.set_description(f"hosts: {host}")
            bar.update()
            out = subprocess.run([sys.executable, __file__, "--one", host, "--stop",
                                  str(args.stop)], capture_output=True, text=True)
            try:
                value = json.loads(out.stdout.strip().splitlines()[-1])
            except (IndexError, ValueError):
                print(f"{host}: failed: {out.stderr.strip().splitlines()[-1:]}")
                continue
            value = value if isinstance(value, dict) else {"time": value, "steps": steps}
            best = runs.setdefault(host, value)
            best["time"] = min(best["time"], value["time"])  # the fastest of the runs
    bar.close()
    bare = runs["bare"]["time"] / steps  # the FMUs' own cost per macro-step

    def overhead(host):
        return runs[host]["time"] / runs[host]["steps"] - bare

    print(f"{steps} macro-steps of 3 FMUs, h = 1 ms, fastest of {args.repeat} runs (containers: "
          f"time includes building them; fmpy-ssp: includes extracting the .ssp and its FMUs, "
          f"not exporting it)")
    for host, run in runs.items():
        extra = "" if host == "bare" else f"  overhead {overhead(host) * 1e6:7.1f} us/step"
        if run["steps"] != steps:
            extra += f" ({run['steps']} steps)"
        print(f"  {host:<16} {run['time']:7.3f} s{extra}")
    for host, ours in (("libcosim", "master"), ("fmpy-ssp", "master"),
                       ("container", "master"), ("fmpy-container", "master-jacobi")):
        if host in runs and ours in runs:
            print(f"  {host} overhead / {ours} overhead: {overhead(host) / overhead(ours):.2f}")

if __name__ == "__main__":
    main()
