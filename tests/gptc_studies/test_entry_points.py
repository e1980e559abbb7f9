"""Every study entry point keeps the output promises of ``gptc run`` (master/outputs.py).

One parametrized test per entry point (``gptc compare``, ``sensitivity``, ``global``,
``guarantee``, ``tune``, ``report``, ``run``) runs each hostile case through ``gptc``'s
``main(argv)`` in this process and checks: the exit status (2 invalid input, nothing run; 1 a
failed run or a file not written where asked; 0 done); the first ``error:`` line names the
option or field and the value (and how many such lines there are); no traceback, no logging
error; every file that existed before (the inputs, the FMUs, a file in the way) is byte for byte
as it was.  The cases: missing, garbage, directory and wrong-type inputs; scenarios that are not
the loop a study needs; outputs that are an input (the scenario, an FMU, a study file), another
output, a directory, under a file or in a folder nothing can be created in; a full disk (the
writes of the output folder raise ENOSPC, simulated in master.outputs.atomic_write: the file
goes to a fallback file in the current folder, named), ``--log`` on a full disk (/dev/full); an
FMU that changes the current folder during the run (simulated: cosim.simulate calls os.chdir
first), after which relative outputs still land where they were checked.  Runs are 0.02 s of
Sec. 4.1 (a); the studies' grids are cut to one point where a case runs them, tune's cluster
is replaced by its outcome (one feasible candidate), and where a full-disk case is about where
a plot goes, not about the plot, it is drawn as a small file.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional, Tuple

import pytest

from gptc_studies import cli as gptc
from master import cosim, outputs

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
FULL = errno.ENOSPC


@pytest.fixture(scope="module")
def fmus(built_fmus, tmp_path_factory):
    """A copy of the built FMUs (a case may aim an output at one: the build stays safe)."""
    folder = tmp_path_factory.mktemp("fmus")
    for fmu in built_fmus.glob("*.fmu"):
        shutil.copy2(fmu, folder / fmu.name)
    return folder


@dataclass
class Ctx:
    """A case's folder (``tmp``, also the current folder), the FMU copies and monkeypatch."""

    tmp: Path
    fmus: Path
    mp: pytest.MonkeyPatch

    def scenario(self, name: str = "s.json", src: str = "sec41_case_a", stop: float = 0.02,
                 edit: Optional[Callable[[dict], None]] = None, fmus: Optional[Path] = None
                 ) -> Path:
        """A scenario file (FMU paths absolute, to ``fmus``: default the copies)."""
        data = json.loads((SCENARIOS / f"{src}.json").read_text())
        for comp in data["components"].values():
            comp["fmu"] = str((fmus or self.fmus) / Path(comp["fmu"]).name)
        data["experiment"]["stop"] = stop
        if edit:
            edit(data)
        path = self.tmp / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(data, indent=1))
        return path

    def file(self, name: str, text: str = "a file, not a folder\n") -> Path:
        path = self.tmp / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        return path

    def full_disk(self, under: Path) -> list:
        """Every write into ``under`` fails with ENOSPC; the fallback (the current folder)
        works.  Returns no arguments (for the argv of a case)."""
        original = outputs.atomic_write
        under = Path(under).resolve()

        def write(path, *args, **kwargs):
            if under in Path(path).resolve().parents:
                raise OSError(FULL, os.strerror(FULL))
            return original(path, *args, **kwargs)
        self.mp.setattr(outputs, "atomic_write", write)
        return []

    def chdir_during(self, module, name: str) -> list:
        """``module.name`` (a run) first changes the current folder (to ``elsewhere``), as an
        FMU in the process may.  Returns no arguments (for the argv of a case)."""
        away = self.tmp / "elsewhere"
        away.mkdir(exist_ok=True)
        original = getattr(module, name)

        def run(*args, **kwargs):
            os.chdir(away)
            return original(*args, **kwargs)
        self.mp.setattr(module, name, run)
        return []


