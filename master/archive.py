"""FMU and SSP archives as untrusted input: bounded reading, bounded extraction, confined names.

An archive is a zip file that someone else made.  Before anything is extracted or parsed the
master checks its directory (:func:`archive_problem`): the number of members, the total size
they unpack to (``Limits.unpacked``, default 1 GiB: a 2.8 MB zip bomb that unpacks to 2 GiB is
refused before a byte is written) and every member name (no absolute path, no ``..``, no
backslash or drive letter, no NUL, each part at most NAME_MAX bytes).  XML members
(``modelDescription.xml``, ``SystemStructure.ssd``) are read only up to ``Limits.xml`` bytes
(default 64 MiB; lxml needs about 20 times the file's size in memory).  :func:`extract` then
writes the members itself, counting the bytes it actually writes (the declared sizes bound what
zipfile decompresses, and the count is checked again), and removes the folder when anything goes
wrong, so a failed extraction leaves nothing behind.

The limits are process-wide (:data:`LIMITS`); ``master/run.py --max-unpacked-size`` and
``--max-xml-size`` raise them for an FMU that really is that large.

:func:`extracted` keeps one extracted copy of each FMU per process (the FMUs' libraries stay
loaded for the life of the process, see master.cosim) and removes them all at exit.
"""

from __future__ import annotations

import atexit
import os
import re
import shutil
import stat
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Optional

from master.errors import MasterError

GiB, MiB = 2**30, 2**20


@dataclass
class Limits:
    """What an archive may hold: total ``unpacked`` bytes, bytes of one ``xml`` member, the
    number of ``members``."""

    unpacked: int = 1 * GiB
    xml: int = 64 * MiB
    members: int = 100_000


#: The limits in force in this process (set from the command line by master/run.py).
LIMITS = Limits()

_OPTION = {"unpacked": "--max-unpacked-size", "xml": "--max-xml-size"}
_NAME_MAX = 255        # bytes of one path component (Linux)
_PATH_MAX = 4000       # bytes of a member path (PATH_MAX 4096 less room for the folder)
_CHUNK = 1 << 20


class ArchiveError(MasterError):
    """An archive is refused or cannot be extracted; the message says why (one line)."""


def size_text(n: float) -> str:
    """The byte count ``n`` for messages: 2.0 GiB, 64 MiB, 512 bytes."""
    for unit, size in (("GiB", GiB), ("MiB", MiB), ("KiB", 1024)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} bytes"


def parse_size(text: str) -> int:
    """A byte count from the command line (``text``): an integer with an optional K, M, G or T
    suffix (powers of 1024), e.g. ``2G``, ``512M``, ``1000000``; raises ValueError."""
    m = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([KMGT]?)i?B?\s*", str(text), flags=re.IGNORECASE)
    if not m:
        raise ValueError(f"expected a size such as 2G, 512M or 1000000, got {text!r}")
    value = float(m.group(1)) * 1024 ** " KMGT".index(m.group(2).upper() or " ")
    if not 1 <= value <= 2**62:
        raise ValueError(f"expected a size between 1 byte and 4 EiB, got {text!r}")
    return int(value)


def member_problem(name: str) -> Optional[str]:
    """What is wrong with a member name of an archive, if anything: it must be a relative
    path inside the archive, with forward slashes, no ``..`` part, no NUL, each part at most
    NAME_MAX bytes."""
    if "\0" in name:
        return f"member name {name[:80]!r} contains a NUL character"
    if "\\" in name or name.startswith("/") or re.match(r"^[A-Za-z]:", name):
        return f"member {name[:80]!r} is not a relative path with forward slashes"
    parts = [p for p in name.split("/") if p not in ("", ".")]
    if ".." in parts:
        return f"member {name[:80]!r} points outside the archive (a '..' part)"
    long = [p for p in parts if len(p.encode("utf-8", "surrogateescape")) > _NAME_MAX]
    if long:
        return (f"member {name[:60]!r}... has a name part of {len(long[0].encode())} bytes, "
                f"more than the file-name limit of {_NAME_MAX}")
    if len(name.encode("utf-8", "surrogateescape")) > _PATH_MAX:
        return f"member name of {len(name.encode())} bytes is longer than {_PATH_MAX}"
    return None


def archive_problem(zf: zipfile.ZipFile, limits: Optional[Limits] = None) -> Optional[str]:
    """What makes the archive unacceptable, from its directory alone (nothing is
    decompressed): too many members, too large unpacked, an unsafe member name.

    zf: the open archive; limits: the limits (default :data:`LIMITS`)."""
    limits = limits or LIMITS
    infos = zf.infolist()
    if len(infos) > limits.members:
        return f"it has {len(infos)} members, more than the limit of {limits.members}"
    total = 0
    for info in infos:
        problem = member_problem(info.filename)
        if problem:
            return problem
        total += info.file_size
    if total > limits.unpacked:
        return (f"it unpacks to {size_text(total)}, more than the limit of "
                f"{size_text(limits.unpacked)} ({_OPTION['unpacked']} raises it)")
    return None


