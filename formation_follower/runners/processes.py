"""The launcher's child processes: start, watch, measure and stop them. Times are seconds
(wall clock, CPU from ``/proc`` or rusage), memory MB."""

from __future__ import annotations

import atexit
import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

#: Folder holding the ``formation_follower`` package (put on the children's PYTHONPATH).
PACKAGE_PARENT = Path(__file__).resolve().parents[2]


def _child_setup() -> None:  # pragma: no cover - runs in the child between fork and exec
    """Default SIGINT (a launcher started in the background ignores it, and the child
    would inherit that); SIGTERM from the kernel when the launcher dies (Linux)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except Exception:
        pass


_CLK_TCK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def proc_cpu_seconds(pid: int) -> float | None:
    """User + system CPU seconds of a live process (``/proc/<pid>/stat``); None if gone."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / _CLK_TCK  # utime, stime
    except (OSError, IndexError, ValueError):
        return None


@dataclass
class Child:
    """One child process and what is known about it."""

    name: str
    argv: list[str]
    log: Path
    uavs: tuple[int, ...] = ()
    popen: subprocess.Popen | None = None
    started: float = 0.0
    ended: float | None = None
    returncode: int | None = None
    rusage: object | None = None
    stopping: bool = False  # the launcher asked it to stop
    fault_killed_at: float | None = None  # scenario time of its faults.kill
    cpu_at_start: float | None = None
    cpu_at_stop: float | None = None

    @property
    def pid(self) -> int:
        return self.popen.pid if self.popen else -1

    @property
    def running(self) -> bool:
        return self.popen is not None and self.returncode is None

    def poll(self) -> int | None:
        """Reap it if it has exited (keeping its rusage); its exit code or None."""
        if not self.running:
            return self.returncode
        try:
            pid, status, ru = os.wait4(self.pid, os.WNOHANG)
        except ChildProcessError:  # reaped elsewhere
            self.returncode = self.popen.poll() if self.popen.returncode is None else \
                self.popen.returncode
            self.ended = time.time()
            return self.returncode
        if pid == 0:
            return None
        self.returncode = os.waitstatus_to_exitcode(status)
        self.popen.returncode = self.returncode
        self.rusage, self.ended = ru, time.time()
        return self.returncode

    def signal(self, sig: int) -> None:
        """Send ``sig`` to its process group (while it is running)."""
        if self.running:
            try:
                os.killpg(self.pid, sig)
            except (ProcessLookupError, PermissionError):
                pass

    def tail(self, lines: int = 12) -> str:
        """The last lines of its log."""
        try:
            text = self.log.read_text(encoding="utf-8", errors="replace")
        except OSError:
            return ""
        return "\n".join(text.rstrip().splitlines()[-lines:])

    @property
    def died_early(self) -> bool:
        return (self.returncode is not None and not self.stopping
                and self.fault_killed_at is None)

    def report(self) -> str:
        """One paragraph: name, exit status, log tail."""
        how = (f"killed by signal {-self.returncode}" if self.returncode and self.returncode < 0
               else f"exit status {self.returncode}")
        return f"{self.name} (pid {self.pid}) {how}; {self.log}:\n{self.tail()}"

    def summary(self, start_time: float, stop_time: float) -> dict:
        """Exit code, CPU and memory figures; ``run_*`` cover ``start_time`` to ``stop_time``
        (wall clock) or its end."""
        ru = self.rusage
        cpu = (ru.ru_utime + ru.ru_stime) if ru is not None else None
        life = (self.ended or time.time()) - self.started
        stop_cpu = self.cpu_at_stop if self.cpu_at_stop is not None else cpu
        run_cpu = (stop_cpu - self.cpu_at_start
                   if self.cpu_at_start is not None and stop_cpu is not None else None)
        run_s = min(stop_time, self.ended or stop_time) - start_time
        return {
            "pid": self.pid,
            "uavs": list(self.uavs),
            "exit_code": self.returncode,
            "died_early": self.died_early,
            "fault_killed_at": self.fault_killed_at,
            "cpu_s": cpu,  # whole life, startup and shutdown included
            "cpu_percent": 100.0 * cpu / life if cpu is not None and life > 0 else None,
            "run_cpu_s": run_cpu,
            "run_cpu_percent": (100.0 * run_cpu / run_s
                                if run_cpu is not None and run_s > 0 else None),
            "peak_rss_mb": ru.ru_maxrss / 1024.0 if ru is not None else None,  # KiB on Linux
            "wall_s": life,
            "log": str(self.log),
        }


