"""The native blocks: each one's C glue (``native_fmu/blocks/``) and generated headers, built by
:func:`build` (``gptc build``) into ``fmus/native/`` from the Python FMUs of the same names
(whose variables, units and annotations they copy)."""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, Sequence

from native_fmu import build_native, traced, variables

HERE = Path(__file__).resolve().parent
BLOCKS_DIR = HERE / "blocks"


@dataclass(frozen=True)
class NativeBlock:
    """A native FMU: ``name`` (that of the Python FMU it replaces), its ``glue`` file in
    native_fmu/blocks/ and its generated ``headers`` (file name -> function printing it)."""

    name: str
    glue: str
    headers: Dict[str, Callable[[], str]]

    def generated_headers(self) -> Dict[str, str]:
        """The generated headers' texts by file name."""
        return {name: make() for name, make in self.headers.items()}


def _shared(name: str) -> Callable[[], str]:
    """The text of native_fmu/blocks/``name``, glue that blocks share (inlined into each)."""
    def text() -> str:
        return (BLOCKS_DIR / name).read_text()
    return text


_vehicle_h = _shared("vehicle.h")      # the aircraft blocks' vehicle parameters
_chain_checks_h = _shared("chain_checks.h")  # the chain blocks' parameter checks


BLOCKS: Sequence[NativeBlock] = (
    NativeBlock("PTObserver", "pt_observer.c", {"ptobserver_laws.h": traced.observer_header,
                                                "chain_checks.h": _chain_checks_h}),
    NativeBlock("GPTController", "gpt_controller.c",
                {"gptcontroller_laws.h": traced.controller_header,
                 "chain_checks.h": _chain_checks_h}),
    NativeBlock("AircraftPlant", "aircraft_plant.c",
                {"aircraftplant_laws.h": traced.aircraft_header, "vehicle.h": _vehicle_h}),
    NativeBlock("FeedbackLinearization", "feedback_linearization.c",
                {"feedbacklinearization_laws.h": traced.linearization_header,
                 "vehicle.h": _vehicle_h}),
)


def build(block: NativeBlock, python_fmus: Path, dest: Path, extra_flags: Sequence[str] = ()) \
        -> Path:
    """Build ``dest/<name>.fmu`` of ``block`` from the Python FMU in ``python_fmus`` (the
    variables and annotations it copies); ``extra_flags``: more compiler flags."""
    return build_native.build(block.name, BLOCKS_DIR / block.glue, dest,
                              block.generated_headers(),
                              python_fmu=Path(python_fmus) / f"{block.name}.fmu",
                              extra_flags=extra_flags)


def stale(python_fmus: Path, dest: Path) -> Dict[str, str]:
    """{block name: reason} for every native FMU in ``dest`` that is missing or not built from
    the current sources (its GUID, a digest of them, differs from the one they give now);
    python_fmus: the folder of the Python FMUs it derives from."""
    problems = {}
    for block in BLOCKS:
        path = Path(dest) / f"{block.name}.fmu"
        try:
            built = variables.guid_of(build_native.python_model_description(path))
            expected = variables.guid_of(build_native.sources(
                block.name, BLOCKS_DIR / block.glue, block.generated_headers(),
                python_fmu=Path(python_fmus) / f"{block.name}.fmu")["modelDescription.xml"])
        except (OSError, KeyError, zipfile.BadZipFile) as exc:
            problems[block.name] = f"{path}: {exc}"
            continue
        if built != expected:
            problems[block.name] = f"{path} is stale: rebuild with gptc build"
    return problems
