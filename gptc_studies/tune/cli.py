"""The tuning aid (beyond the paper): controller parameters for actuator limits.

    gptc tune SCENARIO --limits delta=20deg [--initial-errors CH=LO:HI,...]
                          [--sample diagonal|corners] [--mismatch 0,1] [--space NAME=LO:HI,...]
                          [--objective settling|effort] [--budget 40] [--batch 4] [--seed 0]
                          [--workers N | --scheduler ADDRESS] [--output-dir DIR]
                          [--write-scenario PATH]

Finds T, alpha, p, q, mu, rho0 (rhoT) and the observer's T1, alpha1 that minimise the settling
time (or the effort) subject to: the envelope never reached, the limits respected (the commands
within them: saturation never acts), settling before T and the guarantee's sampling criterion,
worst case over a sample of the initial-error range and the stated mismatch.  optuna's
constrained multi-objective TPE proposes candidates, their runs go to the Dask cluster of
gptc sweep.  Writes DIR/trials.csv, trials.md, pareto.png, summary.json and the scenario
with the chosen parameters (DIR/tuned.json or --write-scenario; its FMU paths relative to the
folder it is written in), which master/run.py runs.  Every one of them is checked before the
cluster starts (not the scenario or an FMU, not one another, in a folder files can be created
in) and written atomically; one that cannot be written (a full disk) goes to a fallback file,
named.  The library is the package gptc_studies/tune/.

Exit status: 0 gains found (the scenario written), 1 no feasible candidate (the diagnosis says
which constraint makes it impossible and by how much) or a file not written where asked, 2
invalid input (one line per problem naming the option and the value, nothing run).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from master import cli, outputs, scenario
from master.errors import ProblemsError
from gptc_studies.sweep.cli import cluster_options
from gptc_studies.guarantee.runner import load_data
from gptc_studies.guarantee.channels import actuators, controllers, observers, plant_of, unfed
from gptc_studies.guarantee.limits import merge, parse_limits, scenario_limits

from . import output
from . import space as space_mod
from .cases import nominal_defaults, parse_mismatch, parse_ranges, sample
from .driver import RunsFailed, Setup, run
from .objective import choose, pareto



FILES = ("trials.csv", "trials.md", "pareto.png", "summary.json")


def build_setup(args, path: Path) -> tuple[Setup, dict, Path, dict, scenario.Scenario]:
    """(setup, original scenario dict, its FMU folder, the scenario's own parameters, the
    scenario) from the parsed options ``args`` and the scenario file ``path`` (absolute);
    raises ScenarioError, LimitsError, CasesError, SpaceError (ProblemsError, one line per
    problem)."""
    data, base = load_data(path)
    sc0 = scenario.from_dict(data, base=base, path=path)
    chans, obs = controllers(sc0), observers(sc0)
    if not chans or unfed(chans):
        raise scenario.ScenarioError(unfed(chans) or
                                     ["components: no component uses GPTController.fmu"])
    act = actuators(sc0, plant_of(sc0, chans))
    limits = merge(scenario_limits(data, act), parse_limits(args.limits, act, chans))
    ranges = parse_ranges(args.initial_errors, chans, data)
    cases = sample(ranges, parse_mismatch(args.mismatch), args.sample)
    own = {k: chans[0].params[k] for k in space_mod.CONTROLLER}
    if obs:
        own.update({k: obs[0].params[k] for k in space_mod.OBSERVER})
    max_e0 = max(max(abs(lo), abs(hi)) for lo, hi in ranges.values())
    dims = space_mod.default_space(own, max_e0)
    if not obs:
        dims = {k: v for k, v in dims.items() if k not in space_mod.OBSERVER}
    dims = space_mod.parse_space(args.space, dims)
    absolute = json.loads(json.dumps(data))
    for comp in absolute["components"].values():
        fmu = Path(comp["fmu"])
        comp["fmu"] = str(fmu if fmu.is_absolute() else (base / fmu).resolve())
    nominal = nominal_defaults(data, act.plant, sc0) if act.plant and act.servos else {}
    setup = Setup(absolute, base, path, [c.name for c in chans], [o.name for o in obs],
                  chans, act.plant, limits, cases, nominal, dims, args.tol, args.objective,
                  args.after, args.margin)
    return setup, data, base, own, sc0


def files(out: Path, target: Path) -> dict:
    """{label: path} of what a tuning run writes: the four files of OUT and the scenario.

    out: the output folder; target: the tuned scenario's file."""
    found = {f"--output-dir ({name})": out / name for name in FILES}
    found["--output-dir (tuned.json)" if target == out / "tuned.json"
          else "--write-scenario"] = target
    return found


