"""Output files that cannot destroy an input or lose a finished result.

Before a run, :func:`problems` checks every path the run will write (result, partial, log,
plot): each must be a regular file or not exist yet, in a folder that exists (or can be made)
and that this process can create files in (tried with a probe file), with a name short enough
for the temporary file written next to it (:func:`temporary_name`: NAME_MAX bytes, 255 on
Linux), and none may be an input of the run (the scenario, the SSP package, an FMU, compared
by device and inode for existing files and by resolved path otherwise) or another output.

Every file is written atomically (:func:`atomic_write`): into a temporary file of a unique
name in the target folder (``.<name>.<8 random characters><suffix>``, never somebody's
``<name>.tmp``), flushed to disk, given the permissions of a new file under the user's umask
(``mkstemp`` makes it 0600), then renamed over the target.  A write that still fails (a full
disk, a folder removed meanwhile) leaves nothing half-written; :func:`write_with_fallback` then
writes the result into a fallback file (the current folder, the temporary folder, the home
folder, whichever works first) and says where.
"""

from __future__ import annotations

import errno
import os
import stat
import tempfile
from pathlib import Path
from typing import Callable, Dict, Iterable, List, Optional, Tuple

_RANDOM_CHARS = 8  # tempfile's random part


def umask() -> int:
    """The process's umask (read without changing it for long)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def temporary_name(path: Path, suffix: str = ".tmp") -> str:
    """The longest name :func:`atomic_write` may give the temporary file of ``path`` (with
    the temporary file's ``suffix``)."""
    return f".{path.name}.{'x' * _RANDOM_CHARS}{suffix}"


def atomic_write(path: Path, write: Callable, binary: bool = False,
                 suffix: str = ".tmp") -> Path:
    """Write ``path`` atomically (see the module docstring); returns it.

    path: the target; write: called with the open temporary file (or, when ``binary`` is
    None, with its path: for writers that open the file themselves, e.g. matplotlib);
    binary: open in binary mode; suffix: of the temporary file (a plot keeps its extension)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~umask())
        if binary is None:
            os.close(fd)
            write(tmp)
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
        else:
            with os.fdopen(fd, "wb" if binary else "w", newline="" if not binary else None) \
                    as f:
                write(f)
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_with_fallback(path: Path, write: Callable, binary: bool = False
                        ) -> Tuple[Optional[Path], Optional[OSError]]:
    """Write ``path`` atomically; if that fails, a fallback file (see the module docstring).
    Returns (the file written or None, the error of the first try or None).

    write, binary: as for :func:`atomic_write`."""
    try:
        return atomic_write(path, write, binary), None
    except OSError as first:
        error = first
    stem, suffix = Path(path).stem, Path(path).suffix or ".out"
    for folder in (Path.cwd(), Path(tempfile.gettempdir()), Path.home()):
        try:
            fd, name = tempfile.mkstemp(prefix=f"gptc_{stem[:40]}_", suffix=suffix,
                                        dir=folder)
            os.close(fd)
            return atomic_write(Path(name), write, binary), error
        except OSError:
            try:
                Path(name).unlink(missing_ok=True)
            except (OSError, UnboundLocalError):
                pass
    return None, error


def _identity(path: Path) -> Tuple:
    """What makes two paths the same file: (device, inode) if it exists, else the resolved
    path."""
    try:
        st = os.stat(path)
        return ("inode", st.st_dev, st.st_ino)
    except OSError:
        return ("path", os.path.realpath(path))


def _folder_problem(folder: Path) -> Optional[str]:
    """Why no file can be created in folder (or in the folder that would hold it)."""
    existing = folder
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is not a folder"
    try:
        fd, probe = tempfile.mkstemp(prefix=".gptc_probe_", dir=existing)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        return f"cannot create files in {existing}: {exc.strerror or exc}"
    return None


def problems(outputs: Dict[str, Path], inputs: Iterable[Tuple[str, Path]],
             suffixes: Dict[str, str] = {}) -> List[str]:
    """One line per problem with the output paths (see the module docstring).

    outputs: what the run writes, by the option or role that names it (``--output``,
    ``partial file``, ``--log``, ``--plot``); inputs: (what, path) pairs the run reads (the
    scenario, each FMU); suffixes: the temporary file's suffix per output (default ".tmp")."""
    found: List[str] = []
    seen_inputs = {}
    for what, path in inputs:
        seen_inputs.setdefault(_identity(Path(path)), what)
    seen_outputs: Dict[Tuple, str] = {}
    for label, path in outputs.items():
        path = Path(path)
        if str(path) in ("", ".") or path.name in ("", ".", ".."):
            found.append(f"{label}: {str(path)!r} is not a file name")
            continue
        try:
            st = os.stat(path)
        except ValueError:  # a NUL character
            found.append(f"{label}: {str(path)[:80]!r} is not a file name (a NUL character)")
            continue
        except OSError as exc:
            if exc.errno == errno.ENAMETOOLONG:
                found.append(f"{label}: the name of {str(path)[:60]}... is too long "
                             f"({exc.strerror})")
                continue
            if exc.errno not in (errno.ENOENT, errno.ENOTDIR):
                found.append(f"{label}: cannot use {path}: {exc.strerror}")
                continue
            st = None  # does not exist (yet), or under a file: see the folder check
        if st is not None and stat.S_ISDIR(st.st_mode):
            found.append(f"{label}: {path} is a directory")
            continue
        if st is not None and not stat.S_ISREG(st.st_mode):
            found.append(f"{label}: {path} is not a regular file (a device, FIFO or socket "
                         f"would be replaced)")
            continue
        ident = _identity(path)
        if ident in seen_inputs:
            found.append(f"{label}: {path} is {seen_inputs[ident]}, an input of the run: "
                         f"it would be overwritten")
            continue
        if ident in seen_outputs:
            found.append(f"{label}: {path} is also {seen_outputs[ident]}")
            continue
        seen_outputs[ident] = label
        folder = path.parent
        try:
            limit = os.pathconf(folder if folder.is_dir() else Path.cwd(), "PC_NAME_MAX")
        except (OSError, ValueError):
            limit = 255
        longest = temporary_name(path, suffixes.get(label, ".tmp"))
        if len(longest.encode("utf-8", "surrogateescape")) > limit:
            found.append(f"{label}: the file name {path.name[:40]!r}... is "
                         f"{len(path.name.encode())} bytes: with the temporary file's "
                         f"{len(longest) - len(path.name)} more it exceeds the limit of "
                         f"{limit} bytes")
            continue
        problem = _folder_problem(folder)
        if problem:
            found.append(f"{label}: {problem}")
    return found
