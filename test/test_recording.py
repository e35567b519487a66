"""StreamRecorder: samples recorded one by one and in blocks give the same log."""

import numpy as np

from formation_follower.sim.analysis.recording import StreamRecorder


def _fill(rec: StreamRecorder, blocks: bool) -> None:
    rng = np.random.default_rng(7)
    for uav in (1, 2):
        stamps = np.round(np.arange(1, 301) * 0.01, 9)
        pos = rng.normal(size=(300, 3))
        rows = np.column_stack((stamps, pos))
        if blocks:  # two blocks, the later one first: the log sorts by stamp
            rec.add_block("odometry", uav, rows[150:])
            rec.add_block("odometry", uav, rows[:150])
        else:
            for r in rows.tolist():
                rec.add("odometry", uav, *r)
        for k in range(1, 76):
            t = round(k * 0.04, 9)
            rec.add("reference", uav, t, 0.1 * k, -0.2 * k, 0.0)
            rec.add("detection", uav, t - 0.01, 640.0 + k, 360.0 - k)
    for k in range(1, 301):
        rec.add_target(round(k * 0.01, 9), 0.05 * k, 0.0, 0.0)


def test_blocks_equal_single_samples(tmp_path):
    a, b = StreamRecorder(2), StreamRecorder(2)
    _fill(a, blocks=False)
    _fill(b, blocks=True)
    ticks = np.arange(1, 76) * 0.04
    la = a.to_runlog(ticks, 6.0, (640.0, 360.0))
    lb = b.to_runlog(ticks, 6.0, (640.0, 360.0))
    for field in ("positions", "alive", "detected", "pixel_error", "setpoint", "target"):
        np.testing.assert_array_equal(getattr(la, field), getattr(lb, field), err_msg=field)
    # the position at tick 0.4 s is the odometry stamped 0.40 (row 39), by hand
    assert np.array_equal(la.positions[9, 0], a.rows("odometry", 1, 3)[39, 1:])
    # saved and loaded: blocks become ordinary samples with the same log
    b.save(tmp_path / "s.npz")
    c = StreamRecorder.load(tmp_path / "s.npz")
    lc = c.to_runlog(ticks, 6.0, (640.0, 360.0))
    np.testing.assert_array_equal(la.positions, lc.positions)
    # shifted moves the blocks' stamps too
    d = b.shifted(1.0)
    assert d.rows("odometry", 1, 3)[:, 0].min() == b.rows("odometry", 1, 3)[:, 0].min() + 1.0


def test_frames_equal_single_samples(tmp_path):
    """Samples of several UAVs recorded a frame at a time (the UAVs change: one dies) give
    the rows and the log of the same samples recorded one by one."""
    rng = np.random.default_rng(11)
    a, b = StreamRecorder(3), StreamRecorder(3)
    for k in range(1, 201):
        stamp = round(k * 0.01, 9)
        uavs = (1, 2, 3) if k <= 120 else (1, 3)  # UAV 2 dies after 1.2 s
        values = rng.normal(size=(len(uavs), 3))
        b.add_frame("odometry", uavs, stamp, values)
        for uav, row in zip(uavs, values.tolist(), strict=True):
            a.add("odometry", uav, stamp, *row)
    for uav, count in ((1, 200), (2, 120), (3, 200)):
        got = b.rows("odometry", uav, 3)
        assert got.shape == (count, 4)
        np.testing.assert_array_equal(got, a.rows("odometry", uav, 3))
    b.add_frame("odometry", (2,), 2.5, np.array([[1.0, 2.0, 3.0]]))  # after a read
    assert b.rows("odometry", 2, 3)[-1].tolist() == [2.5, 1.0, 2.0, 3.0]
    a.add("odometry", 2, 2.5, 1.0, 2.0, 3.0)
    ticks = np.arange(1, 51) * 0.04
    la, lb = a.to_runlog(ticks, 6.0, (640.0, 360.0)), b.to_runlog(ticks, 6.0, (640.0, 360.0))
    np.testing.assert_array_equal(la.positions, lb.positions)
    np.testing.assert_array_equal(la.alive, lb.alive)
    assert not la.alive[-1, 1] and la.alive[20, 1]  # the dead one's odometry stops
    b.add_frame("odometry", (1, 2, 3), 3.0, np.zeros((3, 3)))  # saved, shifted: split first
    b.save(tmp_path / "f.npz")
    assert StreamRecorder.load(tmp_path / "f.npz").rows("odometry", 3, 3).shape == (201, 4)
    b.add_frame("odometry", (1,), 3.5, np.ones((1, 3)))
    assert b.shifted(1.0).rows("odometry", 1, 3)[-1, 0] == 4.5
