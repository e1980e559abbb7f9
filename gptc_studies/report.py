"""Write the measured figures into the documentation pages:  ``gptc report [SECTION ...] [--check]``

Every table of measured figures in the pages of docs/ (the MkDocs site) sits between two
markers,

    <!-- report:NAME -->
    ... (generated: do not edit by hand) ...
    <!-- /report:NAME -->

in exactly one page (gptc_studies/markers.py finds it), and is produced by the section NAME of
this module: it runs what it needs (co-simulations, comparisons, a benchmark) and returns the
Markdown.  This command replaces the text between the markers with a fresh computation (all
sections, or the ones named) and leaves the rest of each page as it is.

With --check it writes nothing: it compares every deterministic section with its page and
exits 1 when one differs, 0 when all agree; a timing section (speed) is measured and printed,
never compared (a timing differs from run to run).  tests/gptc_studies/test_report.py checks
that the pages equal a fresh computation of every cheap section.

Sections (name, page, cheap or not, what it runs; times on an idle core here):

    speed           speed.md          no     timing: benchmarks/bench_cosim_vs_monolithic.py
                                             (Sec. 4.1, best of 3), ~6 s
    sec41           sec41.md          yes    Sec. 4.1 cases (a) and (b): co-simulation +
                                             monolithic reference, ~5 s
    sec42           aircraft.md       yes    the aircraft of Sec. 4.2: co-simulation +
                                             monolithic reference, ~13 s
    comparison      comparison.md     yes    gptc compare on Sec. 4.1 case (a), ~6 s
    comparison_more comparison.md     no     gptc compare on case (b) and on the aircraft's
                                             first 6 s, ~25 s
    global_domain   global-domain.md  no     docs/global_domain.json as tables (the study
                                             itself: gptc global --domain, hours)
    sensitivity     sensitivity.md    no     gptc sensitivity (48 runs), ~15 s
    guarantee       guarantee.md      no     gptc guarantee on Sec. 4.1 (a), (b), 4.2 and four
                                             runs outside the conditions, ~20 s

"Cheap" means deterministic (no timings: the runs are bit-reproducible) and quick enough for the
test suite.  All sections: about 90 s here.  --figures also redraws the pages' images
(sec41_case_a.png, sec42_aircraft.png, compare_sec41_case_a.png, sensitivity_T.png in the
documentation folder) from the runs the sections made (~6 s more, the comparison's plot; 27 s
alone: --figures-only does only that).

Files: --output-dir must be a folder; every page is read before anything runs (a page that
is no regular UTF-8 file is named, exit 2), and the pages and images to be written are checked
then (writable, not folders); each is written atomically, one that cannot be written (a full
disk) into a fallback file, named (exit 1).

Adding a section: write a function that returns the Markdown (in its own module if it is long),
register it below with ``@section(NAME, cheap=..., summary=...)``, put the two markers into a
page of docs/ and run this command.
"""

from __future__ import annotations

import datetime
import functools
import json
import math
import os
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Optional


import numpy as np

from gptc_studies import markers
from master import cli, outputs, progress
from master.errors import ProblemsError, UsageError

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
DEG = 180.0 / math.pi


@dataclass(frozen=True)
class Section:
    """One generated block of the documentation pages.

    name: the marker name; render: returns the Markdown (without the markers); cheap: whether
    tests/gptc_studies/test_report.py recomputes it (deterministic and quick); summary: one line
    for --list; timing: whether it is a measurement of time (reported by --check, never
    compared)."""
    name: str
    render: Callable[[], str]
    cheap: bool
    summary: str
    timing: bool = False


SECTIONS: Dict[str, Section] = {}


def section(name: str, cheap: bool, summary: str, timing: bool = False):
    """Decorator registering a function () -> Markdown as the section ``name``.

    name: the marker name (letters, digits, _); cheap, timing: see :class:`Section`; summary:
    one line describing what it runs."""
    if not re.fullmatch(r"\w+", name):
        raise ValueError(f"section name {name!r}: letters, digits and _ only")

    def register(fn: Callable[[], str]) -> Callable[[], str]:
        if name in SECTIONS:
            raise ValueError(f"section {name!r} registered twice")
        SECTIONS[name] = Section(name, fn, cheap, summary, timing)
        return fn

    return register


