"""Cross-build C sources for win64 (x86_64 Windows) and put the DLL into an FMU.

The compiler (:func:`win64_compiler`) is one a user gets without a system package: zig's C
compiler from the ``ziglang`` wheel (a dependency of the project) as ``python -m ziglang cc
-target x86_64-windows-gnu``; without it ``x86_64-w64-mingw32-gcc`` on PATH (mingw-w64).  Both
link their C runtime support and winpthreads statically (mingw-gcc with ``-static``), so a DLL
imports only DLLs every Windows has (KERNEL32 and the C runtime, ``api-ms-win-crt-*`` / UCRT with
zig, msvcrt with mingw-gcc): it loads on a plain Windows 10 or later, with nothing installed.
The DLL exports what its sources declare ``__declspec(dllexport)``, which the standard FMI 2.0
header ``fmi2Functions.h`` does for every fmi2* function on ``_WIN32``.

Floating point as on linux64: ``-O2 -ffp-contract=off`` (no fused multiply-add; x86_64 does its
double arithmetic in SSE2, so + - * / and sqrt give the same bits as the linux64 build).  The
math library is not glibc's but zig's or mingw-w64's, linked into the DLL (so Wine runs the
same exp as Windows), and it is not glibc's bit for bit: of 20000 random arguments (zig's,
measured under Wine) exp differs in 10 %, tanh 8 %, tan 4 %, sin and cos 3 %, pow 0.07 %, log
in none, by at most 2 ulp.  A loop carries that: the Sec. 4.1 loop's u ends 3.5e-14 from
linux64's after 10 s (the C plant alone, whose sin is hit at every step: no difference).

What a win64 binary in an FMU means ("the FMU declares only the platforms that were tested"):
``gptc build`` makes the C FMUs linux64 only; ``gptc build --win64`` adds
``binaries/win64/<id>.dll`` with :func:`add_tested_win64`, which builds it into a copy
(:func:`add_win64`) and lets it in only when :func:`check` passes: native_fmu/native_host.c,
built for both platforms by :func:`compile_hosts`, runs the FMU with its defaults for
:data:`STEPS` steps of 1 ms, the win64 host under Wine (:func:`wine`: wine64 or wine on PATH,
else Debian's :data:`DEBIAN_WINE64`; :func:`wine_env`: one prefix per user under the temporary
folder, ``WINEDEBUG=-all``), and every Real output must be finite and within :data:`TOLERANCE`
of linux64's (:func:`compare`).  Without Wine or a compiler (:func:`unavailable`) there is no
win64 build.  tests/native_fmu/test_win64.py checks the DLLs' PE exports and imports and, under
Wine, runs the Sec. 4.1 loop in native_fmu/loop_host.c for both platforms.  The first zig
build on a machine compiles zig's Windows C runtime (~100 s on 2 shared cores, then cached;
:func:`first_zig_build` guesses it beforehand).
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

from fmu_front.build_front import BuildError, fmi2_headers, replace_atomically
from native_fmu import hosts

#: every build's flags: the floating-point discipline of linux64's, and no symbol table (-s:
#: 96 kB instead of 245 kB for the C plant; the export table, a DLL's interface, stays)
FLAGS = ["-O2", "-ffp-contract=off", "-s"]
MINGW_GCC = "x86_64-w64-mingw32-gcc"
#: Wine's win64 loader where Debian's wine64 package puts it (not on PATH)
DEBIAN_WINE64 = Path("/usr/lib/wine/wine64")
#: the check's run: steps of 1 ms
STEPS = 1000
#: the bound on |win64 - linux64| of an output, relative to max(1, |linux64|): zig's and
#: mingw-w64's exp, pow, tan, ... may differ from glibc's in the last bit (2e-16 relative), and a
#: stable loop keeps that small (the Sec. 4.1 loop, 10 s: 3.5e-14 on u, measured); a wrong build
#: (an ABI or calling-convention fault, another law) is off by far more
TOLERANCE = 1e-9


def win64_compiler() -> Optional[List[str]]:
    """The command (a list to which flags and sources are appended) that runs a C compiler for
    x86_64 Windows: zig's from the ``ziglang`` package of this Python, else mingw-w64's gcc on
    PATH with ``-static``; None when there is neither."""
    if importlib.util.find_spec("ziglang") is not None:
        return [sys.executable, "-m", "ziglang", "cc", "-target", "x86_64-windows-gnu"]
    gcc = shutil.which(MINGW_GCC)
    return [gcc, "-static"] if gcc else None


def compile_win64(sources: Sequence[Path], include_dirs: Sequence[Path], out: Path,
                  extra_flags: Sequence[str] = ()) -> Path:
    """Compile the C ``sources`` (with ``-I`` each of ``include_dirs``, :data:`FLAGS` and then
    ``extra_flags``) into ``out``: a DLL when its name ends in ``.dll``, a console program when
    it ends in ``.exe``.  ``out`` is replaced by a rename (the compiler's other outputs, zig's .pdb
    and .lib, are dropped).  Returns ``out``; BuildError without a compiler or with the
    compiler's output when it fails (its warnings go to stderr)."""
    out = Path(out)
    kinds = {".dll": ["-shared"], ".exe": []}
    if out.suffix not in kinds:
        raise BuildError(f"{out.name}: a win64 build makes a .dll or an .exe")
    cc = win64_compiler()
    if cc is None:
        raise BuildError(f"no win64 C compiler: pip install ziglang, or put {MINGW_GCC} "
                         "(mingw-w64) on PATH")
    with tempfile.TemporaryDirectory(prefix="gptc_win64_") as tmp:
        built = Path(tmp) / out.name
        cmd = [*cc, *kinds[out.suffix], *FLAGS, *[f"-I{d}" for d in include_dirs],
               *extra_flags, *map(str, sources), "-o", str(built)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise BuildError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
        if proc.stderr.strip():
            print(proc.stderr, file=sys.stderr)
        replace_atomically(built, out)
    return out


def add_win64(fmu: Path, extra_flags: Sequence[str] = ()) -> Path:
    """Build the FMU's win64 binary from its own sources and put it into the FMU: the C files
    its modelDescription.xml lists under ``CoSimulation/SourceFiles``, taken from its
    ``sources/`` folder (also the include folder, with the FMI 2.0 headers), compiled by
    :func:`compile_win64` (with ``extra_flags``) into ``binaries/win64/<modelIdentifier>.dll``,
    which replaces one already there.  The FMU is rewritten into a sibling file and renamed
    over the old one.  Returns ``fmu``; BuildError as :func:`compile_win64`, or when the FMU
    lists no sources."""
    fmu = Path(fmu)
    with tempfile.TemporaryDirectory(prefix="gptc_win64_fmu_") as tmp:
        partial = Path(tmp) / fmu.name
        with zipfile.ZipFile(fmu) as z, zipfile.ZipFile(partial, "w") as new:
            cs = ET.fromstring(z.read("modelDescription.xml")).find("CoSimulation")
            files = [] if cs is None else [f.get("name") for f in cs.iterfind("SourceFiles/File")]
            if not files:
                raise BuildError(f"{fmu}: its modelDescription.xml lists no co-simulation sources")
            member = f"binaries/win64/{cs.get('modelIdentifier')}.dll"
            z.extractall(tmp, [n for n in z.namelist() if n.startswith("sources/")])
            sources = Path(tmp) / "sources"
            dll = compile_win64([sources / f for f in files], [sources, fmi2_headers()],
                                Path(tmp) / Path(member).name, extra_flags)
            for info in z.infolist():
                if info.filename != member:
                    new.writestr(info, z.read(info))
            info = zipfile.ZipInfo(member, date_time=(2020, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o755 << 16
            new.writestr(info, dll.read_bytes())
        replace_atomically(partial, fmu)
    return fmu


def first_zig_build() -> bool:
    """Whether the next zig build is likely the machine's first for Windows, which compiles
    zig's Windows C runtime (mingw-w64's CRT, ~100 s on 2 shared cores) into zig's global cache:
    zig is the compiler and no ``libmingw32.lib`` is in that cache (``ZIG_GLOBAL_CACHE_DIR``,
    else ``$XDG_CACHE_HOME/zig``, else ``~/.cache/zig``).  A heuristic: a cache holding it for
    another zig version also says no."""
    cc = win64_compiler()
    if cc is None or "ziglang" not in cc:
        return False
    cache = os.environ.get("ZIG_GLOBAL_CACHE_DIR") or Path(
        os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "zig"
    return next(Path(cache).glob("o/*/libmingw32.lib"), None) is None


def wine() -> Optional[str]:
    """Wine's loader of win64 programs: wine64 or wine on PATH, else :data:`DEBIAN_WINE64`;
    None when there is none."""
    found = shutil.which("wine64") or shutil.which("wine")
    return found or (str(DEBIAN_WINE64) if DEBIAN_WINE64.is_file() else None)


def wine_env() -> Dict[str, str]:
    """The environment of a Wine run: this one with ``WINEPREFIX`` one prefix per user under
    the temporary folder (``gptc-wine-<uid>``, made by Wine at its first start, ~5-20 s, and
    kept for the next run) and ``WINEDEBUG=-all`` (no Wine diagnostics on stderr)."""
    prefix = Path(tempfile.gettempdir()) / f"gptc-wine-{os.getuid()}"
    return {**os.environ, "WINEPREFIX": str(prefix), "WINEDEBUG": "-all"}


def windows_path(path: Path) -> str:
    """``path`` as a win64 program under Wine names it: drive Z: is / in a Wine prefix."""
    return "Z:" + str(Path(path).resolve()).replace("/", "\\")


def run_wine(cmd: Sequence[str], timeout: float = 300) -> subprocess.CompletedProcess:
    """Run the win64 program ``cmd[0]`` with the arguments ``cmd[1:]`` under :func:`wine` in
    :func:`wine_env` (at most ``timeout`` seconds); stdout and stderr captured as text."""
    return subprocess.run([wine(), *map(str, cmd)], capture_output=True, text=True,
                          timeout=timeout, env=wine_env())


def unavailable() -> Optional[str]:
    """Why win64 binaries cannot be built and tested here (no compiler, no Wine), as one
    sentence; None when they can."""
    if win64_compiler() is None:
        return f"no win64 C compiler (pip install ziglang, or put {MINGW_GCC} on PATH)"
    if wine() is None:
        return ("Wine is not installed (wine64 or wine on PATH, or "
                f"{DEBIAN_WINE64}): a win64 binary cannot be tested here")
    return None


def compile_hosts(source: Path, folder: Path) -> Tuple[Path, Path]:
    """The C host ``source`` (native_fmu/native_host.c or loop_host.c) compiled into
    ``folder`` for linux64 (:func:`native_fmu.hosts.compile_linux64`) and for win64
    (:func:`compile_win64`, an .exe); returns (linux64 program, win64 program)."""
    stem = Path(source).stem
    return (hosts.compile_linux64(source, Path(folder) / stem),
            compile_win64([source], [fmi2_headers()], Path(folder) / f"{stem}.exe",
                          hosts.WARNINGS))


def check(fmu: Path, native_hosts: Tuple[Path, Path], steps: int = STEPS) -> float:
    """Test the win64 binary of the FMU at ``fmu`` against its linux64 binary: ``native_hosts`` (native_host.c
    as :func:`compile_hosts` builds it) each instantiate the FMU, initialise it with its
    default parameters and inputs, take ``steps`` steps of 1 ms and print every Real output,
    the linux64 host on linux64, the win64 host under Wine.  Returns max |win64 - linux64|;
    BuildError when a run fails or :func:`compare` finds a difference."""
    with tempfile.TemporaryDirectory(prefix="gptc_win64_check_") as tmp:
        with zipfile.ZipFile(fmu) as z:
            z.extractall(tmp)
            md = ET.fromstring(z.read("modelDescription.xml"))
        ident = md.find("CoSimulation").get("modelIdentifier")
        args = ["-r", "1", "-s", str(steps)]
        for v in md.iterfind("ModelVariables/ScalarVariable"):
            if v.get("causality") == "output" and v.find("Real") is not None:
                args += ["-o", v.get("valueReference")]
        linux = hosts.outputs(subprocess.run(
            [str(native_hosts[0]), *args, f"{tmp}:{ident}:{md.get('guid')}"],
            capture_output=True, text=True, timeout=300))
        win = hosts.outputs(run_wine(
            [native_hosts[1], *args, f"{windows_path(Path(tmp))}:{ident}:{md.get('guid')}"]))
    return compare(win, linux, str(fmu))


def compare(win: Dict[str, float], linux: Dict[str, float], what: str) -> float:
    """max |win64 - linux64| of two runs' outputs ``win`` and ``linux``
    (:func:`native_fmu.hosts.outputs`), which
    must be the same outputs, all finite, each within :data:`TOLERANCE` relative to
    max(1, |linux64|); BuildError naming ``what`` otherwise."""
    worst = hosts.max_difference(win, linux)
    off = [k for k in linux if abs(win[k] - linux[k]) > TOLERANCE * max(1.0, abs(linux[k]))]
    if off:
        raise BuildError(f"{what}: win64 differs from linux64 beyond {TOLERANCE:g} (relative): "
                         + ", ".join(f"{k}: {win[k]!r} vs {linux[k]!r}" for k in off))
    return worst


def add_tested_win64(fmu: Path, native_hosts: Tuple[Path, Path], steps: int = STEPS) -> float:
    """Add the win64 binary to ``fmu`` (:func:`add_win64`) only when it passes :func:`check`:
    built and checked in a temporary copy, which then replaces ``fmu`` atomically (a failure
    leaves ``fmu`` as it was); ``native_hosts`` and ``steps`` as for :func:`check`.  Returns
    the check's max |win64 - linux64|."""
    with tempfile.TemporaryDirectory(prefix="gptc_win64_tested_") as tmp:
        copy = Path(tmp) / Path(fmu).name
        shutil.copyfile(fmu, copy)
        worst = check(add_win64(copy), native_hosts, steps)
        replace_atomically(copy, Path(fmu))
    return worst
