"""The lockstep simulator's one fast twin changes no number.

- ``TrackerBatch`` (every tracker of a tick in one numpy pass) gives bitwise the states
  of ticking each ``TrackerLoop`` on its own, as the tracker nodes do;
- MPCs built for the same problem share their matrices but nothing they write.
"""

from __future__ import annotations

import numpy as np
import pytest

from formation_follower.paths import config_dir
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world
from formation_follower.sim.vehicle.mpc import PointMassMPC
from formation_follower.sim.vehicle.mpc_settings import Constraints
from formation_follower.sim.vehicle.tracker import TrackerBatch, TrackerLoop
from formation_follower.sim.vehicle.uav_model import PointMassUAV, attitude_quaternion
from formation_follower.sim.world.terrain import FlatTerrain, make_terrain

SCENARIO = config_dir() / "scenarios" / "default.yaml"


def _loops(terrain, constraints, starts):
    return [TrackerLoop(PointMassUAV(constraints), s, terrain, 7.0, 0.5) for s in starts]


def _send(rng, kind, t, receivers):
    """One reference to each receiver: a pose, a trajectory point (with its pose, in either
    order, as a tracker node gets both topics) or, ``mixed``, any of these."""
    off = tuple(rng.normal(size=3) * (15.0 if rng.random() < 0.05 else 2.0))
    dpsi = float(rng.normal() * 0.3)
    vel, lead = tuple(rng.normal(size=3) * 3.0), float(rng.uniform(0.0, 1.0))
    acc = tuple(rng.normal(size=3))
    if kind == "mixed":
        kind = ("pose", "trajectory", "both", "pose first")[int(rng.integers(4))]
    for receive in receivers:
        if kind == "pose first":
            receive(t, off, dpsi)
        if kind != "pose":
            receive(t, off, dpsi, vel, lead, acc)
        if kind in ("pose", "both"):
            receive(t, off, dpsi)


@pytest.mark.parametrize("terrain, cset, kind", [
    (FlatTerrain(), "medium", "pose"), (FlatTerrain(0.5), "fast", "pose"),
    (make_terrain({"type": "hill", "height": 3.0, "sigma": 10.0, "center": [0, 0]}), "slow",
     "pose"),
    (FlatTerrain(), "fast", "both"), (FlatTerrain(0.5), "medium", "mixed"),
    (make_terrain({"type": "hill", "height": 3.0, "sigma": 10.0, "center": [0, 0]}), "fast",
     "mixed")])
def test_batch_equals_each_loop(terrain, cset, kind):
    rng = np.random.default_rng(len(cset))
    n = 6
    starts = [(rng.normal() * 5, rng.normal() * 5, 7.0 + rng.normal(), rng.uniform(-3, 3))
              for _ in range(n)]
    c = Constraints.named(cset)
    solo, batched = _loops(terrain, c, starts), _loops(terrain, c, starts)
    batch = TrackerBatch(batched)
    alive = list(range(n))
    t_ns = 0
    for k in range(1200):
        t_ns += 10_000_000
        t = t_ns * 1e-9
        if k == 700:
            alive.remove(2)  # a killed UAV: the others tick on as a subset
        if k == 900:
            t -= 0.5  # the clock jumps back once
        for j in alive:
            solo[j].tick(t)
        batch.tick(t, None if len(alive) == n else alive)
        for j in alive:
            s = solo[j].state
            assert np.array_equal(s.position, batch.P[j]), (k, j)
            assert np.array_equal(s.velocity, batch.V[j]), (k, j)
            assert np.array_equal(s.acceleration, batch.A[j]), (k, j)
            assert s.heading == batch.H[j], (k, j)
            if k % 11 == 0:
                assert batch.odometry()[j][1] == attitude_quaternion(s)
        # references every 4th tick, with far goals (the QP) and pauses (hover)
        if k % 4 == 3 and not (300 <= k < 400):
            for j in alive:
                _send(rng, kind, t, (solo[j].receive, lambda *a, j=j: batch.receive(j, *a)))
    assert batch.constrained > 100  # the QP ran
    assert batch.moving.any() == (kind != "pose")