def render(name: str) -> str:
    """A fresh computation of the section ``name`` (Markdown, no trailing newline)."""
    return SECTIONS[name].render().strip("\n")


def update(names: List[str], docs: Path = markers.DOCS, check: bool = False
           ) -> tuple[List[str], List[str]]:
    """Recompute the sections ``names`` and write them into their pages under ``docs``
    (atomically, only what changed; nothing with check=True, where a timing section is printed
    and not compared).  Returns the names whose text differed (timings excluded under check)
    and one line per page not written where asked (markers.write).  Before a run: KeyError for
    a block missing or repeated, ProblemsError for a page that cannot be read or written.

    names: section names; docs: the documentation folder; check: compare only."""
    pages = {name: markers.page_of(name, docs) for name in names}  # every block, before a run
    if not check:
        outputs.check({f"page {page.name}": page for page in sorted(set(pages.values()))}, [])
    fresh: Dict[str, str] = {}
    changed = []
    bar = progress.bar(len(names), "report", unit="section", leave=False)
    for name in names:
        bar.set_description(f"report: {name}")
        fresh[name] = render(name)
        old = markers.extract(markers.text_of(pages[name]), name)
        if check and SECTIONS[name].timing:
            progress.write(f"{name} ({pages[name].name}): a timing, reported, not compared; "
                           f"measured now:\n{fresh[name]}")
        else:
            if old != fresh[name]:
                changed.append(name)
            progress.write(f"{name} ({pages[name].name}): "
                           f"{'differs' if name in changed else 'unchanged'}")
        bar.update()
    bar.close()
    if check:
        return changed, []
    return changed, markers.write({name: fresh[name] for name in names}, docs)[1]
    return changed


# ---- formatting ---------------------------------------------------------------------------

def sci(x: float, digits: int = 2) -> str:
    """x in scientific notation with ``digits`` significant digits (6.8e-11; 0 as "0").

    x: the number; digits: significant digits (default 2)."""
    if x == 0:
        return "0"
    mantissa, exponent = f"{x:.{digits - 1}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def sig(x: float, digits: int = 3) -> str:
    """x with ``digits`` significant digits in positional notation (898, 97.4, 0.451, 1100).

    x: the number; digits: significant digits (default 3)."""
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    decimals = digits - 1 - int(math.floor(math.log10(abs(x))))
    if decimals <= 0:  # 1072 -> 1100 (2 digits)
        return f"{int(round(x, decimals))}"
    return f"{x:.{decimals}f}"


def _num(x: float) -> str:
    """x with at most two decimals, trailing zeros dropped (15, 16.42, 0)."""
    return f"{x:.2f}".rstrip("0").rstrip(".")


def _time(t: Optional[float]) -> str:
    return "never" if t is None else f"{t:.3f}"


# ---- shared runs --------------------------------------------------------------------------

def _load(name: str, **experiment):
    from master import scenario

    data = json.loads((SCENARIOS / f"{name}.json").read_text())
    data["experiment"].update(experiment)
    return scenario.from_dict(data, base=SCENARIOS, path=SCENARIOS / f"{name}.json")


@functools.lru_cache(maxsize=None)
def _run(name: str):
    """(scenario, co-simulation result) of the scenario file ``name`` as it is: run once per
    process, for the sections and the figures alike (the runs are deterministic)."""
    from master import cosim

    sc = _load(name)
    return sc, cosim.simulate(sc)


@functools.lru_cache(maxsize=None)
def _sensitivity_runs():
    """gptc sensitivity's 48 runs, once per process (the section and the figure)."""
    from gptc_studies import sensitivity as sens

    return sens.sweep()


def _start(sc, component: str, variable: str) -> float:
    return float(sc.components[component].start(variable))


def _envelope(sc, controller: str):
    from gptc.performance import PerformanceFunction

    return PerformanceFunction(*(_start(sc, controller, v) for v in ("rho0", "rhoT", "T")))


