"""The lockstep simulator: the very core, MPC, camera, target and terrain objects the
nodes wrap, stepped in one loop without DDS. The simulator owns time.

Schedule (the same as the nodes' timers, in integer nanoseconds): the target and
every tracker at 100 Hz, every camera at ``camera.rate``, every follower at its
``rate``; each timer fires first one period after t = 0. At an instant, every
component that is due reads only what was delivered before that instant, then all
their outputs are delivered: exactly what one SingleThreadedExecutor does when the
clock is advanced to the instant and drained (all timers ready at once run before
the messages they publish are taken). So the ROS mode, driven the same way,
reproduces these trajectories.

Speed (docs/results.md section 9): the trackers of a tick are one ``TrackerBatch``
(numpy across the UAVs); odometry reaches the input buffers lazily, at the follower
tick that reads it (see ``LockstepSim``); the run's odometry is recorded in bulk.
None of it changes a number: test/test_lockstep_fast.py runs the lazy against the
message-by-message delivery and the batch against one tracker per UAV.
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..core.camera import CameraModel
from ..core.follower import FollowerCore
from ..core.geometry import quat_from_euler, yaw_from_quat
from ..core.inputs import FUTURE_TOLERANCE, MAX_VALUE, InputBuffer, Sample
from .camera_sim import CameraSimConfig, CameraSimulator
from .metrics import RunLog
from .peer_states import PeerNetwork
from .recording import StreamRecorder
from .scenario import Scenario
from .tracker import TrackerBatch, TrackerLoop
from .uav_model import PointMassUAV, attitude_quaternion_of
from .world import MPC_RATE, TARGET_RATE, World, build_world

NS = 1_000_000_000
DETECTION_TIMEOUT = 0.1  # s, as the follower node's default
REFERENCE_TIMEOUT = 0.5  # s, the tracker hovers on older references


def period_ns(rate: float) -> int:
    """A timer period in integer nanoseconds, as rclpy computes it."""
    return int(round(NS / rate))


class OdometryTick:
    """The odometry every UAV published at one 100 Hz tick, turned into tuples on demand.

    The arrays are the tracker batch's state after that tick (never written again).
    ``odometry(row)`` gives the message a tracker node would publish: position,
    attitude quaternion and velocity, plain floats.
    """

    __slots__ = ("stamp", "t", "P", "V", "A", "H", "_pos", "_vel", "_acc", "_heading", "_quat",
                 "_samples")

    def __init__(self, stamp: float, t: float, batch: TrackerBatch) -> None:
        self.stamp, self.t = stamp, t
        self.P, self.V, self.A, self.H = batch.P, batch.V, batch.A, batch.H
        self._pos: list | None = None
        self._vel: list | None = None
        self._acc: list | None = None
        self._heading: list | None = None
        self._quat: dict[int, tuple] = {}
        self._samples: list[Sample] | None = None

    def position(self, row: int) -> tuple:
        """Position (m, world) of ``row``."""
        if self._pos is None:
            self._pos = list(map(tuple, self.P.tolist()))
        return self._pos[row]

    def sample(self, row: int) -> Sample:
        """``row``'s position as the buffers' ``Sample`` (one shared by its receivers)."""
        if self._samples is None:
            if self._pos is None:
                self._pos = list(map(tuple, self.P.tolist()))
            stamp = self.stamp
            self._samples = [Sample(stamp, p) for p in self._pos]
        return self._samples[row]

    def quaternion(self, row: int) -> tuple:
        """The attitude quaternion (x, y, z, w) of ``row`` (``attitude_quaternion``)."""
        q = self._quat.get(row)
        if q is None:
            if self._acc is None:
                self._acc = self.A.tolist()
                self._heading = self.H.tolist()
            ax, ay, az = self._acc[row]
            q = self._quat[row] = attitude_quaternion_of(ax, ay, az, self._heading[row])
        return q

    def odometry(self, row: int) -> tuple[tuple, tuple, tuple]:
        """(position, quaternion (x, y, z, w), velocity) of ``row``."""
        if self._vel is None:
            self._vel = list(map(tuple, self.V.tolist()))
        return self.position(row), self.quaternion(row), self._vel[row]


@dataclass(eq=False)
class Agent:
    """One simulated UAV: tracker, camera and follower with their buffers.

    Its odometry reaches its own input buffer and its watchers' lazily (see
    ``LockstepSim``): ``odo`` is the newest tick it published, ``last_odometry`` the
    (pos, quat, stamp) its camera reads.
    """

    index: int
    name: str
    tracker: TrackerLoop
    camera: CameraSimulator
    core: FollowerCore
    inputs: InputBuffer
    kill_at: float = math.inf
    delayed: list = field(default_factory=list)  # (deliver_t, stamp, u, v)
    drop_rng: random.Random | None = None  # simulated loss of neighbour messages
    row: int = 0  # its row in the tracker batch
    odo: OdometryTick | None = None  # the newest odometry delivered
    odo_lazy: OdometryTick | None = None  # the same when delivered lazily, else None
    own_pending: list = field(default_factory=list)  # ticks read, not yet in its buffer
    own_last: OdometryTick | None = None  # the newest tick in its own buffer
    ring: tuple = ()  # (name, Agent) of its ring members, once each
    nb_pending: dict = field(default_factory=dict)  # name -> newest tick not dropped

    @property
    def last_odometry(self) -> tuple | None:
        """(pos, quat, stamp) of the newest odometry delivered, or None."""
        rec = self.odo
        if rec is None:
            return None
        pending = self.own_pending
        if not pending or pending[-1] is not rec:
            pending.append(rec)  # its stamp may be looked up (InputBuffer.pose_at)
        row = self.row
        return rec.position(row), rec.quaternion(row), rec.stamp


class LockstepSim:
    """Run a scenario without DDS.

    Delivery of odometry (100 Hz, to the UAV's own buffer and to each ring member
    watching it) is lazy: a buffer keeps only the newest valid sample of a stream, so
    each follower tick first hands its buffer what arrived since its last tick, with
    each sample's own arrival time - the newest of each neighbour, and of its own
    odometry the newest plus every pose its camera took an image at (the only stamps
    ``InputBuffer.pose_at`` is asked for). The checks the buffer would make on arrival
    are made once per tick for all UAVs (finite, plausible values; stamp versus clock);
    a tick that fails them is delivered sample by sample, as the nodes do. The simulated
    loss of neighbour messages draws one random number per message in the nodes'
    order. The trackers tick as one ``TrackerBatch``.

    Parameters
    ----------
    scenario : Scenario
        The validated scenario.
    world : World, optional
        Prebuilt models (built from the scenario by default).
    """

    def __init__(self, scenario: Scenario, world: World | None = None) -> None:
        self.scenario = scenario
        self.world = world or build_world(scenario)
        w = self.world
        cfg = CameraSimConfig(noise_px=scenario.camera.noise_px,
                              drop_rate=scenario.faults.drop_rate,
                              outlier_rate=scenario.faults.outlier_rate,
                              blackout=tuple(scenario.faults.blackout))
        kills = dict(scenario.faults.kill)
        self.agents: list[Agent] = []
        for row, u in enumerate(w.uavs):
            core = FollowerCore(u.params)
            # the same seeds as the ROS nodes get (world.node_parameters)
            cam = CameraSimulator(CameraModel(w.intrinsics, core.camera.mount), w.terrain, cfg,
                                  np.random.default_rng(scenario.seed * 1000 + u.index))
            self.agents.append(Agent(
                index=u.index, name=u.name,
                tracker=TrackerLoop(PointMassUAV(w.constraints), u.start, w.terrain,
                                    scenario.formation.altitude, REFERENCE_TIMEOUT),
                camera=cam, core=core,
                inputs=InputBuffer(u.params.delayThreshold, DETECTION_TIMEOUT, u.left_ring,
                                   u.right_ring, (w.intrinsics.width, w.intrinsics.height),
                                   rejected=core.rejected),
                kill_at=kills.get(u.index, math.inf),
                drop_rng=random.Random(scenario.seed + u.index), row=row))
        self.by_name = {a.name: a for a in self.agents}
        self.peer_net = PeerNetwork(self.agents, scenario)  # issue 16: collision avoidance
        self.watchers = {a.name: [b for b in self.agents
                                  if a.name in b.inputs.left_ring + b.inputs.right_ring]
                         for a in self.agents}
        for b in self.agents:
            b.ring = tuple((n, self.by_name[n]) for n in dict.fromkeys(
                b.inputs.left_ring + b.inputs.right_ring) if n in self.by_name)
        self.batch = TrackerBatch([a.tracker for a in self.agents])
        self.recorder = StreamRecorder(w.size)
        self.target_pos: tuple | None = None
        self._thresholds = sorted({a.inputs.delay_threshold for a in self.agents})
        self._odo_log: list[tuple] = []  # (stamp, live rows or None, positions (N, 3))

    # -- one instant ------------------------------------------------------------------
    def _dropped(self, receiver: Agent) -> bool:
        rate = self.scenario.faults.drop_rate
        return rate > 0.0 and receiver.drop_rng.random() < rate

    def _camera_tick(self, a: Agent, out: list) -> None:
        odo = a.last_odometry
        if odo is None or self.target_pos is None:
            return
        pos, quat, pose_stamp = odo
        # the image is stamped with the pose it was taken from (its exposure time)
        out.append(("range", a, pose_stamp, a.camera.height(pos)))
        px = self._detect(a, pos, quat, pose_stamp)
        if px is not None:
            out.append(("detection", a, pose_stamp, px))

    def _detect(self, a: Agent, pos: tuple, quat: tuple, pose_stamp: float) -> tuple | None:
        """The target pixel (u, v) ``a``'s camera reports from this pose, or None.

        The simulated camera (projection, noise, loss, outliers, blackouts);
        ``vision.loop.RenderedLockstepSim`` renders an image and runs the detector instead.
        """
        return a.camera.detect(pos, quat, self.target_pos, pose_stamp)

    def _follower_tick(self, a: Agent, t: float, stamp: float, out: list) -> None:
        self._flush(a)
        inp = a.inputs.assemble(t)
        if inp is None:
            return
        inp.peers = self.peer_net.states(a.name, t)  # issue 16
        o = a.core.step(inp)
        if o.avoided:
            self.recorder.add("avoided", a.index, stamp, 1.0)
        out.append(("reference", a, stamp, o.setpoint, o.heading_change))
        if o.predicted_velocity is not None:
            out.append(("velocity", a, stamp, o.predicted_velocity))
        if o.target_estimate is not None:
            self.recorder.add("estimate", a.index, stamp, *o.target_estimate)

    def _flush(self, a: Agent) -> None:
        """Hand ``a``'s buffer the odometry (own, neighbours') delivered since its last tick."""
        inputs, row = a.inputs, a.row
        last = a.own_last
        newest = a.odo
        if newest is not None and newest is not last:
            pending = a.own_pending
            if not pending or pending[-1] is not newest:
                pending.append(newest)
            for rec in pending:  # in stamp order, each checked on delivery (_lazy_ok)
                if last is None or rec.stamp > last.stamp:
                    pos, quat, vel = rec.odometry(row)
                    inputs.put_odometry(rec.stamp, pos, quat, vel)
                    last = rec
            a.own_last = last
        a.own_pending.clear()
        odom = inputs.odom  # InputBuffer.put_neighbour, inlined
        if self.scenario.faults.drop_rate > 0.0:
            pending = a.nb_pending
            for name, src in a.ring:
                rec = pending.pop(name, None)
                if rec is not None:
                    odom[name] = rec.sample(src.row)
        else:  # the newest each ring member published (putting it again changes nothing)
            for name, src in a.ring:
                rec = src.odo_lazy
                if rec is not None:
                    odom[name] = rec.sample(src.row)

    def _lazy_ok(self, rec: OdometryTick) -> bool:
        """Would every buffer accept this tick's odometry (InputBuffer._check)?"""
        stamp, now = rec.stamp, rec.t
        if stamp > now + FUTURE_TOLERANCE or now - stamp > self._thresholds[0]:
            return False
        # finite and plausible (NaN fails the comparison); the quaternion is a unit one
        return bool(np.abs(rec.P).max() <= MAX_VALUE and np.abs(rec.V).max() <= MAX_VALUE)

    def _deliver_odometry(self, rec: OdometryTick, live: list[Agent]) -> None:
        """The odometry of a tracker tick: recorded, and delivered (lazily when it may be)."""
        self._odo_log.append((rec.stamp, None if len(live) == len(self.agents) else
                              [a.row for a in live], rec.P))
        if self._lazy_ok(rec):
            for a in live:
                a.odo = a.odo_lazy = rec
            if self.scenario.faults.drop_rate > 0.0:  # one draw per message, in order
                for a in live:
                    for b in self.watchers[a.name]:
                        if not self._dropped(b):
                            b.nb_pending[a.name] = rec
            return
        for b in self.agents:  # sample by sample, as the nodes: first what is pending
            self._flush(b)
        for a in live:
            a.odo = a.own_last = rec
            a.odo_lazy = None  # the buffers have it (or refused it): nothing to hand on
            pos, quat, vel = rec.odometry(a.row)
            a.inputs.add_odometry(rec.stamp, rec.t, pos, quat, vel)
            for b in self.watchers[a.name]:
                if not self._dropped(b):
                    b.inputs.add_neighbour_odometry(a.name, rec.stamp, rec.t, pos)
                    b.nb_pending.pop(a.name, None)

    def _deliver(self, t: float, out: list) -> None:
        rec = self.recorder
        latency = self.scenario.faults.latency
        drops = self.scenario.faults.drop_rate > 0.0
        for item in out:
            kind, a = item[0], item[1]
            if kind == "target":
                self.target_pos = item[3]
                rec.add_target(item[2], *item[3])
            elif kind == "range":
                _, _, stamp, h = item
                inputs = a.inputs
                last = inputs.height
                # add_height's checks, passed: store (else the method, which refuses it)
                if (0.0 < h <= MAX_VALUE and (last is None or stamp >= last.stamp)
                        and not stamp > t + FUTURE_TOLERANCE
                        and not t - stamp > inputs.delay_threshold):
                    inputs.height = Sample(stamp, (h,))
                else:
                    inputs.add_height(stamp, t, h)
            elif kind == "detection":
                _, _, stamp, (u, v) = item
                if latency > 0.0:
                    a.delayed.append((t + latency, stamp, u, v))
                else:
                    rec.add("detection", a.index, stamp, u, v)
                    self._detection(a.inputs, stamp, t, u, v)
            elif kind == "peer":  # issue 16
                self.peer_net.deliver(a.name, item[2], item[3], item[4], t)
            elif kind == "reference":
                _, _, stamp, sp, dpsi = item
                rec.add("reference", a.index, stamp, *sp)
                # the heading change travels as a quaternion (PoseStamped), as in the nodes
                self.batch.receive(a.row, stamp, sp,
                                   yaw_from_quat(*quat_from_euler(0.0, 0.0, dpsi)))
            elif kind == "velocity":
                _, _, stamp, v = item
                rec.add("velocity", a.index, stamp, *v)
                vx, vy = v
                # the checks of add_neighbour_velocity, once for every receiver (the stamps
                # of a sender's velocities grow: never out of order)
                if (-MAX_VALUE <= vx <= MAX_VALUE and -MAX_VALUE <= vy <= MAX_VALUE
                        and not stamp > t + FUTURE_TOLERANCE
                        and not t - stamp > self._thresholds[0]):
                    sample = Sample(stamp, (vx, vy))
                    name = a.name
                    if drops:
                        for b in self.watchers[name]:
                            if not self._dropped(b):
                                b.inputs.vel[name] = sample  # InputBuffer.put_neighbour
                    else:
                        for b in self.watchers[name]:
                            b.inputs.vel[name] = sample
                else:
                    for b in self.watchers[a.name]:
                        if not self._dropped(b):
                            b.inputs.add_neighbour_velocity(a.name, stamp, t, v)

    @staticmethod
    def _detection(inputs: InputBuffer, stamp: float, t: float, u: float, v: float) -> None:
        """``inputs.add_detection``; a pixel that passes its checks is stored directly."""
        last = inputs.detection
        w, h = inputs.image_size
        if (0.0 <= u < w and 0.0 <= v < h and (last is None or stamp >= last.stamp)
                and not stamp > t + FUTURE_TOLERANCE and not t - stamp > inputs.delay_threshold):
            inputs.detection = Sample(stamp, (u, v))
        else:
            inputs.add_detection(stamp, t, u, v)

    def _deliver_delayed(self, t: float) -> None:
        for a in self.agents:
            keep = []
            for d in a.delayed:
                if d[0] <= t + 1e-12:
                    self.recorder.add("detection", a.index, d[1], d[2], d[3])
                    self._detection(a.inputs, d[1], t, d[2], d[3])
                else:
                    keep.append(d)
            a.delayed = keep

    def _record_odometry(self) -> None:
        """Put the odometry of every tick into the recorder (one stream per UAV)."""
        if not self._odo_log:
            return
        stamps = np.array([e[0] for e in self._odo_log])
        P = np.stack([e[2] for e in self._odo_log])  # (T, N, 3)
        alive = np.ones(P.shape[:2], dtype=bool)
        for k, e in enumerate(self._odo_log):
            if e[1] is not None:
                alive[k] = False
                alive[k, e[1]] = True
        for a in self.agents:
            m = alive[:, a.row]
            self.recorder.add_block("odometry", a.index, np.column_stack((stamps[m], P[m, a.row])))
        self._odo_log = []

    # -- the run ----------------------------------------------------------------------
    def run(self, progress: Callable[[float], None] | None = None) -> RunLog:
        """Simulate the whole scenario; return the log sampled at the control ticks."""
        sc, w = self.scenario, self.world
        wall0 = time.perf_counter()
        end = int(round(sc.duration * NS))
        rate = w.uavs[0].params.rate
        p_mpc, p_tgt = period_ns(MPC_RATE), period_ns(TARGET_RATE)
        p_cam, p_ctl = period_ns(sc.camera.rate), period_ns(rate)
        p_peer = period_ns(w.uavs[0].params.peerStateRate)  # issue 16
        nxt = {"target": p_tgt, "mpc": p_mpc, "camera": p_cam, "follower": p_ctl,
               "peer": p_peer}
        periods = dict(nxt)
        last_report = 0.0
        kill_times = sorted({a.kill_at for a in self.agents if a.kill_at < math.inf})
        live = list(self.agents)
        rows: list[int] | None = None
        batch = self.batch
        latency = sc.faults.latency > 0.0
        while True:
            t_ns = min(nxt.values())
            if t_ns > end:
                break
            t = t_ns * 1e-9  # as a node's clock reads it
            stamp = t_ns // NS + (t_ns % NS) * 1e-9  # as a header stamp reads back
            due = [k for k, v in nxt.items() if v == t_ns]
            for k in due:
                nxt[k] += periods[k]
            if kill_times and t >= kill_times[0]:
                while kill_times and t >= kill_times[0]:
                    kill_times.pop(0)
                live = [a for a in self.agents if t < a.kill_at]
                rows = [a.row for a in live]
            out: list = []
            if "target" in due:
                out.append(("target", None, stamp, w.target_at(t)))
            odo = None
            if "mpc" in due and live:
                batch.tick(t, rows)
                odo = OdometryTick(stamp, t, batch)
            if "camera" in due:
                for a in live:
                    self._camera_tick(a, out)
            if "follower" in due:
                for a in live:
                    self._follower_tick(a, t, stamp, out)
            if "peer" in due:  # issue 16
                for a in live:
                    self.peer_net.publish(a, t, out)
            if odo is not None:
                self._deliver_odometry(odo, live)
            self._deliver(t, out)
            if latency and "mpc" in due:
                self._deliver_delayed(t)  # the camera node flushes at 100 Hz
            if progress is not None and t - last_report >= 1.0:
                last_report = t
                progress(t)
        batch.sync()
        self._record_odometry()
        ticks = np.arange(1, end // p_ctl + 1) * (p_ctl / NS)
        rejected: dict[str, int] = {}
        for a in self.agents:
            for k, v in a.inputs.rejected.items():
                rejected[k] = rejected.get(k, 0) + v
        return self.recorder.to_runlog(
            ticks, sc.formation.side, (w.intrinsics.cx, w.intrinsics.cy), DETECTION_TIMEOUT,
            rejected=rejected, sim_time=sc.duration, wall_time=time.perf_counter() - wall0)
