"""The follower's input buffer, shared by the ROS node and the lockstep simulator: the newest
valid sample of every stream, checked on arrival, aged at each tick; the ring closes over gaps."""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass
from typing import Generic, TypeVar

from .follower_io import FollowerInputs, NeighbourInput, Vec2, Vec3
from .geometry import euler_from_quat
from .security.members import MemberCheck

Quat = tuple[float, float, float, float]  # (x, y, z, w)
Pose = tuple[Vec3, Quat, Vec2]  # own odometry: position, orientation, horizontal velocity
T = TypeVar("T")

FUTURE_TOLERANCE = 0.05  # s: clock skew accepted on stamps
MAX_VALUE = 1.0e6  # m, m/s: larger numbers are not a plausible state


def check_values(values: tuple[float, ...]) -> str | None:
    """Why the numbers are unusable (NaN, Inf, beyond MAX_VALUE), or None; receiver-free."""
    # sum() propagates NaN and Inf (and a huge sum overflows): one pass
    if not math.isfinite(sum(values)):
        if all(math.isfinite(v) for v in values):
            return f"a value beyond {MAX_VALUE:g} (not a plausible position or velocity)"
        return "NaN or Inf in the message"
    if values and (max(values) > MAX_VALUE or min(values) < -MAX_VALUE):
        return f"a value beyond {MAX_VALUE:g} (not a plausible position or velocity)"
    return None


def check_stamp(stamp: float, now: float, last_stamp: float | None,
                delay_threshold: float) -> str | None:
    """Why a stamp (s) is unusable for this receiver (future, stale, out of order), or None."""
    if not math.isfinite(stamp):
        return "NaN or Inf in the message"
    if stamp > now + FUTURE_TOLERANCE:
        return f"stamp {stamp:.3f} s is in the future (now {now:.3f} s)"
    if now - stamp > delay_threshold:
        return f"stamp {stamp:.3f} s is older than delayThreshold {delay_threshold} s"
    if last_stamp is not None and stamp < last_stamp:
        return f"out of order (stamp {stamp:.3f} s < previous {last_stamp:.3f} s)"
    return None


def check_sample(stamp: float, now: float, values: tuple[float, ...], last_stamp: float | None,
                 delay_threshold: float) -> str | None:
    """Why a stamped sample (s; every number of the message) is unusable, or None."""
    return check_values(values) or check_stamp(stamp, now, last_stamp, delay_threshold)


class StreamGuard:
    """The checks of :func:`check_sample` for any node's input streams, drops counted by kind."""

    def __init__(self, delay_threshold: float, rejected: Counter[str] | None = None) -> None:
        self.delay_threshold = delay_threshold
        self.rejected: Counter[str] = Counter() if rejected is None else rejected
        self.last: dict[str, float] = {}

    def __call__(self, kind: str, stamp: float, now: float, values: tuple[float, ...],
                 stream: str | None = None) -> str | None:
        """Check one sample of ``stream`` (default ``kind``); count and return a drop reason."""
        key = stream or kind
        why = check_sample(stamp, now, values, self.last.get(key), self.delay_threshold)
        if why:
            self.rejected[kind] += 1
            return why
        self.last[key] = stamp
        return None

    def reset(self) -> None:
        """Forget the last stamps (a backwards jump of the clock)."""
        self.last.clear()


@dataclass(slots=True)
class Sample(Generic[T]):
    """One stamped sample (stamp in seconds) and its value."""

    stamp: float
    value: T


