"""Parameter / Monte-Carlo sweeps on Dask (gptc sweep): a small sweep of Sec. 4.1 case (a)
on a LocalCluster of two worker processes, checked against in-process runs of the same cases; a
case outside the envelope recorded with its error; a worker process that dies in a case; the
re-run of failed cases, and the refusal of another sweep's table (the digests it records); the
validation of sweep files and of --workers (at most one per CPU); a full disk (one line, the
summary, nothing half-written); nothing left in the temporary folder; an FMU that forks and
crashes fails its case as a crash and leaves no process; a sweep of an FMI 3.0 scenario."""

import copy
import csv
import errno
import json
import math
import os
import signal
import tempfile
from pathlib import Path

import pytest

from master import cosim, scenario
from gptc_studies import sweep as sweep_mod
from gptc_studies.metrics import tracking_metrics

ROOT = Path(__file__).resolve().parents[2]
# the native blocks: the sweep machinery is what these tests judge, and the native loop gives the
# Python loop's results bit for bit (tests/native_fmu/) at a quarter of its cost per step; the
# Python blocks in a sweep: test_other_build_of_a_module_is_refused_in_process_and_runs_isolated
CASE_A = ROOT / "scenarios" / "sec41_case_a_native.json"
PYTHON_CASE_A = ROOT / "scenarios" / "sec41_case_a.json"
STOP = 4.0  # T = 3 s: the metrics after T are defined
X1_0 = [2.0, -1.0, 0.5, 6.0]  # 6 is outside the envelope rho0 = 5: that case fails at t = 0
SWEEP = {"description": "test: Sec. 4.1 (a), x1(0) grid, random disturbance amplitude",
         "scenario": str(CASE_A), "experiment": {"stop": STOP},
         "parameters": {"plant.x1_0": {"grid": X1_0},
                        "plant.d_sin_amp": {"uniform": [0.5, 1.5]},
                        "controller.T": 3.0},  # a parameter column beside "controller:T"
         "samples": 1, "seed": 7}
# Waits for the cluster (a worker process to come back after it died, a scheduler connection,
# the closing).  Measured on 2 cores, alone / beside another test run and busy loops: 3 / 13 s
# to start the two workers, 0.4 / 3 s to restart one; but more than 60 s for a new user on a
# loaded machine.  A wait ends when its worker is there: this margin costs a passing run nothing.
WORKER_TIMEOUT = 600.0
TIMEOUT_ARGS = ["--worker-timeout", str(WORKER_TIMEOUT)]