@dataclass
class Case:
    """argv (built in the case's folder), the exit status, the words of the first error line,
    the number of error lines, more checks afterwards."""

    argv: Callable[[Ctx], list]
    code: int
    words: Tuple[str, ...] = ()
    lines: int = 1
    then: Optional[Callable[[Ctx], None]] = None


def _digests(*folders: Path) -> dict:
    out = {}
    for folder in folders:
        for path in folder.rglob("*"):
            if path.is_file() and not path.is_symlink():
                out[path] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def check(command: str, case: Case, tmp_path: Path, fmus: Path, monkeypatch, capsys) -> Ctx:
    """Run the case (module docstring) and check what every case promises."""
    ctx = Ctx(tmp_path, fmus, monkeypatch)
    monkeypatch.chdir(tmp_path)
    argv = [command] + [str(a) for a in case.argv(ctx)]
    before = _digests(tmp_path, fmus)
    try:
        code = gptc.main(argv)
    except SystemExit as exc:  # argparse's usage error
        code = exc.code
    captured = capsys.readouterr()
    text = captured.err + captured.out
    assert "Traceback" not in text and "Logging error" not in text, text[-3000:]
    errors = [line for line in captured.err.splitlines() if "error: " in line]
    assert code == case.code, captured.err[-3000:]
    assert len(errors) == (case.lines if case.code else 0), errors
    if case.words:
        for word in case.words:
            assert str(word) in errors[0], (word, errors[0])
    after = _digests(tmp_path, fmus)
    changed = [str(p) for p, digest in before.items() if after.get(p) != digest]
    assert not changed, changed
    if case.then:
        case.then(ctx)
    return ctx


def _fallback(ctx: Ctx, name: str, lines: int = 1) -> None:
    """The file ``name`` went to one fallback file in the current folder, as said."""
    found = sorted(ctx.tmp.glob(f"gptc_{Path(name).stem}_*{Path(name).suffix}"))
    assert len(found) == lines, found
    assert found[0].stat().st_size > 0


def _stub(ctx: Ctx, module: str, name: str, at: int = 1) -> list:
    """The plot ``module.name`` (its file the argument ``at``) writes a small file instead:
    where a case is about the file, not about matplotlib's second of drawing."""
    import importlib

    ctx.mp.setattr(importlib.import_module(module), name,
                   lambda *args, **kwargs: Path(args[at]).write_bytes(b"png"))
    return []


def _written(*names: str) -> Callable[[Ctx], None]:
    def then(ctx: Ctx) -> None:
        for name in names:
            assert (ctx.tmp / name).is_file(), name
        away = ctx.tmp / "elsewhere"
        assert not away.exists() or not any(away.iterdir())
    return then


def _fields(**edits) -> Callable[[dict], None]:
    def edit(data):
        for where, value in edits.items():
            node, *path = where.split("__")
            obj = data[node]
            for key in path[:-1]:
                obj = obj[key]
            obj[path[-1]] = value
    return edit


def _drop_controllers(data):
    data["components"] = {k: v for k, v in data["components"].items()
                          if "Controller" not in v["fmu"] and "Observer" not in v["fmu"]}
    data["connections"] = [c for c in data["connections"]
                           if all(x.split(".")[0] in data["components"] for x in c)]
    data["record"] = [r for r in data.get("record", []) if r.split(".")[0] in data["components"]]
    data.pop("order", None)


def _scenario_cases(first: str) -> dict:
    """The cases of every study that reads a scenario and writes a folder: the scenario
    missing or not JSON; the output folder a file or in /proc; its file ``first`` the
    scenario."""
    return {
        "scenario missing": Case(lambda c: ["nothere.json"], 2,
                                 ("scenario: cannot read", "nothere.json", "No such file")),
        "scenario not JSON": Case(lambda c: [c.file("bad.json", "{oops")], 2,
                                  ("bad.json", "scenario: not valid JSON")),
        "output folder is a file": Case(lambda c: [c.scenario(), "--output-dir", c.file("o")],
                                        2, ("--output-dir:", "/o is not a folder")),
        "output folder in /proc": Case(lambda c: [c.scenario(), "--output-dir", "/proc/gptc"],
                                       2, ("--output-dir: cannot create files in /proc",)),
        f"{first} is the scenario": Case(
            lambda c: [c.scenario(f"o/{first}"), "--output-dir", "o"], 2,
            (f"--output-dir ({first}):", f"o/{first} is the scenario, an input of the run")),
    }


