"""Build the project's FMUs from source into fmus/:
``gptc build [--dest DIR] [--native | --python] [--force] [--win64]``

First the aircraft's feedback linearisation is derived symbolically into
``gptc/_aircraft_generated.py`` and the controller's jet arithmetic is compiled into
``gptc/_backstepping_generated.py`` (each when stale).  Each FMU bundles its pythonfmu script, the
mathematics package ``gptc`` (with that generated module) and the adapter package ``gptc_fmi`` in
its resources, plus ``resources/gptc_build_info.json`` holding the SHA-256 digest of
those sources; :func:`stale_fmus` (and the test suite) compare it with the working tree.

Each block is also built as an FMI 3.0 FMU into ``DIR/fmi3/`` (:data:`BLOCKS3`: its pythonfmu3
script, the same packages and build info), which keeps pythonfmu3's binary (docs/fmus.md).

Then each FMI 2.0 FMU is post-processed by ``fmu_front/build_front.py``: our front library (the C
sources in ``fmu_front/``, compiled once per build with the system C compiler) becomes
``binaries/linux64/<name>.so`` in place of pythonfmu's binaries, so that the FMU loads in any
host process, Python or not, with no LD_PRELOAD, checks every call, and never takes its host
down (see fmu_front/front.h); ``resources/fmu_front.txt`` records the Python of this build, the
GUID and the slave.  The front library's sources are part of the digest.  linux64 only.

An FMU that is already built from the current sources (same digest, same Python recorded) is
kept as it is, unless --force; the C chain plant (cplant_fmu/build_cplant.py) is always
rebuilt (0.3 s).  A progress bar (on a terminal) names the step under way, and one line per
step says what was generated or built and how long it took.  From cold (no generated modules,
no FMUs) the build takes 5-7 s here (2 cores, shared; 2.5-3 s of it generate the controller
code for n = 1..4, 1-2 s the aircraft's F and B, with gptc/cse.py); with every FMU fresh, under
1 s.

Last, the native FMUs (issue 21, :mod:`native_fmu.catalog`) go to ``DIR/native/``: each is C
generated from the same Python functions (:mod:`gptc.ccode`) on the shared runtime, with the
variables and annotations of the Python FMU of its name (so those must be built first); they are
always rebuilt (about 1 s each).  ``--native`` builds only them (and CChainPlant), ``--python``
only the Python FMUs; the default, both.

The C FMUs (CChainPlant and the native ones) are linux64 only, unless ``--win64``: then each
also gets ``binaries/win64/<id>.dll``, cross-built from its sources and tested before it goes
in (:func:`native_fmu.cross.add_tested_win64`: under Wine, 1000 steps of 1 ms with the default
parameters, every Real output finite and equal to linux64's within
:data:`native_fmu.cross.TOLERANCE`; the line of each FMU gives the measured max difference), so
an FMU declares only the platforms that were tested.  ``--win64`` without a win64 C compiler or
without Wine is an error (exit 2) and builds nothing; it adds about 3 s per FMU (the first zig
build on a machine compiles zig's Windows C runtime once, ~100 s, and says so).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
import tempfile
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional

ROOT = Path(__file__).resolve().parent.parent
from cplant_fmu import build_cplant  # the C chain plant (issue 5), compiled with the system C compiler
from fmu_front import build_front  # the front library
from native_fmu import catalog, cross, hosts  # the native FMUs (issue 21), their win64 builds

from master import cli
from master.errors import UsageError

BUILD_INFO = "resources/gptc_build_info.json"
PACKAGES = ("gptc", "gptc_fmi")


@dataclass(frozen=True)
class Block:
    """One of the project's FMUs."""

    name: str      # FMU model name and file stem
    script: str    # path of the pythonfmu (or pythonfmu3) script, relative to the project root
    fmi: int = 2   # its FMI version: 2 (pythonfmu, the front library) or 3 (pythonfmu3, in fmi3/)

    @property
    def folder(self) -> str:
        """The FMU's folder relative to the build's DIR ("" or "fmi3")."""
        return FMI3_DIR if self.fmi == 3 else ""