def _check_numbers(args) -> list:
    problems = []
    if args.budget < 1:
        problems.append(f"--budget: expected a positive integer, got {args.budget}")
    if args.batch < 1:
        problems.append(f"--batch: expected a positive integer, got {args.batch}")
    if args.workers is not None and args.workers < 1:
        problems.append(f"--workers: expected a positive integer, got {args.workers}")
    if args.workers is not None and args.scheduler:
        problems.append("--workers: applies to the local cluster, not with --scheduler")
    if not (math.isfinite(args.tol) and args.tol > 0):
        problems.append(f"--tol: expected a finite number > 0, got {args.tol:g}")
    if not (math.isfinite(args.after) and 0 < args.after <= 100):
        problems.append(f"--after: expected seconds in (0, 100], got {args.after:g}")
    if not (math.isfinite(args.margin) and 0.0 <= args.margin < 1.0):
        problems.append(f"--margin: expected a fraction of the envelope in [0, 1), got "
                        f"{args.margin:g}")
    if not (math.isfinite(args.worker_timeout) and args.worker_timeout > 0):
        problems.append(f"--worker-timeout: expected a positive number of seconds, got "
                        f"{args.worker_timeout:g}")
    return problems


PARENTS = (cluster_options, cli.progress_options)


def add_arguments(parser) -> None:
    """The command line's arguments (see the module docstring), added to ``parser``."""
    parser.add_argument("scenario", type=Path, help="scenario JSON, .ssp or .ssd")
    parser.add_argument("--limits", help="NAME=VALUE[,...]: delta=15deg, dz=15deg, delta_rate=300deg/s,"
                   " wx=60deg/s, rate=.., u=.., u:CONTROLLER=.. (added to the scenario's "
                   "delta_max / delta_rate_max; default: those alone)")
    parser.add_argument("--initial-errors", metavar="CH=LO:HI,...", help="Delta1(0) range per "
                   "controller, chain units (default +-|Delta1(0)| of the scenario)")
    parser.add_argument("--sample", default="diagonal", help="diagonal (2 runs) or corners (2^k) of "
                   "the initial-error box (default %(default)s)")
    parser.add_argument("--mismatch", help="scales s of the true-vs-nominal plant deviation, e.g. "
                   "0,1 (default 1: the scenario's plant)")
    parser.add_argument("--space", help="NAME=LO:HI or NAME=VALUE (fix), comma-separated; names: "
                   + ", ".join(space_mod.NAMES) + " (default: the ranges of gptc_studies/tune/"
                   "space.py, rhoT fixed)")
    parser.add_argument("--objective", choices=("settling", "effort"), default="settling",
                   help="which objective picks the candidate (default %(default)s)")
    parser.add_argument("--budget", type=int, default=40, help="candidates (default %(default)s)")
    parser.add_argument("--batch", type=int, default=4, help="candidates per round (default "
                   "%(default)s; fixed, so the candidates do not depend on the worker count)")
    parser.add_argument("--seed", type=int, default=0,
                   help="seed of the optimiser's sampler (default %(default)s)")
    parser.add_argument("--workers", type=int, help="local cluster processes (default: one per core)")
    parser.add_argument("--tol", type=float, default=1e-6, help="settling tolerance on |Delta1| "
                   "(chain units, default %(default)g)")
    parser.add_argument("--after", type=float, default=0.5, help="s simulated after T (default "
                   "%(default)g)")
    parser.add_argument("--margin", type=float, default=0.1, help="fraction of the envelope a "
                   "candidate must keep free: max |Delta1|/rho <= 1 - margin (default "
                   "%(default)g)")
    parser.add_argument("--output-dir", type=Path, metavar="DIR", help="output folder (default out/tune/<scenario "
                   "stem>)")
    parser.add_argument("--write-scenario", type=Path, help="where to write the tuned scenario "
                   "(default OUT/tuned.json)")