# -- gptc compare ------------------------------------------------------------------------------

def _no_baselines(ctx: Ctx) -> Path:
    only = ctx.tmp / "only_gpt"
    only.mkdir()
    for name in ("ChainPlant.fmu", "PTObserver.fmu", "GPTController.fmu"):
        shutil.copy2(ctx.fmus / name, only / name)
    return ctx.scenario(fmus=only)


COMPARE = {
    **_scenario_cases("metrics.csv"),
    "scenario a directory": Case(lambda c: [c.tmp], 2, ("scenario:", "is a directory")),
    "a parameter of the wrong type": Case(
        lambda c: [c.scenario(edit=_fields(components__controller__parameters__T="3"))], 2,
        ("components.controller.parameters.T", "'3'")),
    "no GPTController.fmu": Case(lambda c: [c.scenario(edit=_drop_controllers)], 2,
                                 ("components: no component uses GPTController.fmu",)),
    "no baseline FMU next to it": Case(lambda c: ["--output-dir", "o", _no_baselines(c)], 2,
                                       ("components.controller.fmu: the baseline FMU",
                                        "FAPTCController.fmu", "does not exist")),
    "output folder under a file": Case(
        lambda c: [c.scenario(), "--output-dir", c.file("o") / "sub"], 2,
        ("--output-dir:", "/o is not a folder")),
    "overlay.png is a directory": Case(
        lambda c: [c.scenario(), "--output-dir", c.file("o/overlay.png/x").parent.parent], 2,
        ("--output-dir (overlay.png):", "o/overlay.png is a directory")),
    "a full disk": Case(lambda c: [c.scenario(), "--output-dir", "o"] + c.full_disk(c.tmp / "o")
                        + _stub(c, "gptc_studies.plotting", "plot_comparison", 2), 1,
                        ("cannot write", "o/metrics.csv: No space left on device; kept in",
                         "gptc_metrics_"), lines=3,
                        then=lambda c: [_fallback(c, n) for n in ("metrics.csv", "overlay.png")]),
    "an FMU changes the current folder": Case(
        lambda c: [c.scenario(), "--output-dir", "o"] + c.chdir_during(cosim, "simulate"),
        0, then=_written("o/metrics.csv", "o/metrics.md", "o/overlay.png")),
}


@pytest.mark.parametrize("case", COMPARE)
def test_compare(case, tmp_path, fmus, monkeypatch, capsys):
    check("compare", COMPARE[case], tmp_path, fmus, monkeypatch, capsys)


# -- gptc sensitivity (its grid cut to one run of 0.6 s) -----------------------------------------

def _one_run(ctx: Ctx) -> None:
    from gptc_studies import sensitivity

    ctx.mp.setattr(sensitivity, "T_VALUES", (0.1,))
    ctx.mp.setattr(sensitivity, "GRID", [(2.0, 1.0)])


def _unwired(data):
    data["connections"] = [c for c in data["connections"] if c != ["observer.d_hat",
                                                                     "controller.d_hat"]]


def _sensitivity_chdir(ctx: Ctx) -> list:
    from gptc_studies import monolithic

    return ctx.chdir_during(monolithic, "run_chain_loop")


