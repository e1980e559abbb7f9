"""What the tests that start processes wait on: a process's CPU time, a process sleeping in
pause(), the processes of a private TMPDIR, a process's children (all read from /proc).

A test that signals or kills a process waits for the state it needs (bounded by a timeout,
with a message naming what did not happen), never for a fixed time: on a loaded machine a
fixed sleep is too short, and on an idle one it is time wasted.
"""

import os
import subprocess
import time
from pathlib import Path
from typing import Callable, List, Optional

TIMEOUT = 300  # s: a bound no healthy process comes near, even on a loaded machine
PAUSE = 34  # the pause() system call on x86_64 (what the "hang" test plant sleeps in)


def _stat(entry: Path) -> List[str]:
    """The fields of /proc/<pid>/stat after the command name (field 4, the ppid, first)."""
    return (entry / "stat").read_text().rsplit(")", 1)[1].split()


def _family(pid: int):
    """/proc entries of the process and its direct children."""
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = _stat(entry)
        except (OSError, IndexError):
            continue
        if int(entry.name) == pid or int(fields[1]) == pid:
            yield entry, fields


def children(pid: int) -> List[int]:
    """The direct children of the process."""
    return [int(entry.name) for entry, _ in _family(pid) if int(entry.name) != pid]


def cpu_seconds(pid: int) -> float:
    """CPU time (user + system) of the process and its children (the worker processes)."""
    tick = os.sysconf("SC_CLK_TCK")
    return sum((int(fields[11]) + int(fields[12])) / tick for _, fields in _family(pid))


def in_pause(pid: int) -> bool:
    """A thread of the process or of one of its children is in pause()."""
    for entry, _ in _family(pid):
        try:
            for task in (entry / "task").iterdir():
                if (task / "syscall").read_text().split()[0] == str(PAUSE):
                    return True
        except (OSError, IndexError, ValueError):
            continue
    return False


def processes_with(marker: str) -> List[int]:
    """Processes whose environment holds the marker (a test's private TMPDIR)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if marker.encode() in (entry / "environ").read_bytes():
                    found.append(int(entry.name))
            except OSError:
                pass
    return found


def wait_for(condition: Callable[[], bool], what: str, timeout: float = TIMEOUT,
             poll: float = 0.2, process: Optional[subprocess.Popen] = None) -> None:
    """Poll condition() until it holds; AssertionError naming `what` after timeout seconds, or
    at once when ``process`` (the one being waited on) has ended first (with its stderr, when
    piped): a run that failed at its start does not keep the test waiting for the timeout."""
    deadline = time.monotonic() + timeout
    while not condition():
        if process is not None and process.poll() is not None:
            err = process.stderr.read() if process.stderr else ""
            raise AssertionError(f"the process ended (status {process.returncode}) before "
                                 f"{what}: {err[-2000:]}")
        if time.monotonic() > deadline:
            raise AssertionError(f"waited {timeout:g} s for {what}: it did not happen")
        time.sleep(poll)