# ---- sections -----------------------------------------------------------------------------

@section("speed", cheap=False, timing=True,
         summary="timing: benchmarks/bench_cosim_vs_monolithic.py on Sec. 4.1 (a), best of 3, "
                 "~6 s")
def speed() -> str:
    """The benchmark paragraph of the Speed page: co-simulation against the monolithic loop,
    measured now by the benchmark script in a fresh process, with the machine and its load."""
    load = os.getloadavg()[0]
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" /
                                               "bench_cosim_vs_monolithic.py")],
                          capture_output=True, text=True, check=True)
    got = dict(re.findall(r"^\s+(co-simulation|monolithic|ratio)\s+([\d.]+)", proc.stdout, re.M))
    cpu = _cpu()
    text = (f"Benchmark (`benchmarks/bench_cosim_vs_monolithic.py`, Sec. 4.1 case (a), 10 000 "
            f"steps; {cpu}, {os.cpu_count()} cores, load average {load:.2f} at the start, "
            f"{datetime.date.today().isoformat()}; best of 3 side by side): co-simulation "
            f"{float(got['co-simulation']):.2f} s, monolithic loop "
            f"{float(got['monolithic']):.2f} s, ratio {float(got['ratio']):.2f}.  Timings move "
            f"by +-30 % on this shared machine: the spread of several runs is in the table above.")
    return _wrap(text)


def _cpu() -> str:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return "unknown CPU"
    m = re.search(r"^model name\s*:\s*(.+)$", text, re.M)
    return re.sub(r"\s+", " ", m.group(1)).strip() if m else "unknown CPU"


def chain_figures(name: str) -> dict:
    """The Sec. 4.1 figures of one case (co-simulation, Gauss-Seidel, as in the scenario file):
    max |x1|/rho, the last time |x1| >= rhoT, the residuals after T, max |u| and when, the
    observer error after T1 (against d and against the step average of d), and the largest
    difference to the monolithic reference loop.

    name: the scenario's file stem (sec41_case_a, sec41_case_b)."""
    from gptc_studies import monolithic

    sc, r = _run(name)
    mono = monolithic.run_chain_loop(sc)
    env = _envelope(sc, "controller")
    T, rhoT = env.T, _start(sc, "controller", "rhoT")
    T1 = _start(sc, "observer", "T1")
    t, x1 = r.column("time"), r.column("plant.x1")
    rho = np.array([env(ti) for ti in t])
    late = t >= T
    outside = np.nonzero(np.abs(x1) >= rhoT)[0]
    u = r.column("controller.u")
    k = int(np.argmax(np.abs(u)))
    d, d_hat = r.column("plant.d"), r.column("observer.d_hat")
    step_avg = np.full_like(d, np.nan)
    step_avg[2:] = (d[:-2] + d[1:-1]) / 2  # d over the step before the previous point
    after_T1 = t >= T1
    return {
        "x0": tuple(_start(sc, "plant", f"x{i}_0") for i in (1, 2, 3)),
        "T": T, "rhoT": rhoT, "T1": T1, "h": sc.step,
        "ratio": float(np.max(np.abs(x1) / rho)),
        "last_outside_rhoT": float(t[outside[-1]]) if outside.size else None,
        "residual": [float(np.max(np.abs(r.column(f"plant.x{i}")[late]))) for i in (1, 2, 3)],
        "max_u": float(abs(u[k])), "max_u_at": float(t[k]),
        "max_u_late": float(np.max(np.abs(u[late]))),
        "observer": float(np.max(np.abs(d - d_hat)[after_T1])),
        "observer_avg": float(np.max(np.abs(step_avg - d_hat)[after_T1])),
        "vs_monolithic": float(np.max(np.abs(mono.data - r.data))),
    }


@section("sec41", cheap=True,
         summary="Sec. 4.1 cases (a), (b): co-simulation and monolithic reference, ~5 s")
