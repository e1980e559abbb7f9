"""FMU and SSP archives as untrusted input (master/archive.py, scenario.py, ssp.py).

Properties checked:
- an archive that unpacks to more than --max-unpacked-size (default 1 GiB; a 1.1 GiB zip bomb of
  a few MB) is refused before anything is extracted: exit 2, one line naming the component (or
  the package), the size and the option; nothing in the temporary folder; the option raises the
  limit;
- a modelDescription.xml larger than --max-xml-size (default 64 MiB) is refused before it is
  parsed; the option raises the limit;
- an extraction that fails halfway leaves no folder behind;
- modelIdentifier must be a C identifier (it names the library inside the FMU): a path such as
  ../../x/evil is refused at validation, before anything is loaded;
- an SSD component source must lie inside the package (or the .ssd's folder): absolute paths,
  ``file:`` URIs and ``..`` are refused unless --allow-external-sources; unsafe member names
  (``..``, longer than a file name may be) and a component without a name are one error line;
- ssp.py export keeps two different FMUs of the same file name apart, and the package runs
  bit-identically to the scenario.
"""

import json
import re
import shutil
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest

from master import archive, cosim, run, scenario, ssp

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture
def private_tmp(tmp_path, monkeypatch):
    """A temporary folder of this test's own for everything the master extracts."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    yield folder


@pytest.fixture(autouse=True)
def default_limits():
    """run.main sets the process's limits from its options: restore the defaults after."""
    yield
    archive.LIMITS.unpacked, archive.LIMITS.xml = archive.Limits().unpacked, archive.Limits().xml


def copy_fmu(src: Path, dest: Path, extra=(), replace=None) -> Path:
    """A copy of an FMU with extra members (name, bytes or (size of zeros,)) and members
    replaced (name -> function of the old bytes).  Deflate level 1: zeros compress 1000:1
    all the same, in less than half the time of the default level."""
    with zipfile.ZipFile(src) as zin, \
            zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if replace and info.filename in replace:
                data = replace[info.filename](data)
            zout.writestr(info.filename, data)
        for name, content in extra:
            if isinstance(content, tuple):  # zeros, streamed (a bomb: tiny compressed)
                with zout.open(name, "w", force_zip64=True) as f:
                    chunk = bytes(1 << 24)
                    left = content[0]
                    while left > 0:
                        f.write(chunk[:min(left, len(chunk))])
                        left -= len(chunk)
            else:
                zout.writestr(name, content)
    return dest


def scenario_with_plant(tmp_path, plant: Path, stop=0.02) -> Path:
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    for comp in data["components"].values():
        comp["fmu"] = str(ROOT / "fmus" / Path(comp["fmu"]).name)
    data["components"]["plant"]["fmu"] = str(plant)
    data["experiment"]["stop"] = stop
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    return path


def run_main(capsys, *argv):
    code = run.main([str(a) for a in argv])
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err + captured.out
    return code, [ln for ln in captured.err.strip().splitlines() if ln.startswith("error: ")]


@pytest.fixture(scope="module")
def bomb(built_fmus, tmp_path_factory):
    """ChainPlant.fmu with 1.1 GiB of zeros in its resources (about 1 MB on disk)."""
    path = tmp_path_factory.mktemp("bomb") / "ChainPlant.fmu"
    return copy_fmu(built_fmus / "ChainPlant.fmu", path,
                    extra=[("resources/zeros.bin", (int(1.1 * 2**30),))])


# -- sizes ---------------------------------------------------------------------------------------

def test_a_zip_bomb_fmu_is_refused_before_extraction(tmp_path, capsys, bomb, private_tmp):
    assert bomb.stat().st_size < 20 * 2**20
    out = tmp_path / "o.csv"
    code, err = run_main(capsys, scenario_with_plant(tmp_path, bomb), "--output", out)
    assert code == 2 and len(err) == 1, err
    assert "components.plant.fmu: " in err[0] and "is refused: it unpacks to 1.1 GiB, more " \
           "than the limit of 1 GiB (--max-unpacked-size raises it)" in err[0]
    assert list(private_tmp.iterdir()) == [] and not out.exists()


