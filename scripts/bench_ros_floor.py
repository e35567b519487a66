#!/usr/bin/env python3
"""The floor of the ``ros`` mode: what rclpy's transport alone costs for the scenario.

    python scripts/bench_ros_floor.py [--sizes 3,6,12] [--duration 10] [--reps 2000]
                                      [--domain-id D] [--json FILE]

For each formation size N, the thesis scenario (``config/scenarios/default.yaml``,
``--set formation.size=N duration=D``):

1. *Counts*: one instrumented run of the ros mode
   (:class:`~formation_follower.nodes.inprocess.InProcessRun`) counts, per message type
   and QoS, the publications (and their matched subscribers), the messages taken (raw or
   deserialized), the timer callbacks, the waits (calls of ``InProcessRun._wait_ready``,
   polls ``wait(0)`` and blocking ones) and the subscriptions / timers of its wait set.
   The same run times, in place, the waits, ``publish``, the timer and subscription
   callbacks and ``TrackerLoop.tick`` (the instrumentation slows it down: its wall time is
   not the ros mode's).
2. *Times*: the lockstep simulator (``LockstepSim.run``, median of 3) and the ros mode
   (``InProcessRun.run``, one uninstrumented run), as ``scripts/bench_ros.py`` times
   them (construction outside).

Then, once, in a private rclpy context with one node (the nodes' base class, no QoS
event handlers, as in the ros mode), the cheapest per-operation costs with the message
types and QoS profiles the nodes use, each the median of ``--reps`` repetitions after a
warm-up (``perf_counter_ns``): ``publish(msg)`` with a prebuilt message, with no and with
one matched subscription; ``publish(bytes)`` with bytes from ``serialize_message``;
the same through the C handle (``pub.handle.publish`` / ``publish_raw``, no Python
wrapper); a take through the subscription handle (``take_message(type, raw)``) with
exactly one message waiting, raw and deserialized; building and filling the message as
the nodes do (their own helpers); ``serialize_message``; a timer's ``is_timer_ready`` +
``call_timer``; one wait as ``InProcessRun._wait_ready`` does it (clear, add S
subscriptions and T timers, ``wait(0)``, the ready sets), with nothing and with one
message ready; and ``TrackerLoop.tick`` of one UAV, built as the lockstep builds it (the
lockstep ticks all trackers in one numpy pass; the nodes cannot).

The floor (seconds for the run of D simulated seconds):

    transport floor = sum over (type, QoS) of publications x cheapest publish
                      (with one subscriber when it had any, else with none)
                      + takes x cheapest take + waits x cheapest wait(S, T)
                      + timer callbacks x timer call

plus, as *node work*, the tracker ticks x ``TrackerLoop.tick``. floor / lockstep is the
best ratio any ros mode built on rclpy could reach on this machine: it leaves out every
line of node code (the follower and camera work the lockstep also does), the drain
loop, the extra deliveries of a publication with several subscribers and the time DDS
takes to hand a message to another thread. *rclpy as used now* is the same sum with the
calls the nodes make today (``publish(msg)`` or ``publish(bytes)``, as each publication
was made, the take each subscription asks for, the message construction or the CDR
packing of ``nodes/cdr.py``), against the ros mode's wall time.

The last table splits the instrumented run's subscription callbacks by node and topic
(own namespace or another's) and bounds the nodes' interface: the plain ros run minus the
followers' callbacks for their ring members' odometry (as if those cost nothing but
their takes), and minus one raw take each as well (as if the messages were not received
at all).

The machine is shared (2 cores, other jobs): the load averages before and after are
printed with each row; the numbers are medians but still noisy.

The parts live beside this script: ``ros_floor_run.py`` (the counting run),
``ros_floor_ops.py`` (the per-operation costs and the timing helpers),
``ros_floor_tables.py`` (the tables); this file computes the floor and prints it.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import benchutil  # noqa: E402

NS = 1_000_000_000

from ros_floor_ops import (  # noqa: E402, F401 - the helpers, re-exported for the tests
    Probe,
    builders,
    median_us,
    odometry_cdr,
    odometry_pack_us,
    packers,
    qos_label,
    samples,
    short,
    tracker_tick_us,
    typename,
)
from ros_floor_run import CountingRun, count_ros, time_lockstep, time_ros  # noqa: E402
from ros_floor_tables import (  # noqa: E402
    counts_table,
    floor_table,
    in_place_table,
    ops_table,
    parts_table,
    roles_table,
    type_table,
    wait_table,
)


def transport_floor(counts: dict, ops: dict, wait_us: float, timer_us: float) -> dict:
    """Seconds of the floor's parts for the run's counts (see the module doc).

    ``counts``: ``publications`` {key: n}, ``unmatched`` {key: n published with no
    subscriber}, ``takes`` {(key, raw): n}, ``waits``, ``timer_calls``; ``ops``: per key
    (``type QoS``) the medians in us: ``pub0`` (no subscriber), ``pub1`` (one), ``take``
    (cheapest take). Keys without a measurement are left out (``missing``).
    """
    pub = take = 0.0
    missing = []
    for key, n in counts["publications"].items():
        op = ops.get(key)
        if op is None:
            missing.append(key)
            continue
        n0 = counts["unmatched"].get(key, 0)
        pub += (n - n0) * op["pub1"] + n0 * op["pub0"]
    for (key, _raw), n in counts["takes"].items():
        op = ops.get(key)
        if op is None:
            missing.append(key)
            continue
        take += n * op["take"]
    wait = counts["waits"] * wait_us
    timers = counts["timer_calls"] * timer_us
    return {"publish_s": pub * 1e-6, "take_s": take * 1e-6, "wait_s": wait * 1e-6,
            "timer_s": timers * 1e-6, "total_s": (pub + take + wait + timers) * 1e-6,
            "missing": sorted(set(missing))}


def timer_slack(ns: int | None = None) -> int:
    """This thread's timer slack in ns (Linux ``prctl``); with ``ns``, set it first (threads
    started later inherit it: the DDS threads of contexts made afterwards)."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    if ns is not None and libc.prctl(29, int(ns), 0, 0, 0) != 0:  # PR_SET_TIMERSLACK
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_TIMERSLACK)")
    return int(libc.prctl(30, 0, 0, 0, 0))  # PR_GET_TIMERSLACK



