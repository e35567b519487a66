"""The launcher's late-tick statistics on synthetic follower ticks."""

import numpy as np

from formation_follower.runners.control_ticks import tick_phase, tick_summary, tick_timing
from formation_follower.sim.analysis.recording import StreamRecorder

RATE = 25.0
P = 1.0 / RATE


def _ticks(phase: float, n: int, rng, late: dict[int, float], skip: set[int]) -> list[float]:
    out = []
    for k in range(n):
        if k in skip:
            continue
        out.append(1.8e9 + phase + k * P + late.get(k, rng.uniform(0.0, 0.0015)))
    return out


def test_phase_is_found_also_when_it_wraps_around_the_period():
    rng = np.random.default_rng(0)
    for phase in (0.0, 0.0005, 0.013, 0.0395, P - 1e-4):
        t = np.array(_ticks(phase, 500, rng, {}, set())) - 1.8e9
        est = tick_phase(t, P)
        err = (est - phase + P / 2) % P - P / 2
        assert 0.0 <= err < 0.0016, (phase, est)


def test_late_and_skipped_ticks_are_counted():
    rng = np.random.default_rng(1)
    late = {60: 0.007, 70: 0.030, 80: 0.0049}  # 7 ms and 30 ms late; 4.9 ms is on time
    stamps = _ticks(0.0395, 250, rng, late, skip={100, 101})  # two skipped slots
    rec = StreamRecorder(2)
    for t in stamps:
        rec.add("reference", 1, t - 1.8e9, 0.0, 0.0, 0.0)
    for t in _ticks(0.002, 250, rng, {}, set()):
        rec.add("reference", 2, t - 1.8e9, 0.0, 0.0, 0.0)
    timing = tick_timing(rec, RATE, 1.0, 9.0)
    u1, u2 = timing["uav1"], timing["uav2"]
    assert u1["due"] == 200 and u1["missed"] == 2 and u1["late"] == 2 + 2
    assert abs(u1["lateness_max_ms"] - 30.0) < 0.01
    assert u2["late"] == 0 and u2["missed"] == 0 and u2["lateness_max_ms"] < 1.6
    s = tick_summary(timing)
    assert s["late"] == 4 and s["due"] == 400 and s["late_fraction"] == 4 / 400