BLOCKS = (
    Block("ChainPlant", "plant_fmu/gptc_chain_plant.py"),
    Block("PTObserver", "observer_fmu/gptc_pt_observer.py"),
    Block("GPTController", "controller_fmu/gptc_gpt_controller.py"),
    Block("AircraftPlant", "plant_fmu/gptc_aircraft_plant.py"),
    Block("FeedbackLinearization", "controller_fmu/gptc_feedback_linearization.py"),
    Block("FAPTCController", "controller_fmu/gptc_faptc_controller.py"),
    Block("NATCCController", "controller_fmu/gptc_natcc_controller.py"),
)
FMI3_DIR = "fmi3"
#: the FMI 3.0 twin of every block: its script is the FMI 2.0 one's name with a 3
BLOCKS3 = tuple(Block(b.name, b.script.replace(".py", "3.py"), 3) for b in BLOCKS)


def source_files(block: Block) -> List[Path]:
    """Every file whose content goes into the FMU of ``block`` (and this build script)."""
    files = [ROOT / block.script, Path(__file__).resolve()]
    for package in PACKAGES:
        files += sorted((ROOT / package).glob("*.py"))
    return files + (build_front.sources() if block.fmi == 2 else [])


def _pythonfmu(block: Block):
    """The pythonfmu package that builds ``block``: pythonfmu (FMI 2.0) or pythonfmu3."""
    import pythonfmu
    import pythonfmu3

    return pythonfmu if block.fmi == 2 else pythonfmu3


