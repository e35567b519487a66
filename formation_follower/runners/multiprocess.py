"""The multi-process run (``formation-launch``): :func:`run_multiprocess` (one OS process per
UAV, real time, metrics from the recorder's streams) and :func:`run_members` (join a run
started elsewhere). Seconds: wall clock for the start and timeouts, scenario time (t = 0 at
the start) for ``faults.kill`` and the RunLog.
"""

from __future__ import annotations

import json
import signal
import sys
import time
from collections.abc import Callable, Collection
from pathlib import Path

import numpy as np

from ..sim.analysis.metrics import RunLog
from ..sim.analysis.metrics_airspace import with_groups
from ..sim.analysis.recording import StreamRecorder
from ..sim.scenario.world import World
from .control_ticks import snap_to_ticks, tick_summary, tick_timing
from .intruders import read_alerts, read_intruders, spawn_intruders
from .launch_plan import discovery_expectations, only_uavs, process_groups, write_parameter_files
from .lockstep import DETECTION_TIMEOUT
from .processes import Child, ProcessSet, child_env, proc_cpu_seconds
from .recorder_child import ALERTS_FILE, REJECTED_FILE, STREAMS_FILE
from .sros2_policy import RECORDER_ENCLAVE, group_enclave, target_enclave

PROG = "formation-launch"
#: The recorder child: ``RecorderNode`` plus the discovery check and the stream file.
RECORDER_CODE = ("import sys; from formation_follower.runners.recorder_child import recorder_main; "
                 "sys.exit(recorder_main(sys.argv))")
#: The target child: ``TargetNode`` spun by ``run_nodes`` (an ordered shutdown on SIGINT).
TARGET_CODE = ("import sys; from formation_follower.nodes.uav_stack import run_nodes; "
               "from formation_follower.nodes.target_node import TargetNode; "
               "sys.exit(run_nodes(lambda: [TargetNode()], sys.argv, 'target'))")
READY_FILE = "ready.json"
EXPECT_FILE = "expect.json"


class LaunchError(RuntimeError):
    """The multi-process run could not start or lost its recorder."""


