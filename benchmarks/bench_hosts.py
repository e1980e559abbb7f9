"""Master overhead per macro-step: our master against libcosim (libcosimpy) and fmpy simulating
an FMU container (fmu-manipulation-toolbox), on the same three FMUs and step, side by side:

    python benchmarks/bench_hosts.py [--stop 10]

The Sec. 4.1 loop (observer, controller, plant; all seven connections) from the zero state with
d = 0, so that every host (Jacobi ones included) runs the whole horizon; one recorded variable.
Each host runs in its own process.  "bare" is the three FMUs' fmi2DoStep calls alone, in a
Python loop through fmpy with no data exchange: the FMUs' own cost, the same in every host.
Overhead per macro-step = (host time - bare time) / steps.
"""

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "interop"))


def scenario_data(stop: float) -> dict:
    data = json.loads((ROOT / "scenarios" / "sec41_case_a.json").read_text())
    p = data["components"]["plant"]["parameters"]
    p.update(x1_0=0.0, x2_0=0.0, x3_0=0.0, d_sin_amp=0.0)
    data["components"]["observer"]["parameters"]["e_hat0"] = 0.0
    data["experiment"]["stop"] = stop
    data["record"] = ["plant.x1"]
    return data


def one(host: str, stop: float) -> float:
    from master import cosim, scenario

    sc = scenario.from_dict(scenario_data(stop), base=ROOT / "scenarios")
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
        sc.algorithm = "jacobi" if host == "master-jacobi" else "gauss-seidel"
        t0 = time.perf_counter()
        cosim.simulate(sc)
        return time.perf_counter() - t0
    if host == "libcosim":
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimSlave import CosimLocalSlave

        import hosts

        ex = CosimExecution.from_step_size(round(sc.step * 1e9))
        slaves, index = [], {}
        for name, comp in sc.components.items():
            slaves.append(CosimLocalSlave(str(comp.fmu), name))
            index[name] = ex.add_local_slave(slaves[-1])
        for name, comp in sc.components.items():
            for var, value in comp.parameters.items():
                v = hosts._typed(sc, name, var, value)
                (ex.integer_initial_value if isinstance(v, int) else ex.real_initial_value)(
                    index[name], hosts._vr(sc, name, var), v)
        for c1, v1, c2, v2 in sc.connections:
            ex.connect_real_variables(index[c1], hosts._vr(sc, c1, v1), index[c2],
                                      hosts._vr(sc, c2, v2))
        t0 = time.perf_counter()
        ex.step(sc.n_steps)
        return time.perf_counter() - t0
    if host == "container":
        import hosts

        t0 = time.perf_counter()
        hosts.run_container(sc, sequential=True)
        return time.perf_counter() - t0
    raise ValueError(host)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop", type=float, default=10.0)
    parser.add_argument("--one", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(one(args.one, args.stop)))
        sys.stdout.flush()
        from master.process import hard_exit

        hard_exit(0)
    steps = round(args.stop / 1e-3)
    times = {}
    for host in ("bare", "master", "master-jacobi", "libcosim", "container"):
        out = subprocess.run([sys.executable, __file__, "--one", host, "--stop", str(args.stop)],
                             capture_output=True, text=True)
        try:
            times[host] = json.loads(out.stdout.strip().splitlines()[-1])
        except (IndexError, ValueError):
            print(f"{host}: failed: {out.stderr.strip().splitlines()[-1:]}")
    bare = times.get("bare")
    print(f"{steps} macro-steps of 3 FMUs, h = 1 ms (container time includes building it)")
    for host, t in times.items():
        extra = "" if host == "bare" else f"  overhead {(t - bare) / steps * 1e6:7.1f} us/step"
        print(f"  {host:<14} {t:7.3f} s{extra}")
    if "libcosim" in times and "master" in times:
        ours = (times["master"] - bare)
        theirs = (times["libcosim"] - bare)
        print(f"  libcosim overhead / master overhead: {theirs / ours:.2f}")


if __name__ == "__main__":
    main()