class ProcessSet:
    """The launcher's children; a context manager that never leaves one behind (on exit
    SIGINT, SIGTERM, SIGKILL; inside, the launcher's SIGTERM becomes ``SystemExit``)."""

    def __init__(self, log_dir: Path, env: dict[str, str], stop_timeout: float = 10.0) -> None:
        self.log_dir = Path(log_dir)
        self.env = env
        self.stop_timeout = stop_timeout
        self.children: list[Child] = []
        self._old_sigterm = None

    def spawn(self, name: str, argv: Sequence[str], uavs: Sequence[int] = ()) -> Child:
        """Start one child (own session, output to ``log_dir/<name>.log``)."""
        self.log_dir.mkdir(parents=True, exist_ok=True)
        child = Child(name, list(argv), self.log_dir / f"{name}.log", tuple(uavs))
        with open(child.log, "wb") as fh:
            child.popen = subprocess.Popen(
                child.argv, stdin=subprocess.DEVNULL, stdout=fh, stderr=subprocess.STDOUT,
                env=self.env, start_new_session=True,
                preexec_fn=_child_setup if sys.platform.startswith("linux") else None)
        child.started = time.time()
        self.children.append(child)
        return child

    def poll(self) -> list[Child]:
        """Reap what has exited; the children that exited since the last call."""
        return [c for c in self.children if c.running and c.poll() is not None]

    def running(self) -> list[Child]:
        return [c for c in self.children if c.running]

    def stop(self, timeout: float | None = None) -> None:
        """SIGINT to every running child; SIGTERM after ``timeout``; SIGKILL 3 s later."""
        timeout = self.stop_timeout if timeout is None else timeout
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 3.0),
                          (signal.SIGKILL, 3.0)):
            alive = self.running()
            if not alive:
                return
            for c in alive:
                c.stopping = True
                c.signal(sig)
            end = time.monotonic() + wait
            while self.running() and time.monotonic() < end:
                self.poll()
                time.sleep(0.02)
            self.poll()

    def kill_all(self) -> None:
        """SIGKILL every running child (the last resort, at interpreter exit)."""
        for c in self.running():
            c.stopping = True
            c.signal(signal.SIGKILL)
        for c in self.children:
            if c.popen is not None and c.returncode is None:
                try:
                    c.popen.wait(timeout=2.0)
                except subprocess.TimeoutExpired:
                    pass
                c.poll()

    def _on_sigterm(self, signum, frame) -> None:
        raise SystemExit(128 + signum)

    def __enter__(self) -> ProcessSet:
        atexit.register(self.kill_all)
        if threading.current_thread() is threading.main_thread():
            self._old_sigterm = signal.signal(signal.SIGTERM, self._on_sigterm)
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            # An exception (Ctrl-C included): stop them quickly.
            self.stop(self.stop_timeout if exc_type is None else 3.0)
        finally:
            self.kill_all()
            atexit.unregister(self.kill_all)
            if self._old_sigterm is not None:
                signal.signal(signal.SIGTERM, self._old_sigterm)
                self._old_sigterm = None


#: The children's executor (``$FF_EXECUTOR`` of the launcher's environment wins).
DEFAULT_EXECUTOR = "events"


def child_env(domain_id: int | None, log_dir: Path, executor: str | None = None
              ) -> tuple[dict[str, str], int]:
    """The children's environment: domain, localhost discovery, import path, logs, executor."""
    env = dict(os.environ)
    env["FF_EXECUTOR"] = executor or env.get("FF_EXECUTOR") or DEFAULT_EXECUTOR
    if domain_id is None:
        domain_id = int(env.get("ROS_DOMAIN_ID") or 1 + os.getpid() % 100)
    if not 0 <= domain_id <= 101:
        raise ValueError(f"domain_id = {domain_id}: must be in 0..101")
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["PYTHONPATH"] = os.pathsep.join(
        [str(PACKAGE_PARENT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("ROS_LOG_DIR", str(log_dir / "ros"))
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    return env, domain_id