def spawn_uav_groups(procs: ProcessSet, groups: list[list[int]], files: dict[str, Path],
                     params_dir: Path, qos_events: bool, world: World) -> dict[int, Child]:
    """One ``uav_stack`` process per group of UAV indices; {UAV index: its child}."""
    by_uav: dict[int, Child] = {}
    detector = world.camera.render
    for g in groups:
        stack = [sys.executable, "-m", "formation_follower.nodes.uav_stack"] + (
            [] if qos_events else ["--no-qos-events"]) + (["--detector"] if detector else [])
        uavs = [world.uavs[i - 1].name for i in g]
        if len(g) == 1:
            name = uavs[0].replace("/", ".")
            argv = stack + ["--ros-args", "--params-file", str(files[uavs[0]]),
                            "-r", f"__ns:=/{uavs[0]}"]
        else:
            name = f"uav{g[0]}-{g[-1]}" if g == list(range(g[0], g[-1] + 1)) else \
                "uav" + "_".join(map(str, g))
            argv = stack + ["--uavs", ",".join(uavs), "--params-dir", str(params_dir),
                            "--ros-args"]
        argv += ["--enclave", group_enclave(g)]  # the SROS2 policy's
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
    out_dir : ``params/``, ``logs/``, the bag (``run/``, ``run.mcap``), ``streams.npz``, ...
    domain_id : the children's ROS_DOMAIN_ID (default: the environment's, else 1 + pid % 100)
    progress : called each second of the run with the scenario time [s]
    extra_time : seconds run after ``duration``, so the last tick's messages are recorded
    startup_lead : seconds from launch to t = 0 (default 4 + 0.3 per process); a later
        discovery delays the start (``info["discovery_late_s"]``, warned)
    discovery_timeout, stop_timeout : seconds before LaunchError; after SIGINT, to SIGTERM
    qos_events : False: no QoS event handlers (less CPU; the package's QoS cannot mismatch)
    only : start only these processes (``uav<i>``, ``target``; the recorder always), the
        rest elsewhere on the domain (:func:`run_members`); a kill of a UAV not here is
        skipped (``info["kill_skipped"]``)
    executor : ``events`` or ``single`` (default ``$FF_EXECUTOR``, else ``DEFAULT_EXECUTOR``)
    recorder_nice : ``nice -n`` of the recorder, no part of the control loops

    Returns the RunLog at ``k / rate`` and the info (``processes``, ``exit_codes``,
    ``died_early``, ``killed``, ``tick_timing``, ...). LaunchError: a child died before the
    start, discovery timed out or the recorder died.
    """
    wall0 = time.time()
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    for name in (STREAMS_FILE, REJECTED_FILE, READY_FILE, ALERTS_FILE):
        (out / name).unlink(missing_ok=True)
    groups = process_groups(world, uavs_per_process, only_uavs(only))
    lead = 4.0 + 0.3 * (len(groups) + 2) if startup_lead is None else float(startup_lead)
    start_time = wall0 + lead
    files = write_parameter_files(world, out / "params", start_time)
    (out / EXPECT_FILE).write_text(json.dumps(discovery_expectations(world), indent=1))
    env, domain_id = child_env(domain_id, out / "logs", executor)
    info: dict = {"mode": "multiprocess", "domain_id": domain_id, "executor": env["FF_EXECUTOR"],
                  "start_time": start_time,
                  "startup_lead_s": lead, "uavs_per_process": uavs_per_process,
                  "processes": {}, "killed": {}}
    if only is not None:
        info["only"] = sorted(only)
    info["recorder_nice"] = recorder_nice
    with ProcessSet(out / "logs", env, stop_timeout) as procs:
        recorder = _spawn_recorder(procs, out, files["recorder"], qos_events, recorder_nice)
        by_uav = spawn_uav_groups(procs, groups, files, out / "params", qos_events, world)
        if only is None or "target" in only:
            for g in world.groups:
                procs.spawn(g.name("target").replace("/", "."), [
                    sys.executable, "-c", TARGET_CODE, "--ros-args",
                    "--enclave", target_enclave(g.prefix), "-r", f"__ns:={g.namespace}",
                    "--params-file", str(files[g.name("target")])])
        spawn_intruders(procs, world, start_time, out)
        _await_discovery(procs, recorder, out / READY_FILE, wall0, discovery_timeout,
                        start_time, info)
        _await_start(procs, start_time)
        end = start_time + world.duration + extra_time
        _fly(procs, recorder, by_uav, world, start_time, end, progress, info)
        stop_time = time.time()
        for c in procs.running():
            c.cpu_at_stop = proc_cpu_seconds(c.pid)
        procs.stop()
    if progress is not None:
        progress(world.duration)
    return _collect_results(world, out, procs, recorder, start_time, stop_time, wall0, info)


def _spawn_recorder(procs: ProcessSet, out: Path, params: Path, qos_events: bool,
                   nice: int) -> Child:
    """The recorder child: the discovery check, the bag and the streams in ``out``."""
    return procs.spawn("recorder", (["nice", "-n", str(nice)] if nice else []) + [
        sys.executable, "-c", RECORDER_CODE, "--expect", str(out / EXPECT_FILE),
        "--ready", str(out / READY_FILE)] + ([] if qos_events else ["--no-qos-events"]) + [
        "--ros-args", "--enclave", RECORDER_ENCLAVE, "--params-file", str(params),
        "-p", f"out_dir:={out}"])


def _await_discovery(procs: ProcessSet, recorder: Child, ready_file: Path, wall0: float,
                    timeout: float, start_time: float, info: dict) -> None:
    """Wait until the recorder writes ``ready_file`` (it saw every endpoint); the discovery
    time and lateness [s] go into ``info``."""
    while not ready_file.exists():
        dead = procs.poll()
        if dead:
            raise LaunchError("a process died before the start: " + dead[0].report())
        if time.time() - wall0 > timeout:
            raise LaunchError(f"discovery not complete after {timeout:g} s; "
                              f"{recorder.log}:\n{recorder.tail()}")
        time.sleep(0.05)
    ready = json.loads(ready_file.read_text())["time"]
    info["discovery_s"] = ready - wall0
    info["discovery_late_s"] = max(0.0, ready - start_time)
    if ready > start_time:
        print(f"{PROG}: warning: discovery took {ready - wall0:.1f} s, "
              f"{ready - start_time:.1f} s after the start time (raise startup_lead)",
              file=sys.stderr)


def _await_start(procs: ProcessSet, start_time: float) -> None:
    """Wait for the scenario's t = 0 (wall clock ``start_time``); note the CPU counters."""
    while time.time() < start_time:
        dead = procs.poll()
        if dead:
            raise LaunchError("a process died before the start: " + dead[0].report())
        time.sleep(min(0.02, max(0.0, start_time - time.time())))
    for c in procs.children:
        c.cpu_at_start = proc_cpu_seconds(c.pid)


def _fly(procs: ProcessSet, recorder: Child, by_uav: dict[int, Child], world: World,
        start_time: float, end: float, progress: Callable[[float], None] | None,
        info: dict) -> None:
    """Run until wall clock ``end``: kill the UAVs of ``faults.kill`` (started here) on time,
    warn about children that died, report progress."""
    kills = [(at, u) for at, u in world.faults.kill_schedule() if u in by_uav]
    skipped = [u for u, _ in world.faults.kill if u not in by_uav]
    if skipped:
        info["kill_skipped"] = skipped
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
            progress(min(t, world.duration))
        next_kill = start_time + kills[0][0] if kills else end
        time.sleep(max(0.0, min(0.05, next_kill - time.time(), end - time.time())))


def _collect_results(world: World, out: Path, procs: ProcessSet, recorder: Child,
                    start_time: float, stop_time: float, wall0: float,
                    info: dict) -> tuple[RunLog, dict]:
    """The RunLog from the recorder's streams (snapped to the ticks) and the info."""
    info["exit_codes"] = {c.name: c.returncode for c in procs.children}
    info["died_early"] = [c.name for c in procs.children if c.died_early]
    for c in procs.children:
        info["processes"][c.name] = c.summary(start_time, stop_time)
    if not (out / STREAMS_FILE).exists():
        raise LaunchError(f"the recorder saved no {STREAMS_FILE}: {recorder.report()}")
    streams = StreamRecorder.load(out / STREAMS_FILE).shifted(-start_time)
    rejected = json.loads((out / REJECTED_FILE).read_text()) if (out / REJECTED_FILE).exists() \
        else {"total": {}}
    rate, duration = world.uavs[0].params.rate, world.duration
    info["intruders"] = read_intruders(world, start_time, out)
    info["alerts"] = read_alerts(start_time, out)
    info["tick_timing"] = tick_timing(streams, rate, 0.0, duration)
    info["tick_summary"] = tick_summary(info["tick_timing"])
    snap_to_ticks(streams, rate)
    ticks = np.arange(1, int(round(duration * rate)) + 1) / rate
    info["bag"] = str(out / "run.mcap") if (out / "run.mcap").exists() else None
    info["run_wall_s"] = stop_time - start_time  # duration + extra_time (+ loop jitter)
    info["wall_time"] = time.time() - wall0  # launch to results: startup, run, shutdown
    log = streams.to_runlog(ticks, world.side, (world.intrinsics.cx, world.intrinsics.cy),
                            DETECTION_TIMEOUT, rejected=rejected.get("total", {}),
                            sim_time=duration, wall_time=info["wall_time"])
    return with_groups(log, world), info


def run_members(world: World, out_dir, only: Collection[str], *,
                domain_id: int | None = None, uavs_per_process: int = 1,
                timeout: float | None = None, stop_timeout: float = 10.0,
                qos_events: bool = False, executor: str | None = None) -> dict:
    """Join a run started elsewhere: run only the UAV processes of ``only`` until SIGINT or
    SIGTERM (or ``timeout`` s, or they all exit).

    The rest, the recorder among them, run under :func:`run_multiprocess` with the
    complementary ``only`` on the same domain; that launcher picks the start and computes
    the metrics. Returns the info (also ``out_dir/member.json``).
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
            spawn_uav_groups(procs, groups, files, params, qos_events, world)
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
