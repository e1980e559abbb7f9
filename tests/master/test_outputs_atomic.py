"""Atomic outputs (master/outputs.py, master/results.py, master/run.py): a write that fails
half-way over an existing file leaves that file byte for byte as it was and no temporary file
behind.  The failure is made by the writer itself (it writes part of the data, then raises
ENOSPC, as a full disk does), at each level: atomic_write (text, binary and path writers),
results.write_csv, and the master's run writing its result CSV over an earlier one."""

import errno
import json
import os
import tempfile
from pathlib import Path

import numpy as np
import pytest

from master import outputs, results, run

ROOT = Path(__file__).resolve().parents[2]
OLD = b'"time","x"\n0,1\n'


def _full_disk():
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def _existing(tmp_path, name="out.csv"):
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / name).write_bytes(OLD)
    return folder / name


def _assert_untouched(path):
    assert path.read_bytes() == OLD
    assert sorted(p.name for p in path.parent.iterdir()) == [path.name]


def _text(f):
    f.write("half of the new content\n")
    _full_disk()


def _binary(f):
    f.write(b"half of the new content\n")
    _full_disk()


def _by_path(tmp):
    Path(tmp).write_bytes(b"half of the new content\n")
    _full_disk()


@pytest.mark.parametrize("write, binary", [(_text, False), (_binary, True), (_by_path, None)],
                         ids=["text", "binary", "path"])
def test_atomic_write_failing_half_way_keeps_the_old_file(tmp_path, write, binary):
    path = _existing(tmp_path)
    with pytest.raises(OSError) as info:
        outputs.atomic_write(path, write, binary)
    assert info.value.errno == errno.ENOSPC
    _assert_untouched(path)


def _half_savetxt(f, data, **kwargs):
    f.write(kwargs.get("header", "") + "\n")
    f.write(",".join(f"{v:.17g}" for v in data[0]) + "\n")
    _full_disk()


def test_write_csv_failing_half_way_keeps_the_old_file(tmp_path, monkeypatch):
    path = _existing(tmp_path)
    result = results.Result(["time", "c.x"], np.array([[0.0, 2.0], [0.1, 3.0]]))
    monkeypatch.setattr(np, "savetxt", _half_savetxt)
    with pytest.raises(OSError):
        results.write_csv(result, path)
    _assert_untouched(path)


def test_a_run_whose_result_write_fails_half_way_keeps_the_earlier_result(
        tmp_path, capsys, monkeypatch, built_fmus):
    """A 0.01 s run of Sec. 4.1 (a) with --output over an earlier result; the CSV writer fails
    after the header and a row (also for the fallback files, in a folder of their own): exit
    1, the earlier result intact, no temporary file next to it nor a fallback file left."""
    data = json.loads((ROOT / "scenarios" / "sec41_case_a.json").read_text())
    for comp in data["components"].values():
        comp["fmu"] = str(built_fmus / Path(comp["fmu"]).name)
    data["experiment"]["stop"] = 0.01
    sc = tmp_path / "s.json"
    sc.write_text(json.dumps(data))
    path = _existing(tmp_path)
    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the fallback folders: current, temporary, home
    monkeypatch.setattr(tempfile, "tempdir", str(elsewhere))
    monkeypatch.setenv("HOME", str(elsewhere))
    monkeypatch.setattr(np, "savetxt", _half_savetxt)
    code = run.main([str(sc), "--output", str(path)])
    err = capsys.readouterr().err
    assert code == 1, err
    assert f"cannot write {path}: {os.strerror(errno.ENOSPC)}" in err
    _assert_untouched(path)
    assert list(elsewhere.glob("*gptc_out_*")) == []  # no fallback file nor its temporary
