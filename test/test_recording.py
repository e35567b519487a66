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
