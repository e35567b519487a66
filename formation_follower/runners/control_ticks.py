"""The followers' control ticks in a real-time run: stamps snapped to the tick lattice
``k / rate`` and the late-tick statistics (:func:`tick_timing`, :func:`tick_summary`).

Times are seconds (scenario time, relative to the run's start), rates Hz; the
lateness figures of :func:`tick_timing` are milliseconds (``*_ms``).
"""

from __future__ import annotations

import numpy as np

from ..sim.analysis.recording import StreamRecorder


def snap_to_ticks(streams: StreamRecorder, rate: float,
                  kinds=("reference", "estimate", "avoided")) -> StreamRecorder:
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
