"""The Markdown tables of ``scripts/bench_ros_floor.py``."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import benchutil  # noqa: E402


def f(x, digits: int = 2) -> str:
    return benchutil.fmt(x, digits)


def floor_table(rows: list[dict]) -> str:
    head = ["N", "sim s", "lockstep s", "ros s", "ratio", "transport floor s",
            "floor / lockstep", "+ tracker ticks s", "(floor + ticks) / lockstep",
            "(floor + ticks + lockstep) / lockstep", "rclpy as used now s", "share of ros s",
            "load"]
    out = []
    for r in rows:
        fl, now = r["floor"], r["now"]
        out.append([r["N"], f(r["duration"], 0), f(r["lockstep_s"], 3), f(r["ros_s"]),
                    f(r["ratio"], 1), f(fl["total_s"]), f(r["floor_ratio"], 1),
                    f(r["tracker_s"]), f(r["floor_work_ratio"], 1),
                    f(r["floor_work_ratio"] + 1.0, 1), f(now["total_s"]),
                    f"{100 * now['total_s'] / r['ros_s']:.0f} %",
                    benchutil.load_text(r["load_before"], r["load_after"])])
    return benchutil.md_table(head, out)


def parts_table(rows: list[dict]) -> str:
    head = ["N", "publish s", "take s", "wait s", "timer calls s", "floor s",
            "now: publish s", "now: take s", "now: construct / pack s", "now: wait s",
            "now s"]
    out = []
    for r in rows:
        fl, now = r["floor"], r["now"]
        out.append([r["N"], f(fl["publish_s"], 3), f(fl["take_s"], 3), f(fl["wait_s"], 3),
                    f(fl["timer_s"], 3), f(fl["total_s"], 3), f(now["publish_s"], 3),
                    f(now["take_s"], 3), f(now["construct_s"], 3), f(now["wait_s"], 3),
                    f(now["total_s"], 3)])
    return benchutil.md_table(head, out)


def counts_table(rows: list[dict]) -> str:
    head = ["N", "subscriptions S", "timers T", "waits (ready + empty + blocking)",
            "timer callbacks",
            "tracker ticks", "publications", "with no subscriber", "deliveries",
            "takes raw", "takes deserialized", "callbacks (ros mode)"]
    out = []
    for r in rows:
        c, d = r["counts"], r["duration"]
        takes = c["takes"]
        raw = sum(v for (_, rw), v in takes.items() if rw)
        de = sum(v for (_, rw), v in takes.items() if not rw)
        out.append([r["N"], c["subscriptions"], c["timers"],
                    f"{c['waits'] / d:.0f} ({c['waits_poll'] / d:.0f} + "
                    f"{c['waits_empty'] / d:.0f} + {c['waits_block'] / d:.1f})",
                    f(c["timer_calls"] / d, 0), f(r["tracker_ticks"] / d, 0),
                    f(sum(c["publications"].values()) / d, 0),
                    f(sum(c["unmatched"].values()) / d, 0),
                    f(sum(c["deliveries"].values()) / d, 0), f(raw / d, 0), f(de / d, 0),
                    f(r["callbacks"] / d, 0)])
    return benchutil.md_table(head, out)


def type_table(rows: list[dict]) -> str:
    head = ["N", "type QoS", "publications", "subscribers per publication", "takes raw",
            "takes deserialized"]
    out = []
    for r in rows:
        c, d = r["counts"], r["duration"]
        keys = sorted(set(c["publications"]) | {k for k, _ in c["takes"]})
        for k in keys:
            n = c["publications"].get(k, 0)
            out.append([r["N"], k, f(n / d, 0),
                        f(c["deliveries"].get(k, 0) / n, 1) if n else "-",
                        f(c["takes"].get((k, True), 0) / d, 0),
                        f(c["takes"].get((k, False), 0) / d, 0)])
    return benchutil.md_table(head, out)


def ops_table(ops: dict) -> str:
    head = ["type QoS", "bytes", "publish obj, 0 subs", "publish obj", "publish bytes",
            "handle.publish obj", "handle.publish_raw", "take raw", "take deserialize",
            "construct + fill", "pack CDR (nodes/cdr.py)", "serialize_message"]
    out = []
    for k, o in ops.items():
        out.append([k, o["bytes"], f(o["pub0"], 1), f(o["pub1"], 1), f(o["pub1_bytes"], 1),
                    f(o["handle_obj"], 1), f(o["handle_raw"], 1), f(o["take_raw"], 1),
                    f(o["take_deserialize"], 1), f(o.get("construct"), 1), f(o.get("pack"), 1),
                    f(o["serialize"], 1)])
    return benchutil.md_table(head, out)


def wait_table(rows: list[dict], timer_us: float) -> str:
    head = ["N", "S", "T", "wait, none ready us", "wait, one ready us",
            "ros mode: wait(0), some ready us", "ros mode: wait(0), none ready us",
            "ros mode: blocking waits, mean ms", "timer is_ready + call us"]
    out = []
    for r in rows:
        w, p = r["wait"], r["in_place"]
        out.append([r["N"], r["counts"]["subscriptions"], r["counts"]["timers"],
                    f(w["none"], 1), f(w["one"], 1), f(p["wait_poll_us"], 1),
                    f(p["wait_empty_us"], 1), f(p["wait_block_mean_ms"], 2), f(timer_us, 2)])
    return benchutil.md_table(head, out)


def in_place_table(rows: list[dict]) -> str:
    head = ["N", "instrumented run s", "waits s", "timer callbacks s",
            "of which rclpy publish s", "of which the ros mode's publish wrapper + counting s",
            "of which tracker ticks s", "subscription callbacks s", "setting the clocks s",
            "rest s", "publish us (median)", "tracker tick us (median)"]
    out = []
    for r in rows:
        p = r["in_place"]
        rest = p["wall_s"] - p["wait_s"] - p["timer_cb_s"] - p["sub_cb_s"] - p["set_time_s"]
        out.append([r["N"], f(p["wall_s"]), f(p["wait_s"]), f(p["timer_cb_s"]),
                    f(p["publish_s"]), f(p["record_s"]), f(p["tracker_s"]), f(p["sub_cb_s"]),
                    f(p["set_time_s"]), f(rest), f(p["publish_us"], 1),
                    f(p["tracker_us"], 1)])
    return benchutil.md_table(head, out)




#: The role of the followers' callbacks for the ring members' odometry (100 Hz each)
RING_ODOMETRY = "FollowerNode: other odometry"


def roles_table(rows: list[dict]) -> str:
    """Subscription callbacks by role, and the ros run without the ring odometry's:
    without its callbacks, and without their takes too (``take_us``: one raw take)."""
    head = ["N", "node: topic", "callbacks per sim s", "s", "us per callback",
            "ros s", "ros without it s", "ratio without it", "also without the takes s",
            "ratio"]
    out = []
    for r in rows:
        roles = r["in_place"]["sub_cb_by_role"]
        for role, (calls, sec) in sorted(roles.items(), key=lambda kv: -kv[1][1]):
            extra = ["", "", "", "", ""]
            if role == RING_ODOMETRY:
                left = r["ros_s"] - sec
                bare = left - calls * r["take_us"] * 1e-6
                extra = [f(r["ros_s"]), f(left), f(left / r["lockstep_s"], 1), f(bare),
                         f(bare / r["lockstep_s"], 1)]
            out.append([r["N"], role, f(calls / r["duration"], 0), f(sec, 3),
                        f(1e6 * sec / calls, 1) if calls else "-", *extra])
    return benchutil.md_table(head, out, "rl" + "r" * 8)
