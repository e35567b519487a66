"""``formation-launch SCENARIO --out DIR``: the real nodes, one OS process per UAV, real time.

``formation-launch SCENARIO --out DIR [--set k=v]... [--domain-id N] [--uavs-per-process K]
[--only LIST [--member-timeout S]]``

The multi-process mode of DESIGN.md section 4 (``formation-sim --mode multiprocess``
calls :func:`run_multiprocess` too). It

1. writes ``DIR/params/uav<i>.yaml`` (ROS 2 form, ``/**: ros__parameters:``, the keys of
   the UAV's follower, camera simulator and tracker merged) and ``DIR/params/target.yaml``;
2. starts one ``uav_stack`` process per UAV (``--ros-args --params-file
   DIR/params/uav<i>.yaml -r __ns:=/uav<i>``; or K UAVs per process with
   ``--uavs-per-process K``), one target (``TargetNode``) and one recorder (the
   ``recorder_node``'s :class:`RecorderNode` wrapped by :func:`recorder_main`, which also
   saves the metric streams on exit), each in its own session (process group), with
   its output in ``DIR/logs/<name>.log``;
3. waits until the recorder sees every process's publishers and subscriptions
   (discovery), then until the scenario's start time. Everything runs in wall-clock
   time (``use_sim_time`` false): the scenario's t = 0 is a wall-clock start time
   chosen at launch and given to the target node (``start_time``; the target waits at
   its start before it). The other nodes need no start time: their stamps are
   wall-clock and the metrics subtract the start time;
4. runs for ``duration`` seconds (``faults.kill``: SIGKILL of that UAV's process at its
   time), then sends SIGINT to every process and waits (then SIGTERM, then SIGKILL);
5. builds the :class:`~formation_follower.sim.metrics.RunLog` from the recorder's
   streams sampled at the ticks ``start_time + k / rate``, and writes
   ``DIR/metrics.json``, ``DIR/log.npz``, the plots and (the recorder) ``DIR/run.mcap``.

One run over several hosts (``scripts/netns_sim.sh``): ``--only LIST`` starts only
some processes (``uav<i>``, ``uav<i>-<j>``, ``target``, ``recorder``). The launcher
that starts the recorder runs the scenario as above and waits in its discovery step
for the UAVs started elsewhere; a launcher whose list has no recorder *joins*: it
starts its UAV processes and keeps them running until SIGINT / SIGTERM
(:func:`run_members`). Start the joining launchers first.

Late ticks (``info["tick_timing"]``, :func:`tick_timing`): a follower tick whose
reference is stamped more than 5 ms after its due time on the timer's 25 Hz lattice,
or a due tick without a reference.

A process that dies early is reported with its exit status and the tail of its log.
No process outlives the launcher: each child runs in its own process group, which is
signalled on the normal end, on an exception, on Ctrl-C / SIGTERM of the launcher and at
interpreter exit; a child also gets SIGTERM when the launcher dies (PR_SET_PDEATHSIG).
"""

from __future__ import annotations

import argparse
import atexit
import ctypes
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ..sim.lockstep import DETECTION_TIMEOUT
from ..sim.metrics import RunLog
from ..sim.recording import StreamRecorder
from ..sim.world import World, node_parameters, target_parameters

PROG = "formation-launch"
#: Folder holding the ``formation_follower`` package (put on the children's PYTHONPATH).
PACKAGE_PARENT = Path(__file__).resolve().parents[2]
#: The recorder child: ``RecorderNode`` plus the discovery check and the stream file.
RECORDER_CODE = ("import sys; from formation_follower.tools.launch import recorder_main; "
                 "sys.exit(recorder_main(sys.argv))")
#: The target child: ``TargetNode`` spun by ``uav_stack.run_nodes`` (an ordered shutdown on
#: SIGINT; ``spin_node`` of ``nodes/common.py`` lets rclpy's signal handler invalidate the
#: context under a publishing timer callback, which can end the process with status 1).
TARGET_CODE = ("import sys; from formation_follower.nodes.uav_stack import run_nodes; "
               "from formation_follower.nodes.target_node import TargetNode; "
               "sys.exit(run_nodes(lambda: [TargetNode()], sys.argv, 'target'))")
STREAMS_FILE = "streams.npz"
REJECTED_FILE = "rejected.json"
READY_FILE = "ready.json"
EXPECT_FILE = "expect.json"


# ----------------------------------------------------------------------- parameter files