def test_mpcs_of_one_problem_share_matrices_not_state():
    c = Constraints.named("medium")
    a, b = PointMassMPC(c), PointMassMPC(c)
    assert a.KV is b.KV and a._qp_h.G is b._qp_h.G
    p, v, g = np.zeros(3), np.zeros(3), np.array([10.0, 0.0, 0.0])
    first = a.solve(p, v, g).copy()
    assert a.constrained and a._warm_h and not b._warm_h
    assert a._qp_h._cache_key and not b._qp_h._cache_key
    np.testing.assert_array_equal(b.solve(p, v, g), first)
    with pytest.raises(ValueError):
        a.KV[0, 0] = 1.0  # the shared matrices are read only


def test_batch_refuses_a_non_finite_state_as_the_mpc_does():
    c = Constraints.named("medium")
    loops = _loops(FlatTerrain(), c, [(0.0, 0.0, 7.0, 0.0), (5.0, 0.0, 7.0, 0.0)])
    batch = TrackerBatch(loops)
    batch.tick(0.01)
    batch.V = batch.V.copy()
    batch.V[1, 0] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        batch.tick(0.02)
    with pytest.raises(ValueError, match="reference offset"):
        batch.receive(0, 0.02, (np.inf, 0.0, 0.0), 0.0)
        batch.receive(1, 0.02, (0.0, 0.0, 0.0), 0.0)
        batch.V[1, 0] = 0.0
        batch.tick(0.03)


def test_batch_refuses_loops_it_cannot_tick_as_one():
    starts = [(0.0, 0.0, 7.0, 0.0), (4.0, 1.0, 7.0, 1.0)]
    mixed = [TrackerLoop(PointMassUAV(Constraints.named(c)), s, FlatTerrain(), 7.0)
             for c, s in zip(("medium", "fast"), starts, strict=True)]
    with pytest.raises(ValueError, match="differ in constraints"):
        TrackerBatch(mixed)
    ticked = _loops(FlatTerrain(), Constraints.named("medium"), starts)
    ticked[1].tick(0.01)
    with pytest.raises(ValueError, match="have ticked"):
        TrackerBatch(ticked)


def test_lockstep_run_equals_one_tracker_loop_per_uav():
    """The lockstep run with the batch equals the run ticking each UAV's TrackerLoop."""

    class EachLoop:
        def __init__(self, loops):
            self.loops, self.odo = loops, [None] * len(loops)

        def receive(self, j, *reference):
            self.loops[j].receive(*reference)

        def tick(self, t, rows=None):
            for j in range(len(self.loops)) if rows is None else rows:
                p, q, v = self.loops[j].tick(t)
                self.odo[j] = (tuple(p.tolist()), q, tuple(v.tolist()))

        def odometry(self):
            return self.odo

        def _stacked(self, field):
            return np.array([getattr(lp.state, field) for lp in self.loops])

        # the state arrays the lockstep checks the odometry's numbers on, as the batch's
        P = property(lambda self: self._stacked("position"))
        V = property(lambda self: self._stacked("velocity"))
        A = property(lambda self: self._stacked("acceleration"))
        H = property(lambda self: self._stacked("heading"))

    sc = load_scenario(SCENARIO, ["formation.size=4", "duration=6", "faults.drop_rate=0.1",
                                  "faults.kill=[{uav: 2, at: 3.0}]"])
    batched = LockstepSim(build_world(sc)).run()
    sim = LockstepSim(build_world(sc))
    sim.trackers = EachLoop([a.tracker for a in sim.agents])
    each = sim.run()
    for name in ("positions", "setpoint", "detected", "target_estimate"):
        np.testing.assert_array_equal(getattr(batched, name), getattr(each, name), err_msg=name)