SENSITIVITY = {
    **_scenario_cases("sensitivity.csv"),
    "scenario a JSON array": Case(lambda c: [c.file("a.json", "[1, 2]")], 2,
                                  ("scenario: expected an object, got [1, 2]",)),
    "parameters of the wrong type": Case(
        lambda c: [c.scenario(edit=_fields(components__plant__parameters=[1]))], 2,
        ("components.plant.parameters", "[1]")),
    "no controller": Case(lambda c: [c.scenario(edit=_drop_controllers)], 2,
                          ("components: no component 'observer'",), lines=2),
    "the aircraft": Case(lambda c: [c.scenario(src="sec42_aircraft")], 2,
                         ("components: no component 'observer'",), lines=2),
    "not the loop of the reference": Case(lambda c: [c.scenario(edit=_unwired)], 2,
                                          ("scenario: the scenario is not the loop",)),
    "a variant's step does not divide its horizon": Case(
        lambda c: [c.scenario(stop=0.07, edit=_fields(experiment__step=0.007))], 2,
        ("experiment.step: 0.007 does not divide the horizon",)),
    "a full disk": Case(lambda c: [c.scenario(), "--output-dir", "o"] + c.full_disk(c.tmp / "o"),
                        1, ("cannot write", "o/sensitivity.csv: No space left on device; kept "
                            "in"), lines=3,
                        then=lambda c: _fallback(c, "sensitivity.md")),
    "an FMU changes the current folder": Case(
        lambda c: [c.scenario(), "--output-dir", "o"] + _sensitivity_chdir(c), 0,
        then=_written("o/sensitivity.csv", "o/sensitivity.md", "o/sensitivity.png")),
}


@pytest.mark.parametrize("case", SENSITIVITY)
def test_sensitivity(case, tmp_path, fmus, monkeypatch, capsys):
    _one_run(Ctx(tmp_path, fmus, monkeypatch))
    check("sensitivity", SENSITIVITY[case], tmp_path, fmus, monkeypatch, capsys)


# -- gptc global (the comparison cut to one perturbation; --domain from given rows) ------------

ROWS = {"meta": {}, "rows": [
    {"task": "prefix", "plant": "chain", "h": 0.001, "eps": 1e-6, "status": "ok",
     "residual": 1e-8},
    {"task": "run", "plant": "chain", "h": 0.001, "eps": 1e-6, "kind": "kick x1", "size": 0.02,
     "timing": "step", "status": "ok", "outcome": "ok", "reconvergence": 1.2}]}


def _rows(ctx: Ctx, name: str = "rows.json", edit=None) -> Path:
    data = json.loads(json.dumps(ROWS))
    if edit:
        edit(data)
    return ctx.file(name, json.dumps(data))


def _fast_comparison(ctx: Ctx) -> None:
    from gptc_studies import global_study

    ctx.mp.setattr(global_study, "PERTURBATIONS", [("kick x1", {"kick_x1": 0.05})])


def _short_T(data):
    data["components"]["controller"]["parameters"]["T"] = 0.01


def _project(ctx: Ctx) -> Path:
    """A project folder whose fmus/ holds the FMUs the domain study copies (two of them)."""
    from gptc_studies.domain import study

    fmus = ctx.tmp / "proj" / "fmus"
    fmus.mkdir(parents=True)
    for name in ("ChainPlant.fmu", "PTObserver.fmu"):
        shutil.copy2(ctx.fmus / name, fmus / name)
    ctx.mp.setattr(study, "source_fmus", lambda: sorted(fmus.glob("*.fmu")))
    return fmus.parent