def sec41() -> str:
    """The Sec. 4.1 table: both cases, one column each."""
    a, b = chain_figures("sec41_case_a"), chain_figures("sec41_case_b")

    def x0(f):
        return ", ".join(f"{v:g}" for v in f["x0"])

    def cols(fn):
        return f"| {fn(a)} | {fn(b)} |"

    def same(f):
        return "bit-identical (max difference 0.0)" if f["vs_monolithic"] == 0.0 else \
            f"max difference {sci(f['vs_monolithic'])}"

    rows = [
        f"| | case (a) x(0) = ({x0(a)}), d = sin t | case (b) x(0) = ({x0(b)}), d = cos t |",
        "|---|---|---|",
        "| max \\|x1\\| / rho(t) over the run " + cols(lambda f: sig(f["ratio"])),
        f"| last time \\|x1\\| >= rhoT = {a['rhoT']:g} "
        + cols(lambda f: "never" if f["last_outside_rhoT"] is None
               else f"{f['last_outside_rhoT']:.3f} s"),
        f"| max \\|x1\\|, \\|x2\\|, \\|x3\\| for t >= T = {a['T']:g} s "
        + cols(lambda f: ", ".join(sci(v) for v in f["residual"])),
        "| max \\|u\\| (at t) / for t >= T "
        + cols(lambda f: f"{sig(f['max_u'])} (t = {f['max_u_at']:g} s) / "
                         f"{sig(f['max_u_late'])}"),
        f"| max \\|d - d_hat\\| for t >= T1 = {a['T1']:g} s "
        + cols(lambda f: sci(f["observer"], 3)),
        "| same, against the step average of d " + cols(lambda f: sci(f["observer_avg"])),
        "| co-simulation vs monolithic reference " + cols(same),
    ]
    return "\n".join(rows)


def aircraft_figures() -> dict:
    """The Sec. 4.2 figures per channel (co-simulation, Gauss-Seidel): command and initial
    attitude, max |error|/rho(t), the residual after T, the observer error after T1 against
    the true lumped disturbance, the largest body rates, deflections and deflection commands,
    and the largest difference to the monolithic reference."""
    from gptc_studies import monolithic
    from gptc_studies.plotting import lumped_disturbance

    sc, r = _run("sec42_aircraft")
    mono = monolithic.run_aircraft_loop(sc)
    t = r.column("time")
    env = _envelope(sc, "ctl_alpha")
    rho = np.array([env(ti) for ti in t])
    T1 = _start(sc, "obs_alpha", "T1")
    out = {"T": env.T, "T1": T1, "vs_monolithic": float(np.max(np.abs(mono.data - r.data))),
           "channels": {}}
    for ch, rate, servo in (("alpha", "wx", "dx"), ("beta", "wy", "dy"), ("bank", "wz", "dz")):
        command = _start(sc, f"ctl_{ch}", "x1d") * DEG
        err = r.column(f"plant.{ch}") * DEG - command
        d = lumped_disturbance(r, ch, lag=int(_start(sc, f"ctl_{ch}", "delay_steps")))
        out["channels"][ch] = {
            "command": command, "initial": _start(sc, "plant", f"{ch}_0") * DEG,
            "ratio": float(np.max(np.abs(err) / rho)),
            "residual": float(np.max(np.abs(err[t >= env.T]))),
            "observer": float(np.max(np.abs(d - r.column(f"obs_{ch}.d_hat"))[t >= T1])),
            "rate": (rate, float(np.max(np.abs(r.column(f"plant.{rate}")))) * DEG),
            "servo": (servo, float(np.max(np.abs(r.column(f"plant.{servo}")))) * DEG,
                      float(np.max(np.abs(r.column(f"fl.{servo}_c")))) * DEG),
        }
    return out


@section("sec42", cheap=True,
         summary="Sec. 4.2 aircraft: co-simulation and monolithic reference, ~13 s")