class InputBuffer:
    """Newest valid samples of one UAV's input streams (s; ``image_size`` px; nearest first)."""

    def __init__(self, delay_threshold: float, detection_timeout: float = 0.1,
                 left_ring: tuple[str, ...] = (), right_ring: tuple[str, ...] = (),
                 image_size: tuple[int, int] = (1280, 720),
                 rejected: Counter[str] | None = None,
                 members: MemberCheck | None = None) -> None:
        self.members = members
        self.delay_threshold = delay_threshold
        self.detection_timeout = detection_timeout
        self.left_ring = tuple(left_ring)
        self.right_ring = tuple(right_ring)
        self.image_size = image_size
        self.rejected: Counter[str] = Counter() if rejected is None else rejected
        self.pose_history = 128  # own poses kept, to look up the pose of an image
        self.last_reason: str = ""
        self.reset()

    def reset(self) -> None:
        """Forget every sample (a backwards jump of the clock)."""
        self.own: Sample[Pose] | None = None
        self.poses: deque[tuple[float, Vec3, Quat]] = deque(maxlen=self.pose_history)
        self.detection: Sample[Vec2] | None = None
        self.height: Sample[tuple[float]] | None = None
        self.odom: dict[str, Sample[Vec3]] = {}
        self.vel: dict[str, Sample[Vec2]] = {}

    def _check(self, stamp: float, now: float, values: tuple[float, ...],
               last: Sample[T] | None) -> str | None:
        """``check_sample`` against the stream's newest sample ``last``."""
        return check_sample(stamp, now, values, None if last is None else last.stamp,
                            self.delay_threshold)

    def _reject(self, kind: str, reason: str) -> str:
        self.rejected[kind] += 1
        self.last_reason = reason
        return reason

    def add_odometry(self, stamp: float, now: float, pos: Vec3, quat: Quat,
                     vel: tuple[float, ...], checked: bool = False) -> str | None:
        """Own odometry (m, (x, y, z, w), m/s; world; ``checked``: the numbers were checked
        already); None when accepted, else why dropped."""
        last = self.own
        if not (checked and stamp <= now + FUTURE_TOLERANCE  # False for NaN
                and now - stamp <= self.delay_threshold
                and (last is None or stamp >= last.stamp)):
            why = self._check(stamp, now, pos + quat + vel, last)
            if why is None and math.fsum(c * c for c in quat) < 1e-6:
                why = "zero quaternion"
            if why:
                return self._reject("odometry", why)
        self.own = Sample(stamp, (pos, quat, (vel[0], vel[1])))
        self.poses.append((stamp, pos, quat))
        return None

    def add_detection(self, stamp: float, now: float, u: float, v: float) -> str | None:
        """A target detection (u, v), raw pixels, origin top-left."""
        why = self._check(stamp, now, (u, v), self.detection)
        w, h = self.image_size
        if why is None and not (0.0 <= u < w and 0.0 <= v < h):
            why = f"pixel ({u:.1f}, {v:.1f}) outside the {w}x{h} image"
        if why:
            return self._reject("detection", why)
        self.detection = Sample(stamp, (u, v))
        return None

    def add_height(self, stamp: float, now: float, h: float) -> str | None:
        """A range measurement: height above the ground under the UAV, metres."""
        why = self._check(stamp, now, (h,), self.height)
        if why is None and not h > 0.0:
            why = f"height {h} m is not positive"
        if why:
            return self._reject("range", why)
        self.height = Sample(stamp, (h,))
        return None

    def add_neighbour_odometry(self, name: str, stamp: float, now: float, pos: Vec3,
                               ) -> str | None:
        """A ring member's position, world frame, metres."""
        return self.put_neighbour_odometry(name, Sample(stamp, pos), now, check_values(pos))

    def put_neighbour_odometry(self, name: str, sample: Sample[Vec3], now: float,
                               bad: str | None = None) -> str | None:
        """A ring member's position sample checked already (``bad``: from :func:`check_values`);
        only the receiver's checks run, so every receiver shares one sample, never changed."""
        why = self._put_shared("neighbour_odometry", self.odom, name, sample, now, bad)
        if why is None and self.members is not None:
            self.members.report(name, "odometry", sample.stamp, sample.value)
        return why

    def take_neighbour_odometry(self, name: str, sample: Sample[Vec3]) -> None:
        """:meth:`put_neighbour_odometry` of a sample that this buffer's stamp checks and its
        member check's step test passed already (a simulator handing on the newest of a run)."""
        self.odom[name] = sample
        if self.members is not None:
            self.members.remember(name, "odometry", sample.stamp, sample.value)

    def add_neighbour_velocity(self, name: str, stamp: float, now: float,
                               v: tuple[float, ...]) -> str | None:
        """A ring member's shared predicted velocity (world frame, m/s)."""
        vel = (v[0], v[1])
        return self.put_neighbour_velocity(name, Sample(stamp, vel), now, check_values(vel))

    def put_neighbour_velocity(self, name: str, sample: Sample[Vec2], now: float,
                               bad: str | None = None) -> str | None:
        """:meth:`add_neighbour_velocity` of a sample checked already."""
        return self._put_shared("predicted_velocity", self.vel, name, sample, now, bad)

    def _put_shared(self, kind: str, store: dict[str, Sample[T]], name: str,
                    sample: Sample[T], now: float, bad: str | None) -> str | None:
        last = store.get(name)  # the comparisons inline: per message of every ring member
        stamp = sample.stamp
        if bad is None and not (stamp <= now + FUTURE_TOLERANCE  # False for NaN
                                and now - stamp <= self.delay_threshold
                                and (last is None or stamp >= last.stamp)):
            bad = check_stamp(stamp, now, None if last is None else last.stamp,
                              self.delay_threshold)
        if bad:
            return self._reject(kind, bad)
        store[name] = sample
        return None

    def fresh(self, s: Sample[T] | None, now: float, max_age: float | None = None) -> bool:
        """Is the sample there and younger than ``max_age`` (delayThreshold by default)?"""
        return s is not None and now - s.stamp <= (
            self.delay_threshold if max_age is None else max_age)

    def _live(self, ring: tuple[str, ...], now: float) -> str | None:
        odom, limit, m = self.odom, self.delay_threshold, self.members
        for name in ring:
            s = odom.get(name)
            if s is not None and now - s.stamp <= limit and (
                    m is None or not m.evidence or not m.suspect(name, now)):
                return name  # the nearest live member that is not suspect
        return None

    def neighbours(self, now: float) -> tuple[str | None, str | None]:
        """Names of the current left and right neighbours (nearest live ones), or None."""
        left, right = self._live(self.left_ring, now), self._live(self.right_ring, now)
        if left is not None and left == right:
            right = None  # two UAVs left: one neighbour
        return left, right

    def assemble(self, now: float) -> FollowerInputs | None:
        """The inputs of a tick at time ``now``; None when the own odometry is missing or stale."""
        own, limit = self.own, self.delay_threshold
        if own is None or not now - own.stamp <= limit:
            return None
        pos, quat, vel = own.value
        roll, pitch, yaw = euler_from_quat(*quat)
        det = self.detection
        if det is not None and not now - det.stamp <= self.detection_timeout:
            det = None
        hs = self.height
        hgt = hs.value[0] if hs is not None and now - hs.stamp <= limit else None
        left, right = self.neighbours(now)
        # positional (cheaper, every tick): t, position, roll, pitch, yaw, pixel, pixel_pose,
        # height, left, right, velocity, peers, pixel_stamp
        return FollowerInputs(
            now, pos, roll, pitch, yaw, det.value if det else None,
            self.pose_at(det.stamp) if det else None, hgt,
            self._neighbour(left, pos, now), self._neighbour(right, pos, now), vel, (),
            det.stamp if det else None)

    def pose_at(self, stamp: float) -> tuple[Vec3, Vec3] | None:
        """Own (position, (roll, pitch, yaw)) stamped at or just before ``stamp``, or None."""
        for t, pos, quat in reversed(self.poses):
            if t <= stamp + 1e-9:
                return pos, euler_from_quat(*quat)
        return None

    def position_at(self, stamp: float) -> Vec2 | None:
        """Own horizontal position (m, world) stamped at or just before ``stamp``, or None."""
        for t, pos, _ in reversed(self.poses):
            if t <= stamp + 1e-9:
                return pos[0], pos[1]
        return None

    def _neighbour(self, name: str | None, own: Vec3, now: float) -> NeighbourInput | None:
        if name is None:
            return None
        q = self.odom[name].value
        vs = self.vel.get(name)
        # stale or missing: not usable (13)
        v = vs.value if vs is not None and now - vs.stamp <= self.delay_threshold else None
        return NeighbourInput((q[0] - own[0], q[1] - own[1], q[2] - own[2]), v)