GLOBAL = {
    **_scenario_cases("global.csv"),
    "a stop of the wrong type": Case(lambda c: [c.scenario(edit=_fields(experiment__stop="1"))],
                                     2, ("experiment.stop", "'1'")),
    "no controller": Case(lambda c: [c.scenario(edit=_drop_controllers)], 2,
                          ("components: no component 'controller'",)),
    "the aircraft": Case(lambda c: [c.scenario(src="sec42_aircraft")], 2,
                         ("components: no component 'controller'",)),
    "--t0 not a number": Case(lambda c: [c.scenario(), "--t0", "nan"], 2,
                              ("--t0:", "T = 3 s, got nan")),
    "--t0 before T": Case(lambda c: [c.scenario(), "--t0", "1"], 2, ("--t0:", "got 1")),
    "a full disk": Case(lambda c: [c.scenario(edit=_short_T), "--t0", "0.02", "--output-dir",
                                   "o"] + c.full_disk(c.tmp / "o"), 1,
                        ("cannot write", "o/global.csv: No space left on device; kept in"),
                        lines=2, then=lambda c: _fallback(c, "global.md")),
    "an FMU changes the current folder": Case(
        lambda c: [c.scenario(edit=_short_T), "--t0", "0.02", "--output-dir", "o"]
        + c.chdir_during(cosim, "simulate"), 0, then=_written("o/global.csv", "o/global.md")),
    "--report-only missing": Case(lambda c: ["--domain", "--report-only", "nothere.json"], 2,
                                  ("--report-only: nothere.json: cannot read",)),
    "--report-only not JSON": Case(lambda c: ["--domain", "--report-only",
                                              c.file("r.json", "{oops")], 2,
                                   ("--report-only:", "r.json: not valid JSON")),
    "--report-only without rows": Case(lambda c: ["--domain", "--report-only", c.scenario()],
                                       2, ("--report-only:", "s.json: expected an object with "
                                           "a list 'rows'")),
    "--report-only row of an unknown kind": Case(
        lambda c: ["--domain", "--report-only",
                   _rows(c, edit=lambda d: d["rows"][1].update(kind="kick x9"))], 2,
        ("--report-only:", "rows.json: rows.1.kind: no perturbation kind 'kick x9'")),
    "--report-only row with a text size": Case(
        lambda c: ["--domain", "--report-only",
                   _rows(c, edit=lambda d: d["rows"][1].update(size="big"))], 2,
        ("rows.1.size: expected a number, got 'big'",)),
    "--report-only rows are the table it writes": Case(
        lambda c: ["--domain", "--report-only", _rows(c, "o/table.md"), "--output-dir", "o"], 2,
        ("--output-dir (table.md):", "is the rows (--report-only), an input of the run")),
    "--domain into the folder of the FMUs it copies": Case(
        lambda c: ["--domain", "--workers", "0", "--output-dir", _project(c)], 2,
        ("--output-dir (fmus/ChainPlant.fmu):", "proj/fmus/ChainPlant.fmu is the FMU "
         "ChainPlant.fmu the study copies, an input of the run"), lines=2),
    "--domain output folder is a file": Case(
        lambda c: ["--domain", "--report-only", _rows(c), "--output-dir", c.file("o")], 2,
        ("--output-dir:", "/o is not a folder")),
    "--domain on a full disk": Case(
        lambda c: ["--domain", "--report-only", _rows(c), "--output-dir", "o"]
        + c.full_disk(c.tmp / "o") + _stub(c, "gptc_studies.domain.tables", "heatmap"), 1,
        ("cannot write", "o/table.md: No space left on device; kept in"), lines=3,
        then=lambda c: _fallback(c, "global_domain.json")),
}


@pytest.mark.parametrize("case", GLOBAL)
def test_global(case, tmp_path, fmus, monkeypatch, capsys):
    _fast_comparison(Ctx(tmp_path, fmus, monkeypatch))
    check("global", GLOBAL[case], tmp_path, fmus, monkeypatch, capsys)


# -- gptc guarantee ------------------------------------------------------------------------------

def _unfed(data):
    data["connections"] = [c for c in data["connections"] if c[1] != "controller.x1"]


def _quick_loop(data):
    """T = 15 ms, T1 = 10 ms: a 20 ms run that the report can judge."""
    data["components"]["controller"]["parameters"]["T"] = 0.015
    data["components"]["observer"]["parameters"]["T1"] = 0.01