def measure_size(n: int, duration: float, domain: int) -> tuple[dict, CountingRun]:
    before = benchutil.load()
    run, inst_wall = count_ros(n, duration, domain)
    ros_wall, ros_cpu, callbacks = time_ros(n, duration, domain)
    lock = time_lockstep(n, duration)
    after = benchutil.load()
    all_pub = [x for v in run.publish_ns.values() for x in v]
    in_place = {
        "wall_s": inst_wall,
        "wait_s": sum(sum(v) for v in run.wait_ns.values()) / NS,
        "wait_poll_us": median_us(run.wait_ns["poll"]),
        "wait_empty_us": median_us(run.wait_ns["empty"]),
        "wait_block_mean_ms": (statistics.mean(run.wait_ns["block"]) * 1e-6
                               if run.wait_ns["block"] else None),
        "timer_cb_s": run.timer_cb_ns / NS, "sub_cb_s": run.sub_cb_ns / NS,
        "record_s": run.record_ns / NS, "set_time_s": run.set_time_ns / NS,
        "tracker_s": sum(run.tracker_ns) / NS,
        "publish_s": sum(all_pub) / NS, "publish_us": median_us(all_pub),
        "publish_us_by_type": {k: median_us(v) for k, v in run.publish_ns.items()},
        "tracker_us": median_us(run.tracker_ns),
        "sub_cb_by_role": {r: [run.role_calls[r], run.role_ns[r] / NS]
                           for r in sorted(run.role_calls)}}
    row = {"N": n, "duration": duration, "lockstep_s": statistics.median(lock),
           "lockstep_all_s": lock, "ros_s": ros_wall, "ros_cpu_s": ros_cpu,
           "callbacks": callbacks, "ratio": ros_wall / statistics.median(lock),
           "counts": run.counts(), "tracker_ticks": len(run.tracker_ns),
           "in_place": in_place, "load_before": before, "load_after": after}
    return row, run


