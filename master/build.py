"""Build the project's FMUs from source into fmus/:  python master/build.py [--dest DIR]

First the aircraft's feedback linearisation is derived symbolically into
``gptc/_aircraft_generated.py`` and the controller's jet arithmetic is compiled into
``gptc/_backstepping_generated.py`` (each when stale).  Each FMU bundles its pythonfmu script, the
mathematics package ``gptc`` (with that generated module) and the adapter package ``gptc_fmi`` in
its resources, plus ``resources/gptc_build_info.json`` holding the SHA-256 digest of
those sources; :func:`stale_fmus` (and the test suite) compare it with the working tree.

Then each FMU is post-processed by ``fmu_front/build_front.py``: pythonfmu's linux64 library is
kept as ``binaries/linux64/libpythonfmu-export.so`` and our front library (``fmu_front.c``,
compiled once per build with the system C compiler) becomes ``binaries/linux64/<name>.so``, so
that the FMU loads in any host process, Python or not, with no LD_PRELOAD (see fmu_front.c);
``resources/libpython.txt`` records the Python of this build.  The front library's sources are
part of the digest.  linux64 only: the win64 binary pythonfmu ships is left as it is.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT / "fmu_front") not in sys.path:
    sys.path.insert(0, str(ROOT / "fmu_front"))
import build_front  # noqa: E402  (the front library: fmu_front/build_front.py)

BUILD_INFO = "resources/gptc_build_info.json"
PACKAGES = ("gptc", "gptc_fmi")


@dataclass(frozen=True)
class Block:
    name: str      # FMU model name and file stem
    script: str    # path of the pythonfmu script, relative to the project root


BLOCKS = (
    Block("ChainPlant", "plant_fmu/gptc_chain_plant.py"),
    Block("PTObserver", "observer_fmu/gptc_pt_observer.py"),
    Block("GPTController", "controller_fmu/gptc_gpt_controller.py"),
    Block("AircraftPlant", "plant_fmu/gptc_aircraft_plant.py"),
    Block("FeedbackLinearization", "controller_fmu/gptc_feedback_linearization.py"),
    Block("FAPTCController", "controller_fmu/gptc_faptc_controller.py"),
    Block("NATCCController", "controller_fmu/gptc_natcc_controller.py"),
)


def source_files(block: Block) -> List[Path]:
    """Every file whose content goes into the FMU (and this build script)."""
    files = [ROOT / block.script, Path(__file__).resolve()]
    for package in PACKAGES:
        files += sorted((ROOT / package).glob("*.py"))
    return files + build_front.sources()


def source_digest(block: Block) -> str:
    import pythonfmu

    h = hashlib.sha256(f"pythonfmu {pythonfmu.__version__}\n".encode())
    for f in source_files(block):
        h.update(f.relative_to(ROOT).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def build(block: Block, dest: Path, front: Optional[Path] = None) -> Path:
    """Build one FMU into dest and return its path.  front: the compiled front library (from
    build_front.compile_library; compiled here when not given)."""
    from pythonfmu import FmuBuilder

    with tempfile.TemporaryDirectory(prefix="gptc_build_") as tmp:
        info = Path(tmp) / Path(BUILD_INFO).name
        info.write_text(json.dumps({"block": block.name, "sources_sha256": source_digest(block)},
                                   indent=1))
        fmu = FmuBuilder.build_FMU(ROOT / block.script, dest=Path(tmp) / f"{block.name}.fmu",
                                   project_files=[ROOT / p for p in PACKAGES] + [info],
                                   canGetAndSetFMUstate=True, canSerializeFMUstate=True)
        if front is None:
            front = build_front.compile_library(Path(tmp) / "front.so")
        build_front.wrap(Path(fmu), front)
        # atomic replacement: a process reading the old FMU is not disturbed
        target = Path(dest) / f"{block.name}.fmu"
        part = target.with_suffix(".fmu.part")
        shutil.copyfile(fmu, part)
        os.replace(part, target)
    return target


def stale_fmus(fmu_dir: Path = ROOT / "fmus") -> Dict[str, str]:
    """{block name: reason} for every FMU in fmu_dir that is missing or not built from the
    current sources."""
    problems = {}
    for block in BLOCKS:
        path = fmu_dir / f"{block.name}.fmu"
        if not path.is_file():
            problems[block.name] = f"{path} is missing"
            continue
        with zipfile.ZipFile(path) as z:
            try:
                info = json.loads(z.read(BUILD_INFO))
            except KeyError:
                problems[block.name] = f"{path} has no {BUILD_INFO}"
                continue
        if info.get("sources_sha256") != source_digest(block):
            problems[block.name] = f"{path} is stale: rebuild with python master/build.py"
    return problems


def main(argv: List[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dest", type=Path, default=ROOT / "fmus", help="output folder")
    args = parser.parse_args(argv)
    args.dest.mkdir(parents=True, exist_ok=True)
    sys.path.insert(0, str(ROOT))  # the scripts import gptc and gptc_fmi while being built
    from gptc import aircraft_symbolic, backstepping_codegen

    aircraft_symbolic.load()  # F, B and the vector field, derived symbolically (if stale)
    print(f"generated {aircraft_symbolic.TARGET.relative_to(ROOT)}")
    backstepping_codegen.ensure()  # straight-line controller code, n = 1..4 (if stale)
    print(f"generated {backstepping_codegen.TARGET.relative_to(ROOT)}")
    with tempfile.TemporaryDirectory(prefix="gptc_front_") as tmp:
        try:
            front = build_front.compile_library(Path(tmp) / "front.so")
        except build_front.BuildError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        for block in BLOCKS:
            print(f"built {build(block, args.dest, front)}")
    sys.path.insert(0, str(ROOT / "cplant_fmu"))
    import build_cplant  # the C chain plant (issue 5): compiled with the system C compiler

    print(f"built {build_cplant.build(args.dest)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