GUARANTEE = {
    **_scenario_cases("guarantee.json"),
    "a tol of the wrong type": Case(lambda c: [c.scenario(), "--tol", "-1"], 2,
                                    ("--tol: expected a finite number > 0, got -1",)),
    "no channel": Case(lambda c: [c.scenario(edit=_drop_controllers)], 2,
                       ("components: no component uses GPTController.fmu or PTObserver.fmu",)),
    "a controller input nobody feeds": Case(lambda c: [c.scenario(edit=_unfed)], 2,
                                            ("connections: controller.x1 is not connected",)),
    "--domain missing": Case(lambda c: [c.scenario(), "--domain", "nothere.json"], 2,
                             ("--domain: nothere.json not found",)),
    "--domain not JSON": Case(lambda c: [c.scenario(), "--domain", c.file("d.json", "{")], 2,
                              ("--domain: d.json: not valid JSON",)),
    "--domain a directory": Case(lambda c: [c.scenario(), "--domain", c.tmp], 2,
                                 ("--domain:", "is a directory")),
    "--domain without entries": Case(lambda c: [c.scenario(), "--domain", c.file("d.json", "{}")],
                                     2, ("--domain: d.json: no list of entries",)),
    "guarantee.json is the domain study": Case(
        lambda c: [c.scenario(), "--output-dir", "o", "--domain",
                   c.file("o/guarantee.json", (ROOT / "docs" / "global_domain.json").read_text())],
        2, ("--output-dir (guarantee.json):", "is the domain study (--domain), an input")),
    "a run shorter than T": Case(lambda c: [c.scenario(), "--output-dir", "o"], 1,
                                 ("controller: not assessed (the run is too short to judge): "
                                  "the run ends at t = 0.02 s, before T = 3 s",), lines=2,
                                 then=_written("o/guarantee.md", "o/guarantee.json",
                                               "o/guarantee.png")),
    "a full disk": Case(lambda c: [c.scenario(edit=_quick_loop), "--output-dir", "o"]
                        + c.full_disk(c.tmp / "o"), 1,
                        ("cannot write", "o/guarantee.md: No space left on device; kept in"),
                        lines=3, then=lambda c: _fallback(c, "guarantee.json")),
    "an FMU changes the current folder": Case(
        lambda c: [c.scenario(edit=_quick_loop), "--output-dir", "o"]
        + c.chdir_during(cosim, "simulate"), 0,
        then=_written("o/guarantee.md", "o/guarantee.json", "o/guarantee.png")),
}


@pytest.mark.parametrize("case", GUARANTEE)
def test_guarantee(case, tmp_path, fmus, monkeypatch, capsys):
    check("guarantee", GUARANTEE[case], tmp_path, fmus, monkeypatch, capsys)


# -- gptc tune (the cluster replaced by one feasible candidate where a case gets that far) ------

def _one_candidate(ctx: Ctx) -> list:
    """The tuning loop (a Dask cluster, seconds) replaced by its outcome: the scenario's own
    parameters, feasible."""
    from gptc_studies.tune import cli as tune_cli
    from gptc_studies.tune.driver import Outcome
    from gptc_studies.tune.objective import Evaluation

    def run(setup, *args, start_values=None, **kwargs):
        values = {**{d.name: d.lo for d in setup.space.values()}, **start_values}
        return Outcome([Evaluation(0, values, 1.45, 898.0, None, {"envelope": -0.4,
                                                                  "settle": -1.5},
                                   {"ratio_max": 0.5}, [], 2, 0.1)], 2, 0.1, 1, 1)
    ctx.mp.setattr(tune_cli, "run", run)
    return ["--no-progress"]


def _tune_chdir(ctx: Ctx) -> list:
    from gptc_studies.tune import cli as tune_cli

    return ctx.chdir_during(tune_cli, "run")


def _runnable_fallback(ctx: Ctx) -> None:
    """The tuned scenario in its fallback file: FMU paths relative to where it is."""
    from master import scenario

    _fallback(ctx, "tuned.json")
    scenario.load(next(ctx.tmp.glob("gptc_tuned_*.json")))


