"""The lockstep simulator: the very core, MPC, camera, target and terrain objects the
nodes wrap, stepped in one loop without DDS. The simulator owns time.

The nodes' timers in integer nanoseconds, each first one period after t = 0. At an instant
every due component reads only what was delivered before it, then all outputs are
delivered: what one SingleThreadedExecutor does when the clock steps and is drained, so
the ``ros`` mode reproduces these trajectories.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from ..core.camera.model import CameraModel
from ..core.follower import FollowerCore
from ..core.follower_io import FollowerInputs, FollowerOutput
from ..core.follower_port import follower_tick
from ..core.geometry import quat_from_euler, yaw_from_quat
from ..core.inputs import MAX_VALUE, InputBuffer, Sample, check_values
from ..sim.analysis.metrics import RunLog
from ..sim.analysis.metrics_airspace import with_groups
from ..sim.analysis.recording import StreamRecorder
from ..sim.scenario.world import MPC_RATE, TARGET_RATE, World
from ..sim.vehicle.tracker import TrackerBatch, TrackerLoop
from ..sim.vehicle.uav_model import PointMassUAV
from ..sim.world.camera_sim import CameraSimConfig, CameraSimulator
from ..sim.world.faults import DelayLine, MessageLoss, camera_seed, link_seed
from .peer_states import PeerNetwork
from .ring_odometry import OdometryNetwork
from .target_estimates import EstimateNetwork

NS = 1_000_000_000
DETECTION_TIMEOUT = 0.1  # s, as the follower node's default
REFERENCE_TIMEOUT = 0.5  # s, the tracker hovers on older references


YOUNG_COLLECTION = 10_000  # net allocations between two collections of the young generation


def period_ns(rate: float) -> int:
    """A timer period in integer nanoseconds, as rclpy computes it."""
    return int(round(NS / rate))


@contextmanager
def fewer_collections(young: int = YOUNG_COLLECTION) -> Iterator[None]:
    """The garbage collector's young generation collected after ``young`` net allocations
    (Python's default: 700) while the block runs, then as before. Every UAV's input buffer
    holds each tick's odometry for about a second: collected every few ticks, each of
    those objects is traversed once or twice before it is freed, which cost the run more
    than anything it collects (a run makes few reference cycles)."""
    old = gc.get_threshold()
    if old[0] > 0:  # 0: automatic collection is off, left so
        gc.set_threshold(max(young, old[0]), *old[1:])
    try:
        yield
    finally:
        gc.set_threshold(*old)


@dataclass(eq=False)
class Agent:
    """One simulated UAV: tracker, camera and follower with their input buffer."""

    index: int
    name: str
    tracker: TrackerLoop
    camera: CameraSimulator
    core: FollowerCore
    inputs: InputBuffer
    link_loss: MessageLoss  # the neighbour messages it receives
    delayed: DelayLine  # its detections, (stamp, u, v)
    kill_at: float = math.inf
    row: int = 0  # its row in the trackers
    last_odometry: tuple | None = None  # (pos, quat, stamp): the newest odometry it published
    peers: dict[str, int] = field(default_factory=dict)  # the UAVs it avoids: name -> index
    peer_scope: tuple[str, ...] = ()  # the peers it keeps at any distance
    group: int = 0  # its formation: the target its camera films
    mates: dict[str, int] = field(default_factory=dict)  # the other UAVs of its formation


class LockstepPort:
    """One follower's transport in the lockstep simulator (a ``FollowerPort``): its input
    buffer, the peer states and target estimates heard in, the instant's ``outbox`` out."""

    def __init__(self, agent: Agent, odometry_net: OdometryNetwork, peer_net: PeerNetwork,
                 estimate_net: EstimateNetwork, recorder: StreamRecorder, outbox: list) -> None:
        self.agent = agent
        self.odometry_net = odometry_net
        self.peer_net = peer_net
        self.estimate_net = estimate_net
        self.recorder = recorder
        self.outbox = outbox

    def inputs_at(self, t: float) -> FollowerInputs | None:
        a = self.agent
        self.odometry_net.sync(a)
        inp = a.inputs.assemble(t)
        if inp is not None:
            inp.peers = self.peer_net.states(a.name, t)
            inp.target_estimates = self.estimate_net.estimates(a.name, t)
        return inp

    def publish_outputs(self, stamp: float, out: FollowerOutput) -> None:
        a = self.agent
        if out.avoided:
            self.recorder.add("avoided", a.index, stamp, 1.0)
        self.outbox.append(("reference", a, stamp, out.setpoint, out.heading_change,
                            out.reference_velocity, out.lead, out.reference_acceleration))
        if out.own_estimate is not None:
            self.outbox.append(("shared_estimate", a, out.own_estimate))
        if out.predicted_velocity is not None:
            self.outbox.append(("velocity", a, stamp, out.predicted_velocity))
        if out.target_estimate is not None:
            self.recorder.add("estimate", a.index, stamp, *out.target_estimate)


class LockstepSim:
    """Run a scenario without DDS, every message delivered as the nodes receive it (the
    loss draws one number per message in the nodes' order)."""

    def __init__(self, world: World) -> None:
        self.world = w = world
        faults = w.faults
        cfg = CameraSimConfig(noise_px=w.camera.noise_px)
        self.agents: list[Agent] = []
        for row, u in enumerate(w.uavs):
            core = FollowerCore(u.params)
            # the same seeds as the ROS nodes get (world.node_parameters)
            cam = CameraSimulator(CameraModel(w.intrinsics, core.camera.mount), w.terrain, cfg,
                                  np.random.default_rng(camera_seed(w.seed, u.index)), faults)
            # the camera_info calibration: undistorted when the simulated pixels are
            core.set_camera(w.intrinsics if cfg.distort else w.intrinsics.undistorted())
            self.agents.append(Agent(
                index=u.index, name=u.name,
                tracker=TrackerLoop(PointMassUAV(w.constraints), u.start, w.terrain,
                                    w.groups[u.group].altitude, REFERENCE_TIMEOUT),
                camera=cam, core=core,
                inputs=InputBuffer(u.params.delayThreshold, DETECTION_TIMEOUT, u.left_ring,
                                   u.right_ring, (w.intrinsics.width, w.intrinsics.height),
                                   rejected=core.rejected, members=core.members),
                link_loss=MessageLoss(faults.drop_rate, link_seed(w.seed, u.index)),
                delayed=DelayLine(faults.latency), kill_at=faults.kill_time(u.index), row=row,
                peers=u.peers, peer_scope=u.peer_scope, group=u.group, mates=u.mates))
        self.peer_net = PeerNetwork(self.agents, faults, w.seed)
        self.estimate_net = EstimateNetwork(self.agents, faults, w.seed)
        self.odometry_net = OdometryNetwork(self.agents, faults.drop_rate > 0.0)
        self.watchers = self.odometry_net.watchers
        # every UAV's MPC of a tick in one numpy pass, bitwise one TrackerLoop each
        self.trackers = TrackerBatch([a.tracker for a in self.agents])
        self.recorder = StreamRecorder(w.size)
        self.indices = tuple(a.index for a in self.agents)  # the UAV of each tracker row
        self.target_pos: list[tuple | None] = [None] * max(1, len(w.groups))
        self.outbox: list = []  # what the components due at an instant publish
        self.ports = {a.name: LockstepPort(a, self.odometry_net, self.peer_net,
                                           self.estimate_net, self.recorder, self.outbox)
                      for a in self.agents}

    # -- one instant ------------------------------------------------------------------
    def _camera_tick(self, a: Agent, out: list) -> None:
        odo = a.last_odometry
        target = self.target_pos[a.group]
        if odo is None or target is None:
            return
        pos, quat, pose_stamp = odo
        # the image is stamped with the pose it was taken from (its exposure time)
        out.append(("range", a, pose_stamp, a.camera.height(pos)))
        px = self._detect(a, pos, quat, pose_stamp, target)
        if px is not None:
            out.append(("detection", a, pose_stamp, px))

    def _detect(self, a: Agent, pos: tuple, quat: tuple, pose_stamp: float,
                target: tuple) -> tuple | None:
        """The pixel (u, v) of ``target`` that ``a``'s simulated camera reports from this pose,
        or None (``RenderedLockstepSim`` renders and detects instead)."""
        return a.camera.detect(pos, quat, target, pose_stamp)

    def _follower_tick(self, a: Agent, t: float, stamp: float) -> None:
        follower_tick(a.core, self.ports[a.name], t, stamp)

    def _deliver_odometry(self, stamp: float, t: float, live: list[Agent],
                          rows: list[int] | None) -> None:
        """The live trackers' odometry at ``t``, recorded and delivered (a liar's shifted);
        ``rows``: the live trackers' rows (None: every tracker)."""
        trackers = self.trackers
        odometry = trackers.odometry()
        faults = self.world.faults
        # every UAV's numbers checked at once (finite A and H give unit quaternions)
        checked = bool(np.abs(trackers.P).max() <= MAX_VALUE
                       and np.abs(trackers.V).max() <= MAX_VALUE
                       and np.isfinite(trackers.A).all() and np.isfinite(trackers.H).all())
        if rows is None:  # P is replaced at each tick: this one stays as recorded
            self.recorder.add_frame("odometry", self.indices, stamp, trackers.P)
        else:
            self.recorder.add_frame("odometry", tuple(a.index for a in live), stamp,
                                    trackers.P[rows])
        deliver = self.odometry_net.deliver
        liar = faults.liar
        for a in live:
            pos, quat, vel = odometry[a.row]
            a.last_odometry = (pos, quat, stamp)
            # unchecked numbers are checked by the buffer, with the quaternion's
            bad = a.inputs.add_odometry(stamp, t, pos, quat if checked else quat.value(), vel,
                                        checked)
            lie = faults.lie(a.index, t) if liar else None
            if lie is None:
                # fine as its own odometry: fine for every ring member (one shared sample)
                deliver(a.name, Sample(stamp, pos), t, check_values(pos) if bad else None)
            else:
                told = (pos[0] + lie[0], pos[1] + lie[1], pos[2])
                deliver(a.name, Sample(stamp, told), t, check_values(told))

    def _deliver(self, t: float, out: list) -> None:
        rec = self.recorder
        latency = self.world.faults.latency
        lossy = self.world.faults.drop_rate > 0.0
        peer_states = []
        for item in out:
            kind, a = item[0], item[1]
            if kind == "target":  # ("target", its formation, stamp, position)
                self.target_pos[a] = item[3]
                rec.add_target(item[2], *item[3], group=a)
            elif kind == "range":
                _, _, stamp, h = item
                a.inputs.add_height(stamp, t, h)
            elif kind == "detection":
                _, _, stamp, (u, v) = item
                if latency > 0.0:
                    a.delayed.hold(t, (stamp, u, v))
                else:
                    rec.add("detection", a.index, stamp, u, v)
                    a.inputs.add_detection(stamp, t, u, v)
            elif kind == "peer":
                peer_states.append(item)
            elif kind == "reference":
                _, _, stamp, sp, dpsi, vel, lead, acc = item
                rec.add("reference", a.index, stamp, *sp)
                # as in the nodes: the heading change as a quaternion, the lead in ns
                dpsi = yaw_from_quat(*quat_from_euler(0.0, 0.0, dpsi))
                if vel is None:
                    self.trackers.receive(a.row, stamp, sp, dpsi)
                else:
                    lead_ns = int(round(lead * NS))
                    self.trackers.receive(a.row, stamp, sp, dpsi, (vel[0], vel[1], 0.0),
                                          lead_ns // NS + (lead_ns % NS) * 1e-9,
                                          (acc[0], acc[1], 0.0))
            elif kind == "shared_estimate":
                self.estimate_net.deliver(a.name, item[2], t)
            elif kind == "velocity":
                _, _, stamp, v = item
                rec.add("velocity", a.index, stamp, *v)
                sample = Sample(stamp, (v[0], v[1]))
                bad = check_values(sample.value)
                for b in self.watchers[a.name]:
                    if not (lossy and b.link_loss.lost()):
                        b.inputs.put_neighbour_velocity(a.name, sample, t, bad)
        self.peer_net.deliver(peer_states, t)

    def _deliver_delayed(self, t: float) -> None:
        for a in self.agents:
            for stamp, u, v in a.delayed.release(t):
                self.recorder.add("detection", a.index, stamp, u, v)
                a.inputs.add_detection(stamp, t, u, v)

    # -- the run ----------------------------------------------------------------------
    def _periods(self) -> dict[str, int]:
        """Every timer's period [ns]; each first fires one period after t = 0."""
        w = self.world
        return {"target": period_ns(TARGET_RATE), "mpc": period_ns(MPC_RATE),
                "camera": period_ns(w.camera.rate), "follower": period_ns(w.uavs[0].params.rate),
                "peer": period_ns(w.uavs[0].params.peerStateRate)}

    def _instant(self, t_ns: int, due: list[str], live: list[Agent],
                 rows: list[int] | None) -> None:
        """Every timer ``due`` at ``t_ns`` runs, then their outputs are delivered."""
        t = t_ns * 1e-9  # as a node's clock reads it
        stamp = t_ns // NS + (t_ns % NS) * 1e-9  # as a header stamp reads back
        out = self.outbox
        out.clear()
        if "target" in due:
            for k in range(len(self.target_pos)):
                out.append(("target", k, stamp, self.world.target_at(t, k)))
        tracked = "mpc" in due and bool(live)
        if tracked:
            self.trackers.tick(t, rows)
        if "camera" in due:
            for a in live:
                self._camera_tick(a, out)
        if "follower" in due:
            for a in live:
                self._follower_tick(a, t, stamp)
        if "peer" in due:
            for a in live:
                self.peer_net.publish(a, t, out)
        if tracked:
            self._deliver_odometry(stamp, t, live, rows)
        self._deliver(t, out)
        if self.world.faults.latency > 0.0 and "mpc" in due:
            self._deliver_delayed(t)  # the camera node flushes at 100 Hz

    def run(self, progress: Callable[[float], None] | None = None,
            on_tick: Callable[[float, LockstepSim], None] | None = None) -> RunLog:
        """Simulate the whole scenario; return the log sampled at the control ticks.
        ``on_tick(t, sim)`` after each delivered follower tick at ``t`` [s] (read only)."""
        wall0 = time.perf_counter()
        end = int(round(self.world.duration * NS))
        periods = self._periods()
        with fewer_collections():
            self._advance(end, periods, progress, on_tick)
        return self._runlog(end, periods["follower"], time.perf_counter() - wall0)

    def _advance(self, end: int, periods: dict[str, int],
                 progress: Callable[[float], None] | None,
                 on_tick: Callable[[float, LockstepSim], None] | None) -> None:
        """Every instant up to ``end`` [ns], the timers' ``periods`` [ns] apart (see run)."""
        nxt = dict(periods)
        last_report = 0.0
        kill_times = sorted({a.kill_at for a in self.agents if a.kill_at < math.inf})
        live = list(self.agents)
        rows: list[int] | None = None
        while True:
            t_ns = min(nxt.values())
            if t_ns > end:
                break
            t = t_ns * 1e-9
            due = [k for k, v in nxt.items() if v == t_ns]
            for k in due:
                nxt[k] += periods[k]
            if kill_times and t >= kill_times[0]:
                while kill_times and t >= kill_times[0]:
                    kill_times.pop(0)
                live = [a for a in self.agents if t < a.kill_at]
                rows = [a.row for a in live]
            self._instant(t_ns, due, live, rows)
            if on_tick is not None and "follower" in due:
                on_tick(t, self)
            if progress is not None and t - last_report >= 1.0:
                last_report = t
                progress(t)

    def _runlog(self, end: int, p_ctl: int, wall_time: float) -> RunLog:
        """The recorded streams sampled at the control ticks up to ``end`` [ns]."""
        w = self.world
        ticks = np.arange(1, end // p_ctl + 1) * (p_ctl / NS)
        rejected: dict[str, int] = {}
        for a in self.agents:
            for k, v in a.inputs.rejected.items():
                rejected[k] = rejected.get(k, 0) + v
        log = self.recorder.to_runlog(
            ticks, w.side, (w.intrinsics.cx, w.intrinsics.cy), DETECTION_TIMEOUT,
            rejected=rejected, sim_time=w.duration, wall_time=wall_time)
        return with_groups(log, w)