def execute(args) -> int:
    """``gptc tune SCENARIO --limits ...``; exit 0 gains found (scenario written),
    1 no feasible candidate (the diagnosis says which constraint and by how much), 2 invalid
    input (one line per problem naming the option and the value).  args: the parsed arguments."""

    def fail(lines, code=2):
        return cli.fail(lines, args.scenario, code)

    problems = _check_numbers(args)
    if problems:
        return fail(problems)
    path = outputs.absolute(args.scenario)
    out = outputs.absolute(args.output_dir or Path("out") / "tune" / args.scenario.stem)
    target = outputs.absolute(args.write_scenario) or out / "tuned.json"
    try:
        setup, data, base, own, sc0 = build_setup(args, path)
        outputs.check(files(out, target), outputs.inputs_of(path, sc0),
                      folders={"--output-dir": out},
                      suffixes={"--output-dir (pareto.png)": ".png"})
    except ProblemsError as exc:
        return fail(exc.problems)
    client = None
    if args.scheduler:
        from gptc_studies.sweep.driver import connect

        client, problems = connect(args.scheduler, setup.data, args.worker_timeout)
        if problems:
            return fail(problems, code=1)
    print(f"tuning {args.scenario}: {len(setup.cases)} run(s) per candidate "
          f"({'; '.join(c.label() for c in setup.cases)}), limits: "
          f"{', '.join(f'{lim.name} <= {lim.display()}' for lim in setup.limits) or 'none'}; "
          f"space: {', '.join(d.describe() for d in setup.space.values())}", file=sys.stderr)
    try:
        res = run(setup, args.budget, args.batch, args.seed, client=client,
                  n_workers=args.workers, progress=not args.no_progress,
                  worker_timeout=args.worker_timeout, start_values=own)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except RunsFailed as exc:
        return fail([str(exc)[:600]], code=1)
    finally:
        if client is not None:
            from gptc_studies.sweep.driver import close_cluster

            close_cluster(client, None, args.worker_timeout)
    return report(args, setup, data, base, res, out, target)


def main(argv=None) -> int:
    """Command line: see the module docstring.  argv: the arguments (default:
    sys.argv[1:]).  Returns the exit status."""
    return cli.command_main(sys.modules[__name__], argv)


def report(args, setup: Setup, data: dict, base: Path, res, out: Path, target: Path) -> int:
    """Write the table, plot, summary and (if feasible) the scenario, each atomically
    (master.outputs.write_all); print them.  Returns the exit status.  Parameters: args, the
    options; setup; data, base: the original scenario and its FMU folder; res, the driver's
    outcome; out, the output folder; target, the tuned scenario's file."""
    evals = res.evaluations
    chosen = choose(evals, setup.objective)
    servos = any(lim.kind.startswith("deflection") for lim in setup.limits) or bool(
        setup.plant and setup.nominal)
    table = output.markdown(evals, chosen, setup.limits, servos)
    csv_path, md, png, js = (out / name for name in FILES)
    files = {csv_path: (lambda f: output.write_csv(evals, f), False),
             md: (lambda f: f.write(table), False),
             png: (lambda tmp: output.plot_pareto(
                 evals, chosen, setup.limits, tmp, servos,
                 title=f"tuning {args.scenario.name}: {len(evals)} candidates"), None)}
    summary = {"scenario": str(args.scenario), "candidates": len(evals), "runs": res.runs,
               "wall_s": res.wall_s, "workers": res.workers, "rounds": res.rounds,
               "batch": args.batch, "seed": args.seed,
               "feasible": sum(e.feasible for e in evals),
               "pareto": [e.number for e in pareto(evals)],
               "limits": {lim.name: lim.display() for lim in setup.limits},
               "cases": [c.label() for c in setup.cases],
               "chosen": None if chosen is None else {
                   "trial": chosen.number, "params": chosen.params, "settle_s": chosen.settle,
                   "effort": chosen.effort, "constraints": chosen.constraints}}
    print(table, end="")
    print(f"{len(evals)} candidates, {res.runs} runs in {res.wall_s:.1f} s on {res.workers} "
          f"worker(s) ({res.rounds} rounds of {args.batch})")
    code = 0
    if chosen is None:
        lines = output.diagnosis(evals, setup.limits)
        summary["diagnosis"] = lines
        for line in lines:
            print(f"- {line}")
        code = 1
    else:
        note = (f"tuned by gptc tune (trial {chosen.number} of {len(evals)}; limits "
                + (", ".join(f"{lim.name} <= {lim.display()}" for lim in setup.limits) or "none")
                + f"; worst case over {len(setup.cases)} runs)")
        tuned = output.tuned_scenario(data, base, chosen.params, setup.controllers,
                                      setup.observers, setup.plant, setup.limits, note)
        files[target] = (lambda tmp: Path(tmp).write_text(
            output.scenario_text(tuned, Path(tmp).parent)), None)
        summary["written"] = str(target)
        print("chosen: " + ", ".join(f"{k} = {v:.4g}" for k, v in chosen.params.items())
              + f"; settling {chosen.settle:.3f} s (worst case), effort "
              f"{chosen.effort * output.effort_unit(servos)[0]:.4g}")
    files[js] = (lambda f: f.write(json.dumps(summary, indent=1, default=str) + "\n"), False)
    written, failed = outputs.write_all(files)
    if target in written:
        print(f"wrote {target} (run it: python master/run.py {target})")
    return cli.wrote([p for p in written if p != target], failed, args.scenario) or code