TUNE = {
    **_scenario_cases("trials.csv"),
    "no controller": Case(lambda c: [c.scenario(edit=_drop_controllers)], 2,
                          ("components: no component uses GPTController.fmu",)),
    "a controller input nobody feeds": Case(lambda c: [c.scenario(edit=_unfed)], 2,
                                            ("connections: controller.x1 is not connected",)),
    "--limits garbage": Case(lambda c: [c.scenario(), "--limits", "u=lots"], 2,
                             ("--limits: 'u=lots'",)),
    "--budget 0": Case(lambda c: [c.scenario(), "--budget", "0"], 2,
                       ("--budget: expected a positive integer, got 0",)),
    "--write-scenario is the scenario": Case(
        lambda c: [c.scenario(), "--write-scenario", "s.json"], 2,
        ("--write-scenario:", "s.json is the scenario, an input of the run")),
    "--write-scenario is an FMU": Case(
        lambda c: [c.scenario(), "--write-scenario", c.fmus / "PTObserver.fmu"], 2,
        ("--write-scenario:", "PTObserver.fmu is the FMU of component 'observer'")),
    "--write-scenario is a directory": Case(lambda c: [c.scenario(), "--write-scenario", "."], 2,
                                            ("--write-scenario:", "is a directory")),
    "--write-scenario under a file": Case(
        lambda c: [c.scenario(), "--write-scenario", c.file("f") / "t.json"], 2,
        ("--write-scenario:", "/f is not a folder")),
    "--write-scenario is trials.md": Case(
        lambda c: [c.scenario(), "--output-dir", "o", "--write-scenario", "o/trials.md"], 2,
        ("--write-scenario:", "o/trials.md is also --output-dir (trials.md)")),
    "a full disk": Case(lambda c: [c.scenario(), "--output-dir", "o"] + _one_candidate(c)
                        + c.full_disk(c.tmp / "o"), 1,
                        ("cannot write", "o/trials.csv: No space left on device; kept in"),
                        lines=5, then=_runnable_fallback),
    "an FMU changes the current folder": Case(
        lambda c: [c.scenario(), "--output-dir", "o"] + _one_candidate(c) + _tune_chdir(c), 0,
        then=_written("o/trials.csv", "o/trials.md", "o/pareto.png", "o/summary.json",
                      "o/tuned.json")),
}


@pytest.mark.parametrize("case", TUNE)
def test_tune(case, tmp_path, fmus, monkeypatch, capsys):
    check("tune", TUNE[case], tmp_path, fmus, monkeypatch, capsys)


# -- gptc report (a section "demo" of one page) -------------------------------------------------

PAGE = "intro\n<!-- report:demo -->\n\nold\n\n<!-- /report:demo -->\noutro\n"


def _demo(ctx: Ctx, text: str = PAGE) -> list:
    from gptc_studies import report

    ctx.mp.setitem(report.SECTIONS, "demo", report.Section("demo", lambda: "new", True, "test"))
    ctx.file("docs/page.md", text)
    return ["demo", "--output-dir", ctx.tmp / "docs"]


def _fifo(ctx: Ctx) -> list:
    os.mkfifo(ctx.tmp / "docs" / "pipe.md")
    return []


def _not_utf8(ctx: Ctx) -> list:
    (ctx.tmp / "docs" / "bad.md").write_bytes(b"ok\xff")
    return []


def _folder(ctx: Ctx, name: str) -> list:
    (ctx.tmp / name).mkdir(parents=True)
    return []


