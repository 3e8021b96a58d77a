"""Process orchestration for the live demo: start executables, watch them, stop every one.

A small stand-in for ``ros2 launch`` (not installable here) with the one guarantee the
demo needs: every process a :class:`Graph` started is stopped when the ``with`` block
ends, whatever the reason (normal end, a failed node, an exception, Ctrl-C, SIGTERM).
Each process runs in its own session (process group), so a signal reaches it and
anything it spawned; stopping sends SIGINT (what ``ros2 launch`` sends, so nodes and
``record`` shut down cleanly and finalize their output), then SIGTERM, then SIGKILL.
Output of each process goes to ``<log_dir>/<name>.log``.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType, TracebackType
from typing import IO

__all__ = [
    "PACKAGES",
    "DemoError",
    "Graph",
    "GraphError",
    "Process",
    "executable",
    "private_domain",
    "sigterm_as_interrupt",
]

#: executable name -> package
PACKAGES = {
    "record": "vizloc_sim",
    "sim_node": "vizloc_sim",
    "evaluate": "vizloc_sim",
    "bayes_node": "vizloc_bayes",
    "mcl_node": "vizloc_mcl",
    "beacon_detector": "vizloc_vision",
}


class GraphError(RuntimeError):
    """A process of the graph failed (exited while it should run, or with a non-zero status)."""


@dataclass
class Process:
    """One started executable."""

    name: str
    argv: list[str]
    popen: subprocess.Popen
    log_path: Path
    expected_exit: bool = False  # a process that may end on its own (exit 0) without failing the graph
    stopped: bool = False  # stopped by us: its exit is not a failure unless non-zero
    _log: IO[bytes] | None = field(default=None, repr=False)

    @property
    def pid(self) -> int:
        return self.popen.pid

    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    def log_tail(self, lines: int = 15) -> str:
        """The last lines of its output."""
        try:
            text = self.log_path.read_text(encoding="utf-8", errors="replace")
        except OSError:
            return ""
        return "\n".join(text.splitlines()[-lines:])


class Graph:
    """A set of processes started together and always stopped together (a context manager)."""

    def __init__(self, log_dir: str | Path, env: dict[str, str] | None = None) -> None:
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.env = dict(os.environ if env is None else env)
        self.processes: list[Process] = []

    def start(self, name: str, argv: Sequence[str], expected_exit: bool = False) -> Process:
        """Start ``argv`` in its own process group, output to ``<log_dir>/<name>.log``."""
        log_path = self.log_dir / f"{name}.log"
        log = open(log_path, "wb")
        try:
            popen = subprocess.Popen(
                list(argv),
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                env=self.env,
                start_new_session=True,
            )
        except OSError as error:
            log.close()
            raise GraphError(f"{name}: cannot start {argv[0]}: {error.strerror}") from None
        process = Process(name, list(argv), popen, log_path, expected_exit, _log=log)
        self.processes.append(process)
        return process

    def get(self, name: str) -> Process:
        """The process started under ``name``."""
        for process in self.processes:
            if process.name == name:
                return process
        raise KeyError(name)

    def failures(self) -> list[Process]:
        """Processes that ended when they should not have, or with a non-zero status."""
        failed = []
        for process in self.processes:
            code = process.returncode
            if code is None:
                continue
            if code != 0 or not (process.stopped or process.expected_exit):
                failed.append(process)
        return failed

    def check(self) -> None:
        """Raise GraphError naming the first failed process, with its status and the end of its log."""
        failed = self.failures()
        if failed:
            process = failed[0]
            raise GraphError(
                f"{process.name} exited with status {process.returncode} (log {process.log_path}):\n"
                f"{process.log_tail()}"
            )

    def sleep(self, seconds: float, step: float = 0.1) -> None:
        """Sleep, checking the processes every ``step`` seconds (GraphError as soon as one fails)."""
        deadline = time.monotonic() + seconds
        while True:
            self.check()
            left = deadline - time.monotonic()
            if left <= 0:
                return
            time.sleep(min(step, left))

    def stop(self, process: Process, timeout: float = 5.0) -> int | None:
        """SIGINT its process group, then SIGTERM, then SIGKILL; returns its exit status."""
        process.stopped = True
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
            if process.popen.poll() is not None:
                break
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(process.pid, sig)
            with contextlib.suppress(subprocess.TimeoutExpired):
                process.popen.wait(wait)
        # anything left in its group (children it spawned) goes too
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(process.pid, signal.SIGKILL)
        if process._log is not None:
            process._log.close()
            process._log = None
        return process.popen.poll()

    def stop_all(self, timeout: float = 5.0) -> None:
        """Stop every process, the last started first."""
        for process in reversed(self.processes):
            self.stop(process, timeout)

    def __enter__(self) -> Graph:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        # a second Ctrl-C while stopping must not leave processes behind
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            self.stop_all()
        finally:
            signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises KeyboardInterrupt (so ``finally`` clean-up runs)."""

    def handler(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


class DemoError(RuntimeError):
    """The demo cannot go on (a one-line reason)."""


def executable(name: str, overrides: dict[str, str]) -> str:
    """The installed executable ``<prefix>/lib/<package>/<name>`` (or the override given for it)."""
    if name in overrides:
        return overrides[name]
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    package = PACKAGES[name]
    try:
        path = Path(get_package_prefix(package)) / "lib" / package / name
    except PackageNotFoundError:
        raise DemoError(f"package {package} is not installed (run `make setup`)") from None
    except OSError:  # ament_index_python: AMENT_PREFIX_PATH unset or empty
        raise DemoError(
            "AMENT_PREFIX_PATH is not set: run `make demo` (or source a ROS 2 setup that holds vizloc)"
        ) from None
    if not os.access(path, os.X_OK):
        raise DemoError(f"{path}: executable not installed (run `make setup`)")
    return str(path)


def private_domain() -> int:
    """A ROS domain id for this run, away from the test suite's (1-100)."""
    return 101 + os.getpid() % 100