def write_sweep(tmp_path: Path, data: dict = SWEEP, name: str = "sweep.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


def same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


@pytest.fixture(scope="module")
def two_workers(built_fmus):
    with sweep_mod.local_cluster(2, timeout=WORKER_TIMEOUT) as client:
        yield client


@pytest.fixture
def cluster(two_workers):
    """The module's local cluster with both its workers up: a test that kills one (a dead worker
    is restarted by its nanny) leaves the next to wait for it, bounded, instead of finding one
    worker on a loaded machine."""
    try:
        two_workers.wait_for_workers(2, timeout=WORKER_TIMEOUT)
    except Exception as exc:
        pytest.fail(f"the local cluster has {len(two_workers.scheduler_info()['workers'])} of "
                    f"its 2 workers after {WORKER_TIMEOUT:g} s: {type(exc).__name__}: {exc}")
    return two_workers


@pytest.fixture(scope="module")
def reference(built_fmus):
    """In-process runs of the cases of SWEEP (full record, not the sweep's minimal one)."""
    sw = sweep_mod.sweep_from_dict(copy.deepcopy(SWEEP))
    base = json.loads(CASE_A.read_text())
    refs = {}
    for case, values in enumerate(sw.cases()):
        data = copy.deepcopy(base)
        data["experiment"]["stop"] = STOP
        for key, value in values.items():
            comp, _, var = key.partition(".")
            data["components"][comp]["parameters"][var] = value
        data["record"] += ["controller.delta1"]
        sc = scenario.from_dict(data, base=CASE_A.parent)
        try:
            result = cosim.simulate(sc)
        except cosim.SimulationError as exc:
            refs[case] = str(exc)
        else:
            refs[case] = tracking_metrics(result, "controller", 3.0, 0.1).as_dict()
    return refs


def check_against_reference(row: dict, ref) -> None:
    assert row["status"] == "ok", row["error"]
    for k, v in ref.items():
        assert same(row[f"controller:{k}"], v), (row["case"], k, row[f"controller:{k}"], v)
    settle = ref["t_below_1e6"]
    assert row["controller:settling_time"] == settle
    assert row["controller:envelope_kept"] is (ref["envelope_left_at"] is None)
    assert row["success"] is (settle is not None and settle <= 3.0 and
                              ref["envelope_left_at"] is None)


def test_cases_grid_times_seeded_draws(built_fmus):
    data = copy.deepcopy(SWEEP)
    data["parameters"]["controller.p"] = {"choice": [0.5, 1.0, 2.0]}
    data["parameters"]["observer.T1"] = 0.9
    data["samples"] = 3
    cases = sweep_mod.sweep_from_dict(data).cases()
    assert len(cases) == len(X1_0) * 3
    assert [c["plant.x1_0"] for c in cases] == [x for x in X1_0 for _ in range(3)]
    assert all(list(c) == list(data["parameters"]) for c in cases)
    draws = [(c["plant.d_sin_amp"], c["controller.p"]) for c in cases[:3]]
    assert len(set(draws)) == 3 and all(0.5 <= a <= 1.5 and p in (0.5, 1.0, 2.0)
                                        for a, p in draws)
    for i in range(len(X1_0)):  # the same draws at every grid point
        assert [(c["plant.d_sin_amp"], c["controller.p"]) for c in cases[3 * i:3 * i + 3]] == draws
    assert all(c["observer.T1"] == 0.9 for c in cases)
    assert sweep_mod.sweep_from_dict(copy.deepcopy(data)).cases() == cases  # seeded
    data["seed"] = 8
    assert sweep_mod.sweep_from_dict(data).cases() != cases


def test_sweep_on_cluster_matches_in_process_runs(tmp_path, cluster, reference, capsys):
    path = write_sweep(tmp_path)
    out = tmp_path / "out"
    rc = sweep_mod.main([str(path), "--scheduler", cluster.scheduler.address, "--output-dir", str(out),
                         "--no-progress", *TIMEOUT_ARGS])
    assert rc == 1  # one case failed, the table is written all the same
    rows = sweep_mod.read_table(out / "table.csv")
    assert [r["case"] for r in rows] == [0, 1, 2, 3]
    assert [r["plant.x1_0"] for r in rows] == X1_0
    assert all(r["controller.T"] == 3.0 for r in rows)
    assert [r["controller:T"] for r in rows] == [3.0, 3.0, 3.0, None]
    for row in rows[:3]:
        check_against_reference(row, reference[row["case"]])
        assert row["attempt"] == 1 and row["run_time_s"] > 0 and row["pid"] != os.getpid()
    bad = rows[3]
    assert bad["status"] == "failed" and bad["success"] is False
    assert "component 'controller'" in bad["error"] and "EnvelopeViolation" in bad["error"]
    assert bad["error"] == reference[3]  # the master's message, as in a single run
    assert bad["controller:iae"] is None
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cases"] == 4 and summary["ok"] == 3 and summary["failed"] == 1
    assert summary["failures"] == {"EnvelopeViolation": [3]}
    assert summary["success"] == sum(bool(r["success"]) for r in rows)
    assert (out / "settling.png").stat().st_size > 1000
    assert not (out / "table.partial.csv").exists()
    try:
        import pyarrow.parquet as pq
    except ImportError:
        assert not (out / "table.parquet").exists()
    else:
        t = pq.read_table(out / "table.parquet")
        assert t.num_rows == 4 and t.column("plant.x1_0").to_pylist() == X1_0
    printed = capsys.readouterr().out
    assert "EnvelopeViolation: 1 (cases 3)" in printed and "table.csv" in printed


def test_a_sweep_of_an_fmi3_scenario_isolates_its_cases_and_matches_in_process_runs(
        tmp_path, cluster, capsys):
    """The FMI 3.0 loop (scenarios/sec41_case_a_fmi3.json, fmus/fmi3/): every case isolated (the
    default), each row's metrics equal to the run of that case in the master's process."""
    data = {"description": "test: Sec. 4.1 (a) with the FMI 3.0 blocks",
            "scenario": str(ROOT / "scenarios" / "sec41_case_a_fmi3.json"),
            "experiment": {"stop": 0.3},
            "parameters": {"plant.d_sin_amp": {"grid": [0.5, 1.5]}, "controller.T": 3.0}}
    out = tmp_path / "out"
    rc = sweep_mod.main([str(write_sweep(tmp_path, data)), "--scheduler",
                         cluster.scheduler.address, "--output-dir", str(out), "--no-progress",
                         *TIMEOUT_ARGS])
    assert rc == 0, capsys.readouterr().err
    rows = sweep_mod.read_table(out / "table.csv")
    sw = sweep_mod.sweep_from_dict(data)
    assert [r["status"] for r in rows] == ["ok", "ok"]
    for row, values in zip(rows, sw.cases()):
        assert sweep_mod.payload_of(sw, row["case"], values)["isolate"] is True
        ref = sweep_mod.run_case(sweep_mod.payload_of(sw, row["case"], values, isolate=False))
        assert ref["status"] == "ok", ref["error"]
        for key in ("controller:iae", "controller:max_abs_u", "controller:max_abs_u_cmd"):
            assert row[key] == ref[key], key
    assert rows[0]["controller:iae"] != rows[1]["controller:iae"]


def crash_in_case_1(payload):
    """A task whose worker process dies in case 1 (as a crash in an FMU library would)."""
    if payload["case"] == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    return sweep_mod.run_case(payload)


def test_dead_worker_recorded_then_rerun_failed(tmp_path, cluster, reference, capsys):
    path = write_sweep(tmp_path)
    sw = sweep_mod.load_sweep(path)
    out = tmp_path / "out"
    rows = sweep_mod.run_sweep(sw, out, client=cluster, task=crash_in_case_1, progress=False)
    assert [r["status"] for r in rows] == ["ok", "failed", "ok", "failed"]
    assert "worker process died while running this case" in rows[1]["error"]
    assert rows[1]["plant.x1_0"] == X1_0[1]
    table = out / "table.csv"
    before = sweep_mod.read_table(table)
    assert [r["status"] for r in before] == ["ok", "failed", "ok", "failed"]

    cluster.wait_for_workers(2, timeout=WORKER_TIMEOUT)  # the nanny restarts the dead worker
    rc = sweep_mod.main([str(path), "--rerun-failed", str(table), "--scheduler",
                         cluster.scheduler.address, "--no-progress", *TIMEOUT_ARGS])
    assert rc == 1  # case 3 fails again
    after = sweep_mod.read_table(table)  # default --output-dir: the table's folder
    assert [r["case"] for r in after] == [0, 1, 2, 3]
    assert after[0] == before[0] and after[2] == before[2]  # kept as they were
    check_against_reference(after[1], reference[1])
    assert after[1]["attempt"] == 2
    assert after[3]["status"] == "failed" and after[3]["attempt"] == 2
    assert "EnvelopeViolation" in after[3]["error"]
    assert "worker process died" not in (out / "summary.md").read_text()

    # a table of another sweep is refused before anything runs
    other = copy.deepcopy(SWEEP)
    other["seed"] = 8
    rc = sweep_mod.main([str(write_sweep(tmp_path, other, "other.json")), "--rerun-failed",
                         str(table), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and err and all(ln.startswith("error: ") for ln in err)
    assert "plant.d_sin_amp" in err[0] and "another sweep" in err[0]


def test_default_local_cluster(tmp_path, built_fmus, monkeypatch):
    data = copy.deepcopy(SWEEP)
    data["experiment"]["stop"] = 0.5
    data["parameters"] = {"plant.x1_0": {"grid": [1.0, -2.0]}}
    del data["samples"], data["seed"]
    # the scratch folder in a temporary folder of this test's own: another test run beside this
    # one makes and removes its gptc_sweep_* folders in the common one
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    out = tmp_path / "out"
    rc = sweep_mod.main([str(write_sweep(tmp_path, data)), "--workers", "2", "--output-dir", str(out),
                         "--no-progress", *TIMEOUT_ARGS])
    assert rc == 0
    rows = sweep_mod.read_table(out / "table.csv")
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert [r["plant.x1_0"] for r in rows] == [1.0, -2.0]
    assert os.listdir(tmp_path / "tmp") == []  # the scratch folder and Dask's removed


GRID_ONLY = {k: v for k, v in SWEEP.items() if k not in ("samples", "seed")}


def params(**p):
    """SWEEP with other parameters (samples only when one of them is random)."""
    random = any(isinstance(s, dict) and set(s) & {"uniform", "normal", "choice"}
                 for s in p.values())
    return {**(SWEEP if random else GRID_ONLY), "parameters": {k.replace("__", "."): v
                                                               for k, v in p.items()}}


BAD = [
    ({"parameters": {"plant.x1_0": 1.0}}, "scenario: missing"),
    ({**SWEEP, "sample": 3}, "sweep: unknown key(s) 'sample'"),
    (params(**{"plant.x9_0": {"grid": [1.0]}}),
     "parameters.plant.x9_0: plant (CChainPlant.fmu) has no variable 'x9_0'"),
    (params(**{"x1_0": {"grid": [1.0]}}),
     "parameters.x1_0: expected \"component.parameter\""),
    (params(**{"ctrl.T": {"grid": [1.0]}}),
     "parameters.ctrl.T: the scenario has no component 'ctrl'"),
    (params(**{"plant.x1": {"grid": [1.0]}}),
     "parameters.plant.x1: 'x1' has causality 'output'"),
    (params(**{"plant.x1_0": {"uniform": [2.0, 1.0]}}),
     "parameters.plant.x1_0.uniform: expected [low, high] with low < high"),
    (params(**{"plant.x1_0": {"normal": [0.0, 0.0]}}),
     "parameters.plant.x1_0.normal: expected [mean, sd] with sd > 0"),
    (params(**{"plant.x1_0": {"uniform": [-1e308, 1e308]}}),
     "parameters.plant.x1_0.uniform: high - low overflows the range of doubles"),
    (params(**{"plant.x1_0": {"normal": [0.0, 1e307]}}),
     "parameters.plant.x1_0.normal: draws would overflow the range of doubles"),
    (params(**{"plant.n": {"uniform": [1, 3]}}),
     "parameters.plant.n.uniform: draws real numbers, 'n' is Integer"),
    (params(**{"plant.n": {"grid": [2, 3.5]}}),
     "parameters.plant.n.grid: expected an integer (Integer) for 'n' (Integer), got 3.5 (item 1)"),
    (params(**{"plant.x1_0": {"grid": [1.0, "a"]}}),
     "parameters.plant.x1_0.grid: expected a finite number"),
    (params(**{"plant.x1_0": {"grid": []}}),
     "parameters.plant.x1_0.grid: expected a non-empty list"),
    (params(**{"plant.x1_0": {"grid": [1.0], "uniform": [0, 1]}}),
     "parameters.plant.x1_0: expected exactly one of grid, uniform, normal, choice"),
    (params(**{"plant.x1_0": "2"}),
     "parameters.plant.x1_0: expected a finite number for 'x1_0' (Real), got '2'"),
    ({k: v for k, v in SWEEP.items() if k != "samples"}, "samples: missing"),
    ({**SWEEP, "parameters": {"plant.x1_0": {"grid": [1.0]}}}, "samples: given (1)"),
    ({**SWEEP, "samples": 0}, "samples: expected a positive integer, got 0"),
    ({**SWEEP, "seed": -1}, "seed: expected a non-negative integer, got -1"),
    ({**SWEEP, "settling": "fast"}, "settling: expected one of"),
    ({**SWEEP, "experiment": {"stpe": 0.1}}, "experiment.stpe: unknown key"),
    ({**SWEEP, "experiment": {"step": 0.3}},
     "case 0 (scenario "),
    ({**SWEEP, "scenario": "nowhere.json"}, "scenario: nowhere.json: scenario: cannot read"),
]


@pytest.mark.parametrize("data,expected", BAD, ids=[e.split(":")[0] for _, e in BAD])
def test_invalid_sweep_files(tmp_path, built_fmus, capsys, data, expected):
    path = write_sweep(tmp_path, data)
    assert sweep_mod.main([str(path), "--output-dir", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"error: {path}: ") and expected in err[0], err[0]
    assert not (tmp_path / "out").exists()


def test_invalid_json_and_options(tmp_path, built_fmus, capsys):
    path = tmp_path / "broken.json"
    path.write_text('{"scenario": ')
    assert sweep_mod.main([str(path)]) == 2
    assert "sweep: not valid JSON" in capsys.readouterr().err
    good = write_sweep(tmp_path)
    assert sweep_mod.main([str(good), "--workers", "0"]) == 2
    assert "--workers: expected a positive integer" in capsys.readouterr().err
    assert sweep_mod.main([str(good), "--worker-timeout", "0"]) == 2
    assert "--worker-timeout: expected a positive number of seconds" in capsys.readouterr().err
    assert sweep_mod.main([str(good), "--rerun-failed", str(tmp_path / "none.csv")]) == 2
    assert "--rerun-failed: cannot read" in capsys.readouterr().err


def test_other_build_of_a_module_is_refused_in_process_and_runs_isolated(tmp_path, built_fmus,
                                                                        monkeypatch):
    """A process keeps the first module of a name: a case run in the worker's own process
    (--in-process) whose FMU brings another version of a module that the process already
    imported fails with that reason, in-process here; the same case isolated (the default) runs,
    each FMU in a process of its own."""
    import faulty_fmus
    from master import fmu_modules

    monkeypatch.setattr(fmu_modules, "IMPORTED", {})
    other = faulty_fmus.rewritten(built_fmus / "ChainPlant.fmu", tmp_path / "ChainPlant.fmu",
                                  "resources/gptc_chain_plant.py",
                                  lambda data: data + b"\n# another build\n")
    data = copy.deepcopy(SWEEP)
    data["experiment"]["stop"] = 0.01
    data["scenario"] = str(PYTHON_CASE_A)
    sw = sweep_mod.sweep_from_dict(data)
    payload = sweep_mod.payload_of(sw, 0, sw.cases()[0], isolate=False)
    row = sweep_mod.run_case(payload)
    assert row["status"] == "ok", row["error"]
    payload["scenario"]["components"]["plant"]["fmu"] = str(other)
    row = sweep_mod.run_case(payload)
    assert row["status"] == "failed"
    assert "brings Python module 'gptc_chain_plant' in another version" in row["error"]
    assert "component 'plant'" in row["error"]
    isolated = sweep_mod.run_case({**payload, "isolate": True})
    assert isolated["status"] == "ok", isolated["error"]
    assert isolated["controller:iae"] == sweep_mod.run_case(
        sweep_mod.payload_of(sw, 0, sw.cases()[0]))["controller:iae"]


def test_more_invalid_command_lines_and_files(tmp_path, built_fmus, capsys):
    """Each one line, exit 2, nothing run: --output-dir that is a file, a 5000-digit integer, a step
    timeout with --in-process."""
    good = write_sweep(tmp_path)
    (tmp_path / "afile").write_text("not a folder\n")
    assert sweep_mod.main([str(good), "--output-dir", str(tmp_path / "afile")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"--output-dir: {tmp_path / 'afile'} is a file, not a folder" in err[0]
    huge = tmp_path / "huge.json"
    huge.write_text(json.dumps(SWEEP).replace('"seed": 7', '"seed": ' + "7" * 5000))
    assert sweep_mod.main([str(huge)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {huge}: sweep: not valid JSON: an integer literal of more than 4300 "
                   f"digits"]
    assert sweep_mod.main([str(good), "--in-process", "--step-timeout", "5"]) == 2
    assert "--step-timeout: applies to isolated FMUs" in capsys.readouterr().err


def _valid_table(tmp_path):
    """A table of SWEEP as write_table writes it (the cases ok, no metrics)."""
    from gptc_studies.sweep import table as sweep_table

    sw = sweep_mod.sweep_from_dict(copy.deepcopy(SWEEP))
    rows = [{"case": i, "status": "ok", "success": True, "attempt": 1, **values}
            for i, values in enumerate(sw.cases())]
    path = tmp_path / "table.csv"
    sweep_table.write_table(sw, rows, path)
    return path


@pytest.mark.parametrize("tamper,words", [
    ("empty case cell", "row 2: column 'case': expected a case number, got ''"),
    ("short row", "row 3: 2 cells, the header has"),
    ("over-long field", "not a readable CSV table: field larger than field limit"),
    ("invalid UTF-8", "not UTF-8 text (byte 0xff at offset"),
    ("not a number", "row 1: column 'run_time_s': unreadable cell 'fast'"),
    ("a FIFO", "is a FIFO, not a regular file"),
])
def test_a_tampered_rerun_table_is_one_line(tmp_path, built_fmus, capsys, tamper, words):
    table = _valid_table(tmp_path)
    lines = table.read_text().splitlines()
    header = lines[0].split(",")
    if tamper == "empty case cell":
        lines[2] = "," + lines[2].split(",", 1)[1]
    elif tamper == "short row":
        lines[3] = "2,ok"
    elif tamper == "over-long field":
        lines[1] = lines[1] + ",\"" + "x" * 200_000 + "\""
    elif tamper == "not a number":
        cells = lines[1].split(",")
        cells[header.index("run_time_s")] = "fast"
        lines[1] = ",".join(cells)
    if tamper == "invalid UTF-8":
        table.write_bytes(table.read_bytes() + b"\xff\xfe\n")
    elif tamper == "a FIFO":
        table.unlink()
        os.mkfifo(table)
    else:
        table.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    rc = sweep_mod.main([str(write_sweep(tmp_path)), "--rerun-failed", str(table), "--output-dir",
                         str(out), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert err[0].startswith("error: ") and words in err[0], err[0]
    assert not (out / "table.csv").exists()


def _faulty_sweep(tmp_path, fault):
    """SWEEP on Sec. 4.1 (a) with the C plant faulting at t = 0.5 (tests/faulty_fmus.py)."""
    import faulty_fmus

    plant = faulty_fmus.shared(fault, at=0.5)
    base = json.loads((ROOT / "scenarios" / "sec41_case_a_cplant.json").read_text())
    for comp in base["components"].values():
        comp["fmu"] = str(ROOT / "fmus" / Path(comp["fmu"]).name)
    base["components"]["plant"]["fmu"] = str(plant)
    (tmp_path / "base.json").write_text(json.dumps(base))
    data = {**GRID_ONLY, "scenario": str(tmp_path / "base.json"),
            "parameters": {"plant.x1_0": {"grid": [2.0, -1.0, 0.5]}}}
    return write_sweep(tmp_path, data)


def test_a_crashing_fmu_fails_its_cases_and_the_workers_go_on(tmp_path, cluster, capsys):
    """Isolated by default: the FMU's process dies in every case, the Dask workers do not."""
    out = tmp_path / "out"
    pids_before = set(cluster.run(os.getpid).values())
    rc = sweep_mod.main([str(_faulty_sweep(tmp_path, "segv")), "--scheduler",
                         cluster.scheduler.address, "--output-dir", str(out), "--no-progress",
                         *TIMEOUT_ARGS])
    assert rc == 1
    rows = sweep_mod.read_table(out / "table.csv")
    assert [r["status"] for r in rows] == ["failed"] * 3
    for r in rows:
        assert r["error"] == ("component 'plant': fmi2DoStep at t = 0.5 failed: the FMU crashed "
                              "its worker process (SIGSEGV: Segmentation fault)")
    assert set(cluster.run(os.getpid).values()) == pids_before  # no worker died
    assert {r["pid"] for r in rows} <= pids_before
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failures"] == {"FMU crashed its process (SIGSEGV)": [0, 1, 2]}


def test_a_hanging_fmu_fails_its_case_after_the_step_timeout(tmp_path, cluster, capsys):
    out = tmp_path / "out"
    rc = sweep_mod.main([str(_faulty_sweep(tmp_path, "hang")), "--scheduler",
                         cluster.scheduler.address, "--output-dir", str(out), "--no-progress",
                         "--step-timeout", "2", *TIMEOUT_ARGS])
    assert rc == 1
    rows = sweep_mod.read_table(out / "table.csv")
    assert all(r["error"] == "component 'plant': fmi2DoStep at t = 0.5 failed: no answer within "
               "2 s (--step-timeout), its worker process was killed" for r in rows), rows
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failures"] == {"FMU call timed out": [0, 1, 2]}


def test_an_unreachable_scheduler_is_named_and_exits_1(tmp_path, capsys):
    """No scheduler listens on port 1: one line naming the sweep file, --scheduler and the
    address, exit 1, and no table."""
    path = write_sweep(tmp_path)
    out = tmp_path / "out"
    rc = sweep_mod.main([str(path), "--scheduler", "tcp://127.0.0.1:1", "--worker-timeout", "2",
                         "--output-dir", str(out), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1
    assert len(err) == 1 and err[0].startswith(
        f"error: {path}: --scheduler: cannot connect to tcp://127.0.0.1:1"), err
    assert not (out / "table.csv").exists()


def _task_placement():
    """In a Dask task: the task thread's CPUs after worker_setup, and a child process's."""
    import subprocess as sp

    from gptc_studies.sweep.worker import worker_setup

    worker_setup()
    status = sp.run(["cat", "/proc/self/status"], capture_output=True, text=True).stdout
    child = next(ln.split(":", 1)[1].strip() for ln in status.splitlines()
                 if ln.startswith("Cpus_allowed_list"))
    return sorted(os.sched_getaffinity(0)), child


@pytest.mark.skipif(not hasattr(os, "sched_getaffinity") or len(os.sched_getaffinity(0)) < 2,
                    reason="needs at least 2 CPUs this process may run on")
def test_each_local_worker_runs_its_tasks_on_a_cpu_of_its_own(cluster):
    """master.isolate.placement: a local cluster of 2 workers on >= 2 CPUs pins each worker's
    task thread, and so the FMU processes it starts, to a CPU of its own (distinct CPUs)."""
    placed = {}
    for address in sorted(cluster.scheduler_info()["workers"]):
        cpus, child = cluster.submit(_task_placement, workers=[address], pure=False,
                                     allow_other_workers=False).result(timeout=WORKER_TIMEOUT)
        assert len(cpus) == 1 and child == str(cpus[0]), (cpus, child)
        placed[address] = cpus[0]
    assert len(placed) == 2 and len(set(placed.values())) == 2, placed


def test_local_worker_cpus_gives_one_cpu_per_worker_or_none():
    from master.isolate.placement import local_worker_cpus

    assert [local_worker_cpus(i, 2, {3, 5}) for i in (0, 1)] == [{3}, {5}]
    assert local_worker_cpus(0, 3, {0, 1}) is None       # more workers than CPUs
    assert local_worker_cpus(2, 2, {0, 1}) is None       # not a worker index
    assert local_worker_cpus("w-1", 2, {0, 1}) is None   # a name of another cluster
    assert local_worker_cpus(True, 2, {0, 1}) is None


def test_a_rerun_against_the_table_of_another_sweep_is_refused(tmp_path, built_fmus, capsys):
    """The same parameter columns and values, but another stop time (the cases would be reported
    for runs that stop before T), or the same sweep file on an edited base scenario: refused,
    naming the table's sweep (the digests the table records) and this one, nothing run."""
    table = _valid_table(tmp_path)
    with open(table, newline="") as f:
        head, first = list(csv.reader(f))[:2]
    recorded = dict(zip(head, first))
    short = write_sweep(tmp_path, {**SWEEP, "experiment": {"stop": 1.0}}, "short.json")
    out = tmp_path / "out"
    rc = sweep_mod.main([str(short), "--rerun-failed", str(table), "--output-dir", str(out),
                         "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert err[0].startswith(f"error: {short}: --rerun-failed: {table}: row 1 is of another sweep "
                             f"(sweep {recorded['sweep_sha256'][:12]}, scenario "
                             f"{recorded['scenario_sha256'][:12]}) than {short} (sweep "), err
    assert err[0].endswith("): the sweep file differs"), err
    assert not (out / "table.csv").exists()

    base = tmp_path / "base.json"  # the same sweep file, its base scenario edited
    base.write_text(CASE_A.read_text().replace('"../fmus/', f'"{ROOT / "fmus"}/'))
    sweep = write_sweep(tmp_path, {**SWEEP, "scenario": str(base)}, "own.json")
    sweep_mod.table.write_table(sweep_mod.load_sweep(sweep), [
        {"case": 0, "status": "failed", **sweep_mod.load_sweep(sweep).cases()[0]}], table)
    base.write_text(base.read_text().replace('"x1_0": 2.0', '"x1_0": 2.5', 1))
    rc = sweep_mod.main([str(sweep), "--rerun-failed", str(table), "--output-dir", str(out),
                         "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].endswith("): the base scenario differs"), err


def test_more_workers_than_cpus_is_a_usage_error(tmp_path, built_fmus, capsys):
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    out = tmp_path / "out"
    path = write_sweep(tmp_path)
    for n in (cpus + 1, 100000):
        assert sweep_mod.main([str(path), "--workers", str(n), "--output-dir", str(out)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == [f"error: {path}: --workers: at most {cpus} (the CPUs this process may "
                       f"run on; more workers only share them), got {n}"]
    assert not out.exists()


def test_a_full_disk_is_one_line_the_summary_and_nothing_half_written(tmp_path, cluster, capsys,
                                                                      monkeypatch):
    """Every write into the output folder fails with ENOSPC: the table goes to a fallback file in
    the current folder (named), the summary is printed, exit 1, the output folder stays empty."""
    from master import outputs

    data = {**GRID_ONLY, "experiment": {"stop": 0.02},
            "parameters": {"plant.x1_0": {"grid": [1.0, 2.0]}}}
    path = write_sweep(tmp_path, data)
    out, cwd = tmp_path / "out", tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    original = outputs.atomic_write

    def full_disk(target, write, binary=False, suffix=".tmp"):
        if Path(target).parent == out:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return original(target, write, binary, suffix)
    monkeypatch.setattr(outputs, "atomic_write", full_disk)
    rc = sweep_mod.main([str(path), "--scheduler", cluster.scheduler.address, "--output-dir",
                         str(out), "--no-progress", *TIMEOUT_ARGS])
    captured = capsys.readouterr()
    fallback = list(cwd.glob("gptc_table_*.csv"))
    assert rc == 1 and len(fallback) == 1
    assert captured.err.strip().splitlines() == [
        f"error: {path}: cannot write {out / 'table.csv'}: No space left on device; the table "
        f"(2 rows) is kept in {fallback[0]}"]
    assert captured.out.startswith(f"# Sweep: {SWEEP['description']}")
    assert "| ran to the end | 2 | 100.0 % |" in captured.out
    assert [r["status"] for r in sweep_mod.read_table(fallback[0])] == ["ok", "ok"]
    assert os.listdir(out) == []


def test_a_crash_after_a_fork_fails_its_case_and_leaves_no_process(tmp_path, built_fmus,
                                                                   monkeypatch):
    """The plant forks a child that holds the worker's pipes, then crashes: the case fails as a
    crash (not after its --step-timeout of 5 s) and the child is killed with the worker."""
    import faulty_fmus
    from master.isolate.proxy import close_idle_workers
    from processes import processes_with, wait_for

    marker = f"GPTC_TEST_{os.getpid()}_{tmp_path.name}"
    monkeypatch.setenv("GPTC_TEST_MARKER", marker)
    plant = faulty_fmus.shared("fork_segv", at=0.05, name="fork_segv")
    base = json.loads((ROOT / "scenarios" / "sec41_case_a_cplant.json").read_text())
    for comp in base["components"].values():
        comp["fmu"] = str(ROOT / "fmus" / Path(comp["fmu"]).name)
    base["components"]["plant"]["fmu"] = str(plant)
    (tmp_path / "base.json").write_text(json.dumps(base))
    sw = sweep_mod.sweep_from_dict({**GRID_ONLY, "scenario": str(tmp_path / "base.json"),
                                    "experiment": {"stop": 0.1},
                                    "parameters": {"plant.x1_0": {"grid": [2.0]}}})
    row = sweep_mod.run_case(sweep_mod.payload_of(sw, 0, sw.cases()[0], step_timeout=5.0))
    assert row["error"] == ("component 'plant': fmi2DoStep at t = 0.05 failed: the FMU crashed "
                            "its worker process (SIGSEGV: Segmentation fault)"), row["error"]
    close_idle_workers()
    wait_for(lambda: processes_with(marker) == [], "the case's processes to be gone", 30)