REPORT = {
    "output folder missing": Case(lambda c: _demo(c) + ["--output-dir", "nothere"], 2,
                                  ("--output-dir: nothere: no such folder",)),
    "output folder is a file": Case(lambda c: _demo(c) + ["--output-dir", c.file("f")], 2,
                                    ("--output-dir:", "/f is not a folder")),
    "--list in a file": Case(lambda c: ["--list", "--output-dir", c.file("f")], 2,
                             ("--output-dir:", "/f is not a folder")),
    "unknown section": Case(lambda c: ["nosuch"] + _demo(c), 2, ("unknown section(s) nosuch",)),
    "a page that is not UTF-8": Case(lambda c: _demo(c) + _not_utf8(c), 2,
                                     ("docs/bad.md: not UTF-8 text (byte 0xff at offset 2)",)),
    "a page that is a FIFO": Case(lambda c: _demo(c) + _fifo(c), 2,
                                  ("docs/pipe.md: cannot read it:", "is a FIFO")),
    "no page holds the section": Case(lambda c: _demo(c, "no markers\n"), 2,
                                      ("expected one page with '<!-- report:demo -->', found 0",)),
    "an image is a directory": Case(
        lambda c: _demo(c) + ["--figures"] + _folder(c, "docs/sec41_case_a.png"), 2,
        ("--figures (sec41_case_a.png):", "docs/sec41_case_a.png is a directory")),
    "a full disk": Case(lambda c: _demo(c) + c.full_disk(c.tmp / "docs"), 1,
                        ("cannot write", "docs/page.md: No space left on device; kept in"),
                        then=lambda c: _fallback(c, "page.md")),
}


@pytest.mark.parametrize("case", REPORT)
def test_report(case, tmp_path, fmus, monkeypatch, capsys):
    check("report", REPORT[case], tmp_path, fmus, monkeypatch, capsys)


# -- gptc run (master/run.py with the paper's plot and --guarantee) ------------------------------

def _log_to_full_disk(ctx: Ctx) -> list:
    """--log's file is /dev/full: every write fails with ENOSPC."""
    ctx.mp.setattr(outputs.LogFile, "_open", lambda self: open("/dev/full", "w"))
    return ["--log", "run.log", "--fmi-logging"]


RUN = {
    "an aircraft without its controllers, --plot": Case(
        lambda c: [c.scenario(src="sec42_aircraft", stop=0.002, edit=_drop_controllers),
                   "--output", "o.csv", "--plot", "o.png"], 0, then=_written("o.csv", "o.png")),
    "--guarantee without a channel": Case(
        lambda c: [c.scenario(edit=_drop_controllers), "--output", "o.csv", "--guarantee"], 2,
        ("--guarantee: components: no component uses GPTController.fmu",)),
    "--guarantee's report is the scenario": Case(
        lambda c: [c.scenario("o.guarantee.json"), "--output", "o.csv", "--guarantee"], 2,
        ("--guarantee (json): o.guarantee.json is the scenario",)),
    "--log on a full disk": Case(lambda c: [c.scenario(), "--output", "o.csv"]
                                 + _log_to_full_disk(c), 1,
                                 ("--log: cannot write", "run.log: No space left on device; the "
                                  "log ends there"), then=_written("o.csv")),
    "--guarantee on a full disk": Case(
        lambda c: [c.scenario(), "--output", "o/r.csv", "--guarantee"]
        + _guarantee_disk_full(c), 1,
        ("cannot write", "o/r.guarantee.md: No space left on device; kept in"), lines=3,
        then=lambda c: (_written("o/r.csv")(c), _fallback(c, "r.guarantee.json"))),
    "an FMU changes the current folder": Case(
        lambda c: [c.scenario(), "--output", "o.csv", "--plot", "o.png", "--log", "o.log"]
        + c.chdir_during(cosim, "simulate"), 0, then=_written("o.csv", "o.png", "o.log")),
}


def _guarantee_disk_full(ctx: Ctx) -> list:
    """The report's files fail (ENOSPC), the result CSV does not."""
    original = outputs.atomic_write

    def write(path, *args, **kwargs):
        if ".guarantee." in Path(path).name and Path(path).parent == ctx.tmp / "o":
            raise OSError(FULL, os.strerror(FULL))
        return original(path, *args, **kwargs)
    ctx.mp.setattr(outputs, "atomic_write", write)
    return []


@pytest.mark.parametrize("case", RUN)
def test_run(case, tmp_path, fmus, monkeypatch, capsys):
    check("run", RUN[case], tmp_path, fmus, monkeypatch, capsys)