def now_model(counts: dict, ops: dict, wait: dict, timer_us: float) -> dict:
    """The rclpy calls the nodes make today, at the probe's medians (seconds); ``wait``:
    the probe's wait medians (``one``: something ready, ``none``: nothing ready).

    A publication of bytes (``bytes_publications``) costs ``publish(bytes)`` and the
    packing, one of a message object ``publish(msg)`` and the construction."""
    pub = take = construct = 0.0
    for key, n in counts["publications"].items():
        o = ops.get(key)
        if o is None:
            continue
        nb = counts.get("bytes_publications", {}).get(key, 0)
        nb0 = counts.get("bytes_unmatched", {}).get(key, 0)
        no, no0 = n - nb, counts["unmatched"].get(key, 0) - nb0
        pub += ((no - no0) * o["pub1"] + no0 * o["pub0"]
                + (nb - nb0) * o["pub1_bytes"] + nb0 * o["pub0_bytes"])
        construct += no * (o.get("construct") or 0.0) + nb * (o.get("pack") or 0.0)
    for (key, raw), n in counts["takes"].items():
        o = ops.get(key)
        if o is not None:
            take += n * (o["take_raw"] if raw else o["take_deserialize"])
    wait = ((counts["waits"] - counts["waits_empty"]) * wait["one"]
            + counts["waits_empty"] * wait["none"])
    timers = counts["timer_calls"] * timer_us
    return {"publish_s": pub * 1e-6, "take_s": take * 1e-6, "construct_s": construct * 1e-6,
            "wait_s": wait * 1e-6, "timer_s": timers * 1e-6,
            "total_s": (pub + take + construct + wait + timers) * 1e-6}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="3,6,12", help="formation sizes, comma-separated")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    ap.add_argument("--reps", type=int, default=2000,
                    help="repetitions of each per-operation measurement (after reps/10 "
                         "warm-up)")
    ap.add_argument("--domain-id", type=int, default=None,
                    help="ROS_DOMAIN_ID (default: a free one, 101 first)")
    ap.add_argument("--timerslack", type=int, default=None,
                    help="set the process's timer slack to this many ns first (Linux; the "
                         "default is 50000: a wait(0) that finds nothing ready sleeps it)")
    ap.add_argument("--json", type=Path, default=None, help="write the results as JSON")
    args = ap.parse_args()
    t_start = time.perf_counter()
    slack = timer_slack(args.timerslack)
    domain = args.domain_id if args.domain_id is not None else benchutil.free_domain()
    sizes = [int(s) for s in args.sizes.split(",") if s]
    rows, kinds = [], {}
    for n in sizes:
        row, run = measure_size(n, args.duration, domain)
        kinds.update(run.kinds)
        rows.append(row)
        print(f"N={n}: lockstep {row['lockstep_s']:.3f} s, ros {row['ros_s']:.2f} s "
              f"({row['ratio']:.1f}x), {row['counts']['subscriptions']} subscriptions, "
              f"{row['counts']['timers']} timers, "
              f"{benchutil.load_text(row['load_before'], row['load_after'])}", flush=True)

    # the per-operation costs, once, for every (type, QoS) that was published or taken
    load_ops = benchutil.load()
    warm = max(20, args.reps // 10)
    used = set()
    for r in rows:
        used |= set(r["counts"]["publications"]) | {k for k, _ in r["counts"]["takes"]}
    build, pack = builders(), packers()
    probe = Probe(domain, args.reps, warm)
    try:
        ops = {}
        for key in sorted(used):
            cls, qos = kinds[key]
            name = short(typename(cls))
            ops[key] = probe.message_ops(cls, qos, build.get(name), pack.get(name))
        timer_us = probe.timer_call()
        st = sorted({(r["counts"]["subscriptions"], r["counts"]["timers"]) for r in rows})
        waits = probe.waits(st)
    finally:
        probe.close()
    pack_us = odometry_pack_us(args.reps, warm)
    tick_us = tracker_tick_us(args.reps, warm)
    load_ops_after = benchutil.load()

    floor_ops = {k: {"pub0": min(o["pub0"], o["pub0_bytes"]),
                     "pub1": min(o["pub1"], o["pub1_bytes"], o["handle_obj"], o["handle_raw"]),
                     "take": min(o["take_raw"], o["take_deserialize"])}
                 for k, o in ops.items()}
    for r in rows:
        c = r["counts"]
        w = waits[(c["subscriptions"], c["timers"])]
        r["wait"] = w
        r["floor"] = transport_floor(c, floor_ops, min(w["none"], w["one"]), timer_us)
        r["now"] = now_model(c, ops, w, timer_us)
        r["tracker_s"] = r["tracker_ticks"] * tick_us * 1e-6
        r["floor_ratio"] = r["floor"]["total_s"] / r["lockstep_s"]
        r["floor_work_ratio"] = (r["floor"]["total_s"] + r["tracker_s"]) / r["lockstep_s"]
        r["take_us"] = ops["Odometry BE5"]["take_raw"] if "Odometry BE5" in ops else 0.0

    print()
    print(f"`python scripts/bench_ros_floor.py --sizes {args.sizes} --duration "
          f"{args.duration:g} --reps {args.reps}"
          f"{f' --timerslack {args.timerslack}' if args.timerslack is not None else ''}` "
          f"({benchutil.stamp()}, domain {domain}, timer slack {slack} ns, "
          f"{time.perf_counter() - t_start:.0f} s in all):\n")
    print("The floor against lockstep (seconds for the whole run; *ros s*: one plain "
          "`InProcessRun.run`; lockstep: median of 3; (floor + ticks + lockstep) / lockstep adds "
          "the lockstep's own time as a stand-in for the node code both modes run: an "
          "estimate, not a floor):\n")
    print(floor_table(rows))
    print("\nThe parts (s): floor = cheapest calls; now = the calls the nodes make today:\n")
    print(parts_table(rows))
    print("\nWhat the ros mode does per simulated second:\n")
    print(counts_table(rows))
    print("\nPer message type and QoS, per simulated second:\n")
    print(type_table(rows))
    print(f"\nPer-operation costs, us (median of {args.reps}, one node in a private "
          f"context, one subscriber unless marked; "
          f"{benchutil.load_text(load_ops, load_ops_after)}):\n")
    print(ops_table(ops))
    odo = ops.get("Odometry BE5")
    if odo is not None:
        print(f"\nOdometry as the tracker publishes it: packed (StampedWriter) "
              f"{odo['pack']:.1f} + publish(bytes) {odo['pub1_bytes']:.1f} = "
              f"{odo['pack'] + odo['pub1_bytes']:.1f} us (odometry_cdr, with the writer "
              f"looked up: {pack_us:.1f} us to pack); as a message object: fill_odometry "
              f"{odo['construct']:.1f} + publish(msg) {odo['pub1']:.1f} = "
              f"{odo['construct'] + odo['pub1']:.1f} us.")
    print(f"TrackerLoop.tick of one UAV: {tick_us:.1f} us (standalone, median of "
          f"{args.reps}).\n")
    print("One wait as `InProcessRun._wait_ready(0)` does it (S subscriptions, T timers):\n")
    print(wait_table(rows, timer_us))
    print("\nIn the instrumented run (in place; timer callbacks include their publishes; "
          "the rest: takes, the drain loop, /clock, the instrumentation):\n")
    print(in_place_table(rows))
    print("\nThe subscription callbacks of the instrumented run by node and topic (*other*: "
          "a topic of another namespace; the take before each callback not included). "
          "*ros without it*: the plain run's seconds minus the followers' callbacks for "
          "the ring members' odometry, as if they cost nothing but their takes; *also without "
          "the takes*: minus one raw Odometry take each as well (the probe's median), as "
          "if the messages were not received at all (both generous: the instrumented "
          "callbacks are dearer than plain ones):\n")
    print(roles_table(rows))
    benchutil.write_json(args.json, {
        "command": " ".join(sys.argv), "domain": domain, "reps": args.reps,
        "timerslack_ns": slack,
        "rows": [dict(r, counts=dict(r["counts"], takes={f"{k} {'raw' if raw else 'de'}": v
                                                          for (k, raw), v in
                                                          r["counts"]["takes"].items()}),
                      wait=r["wait"]) for r in rows],
        "ops_us": ops, "timer_call_us": timer_us, "odometry_pack_us": pack_us,
        "tracker_tick_us": tick_us,
        "waits_us": {f"S={s} T={t}": v for (s, t), v in waits.items()},
        "load_ops": [load_ops, load_ops_after]})
    return 0


if __name__ == "__main__":
    sys.exit(main())