def uav_parameters(world: World, index: int) -> dict:
    """The parameters of uav<index>'s three nodes merged into one mapping.

    The nodes' keys do not collide except for shared facts (``uav_name``, the camera
    mount, ``formationAltitude``, ``terrain``), which must then be equal.
    """
    merged: dict = {}
    for node, values in node_parameters(world, index).items():
        for k, v in values.items():
            if k in merged and merged[k] != v:
                raise ValueError(f"uav{index} parameter {k}: {node} has {v!r}, another node "
                                 f"{merged[k]!r}: cannot share one parameter file")
            merged[k] = v
    return merged


def write_ros_parameters(path: Path, values: dict) -> Path:
    """Write ``values`` as a ROS 2 parameter file applying to every node (``/**``)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"/**": {"ros__parameters": values}}
    path.write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None,
                                   width=1 << 30), encoding="utf-8")
    return path


def write_parameter_files(world: World, folder: Path, start_time: float) -> dict[str, Path]:
    """``folder/uav<i>.yaml`` for every UAV and ``folder/target.yaml``; {name: path}."""
    files = {u.name: write_ros_parameters(folder / f"{u.name}.yaml",
                                          uav_parameters(world, u.index))
             for u in world.uavs}
    target = dict(target_parameters(world), start_time=float(start_time))
    files["target"] = write_ros_parameters(folder / "target.yaml", target)
    return files


def process_groups(world: World, per_process: int = 1,
                   uavs: Collection[int] | None = None) -> list[list[int]]:
    """UAV indices per ``uav_stack`` process: a UAV that ``faults.kill`` names runs
    alone (its SIGKILL must not take others with it), the rest ``per_process`` at a time.
    ``uavs``: only these indices (default: every UAV of the world).
    """
    if per_process < 1:
        raise ValueError(f"uavs_per_process = {per_process}: must be >= 1")
    killed = {u for u, _ in world.scenario.faults.kill}
    mine = [u.index for u in world.uavs if uavs is None or u.index in uavs]
    groups = [[i] for i in mine if i in killed]
    rest = [i for i in mine if i not in killed]
    groups += [rest[k:k + per_process] for k in range(0, len(rest), per_process)]
    return sorted(groups)


def parse_only(text: str, world: World) -> set[str]:
    """The processes of ``--only``: ``"uav1,uav2"``, ranges ``"uav3-6"``, ``"target"``,
    ``"recorder"`` -> the set of names (``uav<i>`` per UAV, whatever its process)."""
    names: set[str] = set()
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        if part in ("target", "recorder"):
            names.add(part)
            continue
        lo, sep, hi = part.removeprefix("uav").partition("-")
        try:
            ids = range(int(lo), int(hi.removeprefix("uav")) + 1) if sep else [int(lo)]
        except ValueError:
            raise ValueError(f"--only {text!r}: {part!r} is not uav<i>, uav<i>-<j>, target "
                             "or recorder") from None
        for i in ids:
            if not 1 <= i <= world.size:
                raise ValueError(f"--only {text!r}: uav{i} is not in the formation "
                                 f"(N = {world.size})")
            names.add(f"uav{i}")
    if not names:
        raise ValueError(f"--only {text!r}: names no process")
    return names


def only_uavs(only: Collection[str] | None) -> set[int] | None:
    """The UAV indices of an ``--only`` set (None: all)."""
    if only is None:
        return None
    return {int(n[3:]) for n in only if n.startswith("uav")}


def discovery_expectations(world: World) -> dict[str, dict[str, int]]:
    """What the recorder must see before the run starts: publishers and subscriptions per
    topic (the recorder's own subscriptions included)."""
    watchers = {u.name: 0 for u in world.uavs}
    for u in world.uavs:
        for name in set(u.left_ring) | set(u.right_ring):
            if name in watchers and name != u.name:
                watchers[name] += 1
    pubs: dict[str, int] = {"/target/odometry": 1}
    subs: dict[str, int] = {"/target/odometry": world.size + 1}  # the cameras + recorder
    for u in world.uavs:
        ns, w = f"/{u.name}", watchers[u.name]
        for suffix in ("odometry", "target_detection", "reference",
                       "formation/predicted_velocity", "camera_info", "range"):
            pubs[f"{ns}/{suffix}"] = 1
        subs[f"{ns}/odometry"] = 3 + w  # camera, follower, recorder + watching followers
        subs[f"{ns}/formation/predicted_velocity"] = 1 + w
        subs[f"{ns}/reference"] = 2  # tracker, recorder
        subs[f"{ns}/target_detection"] = 2  # follower, recorder
    return {"publishers": pubs, "subscribers": subs}


# ----------------------------------------------------------------------- recorder child


def _missing(node, expect: dict) -> list[str]:
    miss = [f"{t} publishers {node.count_publishers(t)}/{n}"
            for t, n in expect["publishers"].items() if node.count_publishers(t) < n]
    miss += [f"{t} subscriptions {node.count_subscribers(t)}/{n}"
             for t, n in expect["subscribers"].items() if node.count_subscribers(t) < n]
    mine = {s.topic_name: s for s in node.subscriptions}
    miss += [f"{t} not matched by the recorder" for t in expect["publishers"]
             if t in mine and mine[t].get_publisher_count() < 1]
    return miss


def recorder_main(args: list[str] | None = None) -> int:
    """The recorder process: :class:`RecorderNode` until SIGINT, then the bag is finished
    and the streams saved to ``<out_dir>/streams.npz`` and the reject counts to
    ``<out_dir>/rejected.json``.

    ``--expect FILE`` (JSON of :func:`discovery_expectations`) and ``--ready FILE``: once
    the graph holds what FILE expects, the wall-clock time is written to the ready file.
    """
    from rclpy.utilities import remove_ros_args

    from ..nodes.recorder_node import RecorderNode
    from ..nodes.uav_stack import run_nodes

    argv = list(sys.argv if args is None else args)
    ap = argparse.ArgumentParser(prog="recorder")
    ap.add_argument("--expect", type=Path, default=None)
    ap.add_argument("--ready", type=Path, default=None)
    ap.add_argument("--no-qos-events", action="store_true")
    opts = ap.parse_args(remove_ros_args(argv)[1:])
    expect = json.loads(opts.expect.read_text()) if opts.expect else None

    def make() -> list:
        node = RecorderNode(qos_events=not opts.no_qos_events)
        if expect is None or opts.ready is None:
            return [node]
        t0 = time.time()
        last_log = [t0]

        def check() -> None:
            miss = _missing(node, expect)
            now = time.time()
            if not miss:
                tmp = opts.ready.with_suffix(".tmp")
                tmp.write_text(json.dumps({"time": now, "waited": now - t0}))
                tmp.replace(opts.ready)  # atomic: the launcher never reads half a file
                node.get_logger().info(f"discovery complete after {now - t0:.2f} s")
                timer.cancel()
            elif now - last_log[0] >= 2.0:
                last_log[0] = now
                node.get_logger().info(f"waiting for {len(miss)}: {'; '.join(miss[:4])}")

        timer = node.create_timer(0.05, check)
        return [node]

    def save(nodes: list) -> None:
        if not nodes:
            return
        node = nodes[0]
        node.close()  # the bag
        out = node.get_parameter("out_dir").value
        if out:
            node.streams.save(Path(out) / STREAMS_FILE)
            (Path(out) / REJECTED_FILE).write_text(json.dumps(
                {"total": node.rejected_total(), "by_follower": node.rejected}))

    return run_nodes(make, argv, "recorder", on_exit=save)


# ----------------------------------------------------------------------- children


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
        """Exit code, CPU and memory figures for the info dict; ``run_*`` cover the run
        window from ``start_time`` to ``stop_time`` (wall clock) or to its end."""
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
    """The launcher's children; a context manager that never leaves one behind.

    On leaving the ``with`` block every running child gets SIGINT, then SIGTERM and
    SIGKILL after ``stop_timeout`` / 3 s. While inside, SIGTERM of the launcher becomes
    ``SystemExit`` (so the block is left the same way) and an ``atexit`` hook kills what
    is left.
    """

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


#: The executor the children spin their nodes on (``nodes/common.py`` make_executor;
#: ``$FF_EXECUTOR`` of the launcher's environment wins).
DEFAULT_EXECUTOR = "events"


def child_env(domain_id: int | None, log_dir: Path, executor: str | None = None
              ) -> tuple[dict[str, str], int]:
    """The children's environment (domain, localhost discovery, import path, logs, the
    executor: ``executor``, else ``$FF_EXECUTOR``, else :data:`DEFAULT_EXECUTOR`)."""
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


# ----------------------------------------------------------------------- the run


class LaunchError(RuntimeError):
    """The multi-process run could not start or lost its recorder."""


def snap_to_ticks(streams: StreamRecorder, rate: float, kinds=("reference", "estimate")
                  ) -> StreamRecorder:
    """Move the stamps of the per-tick streams to the nearest control tick ``k / rate``.

    Each follower's timer has its own phase in wall-clock time; the RunLog takes the
    setpoint "stamped at the tick", so each follower tick is assigned to the nearest
    scenario tick (a tick more than half a period late lands on the next one).
    """
    for (kind, uav), rows in streams.streams.items():
        if kind in kinds:
            streams.streams[(kind, uav)] = [(round(r[0] * rate) / rate, *r[1:]) for r in rows]
    return streams


#: A follower tick later than this after its due time counts as late (seconds).
LATE_TICK_S = 0.005


def tick_phase(stamps: np.ndarray, period: float) -> float:
    """The phase of a periodic timer from the times its callbacks ran.

    An rcl timer is due at ``phase + k * period`` for ever (a late call does not move
    the next due time; a call more than a period late skips the missed ones), and a
    callback never runs before its due time. The phase is taken as the stamp residue
    (stamp modulo the period) that, taken as the due phase, gives the smallest mean
    lateness: the start of the bunch of on-time ticks, not moved by a few late ones.
    The constant part of the callback latency (the on-time ticks' fraction of a
    millisecond) is thereby not counted.
    """
    r = np.mod(np.asarray(stamps, dtype=float), period)
    if len(r) == 0:
        return 0.0
    cand = np.unique(np.floor(r * 1e6) / 1e6)  # 1 us bins, rounded down (no tick early)
    if len(cand) > 2000:
        cand = np.quantile(r, np.linspace(0.0, 1.0, 2001), method="lower")
    cost = [float(np.mean(np.mod(r - c, period))) for c in cand]
    return float(cand[int(np.argmin(cost))])


def tick_timing(streams: StreamRecorder, rate: float, start: float, end: float,
                late_s: float = LATE_TICK_S) -> dict:
    """Per UAV: how late the follower's 25 Hz ticks ran after their due times.

    The ticks are the follower's references as the recorder got them, each stamped
    with the node clock read at the start of the tick callback. The timer's due times
    ``phase + k / rate`` come from :func:`tick_phase`; a tick's lateness is its stamp
    minus the due time of its period slot. The due slots are those with a due time in
    [start, end]; a slot without a reference (a tick skipped because the timer ran
    more than a period late, a tick without fresh odometry, or a reference the
    recorder lost) counts as late as well.

    Keys per UAV: ``due`` (slots), ``ticks`` (slots with a reference), ``missed``,
    ``late`` (ticks more than ``late_s`` after their due time, plus the missed slots),
    ``late_fraction`` (late / due), ``lateness_p50_ms``, ``lateness_p99_ms``,
    ``lateness_max_ms`` (of the ticks that ran), ``max_gap_s`` (longest time between
    two ticks) and ``jitter_rms_ms`` (RMS of the tick intervals minus the period).
    """
    out = {}
    period = 1.0 / rate
    for (kind, uav), rows in sorted(streams.streams.items()):
        if kind != "reference":
            continue
        t = np.array(sorted(r[0] for r in rows if start - period <= r[0] <= end + period))
        if len(t) == 0:
            out[f"uav{uav}"] = {"due": int(round((end - start) * rate)), "ticks": 0,
                                "missed": int(round((end - start) * rate)),
                                "late": int(round((end - start) * rate)), "late_fraction": 1.0,
                                "lateness_p50_ms": None, "lateness_p99_ms": None,
                                "lateness_max_ms": None, "max_gap_s": None,
                                "jitter_rms_ms": None}
            continue
        phase = tick_phase(t, period)
        slot = np.floor((t - phase) / period + 1e-9).astype(np.int64)
        lateness = t - (phase + slot * period)
        first = int(np.ceil((start - phase) / period - 1e-9))
        last = int(np.floor((end - phase) / period + 1e-9))
        due = max(0, last - first + 1)
        inside = (slot >= first) & (slot <= last)
        seen = np.unique(slot[inside])
        late_ran = lateness[inside]
        d = np.diff(t[inside])
        missed = due - len(seen)
        late = int(np.sum(late_ran > late_s)) + missed
        out[f"uav{uav}"] = {
            "due": due,
            "ticks": int(len(seen)),
            "missed": int(missed),
            "late": late,
            "late_fraction": late / due if due else None,
            "lateness_p50_ms": float(1e3 * np.percentile(late_ran, 50)) if len(late_ran)
            else None,
            "lateness_p99_ms": float(1e3 * np.percentile(late_ran, 99)) if len(late_ran)
            else None,
            "lateness_max_ms": float(1e3 * late_ran.max()) if len(late_ran) else None,
            "max_gap_s": float(d.max()) if len(d) else None,
            "jitter_rms_ms": float(1e3 * np.sqrt(np.mean((d - period) ** 2))) if len(d)
            else None,
        }
    return out


def tick_summary(timing: dict) -> dict:
    """All UAVs together: due slots, late ticks, the late fraction, the worst UAV's
    fraction and the p99 and max lateness over every tick."""
    due = sum(v["due"] for v in timing.values())
    late = sum(v["late"] for v in timing.values())
    fr = [v["late_fraction"] for v in timing.values() if v["late_fraction"] is not None]
    p99 = [v["lateness_p99_ms"] for v in timing.values() if v["lateness_p99_ms"] is not None]
    mx = [v["lateness_max_ms"] for v in timing.values() if v["lateness_max_ms"] is not None]
    return {"due": due, "late": late, "late_fraction": late / due if due else None,
            "worst_uav_late_fraction": max(fr) if fr else None,
            "lateness_p99_ms_max": max(p99) if p99 else None,
            "lateness_max_ms": max(mx) if mx else None,
            "missed": sum(v["missed"] for v in timing.values())}


def spawn_uav_groups(procs: ProcessSet, groups: list[list[int]], files: dict[str, Path],
                     params_dir: Path, qos_events: bool, detector: bool) -> dict[int, Child]:
    """One ``uav_stack`` process per group of UAV indices; {UAV index: its child}."""
    by_uav: dict[int, Child] = {}
    for g in groups:
        stack = [sys.executable, "-m", "formation_follower.nodes.uav_stack"] + (
            [] if qos_events else ["--no-qos-events"]) + (["--detector"] if detector else [])
        if len(g) == 1:
            name = f"uav{g[0]}"
            argv = stack + ["--ros-args", "--params-file", str(files[name]),
                            "-r", f"__ns:=/{name}"]
        else:
            name = f"uav{g[0]}-{g[-1]}" if g == list(range(g[0], g[-1] + 1)) else \
                "uav" + "_".join(map(str, g))
            argv = stack + ["--uavs", ",".join(map(str, g)), "--params-dir", str(params_dir)]
        child = procs.spawn(name, argv, g)
        by_uav.update({i: child for i in g})
    return by_uav


def run_multiprocess(world: World, out_dir, *, domain_id: int | None = None,
                     progress: Callable[[float], None] | None = None,
                     uavs_per_process: int = 1, extra_time: float = 0.3,
                     startup_lead: float | None = None, discovery_timeout: float = 60.0,
                     stop_timeout: float = 10.0, qos_events: bool = False,
                     only: Collection[str] | None = None, executor: str | None = None,
                     recorder_nice: int = 0) -> tuple[RunLog, dict]:
    """Run the scenario with one OS process per UAV in real time.

    Parameters
    ----------
    world : World
        The built scenario.
    out_dir : path-like
        Output folder: ``params/``, ``logs/``, ``run/`` + ``run.mcap`` (the bag),
        ``streams.npz``, ``rejected.json``.
    domain_id : int, optional
        ROS_DOMAIN_ID of the children (default: the environment's, else 1 + pid % 100).
    progress : callable, optional
        Called about once a second with the scenario time.
    uavs_per_process : int
        UAVs per ``uav_stack`` process (1: one process per UAV).
    extra_time : float
        Seconds the processes keep running after ``duration`` (so the last tick's
        messages reach the recorder).
    startup_lead : float, optional
        Seconds from the launch to the scenario's t = 0 (default 4 s + 0.3 s per
        process). Discovery must be complete before it; when it is not, the start is
        late by that much (``info["discovery_late_s"]``, a warning on stderr).
    discovery_timeout : float
        Seconds to wait for discovery before giving up (LaunchError).
    stop_timeout : float
        Seconds a child gets after SIGINT before SIGTERM.
    qos_events : bool
        False (default): the nodes run without QoS event handlers (``--no-qos-events``),
        which saves CPU per executor wait; every QoS of the package is fixed, so our own
        nodes cannot mismatch.
    only : set of str, optional
        Start only these processes (:func:`parse_only`: ``uav<i>``, ``target``; the
        recorder always runs here). The others must be started elsewhere on the same
        DDS domain, e.g. by :func:`run_members` on another host: discovery waits for
        every UAV's topics as usual. A ``faults.kill`` of a UAV not started here is
        ignored (``info["kill_skipped"]``).
    executor : str, optional
        The children's executor, ``events`` or ``single`` (default: ``$FF_EXECUTOR``,
        else :data:`DEFAULT_EXECUTOR`); see ``nodes/common.py`` make_executor.
    recorder_nice : int
        Niceness of the recorder process (``nice -n``; 0: as the others). The recorder
        is the largest single process and no part of the control loops; a positive
        value lets the UAV processes go first when the cores are busy.

    Returns
    -------
    (RunLog, dict)
        The log sampled at ``start_time + k / rate`` (times relative to the start) and
        the info: ``processes`` ({name: exit code, CPU seconds and percent, peak RSS,
        ...}), ``exit_codes``, ``died_early``, ``killed``, ``tick_timing``, ...

    Raises
    ------
    LaunchError
        A child died before the start, discovery timed out, or the recorder died.
    """
    sc = world.scenario
    wall0 = time.time()
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    logs, params = out / "logs", out / "params"
    for name in (STREAMS_FILE, REJECTED_FILE, READY_FILE):
        (out / name).unlink(missing_ok=True)
    groups = process_groups(world, uavs_per_process, only_uavs(only))
    n_proc = len(groups) + 2
    lead = 4.0 + 0.3 * n_proc if startup_lead is None else float(startup_lead)
    start_time = wall0 + lead
    files = write_parameter_files(world, params, start_time)
    (out / EXPECT_FILE).write_text(json.dumps(discovery_expectations(world), indent=1))
    env, domain_id = child_env(domain_id, logs, executor)
    py = sys.executable
    rate = world.uavs[0].params.rate
    duration = sc.duration
    info: dict = {"mode": "multiprocess", "domain_id": domain_id, "executor": env["FF_EXECUTOR"],
                  "start_time": start_time,
                  "startup_lead_s": lead, "uavs_per_process": uavs_per_process,
                  "processes": {}, "killed": {}}
    if only is not None:
        info["only"] = sorted(only)
    info["recorder_nice"] = recorder_nice
    with ProcessSet(logs, env, stop_timeout) as procs:
        recorder = procs.spawn("recorder", (["nice", "-n", str(recorder_nice)] if recorder_nice
                                            else []) + [
            py, "-c", RECORDER_CODE, "--expect", str(out / EXPECT_FILE),
            "--ready", str(out / READY_FILE)] + ([] if qos_events else ["--no-qos-events"]) + [
            "--ros-args",
            "-p", f"formationSize:={world.size}", "-p", f"out_dir:={out}"])
        by_uav = spawn_uav_groups(procs, groups, files, params, qos_events, sc.camera.render)
        if only is None or "target" in only:
            procs.spawn("target", [py, "-c", TARGET_CODE, "--ros-args",
                                   "--params-file", str(files["target"])])

        # -- discovery
        ready_file = out / READY_FILE
        while not ready_file.exists():
            dead = procs.poll()
            if dead:
                raise LaunchError("a process died before the start: " + dead[0].report())
            if time.time() - wall0 > discovery_timeout:
                raise LaunchError(f"discovery not complete after {discovery_timeout:g} s; "
                                  f"{recorder.log}:\n{recorder.tail()}")
            time.sleep(0.05)
        ready = json.loads(ready_file.read_text())["time"]
        info["discovery_s"] = ready - wall0
        info["discovery_late_s"] = max(0.0, ready - start_time)
        if ready > start_time:
            print(f"{PROG}: warning: discovery took {ready - wall0:.1f} s, "
                  f"{ready - start_time:.1f} s after the start time (raise startup_lead)",
                  file=sys.stderr)

        # -- wait for t = 0, then run
        while time.time() < start_time:
            dead = procs.poll()
            if dead:
                raise LaunchError("a process died before the start: " + dead[0].report())
            time.sleep(min(0.02, max(0.0, start_time - time.time())))
        for c in procs.children:
            c.cpu_at_start = proc_cpu_seconds(c.pid)
        kills = sorted((at, u) for u, at in sc.faults.kill if u in by_uav)
        skipped = [u for u, _ in sc.faults.kill if u not in by_uav]
        if skipped:
            info["kill_skipped"] = skipped
        end = start_time + duration + extra_time
        last_progress = -1.0
        while True:
            now = time.time()
            if now >= end:
                break
            t = now - start_time
            while kills and kills[0][0] <= t:
                at, u = kills.pop(0)
                child = by_uav[u]
                child.cpu_at_stop = proc_cpu_seconds(child.pid)
                child.fault_killed_at = at
                child.signal(signal.SIGKILL)
                info["killed"][child.name] = {"at": at, "actual": t, "uavs": list(child.uavs)}
            for c in procs.poll():
                if c.died_early:
                    print(f"{PROG}: warning: {c.report()}", file=sys.stderr)
                    if c is recorder:
                        raise LaunchError("the recorder died: " + c.report())
            if progress is not None and t - last_progress >= 1.0:
                last_progress = t
                progress(min(t, duration))
            next_kill = start_time + kills[0][0] if kills else end
            time.sleep(max(0.0, min(0.05, next_kill - time.time(), end - time.time())))
        stop_time = time.time()
        for c in procs.running():
            c.cpu_at_stop = proc_cpu_seconds(c.pid)
        procs.stop()
    if progress is not None:
        progress(duration)

    # -- results
    info["exit_codes"] = {c.name: c.returncode for c in procs.children}
    info["died_early"] = [c.name for c in procs.children if c.died_early]
    for c in procs.children:
        info["processes"][c.name] = c.summary(start_time, stop_time)
    if not (out / STREAMS_FILE).exists():
        raise LaunchError(f"the recorder saved no {STREAMS_FILE}: {recorder.report()}")
    streams = StreamRecorder.load(out / STREAMS_FILE).shifted(-start_time)
    rejected = json.loads((out / REJECTED_FILE).read_text()) if (out / REJECTED_FILE).exists() \
        else {"total": {}}
    info["tick_timing"] = tick_timing(streams, rate, 0.0, duration)
    info["tick_summary"] = tick_summary(info["tick_timing"])
    snap_to_ticks(streams, rate)
    ticks = np.arange(1, int(round(duration * rate)) + 1) / rate
    info["bag"] = str(out / "run.mcap") if (out / "run.mcap").exists() else None
    info["run_wall_s"] = stop_time - start_time  # duration + extra_time (+ loop jitter)
    info["wall_time"] = time.time() - wall0  # launch to results: startup, run, shutdown
    log = streams.to_runlog(ticks, sc.formation.side, (world.intrinsics.cx, world.intrinsics.cy),
                            DETECTION_TIMEOUT, rejected=rejected.get("total", {}),
                            sim_time=duration, wall_time=info["wall_time"])
    return log, info


def run_members(world: World, out_dir, only: Collection[str], *,
                domain_id: int | None = None, uavs_per_process: int = 1,
                timeout: float | None = None, stop_timeout: float = 10.0,
                qos_events: bool = False, executor: str | None = None) -> dict:
    """Join a run started elsewhere: start only the UAV processes of ``only`` and keep
    them running until SIGINT or SIGTERM (or ``timeout`` seconds, or until they all
    exit), then stop them.

    The other processes, the recorder among them, run under :func:`run_multiprocess`
    with the complementary ``only`` on the same DDS domain, typically on another host;
    that launcher chooses the start time and computes the metrics. Here the UAV
    processes only need their parameter files (the same scenario gives the same ones).

    Returns the info dict (``processes`` with CPU and memory over the processes' lives,
    ``exit_codes``, ``died_early``), also written to ``out_dir/member.json``.
    """
    extra = sorted(set(only) - {f"uav{u.index}" for u in world.uavs})
    if extra:
        raise ValueError(f"a member run starts UAV processes only, not {', '.join(extra)}")
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    logs, params = out / "logs", out / "params"
    groups = process_groups(world, uavs_per_process, only_uavs(only))
    files = write_parameter_files(world, params, time.time())
    env, domain_id = child_env(domain_id, logs, executor)
    info: dict = {"mode": "multiprocess-member", "domain_id": domain_id,
                  "executor": env["FF_EXECUTOR"],
                  "only": sorted(only), "uavs_per_process": uavs_per_process,
                  "processes": {}}
    stop: list[int] = []
    with ProcessSet(logs, env, stop_timeout) as procs:
        old = {sig: signal.signal(sig, lambda signum, frame: stop.append(signum))
               for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            spawn_uav_groups(procs, groups, files, params, qos_events,
                             world.scenario.camera.render)
            start = time.time()
            for c in procs.children:
                c.cpu_at_start = proc_cpu_seconds(c.pid)
            while not stop and procs.running():
                if timeout is not None and time.time() - start > timeout:
                    break
                for c in procs.poll():
                    print(f"{PROG}: warning: {c.report()}", file=sys.stderr)
                time.sleep(0.05)
            stop_time = time.time()
            for c in procs.running():
                c.cpu_at_stop = proc_cpu_seconds(c.pid)
            procs.stop()
        finally:
            for sig, handler in old.items():
                signal.signal(sig, handler)
    info["exit_codes"] = {c.name: c.returncode for c in procs.children}
    info["died_early"] = [c.name for c in procs.children if c.died_early]
    info["signal"] = stop[0] if stop else None
    for c in procs.children:
        info["processes"][c.name] = c.summary(start, stop_time)
    (out / "member.json").write_text(json.dumps(info, indent=1))
    return info


# ----------------------------------------------------------------------- command line


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``formation-launch``."""
    from ..core.params import ParameterError
    from ..sim.metrics import compute_metrics, write_metrics
    from ..sim.scenario import ScenarioError, load_scenario
    from ..sim.world import build_world

    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    ap.add_argument("scenario", help="scenario YAML (DESIGN.md section 3)")
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="dotted scenario key, e.g. formation.size=6 (repeatable)")
    ap.add_argument("--domain-id", type=int, default=None,
                    help="ROS_DOMAIN_ID of the processes, 0..101 (default: the "
                         "environment's, else derived from the pid)")
    ap.add_argument("--uavs-per-process", type=int, default=1, metavar="K",
                    help="UAVs per uav_stack process (default 1)")
    ap.add_argument("--startup-lead", type=float, default=None, metavar="S",
                    help="seconds from the launch to the scenario's t = 0")
    ap.add_argument("--only", default=None, metavar="LIST",
                    help="start only these processes: uav<i> (or uav<i>-<j>), target, "
                         "recorder, comma-separated; the rest run elsewhere on the same "
                         "domain. Without the recorder this launcher joins a run started "
                         "elsewhere and keeps its UAVs running until SIGINT / SIGTERM")
    ap.add_argument("--member-timeout", type=float, default=None, metavar="S",
                    help="with --only and no recorder: stop after S seconds at the latest")
    ap.add_argument("--executor", choices=("events", "single"), default=None,
                    help="the processes' rclpy executor (default: $FF_EXECUTOR, else "
                         f"{DEFAULT_EXECUTOR})")
    ap.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    args = ap.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario, args.sets)
        world = build_world(scenario)
        only = parse_only(args.only, world) if args.only is not None else None
        if args.uavs_per_process < 1:
            raise ValueError(f"--uavs-per-process {args.uavs_per_process}: must be >= 1")
        if args.domain_id is not None and not 0 <= args.domain_id <= 101:
            raise ValueError(f"--domain-id {args.domain_id}: must be in 0..101")
    except (ScenarioError, ParameterError, FileNotFoundError, ValueError) as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 2
    out = Path(args.out)
    if only is not None and "recorder" not in only:
        try:
            info = run_members(world, out, only, domain_id=args.domain_id,
                               uavs_per_process=args.uavs_per_process,
                               timeout=args.member_timeout, executor=args.executor)
        except ValueError as e:
            print(f"{PROG}: {e}", file=sys.stderr)
            return 2
        print(f"{PROG}: member run of {', '.join(sorted(only))} ended -> {out}/member.json")
        for name, p in info["processes"].items():
            cpu, rss = p["run_cpu_percent"], p["peak_rss_mb"]
            print(f"  {name:10s} exit {p['exit_code']}, CPU "
                  f"{'-' if cpu is None else f'{cpu:.0f}%'}, peak RSS "
                  f"{'-' if rss is None else f'{rss:.0f} MB'}")
        return 1 if info["died_early"] else 0

    def progress(t: float) -> None:
        if sys.stderr.isatty():
            print(f"\r{PROG}: {t:5.1f} / {scenario.duration:g} s", end="", file=sys.stderr)

    try:
        log, info = run_multiprocess(world, out, domain_id=args.domain_id, progress=progress,
                                     uavs_per_process=args.uavs_per_process,
                                     startup_lead=args.startup_lead, only=only,
                                     executor=args.executor)
    except KeyboardInterrupt:
        print(f"\n{PROG}: interrupted", file=sys.stderr)
        return 130
    except LaunchError as e:
        print(f"\n{PROG}: {e}", file=sys.stderr)
        return 1
    if sys.stderr.isatty():
        print(file=sys.stderr)
    metrics = compute_metrics(log)
    log.save(out / "log.npz")
    write_metrics(out / "metrics.json", metrics,
                  extra={"scenario": scenario.to_dict(), "run": info})
    if not args.no_plots:
        from ..sim.plots import write_plots

        title = (f"{Path(args.scenario).stem} ({world.uavs[0].params.law}, "
                 f"N={scenario.formation.size}, multiprocess)")
        write_plots(log, out, title=title)
    print(f"{PROG}: {scenario.duration:g} s run in {info['wall_time']:.1f} s wall, "
          f"{len(info['processes'])} processes -> {out}/metrics.json")
    for name, p in info["processes"].items():
        cpu = p["run_cpu_percent"]
        rss = p["peak_rss_mb"]
        print(f"  {name:10s} exit {p['exit_code']}, CPU "
              f"{'-' if cpu is None else f'{cpu:.0f}%'}, peak RSS "
              f"{'-' if rss is None else f'{rss:.0f} MB'}")
    print("  " + ", ".join(f"{k} {metrics[k]:.3g}" if isinstance(metrics[k], float) else
                           f"{k} {metrics[k]}" for k in ("target_visible_any",
                                                         "centroid_error_rms",
                                                         "formation_error_rms",
                                                         "min_separation")))
    return 1 if info["died_early"] else 0


if __name__ == "__main__":
    sys.exit(main())