def sec42() -> str:
    """The Sec. 4.2 table: one column per channel."""
    f = aircraft_figures()
    chs = f["channels"]

    def row(label, fn):
        return f"| {label} | " + " | ".join(fn(chs[c]) for c in ("alpha", "beta", "bank")) + " |"

    same = "bit-identical" if f["vs_monolithic"] == 0.0 else \
        f"max difference {sci(f['vs_monolithic'])}"
    return "\n".join([
        "| | alpha | beta | bank |", "|---|---|---|---|",
        row("command / initial", lambda c: f"{_num(c['command'])} / {_num(c['initial'])} deg"),
        row("max \\|error\\| / rho(t)", lambda c: sig(c["ratio"], 2) if c["ratio"] > 1e-2
            else sci(c["ratio"])),
        row(f"max \\|error\\| for t >= T = {f['T']:g} s", lambda c: f"{sci(c['residual'])} deg"),
        row(f"max \\|d - d_hat\\| for t >= T1 = {f['T1']:g} s (true lumped d from the plant's "
            "truth outputs)", lambda c: f"{sig(c['observer'], 2)} deg/s^3"),
        row("max body rate", lambda c: f"{c['rate'][0]} {c['rate'][1]:.1f} deg/s"),
        row("max deflection (max command)",
            lambda c: f"{c['servo'][0]} {c['servo'][1]:.1f} ({c['servo'][2]:.1f}) deg"),
        f"| co-simulation vs monolithic reference | {same} | | |",
    ])


def _compare(name: str, stop: Optional[float] = None) -> List[dict]:
    """gptc_studies.compare's rows for a scenario (its horizon cut to ``stop`` if given), computed in
    a temporary folder (the tables and plot it writes are discarded)."""
    from gptc_studies import compare

    data = json.loads((SCENARIOS / f"{name}.json").read_text())
    if stop is not None:
        data["experiment"]["stop"] = stop
    for comp in data["components"].values():  # absolute FMU paths: the copy lives elsewhere
        comp["fmu"] = str((SCENARIOS / comp["fmu"]).resolve())
    with tempfile.TemporaryDirectory(prefix="gptc_report_") as tmp:
        path = Path(tmp) / f"{name}.json"
        path.write_text(json.dumps(data))
        return compare.compare(path, Path(tmp) / "out")[0]


@section("comparison", cheap=True,
         summary="gptc compare on Sec. 4.1 case (a): three controllers, ~6 s")
def comparison() -> str:
    """The comparison table of Sec. 4.1 case (a): one row per controller."""
    rows = _compare("sec41_case_a")
    lines = ["| controller | into rhoT for good | below 1e-3 | below 1e-6 | envelope left at | "
             "max \\|Delta1\\| after T | max \\|u\\| | TV of u after T | IAE |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['controller']} | {_time(r['t_in_rhoT'])} | "
                     f"{_time(r['t_below_1e3'])} | {_time(r['t_below_1e6'])} | "
                     f"{_time(r['envelope_left_at'])} | {sci(r['residual_after_T'])} | "
                     f"{sig(r['max_abs_u'])} | {sig(r['tv_u_after_T'])} | "
                     f"{r['iae']:.3f} |")
    return "\n".join(lines)


@section("comparison_more", cheap=False,
         summary="gptc compare on Sec. 4.1 case (b) and the aircraft's first 6 s, ~25 s")