def test_a_zip_bomb_ssp_package_is_refused_before_extraction(tmp_path, capsys, built_fmus,
                                                             private_tmp):
    package = ssp.export(SCENARIOS / "sec41_case_a.json", tmp_path / "a.ssp")
    with zipfile.ZipFile(package, "a", zipfile.ZIP_DEFLATED, compresslevel=1) as z, \
            z.open("resources/zeros.bin", "w", force_zip64=True) as f:
        for _ in range(70):
            f.write(bytes(1 << 24))  # 1.1 GiB
    code, err = run_main(capsys, package, "--output", tmp_path / "o.csv")
    assert code == 2 and len(err) == 1, err
    assert re.search(r"it unpacks to 1\.\d+ GiB, more than the limit of 1 GiB", err[0]), err[0]
    assert list(private_tmp.iterdir()) == []


def test_the_unpacked_size_limit_is_an_option(tmp_path, capsys, built_fmus, private_tmp):
    fmu = copy_fmu(built_fmus / "ChainPlant.fmu", tmp_path / "ChainPlant.fmu",
                   extra=[("resources/zeros.bin", (20 * 2**20,))])
    sc = scenario_with_plant(tmp_path, fmu)
    code, err = run_main(capsys, sc, "--output", tmp_path / "o.csv", "--max-unpacked-size", "10M")
    assert code == 2 and "more than the limit of 10 MiB" in err[0]
    code, err = run_main(capsys, sc, "--output", tmp_path / "o.csv", "--max-unpacked-size", "1G")
    assert code == 0, err
    code, err = run_main(capsys, sc, "--output", tmp_path / "o.csv", "--max-unpacked-size", "lots")
    assert code == 2 and err == ["error: --max-unpacked-size: expected a size such as 2G, 512M "
                                 "or 1000000, got 'lots'"]


def _padded(size: int):
    """modelDescription.xml followed by `size` bytes of white space (still valid XML)."""
    return lambda xml: xml + b" " * size


def test_a_huge_model_description_is_refused_before_it_is_parsed(tmp_path, capsys, built_fmus):
    fmu = copy_fmu(built_fmus / "ChainPlant.fmu", tmp_path / "ChainPlant.fmu",
                   replace={"modelDescription.xml": _padded(65 * 2**20)})
    code, err = run_main(capsys, scenario_with_plant(tmp_path, fmu), "--output", tmp_path / "o.csv")
    assert code == 2 and len(err) == 1, err
    assert "its modelDescription.xml is 65 MiB, more than the limit of 64 MiB (--max-xml-size " \
           "raises it)" in err[0]


def test_the_model_description_limit_is_an_option(tmp_path, capsys, built_fmus):
    fmu = copy_fmu(built_fmus / "ChainPlant.fmu", tmp_path / "ChainPlant.fmu",
                   replace={"modelDescription.xml": _padded(2 * 2**20)})
    sc = scenario_with_plant(tmp_path, fmu)
    code, err = run_main(capsys, sc, "--output", tmp_path / "o.csv", "--max-xml-size", "1M")
    assert code == 2 and "more than the limit of 1 MiB" in err[0]
    code, err = run_main(capsys, sc, "--output", tmp_path / "o.csv", "--max-xml-size", "4M")
    assert code == 0, err