def read_member(zf: zipfile.ZipFile, name: str, limits: Optional[Limits] = None) -> bytes:
    """The bytes of one member, refused (ArchiveError, naming the archive) beyond ``limits.xml``
    bytes; KeyError if there is no such member.

    zf: the open archive; name: the member; limits: the limits (default :data:`LIMITS`)."""
    limits = limits or LIMITS
    info = zf.getinfo(name)
    if info.file_size > limits.xml:
        raise ArchiveError(f"{Path(str(zf.filename)).name}: {name} is "
                           f"{size_text(info.file_size)}, more than the limit of "
                           f"{size_text(limits.xml)} for an XML file ({_OPTION['xml']} "
                           f"raises it)")
    with zf.open(info) as f:
        data = f.read(limits.xml + 1)
    if len(data) > limits.xml:  # pragma: no cover - zipfile stops at the declared size
        raise ArchiveError(f"{name} is larger than the limit of {size_text(limits.xml)}")
    return data


def regular_file_problem(path: Path) -> Optional[str]:
    """Why the path cannot be read as an input file (missing, a directory, a FIFO, a device):
    opening a FIFO would wait for a writer, a device may never end."""
    try:
        st = os.stat(path)
    except OSError as exc:
        return f"cannot read {path}: {exc.strerror}"
    if stat.S_ISDIR(st.st_mode):
        return f"{path} is a directory, not a file"
    if not stat.S_ISREG(st.st_mode):
        kind = "a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device" if \
            stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else "a socket" \
            if stat.S_ISSOCK(st.st_mode) else "not a regular file"
        return f"{path} is {kind}, not a regular file"
    return None


def read_bounded(path: Path, limit: int) -> bytes:
    """The bytes of the regular file at ``path``, at most ``limit`` of them; OSError/ValueError
    (with the reason) for anything else or a larger file."""
    problem = regular_file_problem(path)
    if problem:
        raise ValueError(problem)
    with open(path, "rb") as f:
        data = f.read(limit + 1)
    if len(data) > limit:
        raise ValueError(f"{path} is larger than {size_text(limit)}, the limit for this kind "
                         f"of file")
    return data


def extract(archive: Path, prefix: str = "gptc_fmu_", limits: Optional[Limits] = None) -> str:
    """Extract the archive into a new temporary folder and return its path; ArchiveError
    (the folder removed) when the archive is refused or extraction fails.

    archive: the zip file; prefix: of the folder's name; limits: the limits (default
    :data:`LIMITS`)."""
    limits = limits or LIMITS
    folder = tempfile.mkdtemp(prefix=prefix)
    try:
        with zipfile.ZipFile(archive) as zf:
            problem = archive_problem(zf, limits)
            if problem:
                raise ArchiveError(f"{Path(archive).name}: {problem}")
            written = 0
            for info in zf.infolist():
                target = os.path.join(folder, *[p for p in info.filename.split("/")
                                                 if p not in ("", ".")])
                if info.is_dir():
                    os.makedirs(target, exist_ok=True)
                    continue
                os.makedirs(os.path.dirname(target), exist_ok=True)
                with zf.open(info) as src, open(target, "wb") as dst:
                    while True:
                        chunk = src.read(_CHUNK)
                        if not chunk:
                            break
                        written += len(chunk)
                        if written > limits.unpacked:
                            raise ArchiveError(
                                f"{Path(archive).name}: it unpacks to more than the limit of "
                                f"{size_text(limits.unpacked)} ({_OPTION['unpacked']} raises "
                                f"it)")
                        dst.write(chunk)
                mode = (info.external_attr >> 16) & 0o777
                if mode & 0o100:  # keep the executable bit (shared libraries, helpers)
                    os.chmod(target, 0o755)
    except ArchiveError:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    except (OSError, zipfile.BadZipFile, EOFError, RuntimeError, ValueError) as exc:
        shutil.rmtree(folder, ignore_errors=True)
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ArchiveError(f"cannot extract {Path(archive).name}: {type(exc).__name__}: "
                           f"{reason}") from None
    except BaseException:  # Ctrl-C while extracting: no folder left behind
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return folder


# FMU archives are extracted once per process and their shared libraries never unloaded (see
# master.cosim); the folders go at exit.
_EXTRACTED: Dict[tuple, str] = {}


def _remove_extracted() -> None:
    for folder in _EXTRACTED.values():
        shutil.rmtree(folder, ignore_errors=True)


def extracted(path: Path) -> str:
    """The folder holding the FMU at ``path`` extracted (once per process and file version);
    raises ArchiveError."""
    path = Path(path)
    st = path.stat()
    key = (str(path), st.st_mtime_ns, st.st_size)
    if key not in _EXTRACTED:
        if not _EXTRACTED:
            atexit.register(_remove_extracted)
        _EXTRACTED[key] = extract(path)
    return _EXTRACTED[key]