def comparison_more() -> str:
    """The paragraph after the comparison table: case (b) and the aircraft per channel."""
    b = {r["controller"]: r for r in _compare("sec41_case_b")}
    gpt, faptc, natcc = (b[k] for k in ("GPT (proposed)", "FAPTC", "NATCC"))
    below = "never below 1e-6" if faptc["t_below_1e6"] is None else \
        f"below 1e-6 only from {faptc['t_below_1e6']:.2f} s"
    natcc_env = "never leaves the envelope" if natcc["envelope_left_at"] is None else \
        f"leaves the envelope at {natcc['envelope_left_at']:.3f} s"
    text = (f"Case (b): GPT {sci(gpt['residual_after_T'])} after T, FAPTC "
            f"{sci(faptc['residual_after_T'])} ({below}), NATCC {natcc_env}; max |u| "
            f"{sig(gpt['max_abs_u'])} / {sig(faptc['max_abs_u'])} / {sig(natcc['max_abs_u'])}.")
    rows = _compare("sec42_aircraft", stop=6.0)
    by = {(r["controller"], r["channel"]): r for r in rows}
    chs = ("ctl_alpha", "ctl_beta", "ctl_bank")

    def per(ctrl, key, fmt):
        return " / ".join(fmt(by[(ctrl, c)][key]) for c in chs)

    ratios = " / ".join(sig(by[("FAPTC", c)]["residual_after_T"]
                            / by[("GPT (proposed)", c)]["residual_after_T"], 2) for c in chs)
    left = [f"{c[4:]} ({by[('NATCC', c)]['envelope_left_at']:.2f} s)" for c in chs
            if by[("NATCC", c)]["envelope_left_at"] is not None]
    natcc_air = ("leaves the envelope in " + " and ".join(left)) if left else \
        "never leaves the envelope"
    text += (f"  Aircraft (first 6 s of `sec42_aircraft`, per channel alpha / beta / bank, deg): "
             f"residual after T GPT {per('GPT (proposed)', 'residual_after_T', sci)}, FAPTC "
             f"{per('FAPTC', 'residual_after_T', sci)} (ratios {ratios}); NATCC {natcc_air}; "
             f"max |u| (deg/s^3) GPT {per('GPT (proposed)', 'max_abs_u', sig)}, "
             f"FAPTC {per('FAPTC', 'max_abs_u', sig)}, NATCC {per('NATCC', 'max_abs_u', sig)}.")
    return _wrap(text)


def _wrap(text: str, width: int = 100) -> str:
    import textwrap

    return textwrap.fill(text, width, break_long_words=False, break_on_hyphens=False)


@section("sensitivity", cheap=False,
         summary="gptc sensitivity: 48 runs of Sec. 4.1 (a), T in 1, 2, 3, 5 s, ~15 s")
def sensitivity() -> str:
    """The table of the settling time against T (gptc sensitivity)."""
    from gptc_studies import sensitivity as sens

    return sens.table(_sensitivity_runs())


@section("global_domain", cheap=False,
         summary="docs/global_domain.json as tables (the study itself: gptc global "
                 "--domain, ~1.5 h)")
def global_domain() -> str:
    """The domain of the global claim, from the boundaries the study wrote (gptc_studies/domain)."""
    from gptc_studies.domain import tables as domain_tables

    return domain_tables.docs_markdown(ROOT / "docs" / "global_domain.json")


@section("guarantee", cheap=False,
         summary="gptc guarantee on Sec. 4.1 (a), (b), 4.2 and four runs outside the "
                 "conditions, ~20 s")
def guarantee() -> str:
    """The guarantee report's tables (gptc_studies/guarantee/paper_runs.py)."""
    from gptc_studies.guarantee.paper_runs import docs_section

    return docs_section(ROOT / "docs" / "global_domain.json")


# ---- figures ------------------------------------------------------------------------------

FIGURES = ("sec41_case_a.png", "sec42_aircraft.png", "compare_sec41_case_a.png",
           "sensitivity_T.png")


def figures(docs: Path = ROOT / "docs") -> tuple[List[Path], List[str]]:
    """Redraw the pages' images (:data:`FIGURES`) from fresh runs into ``docs``, each
    atomically (master.outputs.write_all).  Returns the files written and one line per image
    not written where asked.

    docs: the folder of the images (default: docs/ of the project)."""
    from gptc_studies import compare, plotting

    a, ra = _run("sec41_case_a")
    air, rair = _run("sec42_aircraft")
    commands = {ch: _start(air, f"ctl_{ch}", "x1d") for ch in ("alpha", "beta", "bank")}
    files = {
        docs / FIGURES[0]: (lambda tmp: plotting.plot_chain_loop(
            ra, tmp, _envelope(a, "controller"), title=a.description,
            T1=_start(a, "observer", "T1")), None),
        docs / FIGURES[1]: (lambda tmp: plotting.plot_aircraft_loop(
            rair, tmp, _envelope(air, "ctl_alpha"), commands, title=air.description,
            T1=_start(air, "obs_alpha", "T1")), None),
        docs / FIGURES[3]: (lambda tmp: plotting.plot_sensitivity(_sensitivity_runs(), tmp),
                            None)}
    with tempfile.TemporaryDirectory(prefix="gptc_report_") as tmp:
        compare.compare(SCENARIOS / "sec41_case_a.json", Path(tmp))
        overlay = (Path(tmp) / "overlay.png").read_bytes()
    files[docs / FIGURES[2]] = (lambda f: f.write(overlay), True)
    return outputs.write_all(dict(sorted(files.items())))


