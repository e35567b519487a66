"""How the ``ros`` mode runs the callbacks of one instant: rounds of ``spin_once``,
counted instead of asked for.

An executor waits on DDS before each round to learn what is ready. In the ros mode the
drain knows it: the clock was just moved and the last drain took every message, so the
first round is the timers whose time has come, and every later round is the
subscriptions that publications since have reached (the run wraps every publisher and
calls :meth:`CountedDrain._deliveries`). Only when the count cannot be trusted does a
round wait on an ``rcl`` wait set. ``test/test_inprocess_drain.py`` checks the counted
drain against the waiting one, bit for bit.
"""

from __future__ import annotations

import time

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy


class CountedDrain:
    """The drain of a run whose nodes (``self.nodes``) live in one context.

    The subclass wraps every publisher so that a publication calls :meth:`_deliveries`
    with its ``get_subscription_count()``, calls
    :meth:`_await_matching` once the nodes are built, and :meth:`_forget_entities` when a
    node leaves.

    Parameters
    ----------
    context : rclpy.context.Context
        The run's context (for its wait set).
    """

    def __init__(self, context) -> None:
        self._context = context
        self._wait = None  # (wait set, subscription handles, timer handles, by pointer)
        self._due: dict[int, int] = {}  # subscription rank -> messages published to it, untaken
        # a publication the counts cannot follow: drain with waits (the nodes' constructors
        # published before the counting began)
        self._blind = True
        self.expected = 0  # messages published x the run's subscriptions they reach
        self.received = 0  # messages taken

    def _forget_entities(self) -> None:
        """A node left: the wait set and the ranks are built again when next needed."""
        self._wait = None

    def _await_matching(self, timeout: float = 30.0) -> None:
        """Wait until every publisher is matched with each subscription of the run on its
        topic (DDS matches endpoints on its own threads; a message published before that
        would not reach a subscription). RuntimeError after ``timeout`` seconds."""
        self._entities()
        pubs = [(p, len(self._topic_ranks.get(p.topic_name, ())))
                for n in self.nodes for p in n.publishers]
        deadline = time.monotonic() + timeout
        while True:
            counts = [(p.topic_name, p.get_subscription_count(), k) for p, k in pubs]
            missing = [c for c in counts if c[1] < c[2]]
            if not missing:
                return
            if time.monotonic() > deadline:
                topic, got, want = missing[0]
                raise RuntimeError(f"{len(missing)} publishers not matched after {timeout} s "
                                   f"({topic}: {got} of {want} subscriptions)")
            time.sleep(0.01)

    def _entities(self):
        """The wait set, the handles to put into it, and every entity by its pointer.

        ``rank`` orders the entities as one ``spin_once`` round visits them: node by node,
        its timers, then its subscriptions. Also sets ``_timers`` (``(handle, timer)`` in
        rank order), ``_by_rank`` and ``_topic_ranks`` (topic -> the ranks of the
        subscriptions on it). Built once; again after a node left.
        """
        if self._wait is None:
            subs, timers, by_pointer = [], [], {}
            self._timers, self._by_rank, self._topic_ranks = [], [], {}
            for n in self.nodes:
                for kind, entities, handles in (("timer", n.timers, timers),
                                                ("subscription", n.subscriptions, subs)):
                    for e in entities:
                        rank = len(by_pointer)
                        entry = (rank, kind == "timer", e.handle, e)
                        handles.append(e.handle)
                        by_pointer[e.handle.pointer] = entry
                        self._by_rank.append(entry)
                        if kind == "timer":
                            self._timers.append((e.handle, e))
                        else:
                            self._topic_ranks.setdefault(e.topic_name, []).append(rank)
            ws = _rclpy.WaitSet(len(subs), 0, len(timers), 0, 0, 0, self._context.handle)
            self._wait = (ws, subs, timers, by_pointer)
        return self._wait

    def _deliveries(self, topic: str, matched: int) -> None:
        """A publication on ``topic`` reached ``matched`` subscriptions: one message is
        due at each of the run's subscriptions on the topic.

        Subscriptions beyond the run's (another process on the domain: a bag recorder, a
        Foxglove bridge) get their copy from DDS and are not waited for. Fewer matches
        than the run has subscriptions (matching still in progress) leave the count
        unknown: the drain then waits (``expected`` grows by ``matched``, as a bound).
        """
        if self._wait is None:
            self._entities()
        ranks = self._topic_ranks.get(topic, ())
        if matched < len(ranks):
            self._blind = True
            self.expected += matched
            return
        self.expected += len(ranks)
        due = self._due
        for r in ranks:
            due[r] = due.get(r, 0) + 1

    def _wait_ready(self, timeout_ns: int) -> list[tuple]:
        """Wait up to ``timeout_ns`` for the nodes' timers and subscriptions; the ready
        ones as ``(rank, is_timer, handle, entity)``, in the order they are to run."""
        ws, subs, timers, by_pointer = self._entities()
        ws.clear_entities()
        for handle in subs:
            ws.add_subscription(handle)
        for handle in timers:
            ws.add_timer(handle)
        ws.wait(timeout_ns)
        ready = [by_pointer[p] for p in ws.get_ready_entities("timer")]
        ready += [by_pointer[p] for p in ws.get_ready_entities("subscription")]
        ready.sort()
        return ready

    def drain(self, patience: float = 5.0) -> int:
        """Run callbacks until none is ready and every published message was delivered.

        The order is that of rounds of ``SingleThreadedExecutor.spin_once``: per round,
        node by node, the ready timers, then one message of each ready subscription. The
        drain knows what is ready without asking DDS: the clock was just moved and the
        last drain took every message, so the first round is the timers whose time has
        come (``is_timer_ready``); every later round is the subscriptions that
        publications since have reached (counted by the publishers' wrappers), one
        message each. That saves the ``rcl`` wait of each round (15-80 us with something
        ready, N = 3-12: ``scripts/bench_ros_floor.py``). When the count cannot be
        trusted (a subscriber outside the run, a message DDS has not handed over yet:
        a take that finds nothing), the rest is drained with waits
        (:meth:`_drain_waiting`). Returns how many callbacks ran.
        """
        self._entities()
        if self._blind or self._due:
            return self._drain_waiting(patience)
        ran = 0
        for handle, e in self._timers:
            if handle.is_timer_ready():
                handle.call_timer()
                e.callback()
                ran += 1
        due, by_rank = self._due, self._by_rank
        while due and not self._blind:
            for rank in sorted(due):
                _, _, handle, e = by_rank[rank]
                taken = handle.take_message(e.msg_type, e.raw)
                if taken is None:  # not handed over yet: wait for it
                    return ran + self._drain_waiting(patience)
                left = due[rank] - 1
                if left:
                    due[rank] = left
                else:
                    del due[rank]
                self.received += 1
                e.callback(taken[0])
                ran += 1
        if self._blind or self.received < self.expected:
            return ran + self._drain_waiting(patience)
        return ran

    def _drain_waiting(self, patience: float) -> int:
        """``drain`` with an ``rcl`` wait before every round: what is ready comes from DDS.

        It ends when a wait finds nothing ready and every counted message has been taken
        (not as soon as as many were taken as were counted: a message the counts did not
        see, such as a latched one published before the run, would end it early).
        Raises RuntimeError when messages stay missing for ``patience`` seconds (a
        subscriber that cannot keep up, or a lost message).
        """
        ran = 0
        waited = 0.0
        while True:
            ready = self._wait_ready(0)
            if not ready:
                if self.received >= self.expected:
                    break
                # in flight (DDS delivers on its own threads): block until it arrives
                ready = self._wait_ready(50_000_000)
                if not ready:
                    waited += 0.05
                    if waited > patience:
                        raise RuntimeError(
                            f"{self.expected - self.received} messages not delivered after "
                            f"{patience} s")
                    continue
            for _, is_timer, handle, e in ready:
                if is_timer:
                    if handle.is_timer_ready():
                        handle.call_timer()
                        e.callback()
                        ran += 1
                else:
                    taken = handle.take_message(e.msg_type, e.raw)
                    if taken is not None:
                        self.received += 1
                        e.callback(taken[0])
                        ran += 1
        self._due.clear()  # everything published was taken
        self._blind = False
        return ran
