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
folder, whichever works first) and says where; :func:`write_all` does so for every file of a
command that writes several (the studies' tables and plots), one line per file that did not
go where asked.

A command makes its paths absolute (:func:`absolute`) before anything runs: an FMU in its
process that changes the current folder (``os.chdir``) then moves none of its files, and the
files are written where they were checked.  :func:`check` is :func:`problems` raised as a
:class:`master.errors.ProblemsError`, with an output folder's own problem said once.  A log
file (:class:`LogFile`) that cannot be written (a full disk) says so once and drops the
records after it, instead of a traceback per record.
"""

from __future__ import annotations

import errno
import logging
import os
import stat
import sys
import tempfile
from pathlib import Path
from typing import Callable, Dict, Iterable, List, Optional, Tuple

from master.errors import ProblemsError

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


def absolute(path: Optional[Path], cwd: Optional[Path] = None) -> Optional[Path]:
    """``path`` made absolute against ``cwd`` (default: the current folder now), links and
    ``..`` left as they are (see the module docstring); None stays None."""
    if path is None:
        return None
    path = Path(path)
    return path if path.is_absolute() else (cwd or Path.cwd()) / path


def write_with_fallback(path: Path, write: Callable, binary: bool = False,
                        suffix: str = ".tmp") -> Tuple[Optional[Path], Optional[OSError]]:
    """Write ``path`` atomically; if that fails, a fallback file (see the module docstring).
    Returns (the file written or None, the error of the first try or None).

    write, binary, suffix: as for :func:`atomic_write`."""
    try:
        return atomic_write(path, write, binary, suffix), None
    except OSError as first:
        error = first
    stem, extension = Path(path).stem, Path(path).suffix or ".out"
    for folder in (Path.cwd(), Path(tempfile.gettempdir()), Path.home()):
        try:
            fd, name = tempfile.mkstemp(prefix=f"gptc_{stem[:40]}_", suffix=extension,
                                        dir=folder)
            os.close(fd)
            return atomic_write(Path(name), write, binary, suffix), error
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


def inputs_of(scenario_path: Path, sc) -> List[Tuple[str, Path]]:
    """The inputs of a run of the scenario ``sc`` read from ``scenario_path``, for
    :func:`problems`: the scenario file and the FMU of each component."""
    return [("the scenario", Path(scenario_path))] + [
        (f"the FMU of component {c.name!r}", c.fmu) for c in sc.components.values()]


def check(outputs: Dict[str, Path], inputs: Iterable[Tuple[str, Path]],
          folders: Dict[str, Path] = {}, suffixes: Dict[str, str] = {}) -> None:
    """Raise ProblemsError with the :func:`problems` of ``outputs``, if any; an output folder
    that cannot hold files (``folders``: {option: folder}, e.g. ``--output-dir``) is said once,
    instead of once per file in it.

    outputs, inputs, suffixes: as for :func:`problems`."""
    found = [f"{label}: {problem}" for label, folder in folders.items()
             if (problem := _folder_problem(Path(folder))) is not None]
    found = found or problems(outputs, inputs, suffixes)
    if found:
        raise ProblemsError(found)


def write_all(files: Dict[Path, Tuple[Callable, Optional[bool]]]
              ) -> Tuple[List[Path], List[str]]:
    """Write every file of ``files`` ({path: (write, binary)}, as for :func:`atomic_write`; a
    file written by path (binary None, a plot) keeps its extension on its temporary file) with
    :func:`write_with_fallback`.  Returns (the files written where asked, one line per other
    file: the error, and the fallback file that holds it or that it is lost)."""
    written, lines = [], []
    for path, (write, binary) in files.items():
        path = Path(path)
        where, error = write_with_fallback(path, write, binary,
                                           path.suffix if binary is None else ".tmp")
        if error is None:
            written.append(path)
        else:
            lines.append(unwritten(path, error, where))
    return written, lines


def unwritten(path: Path, error: OSError, kept: Optional[Path], what: str = "") -> str:
    """The line that says the output ``path`` could not be written there (``error``, the
    :func:`write_with_fallback` error) and where it is ``kept`` instead (None: nowhere, lost);
    ``what``: the thing kept, e.g. "the result (21 rows)" (default: nothing said)."""
    why = f"cannot write {path}: {error.strerror or error}"
    it = f"{what} is " if what else ""
    if kept is not None:
        return f"{why}; {it}kept in {kept}"
    return f"{why}, nor a fallback file in the current, temporary or home folder: {it}lost"


class LogFile(logging.FileHandler):
    """The log file ``path`` (``--log``), written as records come (a stream, not atomically).
    When it cannot be written (a full disk) ``on_error`` is called once with the line that
    says so, and the records after it are dropped: logging's default would print a traceback
    for every record.  ``error``: that OSError (or the exception of a record that could not
    be written), None while all is well."""

    def __init__(self, path: Path, on_error: Callable[[str], None]):
        super().__init__(path, mode="w")
        self.on_error = on_error
        self.error: Optional[BaseException] = None

    def _failed(self, exc: BaseException) -> None:
        if self.error is None:
            self.error = exc
            self.on_error(f"--log: cannot write {self.baseFilename}: "
                          f"{getattr(exc, 'strerror', None) or exc}; the log ends there")

    def emit(self, record: logging.LogRecord) -> None:
        if self.error is None:
            super().emit(record)

    def handleError(self, record: logging.LogRecord) -> None:
        self._failed(sys.exc_info()[1])

    def flush(self) -> None:
        try:
            super().flush()
        except OSError as exc:
            self._failed(exc)

    def close(self) -> None:
        try:
            super().close()
        except OSError as exc:  # the buffer's last bytes, on closing
            self._failed(exc)
