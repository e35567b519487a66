"""The followers' control ticks in a real-time run: stamps snapped to the lattice ``k / rate``
and the late-tick statistics. Times in scenario seconds, rates Hz, ``*_ms`` milliseconds."""

from __future__ import annotations

import numpy as np

from ..sim.analysis.recording import StreamRecorder


def snap_to_ticks(streams: StreamRecorder, rate: float,
                  kinds=("reference", "estimate", "avoided")) -> StreamRecorder:
    """Move the stamps of the per-tick streams to the nearest control tick ``k / rate``
    (each timer has its own wall-clock phase; the RunLog wants setpoints at the ticks)."""
    for (kind, uav), rows in streams.streams.items():
        if kind in kinds:
            streams.streams[(kind, uav)] = [(round(r[0] * rate) / rate, *r[1:]) for r in rows]
    return streams


#: A follower tick later than this after its due time counts as late (seconds).
LATE_TICK_S = 0.005


def tick_phase(stamps: np.ndarray, period: float) -> float:
    """The phase of a periodic timer from the times its callbacks ran.

    An rcl timer is due at ``phase + k * period`` for ever and never runs early; the phase
    is the stamp residue that gives the smallest mean lateness (the start of the on-time
    bunch, not moved by a few late ticks; the constant callback latency is not counted).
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
    """Per UAV: how late the follower's ticks (its recorded references) ran after their due
    times ``phase + k / rate`` (:func:`tick_phase`) in [start, end].

    A due slot without a reference counts as late. Keys: ``due``, ``ticks``, ``missed``,
    ``late`` (over ``late_s``, plus missed), ``late_fraction``, ``lateness_p50_ms``,
    ``_p99_ms``, ``_max_ms``, ``max_gap_s``, ``jitter_rms_ms`` (intervals minus the period).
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
    """All UAVs together: due, late, late fractions (also the worst UAV's), p99 and max."""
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