def source_digest(block: Block) -> str:
    """SHA-256 of the pythonfmu(3) version and the :func:`source_files` of ``block`` (each: its
    relative name, NUL, its content, NUL): the ``sources_sha256`` of the FMU's build info."""
    package = _pythonfmu(block)
    h = hashlib.sha256(f"{package.__name__} {package.__version__}\n".encode())
    for f in source_files(block):
        h.update(f.relative_to(ROOT).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def build(block: Block, dest: Path, front: Optional[Path] = None,
          front3: Optional[Path] = None) -> Path:
    """Build the FMU of ``block`` into dest (its FMI 3.0 ones into dest/fmi3/) and return its
    path.  front, front3: the compiled front libraries of FMI 2.0 and FMI 3.0 (from
    build_front.compile_library; compiled here when not given), the binary of an FMI 2.0 and
    an FMI 3.0 FMU (pythonfmu's and pythonfmu3's own are replaced)."""
    from gptc_fmi.block import module_digest  # the digest the FMU checks at load time

    modules = [(p, ROOT / p) for p in PACKAGES] + [(Path(block.script).stem, ROOT / block.script)]
    with tempfile.TemporaryDirectory(prefix="gptc_build_") as tmp:
        info = Path(tmp) / Path(BUILD_INFO).name
        info.write_text(json.dumps({"block": block.name, "sources_sha256": source_digest(block),
                                    "modules_sha256": {name: module_digest(path)
                                                       for name, path in modules}}, indent=1))
        state = "FMUstate" if block.fmi == 2 else "FMUState"  # (the standards' spellings)
        fmu = _pythonfmu(block).FmuBuilder.build_FMU(
            ROOT / block.script, dest=Path(tmp) / f"{block.name}.fmu",
            project_files=[ROOT / p for p in PACKAGES] + [info],
            **{f"canGetAndSet{state}": True, f"canSerialize{state}": True},
            **({} if block.fmi == 2 else {"canHandleVariableCommunicationStepSize": True}))
        if block.fmi == 2:
            if front is None:
                front = build_front.compile_library(Path(tmp) / "front.so")
            build_front.wrap(Path(fmu), front)
        else:
            if front3 is None:
                front3 = build_front.compile_library(Path(tmp) / "front3.so", fmi=3)
            build_front.wrap3(Path(fmu), front3)
        # atomic replacement: a process reading the old FMU is not disturbed
        target = Path(dest) / block.folder / f"{block.name}.fmu"
        target.parent.mkdir(parents=True, exist_ok=True)
        part = target.with_suffix(".fmu.part")
        shutil.copyfile(fmu, part)
        os.replace(part, target)
    return target


def stale_fmus(fmu_dir: Path = ROOT / "fmus", blocks=BLOCKS + BLOCKS3) -> Dict[str, str]:
    """{block name (fmi3/name for FMI 3.0): reason} for every FMU of ``blocks`` in fmu_dir that
    is missing or not built from the current sources."""
    problems = {}
    for block in blocks:
        key = f"{block.folder}/{block.name}".lstrip("/")
        path = fmu_dir / block.folder / f"{block.name}.fmu"
        if not path.is_file():
            problems[key] = f"{path} is missing"
            continue
        with zipfile.ZipFile(path) as z:
            try:
                info = json.loads(z.read(BUILD_INFO))
            except KeyError:
                problems[key] = f"{path} has no {BUILD_INFO}"
                continue
        if info.get("sources_sha256") != source_digest(block):
            problems[key] = f"{path} is stale: rebuild with gptc build"
    return problems


def fresh(block: Block, fmu_dir: Path) -> bool:
    """Whether fmu_dir holds block's FMU built from the current sources (digest) and, for an FMI
    2.0 FMU, by the Python running now (the front library's record).

    block: the block; fmu_dir: the folder of the FMUs."""
    path = Path(fmu_dir) / block.folder / f"{block.name}.fmu"
    try:
        with zipfile.ZipFile(path) as z:
            info = json.loads(z.read(BUILD_INFO))
            record = z.read(build_front.RECORD).decode() if block.fmi == 2 else None
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return False
    return (info.get("sources_sha256") == source_digest(block)
            and (record is None or build_front.python_part(record) == build_front.python_part(
                build_front.record_text())))


def _generated_is_fresh(module) -> bool:
    """Whether a code generator's module (module.TARGET) exists and records the digest of its
    current sources (module.source_digest())."""
    try:
        text = module.TARGET.read_text()
    except OSError:
        return False
    return f'SOURCE_DIGEST = "{module.source_digest()}"' in text


def add_arguments(parser) -> None:
    """The command line's arguments (see the module docstring), added to ``parser``."""
    parser.add_argument("--dest", type=Path, default=ROOT / "fmus", metavar="DIR",
                        help="folder the FMUs are written to (default: fmus/ of the project)")
    kinds = parser.add_mutually_exclusive_group()
    kinds.add_argument("--native", action="store_true",
                       help="build only the native FMUs (DIR/native/, from the Python FMUs in "
                            "DIR, which must be built) and CChainPlant (default: both kinds)")
    kinds.add_argument("--python", action="store_true",
                       help="build only the Python FMUs (default: both kinds)")
    parser.add_argument("--force", action="store_true",
                        help="rebuild every FMU, also those already built from the current "
                             "sources (default: off, only missing or stale ones are built)")
    parser.add_argument("--win64", action="store_true",
                        help="also cross-build the C FMUs' win64 DLLs, each tested under Wine "
                             "against linux64 before it goes in (needs a win64 C compiler and "
                             "Wine; default: off, the C FMUs are linux64 only)")


def _build_c_fmus(args, native: bool, done, describe) -> int:
    """Build CChainPlant and (when ``native``) the native FMUs into ``args.dest`` and, with
    ``args.win64``, add to each its win64 DLL tested under Wine; returns how many FMUs were
    built.  done(message, since): a step's line; describe(text): the step under way.
    BuildError as the builds."""
    with tempfile.TemporaryDirectory(prefix="gptc_win64_hosts_") as tmp:
        if args.win64:
            t0 = time.perf_counter()
            if cross.first_zig_build():
                from tqdm import tqdm

                tqdm.write("compiling zig's Windows C runtime once (about 100 s; cached for "
                           "later builds)")
            describe("compiling the C host for linux64 and win64")
            native_hosts = cross.compile_hosts(hosts.NATIVE_HOST, Path(tmp))
            done("compiled  native_fmu/native_host.c for linux64 and win64 (the test host)", t0)
        t0 = time.perf_counter()
        describe("building CChainPlant.fmu")
        made = [build_cplant.build(args.dest)]
        done(f"built     {made[0]}", t0)
        for block in catalog.BLOCKS if native else ():
            t0 = time.perf_counter()
            describe(f"building native/{block.name}.fmu")
            made.append(catalog.build(block, args.dest, args.dest / "native"))
            done(f"built     {made[-1]} (native)", t0)
        for fmu in made if args.win64 else ():
            t0 = time.perf_counter()
            describe(f"win64 of {fmu.name}, tested under Wine")
            worst = cross.add_tested_win64(fmu, native_hosts)
            done(f"win64     {fmu}: tested under Wine, {cross.STEPS} steps, "
                 f"max |win64 - linux64| = {worst!r}", t0)
    return len(made)


def execute(args) -> int:
    """Command line: see the module docstring.  args: the parsed arguments."""
    if args.win64 and args.python:
        raise UsageError(["--win64 builds the C FMUs' DLLs, which --python does not build"])
    if args.win64 and cross.unavailable():
        return cli.fail([cross.unavailable()], "--win64")
    args.dest.mkdir(parents=True, exist_ok=True)
    from tqdm import tqdm

    from gptc import aircraft_symbolic, backstepping_codegen

    start = time.perf_counter()
    generators = (
        (aircraft_symbolic, aircraft_symbolic.load,
         "aircraft F, B and vector field (sympy, eq. 7)"),
        (backstepping_codegen, backstepping_codegen.ensure,
         f"controller code, n = 1..{backstepping_codegen.N_MAX} (sympy cse)"))
    python, native = not args.native, not args.python
    if not python and stale_fmus(args.dest, BLOCKS):
        print(f"error: --native: the native FMUs copy the variables of the Python FMUs in "
              f"{args.dest}, which are missing or stale: "
              f"{'; '.join(stale_fmus(args.dest, BLOCKS).values())} (run gptc build)",
              file=sys.stderr)
        return 1
    # generators, front library, FMUs, C plant, native FMUs; with --win64 the hosts and each test
    c_fmus = 1 + len(catalog.BLOCKS) * native
    python_fmus = BLOCKS + BLOCKS3
    steps = ((len(generators) + 1 + len(python_fmus)) * python + c_fmus * (1 + args.win64)
             + args.win64)
    built = 0
    with tqdm(total=steps, desc="build", unit="step", disable=None, leave=False) as bar:
        def done(message: str, since: Optional[float] = None) -> None:
            took = "" if since is None else f" ({time.perf_counter() - since:.1f} s)"
            tqdm.write(message + took)
            bar.update()

        for module, make, what in generators if python else ():
            name = module.TARGET.relative_to(ROOT)
            t0 = time.perf_counter()
            if _generated_is_fresh(module):
                done(f"fresh     {name}: {what}")
                continue
            bar.set_description(f"generating {name}")
            make()
            done(f"generated {name}: {what}", t0)
        todo = [b for b in python_fmus if python and (args.force or not fresh(b, args.dest))]
        with tempfile.TemporaryDirectory(prefix="gptc_front_") as tmp:
            t0 = time.perf_counter()
            fronts = {}
            if python and todo:
                bar.set_description("compiling the front libraries")
                try:
                    fronts = {fmi: build_front.compile_library(Path(tmp) / f"front{fmi}.so",
                                                               fmi=fmi)
                              for fmi in sorted({b.fmi for b in todo})}
                except build_front.BuildError as exc:
                    print(f"error: {exc}", file=sys.stderr)
                    return 1
                done(f"compiled  fmu_front/*.c (the FMUs' library, FMI "
                     f"{' and '.join(f'{v}.0' for v in fronts)})", t0)
            elif python:
                done("skipped   fmu_front/*.c (every Python FMU is fresh)")
            for block in python_fmus if python else ():
                t0 = time.perf_counter()
                if block not in todo:
                    done(f"fresh     {args.dest / block.folder / block.name}.fmu (--force "
                         f"rebuilds it)")
                    continue
                bar.set_description(f"building {block.name}.fmu")
                done(f"built     {build(block, args.dest, fronts.get(2), fronts.get(3))}", t0)
                built += 1
        try:
            built += _build_c_fmus(args, native, done, bar.set_description)
        except build_front.BuildError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
    total = (len(python_fmus) * python + 1 + len(catalog.BLOCKS) * native)
    print(f"{built} FMU(s) built, {total - built} fresh, in {args.dest} "
          f"({time.perf_counter() - start:.1f} s)")
    return 0


def main(argv=None) -> int:
    """Command line: see the module docstring.  argv: the arguments (default:
    sys.argv[1:]).  Returns the exit status."""
    return cli.command_main(sys.modules[__name__], argv)