def add_arguments(parser) -> None:
    """The command line's arguments (see the module docstring), added to ``parser``."""
    parser.add_argument("sections", nargs="*", metavar="SECTION",
                        help=f"sections to recompute, of {', '.join(SECTIONS)} (default: all)")
    parser.add_argument("--cheap", action="store_true",
                        help="only the cheap sections (default: off, all sections)")
    parser.add_argument("--check", action="store_true",
                        help="write nothing; exit 1 if a deterministic section differs from "
                             "its page, report the timings without comparing them (default: "
                             "off, the pages are updated)")
    parser.add_argument("--figures", action="store_true",
                        help="also redraw the pages' images in the documentation folder "
                             "(default: off)")
    parser.add_argument("--figures-only", action="store_true",
                        help="only redraw the images, no tables (default: off)")
    parser.add_argument("--output-dir", type=Path, default=markers.DOCS, metavar="DIR",
                        help="the documentation folder whose pages hold the markers (default: "
                             "docs/ of the project)")
    parser.add_argument("--list", action="store_true",
                        help="list the sections and their pages, and exit (default: off)")


def execute(args) -> int:
    """Command line: see the module docstring.  args: the parsed arguments."""
    docs = outputs.absolute(args.output_dir)
    if not docs.is_dir():
        return cli.fail([f"--output-dir: {args.output_dir} is not a folder" if docs.exists()
                         else f"--output-dir: {args.output_dir}: no such folder"])
    unknown = [n for n in args.sections if n not in SECTIONS]
    if unknown:
        raise UsageError(f"unknown section(s) {', '.join(unknown)}; known: {', '.join(SECTIONS)}")
    try:
        if args.list:
            return _list(docs)
        if (args.figures and not args.check) or args.figures_only:
            outputs.check({f"--figures ({name})": docs / name for name in FIGURES}, [],
                          suffixes={f"--figures ({name})": ".png" for name in FIGURES})
        if args.figures_only:
            return cli.wrote(*figures(docs))
        names = args.sections or [n for n, s in SECTIONS.items() if s.cheap or not args.cheap]
        changed, failed = update(names, docs, check=args.check)
    except ProblemsError as exc:
        return cli.fail(exc.problems)
    except KeyError as exc:
        return cli.fail([exc.args[0]])
    if args.check:
        compared = [n for n in names if not SECTIONS[n].timing]
        print(f"{args.output_dir}: {len(changed)} of {len(compared)} deterministic section(s) "
              f"differ" + (f": {', '.join(changed)}" if changed else "")
              + (f"; {len(names) - len(compared)} timing(s) reported, not compared"
                 if len(compared) < len(names) else ""))
        return 1 if changed else 0
    print(f"{args.output_dir}: {len(changed)} of {len(names)} section(s) updated"
          + (f": {', '.join(changed)}" if changed else ""))
    code = cli.fail(failed, code=1) if failed else 0
    if args.figures:
        code = cli.wrote(*figures(docs)) or code
    return code


def _list(docs: Path) -> int:
    """--list: every section with its page under ``docs`` (ProblemsError: a page unreadable)."""
    for s in SECTIONS.values():
        try:
            page = markers.page_of(s.name, docs).name
        except KeyError:
            page = "(no page)"
        print(f"{s.name:<16} {page:<17} {'cheap' if s.cheap else '     '}  {s.summary}")
    return 0


def main(argv=None) -> int:
    """Command line: see the module docstring.  argv: the arguments (default:
    sys.argv[1:]).  Returns the exit status."""
    return cli.command_main(sys.modules[__name__], argv)