def test_an_extraction_that_fails_halfway_leaves_nothing(tmp_path, capsys, built_fmus,
                                                         private_tmp):
    """A member "resources/x" (a file) and another "resources/x/y": the second cannot be
    written.  The scenario validates (names and sizes are fine); the run fails, exit 1."""
    fmu = copy_fmu(built_fmus / "ChainPlant.fmu", tmp_path / "ChainPlant.fmu",
                   extra=[("resources/x", b"a file"), ("resources/x/y", b"under a file")])
    code, err = run_main(capsys, scenario_with_plant(tmp_path, fmu), "--output", tmp_path / "o.csv")
    assert code == 1 and len(err) == 1, err
    assert "component 'plant': cannot extract ChainPlant.fmu: " in err[0]
    assert "NotADirectoryError" in err[0] or "FileExistsError" in err[0]
    assert [p for p in private_tmp.iterdir() if p.name.startswith("gptc_fmu_")] == []
    with pytest.raises(archive.ArchiveError):
        archive.extract(fmu)
    assert [p for p in private_tmp.iterdir() if p.name.startswith("gptc_fmu_")] == []


# -- names ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("identifier", ["../../x/evil", "/tmp/evil", "lib.so", "a b", ""])
def test_a_model_identifier_that_is_not_a_c_identifier_is_refused(tmp_path, capsys, built_fmus,
                                                                  identifier):
    def rename(xml: bytes) -> bytes:
        return xml.replace(b'modelIdentifier="CChainPlant"',
                           f'modelIdentifier="{identifier}"'.encode())
    fmu = copy_fmu(built_fmus / "CChainPlant.fmu", tmp_path / "Evil.fmu",
                   replace={"modelDescription.xml": rename})
    code, err = run_main(capsys, scenario_with_plant(tmp_path, fmu), "--output", tmp_path / "o.csv")
    assert code == 2 and len(err) == 1, err
    assert f"declares modelIdentifier {identifier!r}, which is not a C identifier" in err[0]


def _package_with(tmp_path, built_fmus, source=None, members=(), name="plant") -> Path:
    """Our SSP export of Sec. 4.1 (a) with the plant's source (and name) changed and members
    added."""
    package = ssp.export(SCENARIOS / "sec41_case_a.json", tmp_path / "src.ssp")
    out = tmp_path / "a.ssp"
    with zipfile.ZipFile(package) as zin, zipfile.ZipFile(out, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "SystemStructure.ssd":
                text = data.decode()
                if source is not None:
                    text = text.replace('source="resources/ChainPlant.fmu"',
                                        f'source="{source}"')
                if name != "plant":
                    text = text.replace('<ssd:Component name="plant"',
                                        f'<ssd:Component {name}')
                data = text.encode()
            zout.writestr(info, data)
        for member, content in members:
            zout.writestr(member, content)
    return out


@pytest.mark.parametrize("source", ["ABSOLUTE", "../ChainPlant.fmu", "resources/../../x.fmu",
                                    "file:///tmp/ChainPlant.fmu"])
def test_an_ssd_source_outside_the_package_is_refused(tmp_path, capsys, built_fmus, source):
    source = str(built_fmus / "ChainPlant.fmu") if source == "ABSOLUTE" else source
    package = _package_with(tmp_path, built_fmus, source=source)
    code, err = run_main(capsys, package, "--output", tmp_path / "o.csv")
    assert code == 2 and len(err) == 1, err
    assert "components.plant.fmu: source" in err[0] and "--allow-external-sources" in err[0]


def test_allow_external_sources_runs_a_trusted_package(tmp_path, capsys, built_fmus):
    package = _package_with(tmp_path, built_fmus, source=str(built_fmus / "ChainPlant.fmu"))
    code, err = run_main(capsys, package, "--output", tmp_path / "o.csv",
                         "--allow-external-sources")
    assert code == 0, err


def test_an_ssd_file_with_a_source_outside_its_folder(tmp_path, capsys, built_fmus):
    package = ssp.export(SCENARIOS / "sec41_case_a.json", tmp_path / "src.ssp")
    folder = tmp_path / "unpacked"
    with zipfile.ZipFile(package) as z:
        z.extractall(folder)
    ssd = folder / "SystemStructure.ssd"
    shutil.move(str(folder / "resources" / "ChainPlant.fmu"), str(tmp_path / "ChainPlant.fmu"))
    ssd.write_text(ssd.read_text().replace('source="resources/ChainPlant.fmu"',
                                           'source="../ChainPlant.fmu"'))
    code, err = run_main(capsys, ssd, "--output", tmp_path / "o.csv")
    assert code == 2 and "points outside the package (a '..' part" in err[0]
    code, err = run_main(capsys, ssd, "--output", tmp_path / "o.csv", "--allow-external-sources")
    assert code == 0, err


@pytest.mark.parametrize("members,words", [
    ([("../evil.txt", b"x")], "points outside the archive (a '..' part)"),
    ([("resources/" + "n" * 300, b"x")], "more than the file-name limit of 255"),
    ([("resources/a\\b.txt", b"x")], "not a relative path with forward slashes"),
])
def test_unsafe_member_names_in_a_package_are_refused(tmp_path, capsys, built_fmus,
                                                      private_tmp, members, words):
    package = _package_with(tmp_path, built_fmus, members=members)
    code, err = run_main(capsys, package, "--output", tmp_path / "o.csv")
    assert code == 2 and len(err) == 1, err
    assert words in err[0]
    assert [p for p in private_tmp.iterdir() if p.name.startswith("gptc_")] == []


def test_a_package_component_without_a_name(tmp_path, capsys, built_fmus):
    package = _package_with(tmp_path, built_fmus, name="")
    code, err = run_main(capsys, package, "--output", tmp_path / "o.csv")
    assert code == 2 and len(err) == 1, err
    assert "System.Elements.Component 3: has no name" in err[0]


# -- export --------------------------------------------------------------------------------------

def test_export_keeps_fmus_of_the_same_file_name_apart(tmp_path, built_fmus):
    """The proposed controller and the FAPTC baseline, each as GPTController.fmu in a folder of
    its own: the package holds both, and runs as the scenario does."""
    for folder, fmu in (("a", "GPTController.fmu"), ("b", "FAPTCController.fmu"),
                        ("c", "GPTController.fmu")):
        (tmp_path / folder).mkdir()
        shutil.copy(built_fmus / fmu, tmp_path / folder / "GPTController.fmu")
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    for comp in data["components"].values():
        comp["fmu"] = str(ROOT / "fmus" / Path(comp["fmu"]).name)
    data["experiment"]["stop"] = 0.5
    data["components"]["controller"]["fmu"] = str(tmp_path / "a" / "GPTController.fmu")
    faptc = {"fmu": str(tmp_path / "b" / "GPTController.fmu"),
             "parameters": {"n": 3, "T": 3.0, "b": 100.0}}
    data["components"]["faptc"] = faptc
    data["components"]["gpt2"] = {"fmu": str(tmp_path / "c" / "GPTController.fmu"),
                                  "parameters": {"n": 3}}
    data["order"] += ["faptc", "gpt2"]
    data["connections"] += [["plant.x1", "faptc.x1"], ["plant.x2", "faptc.x2"],
                            ["plant.x3", "faptc.x3"], ["plant.x1", "gpt2.x1"]]
    data["record"] += ["faptc.u", "gpt2.u"]
    path = tmp_path / "two.json"
    path.write_text(json.dumps(data))
    package = ssp.export(path, tmp_path / "two.ssp")
    with zipfile.ZipFile(package) as z:
        fmus = sorted(n for n in z.namelist() if n.endswith(".fmu"))
        contents = {n: z.read(n) for n in fmus}
    assert len(fmus) == 5  # observer, plant, and three controllers
    assert len({contents[n] for n in fmus if "GPTController" in n}) == 2  # a and c are equal...
    assert len([n for n in fmus if "GPTController" in n]) == 3  # ...but different files
    from_json = cosim.simulate(scenario.load(path))
    from_ssp = cosim.simulate(run.load(package))
    assert from_json.names == from_ssp.names
    assert np.array_equal(from_json.data, from_ssp.data)
    assert not np.array_equal(from_json.column("controller.u"), from_json.column("faptc.u"))
