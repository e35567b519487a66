"""common.RateLimit: the streams nobody needs at every tick (``~/debug``, ``camera_info``)."""

from formation_follower.nodes.common import RateLimit


def test_rate_limit_lets_the_first_tick_of_each_slot_through():
    ticks = [k / 25.0 for k in range(1, 50)]  # 25 Hz ticks of 0.04 to 1.96 s
    limit = RateLimit(5.0)
    assert sum(limit(t) for t in ticks) == 10
    assert RateLimit(1.0)(0.04) and not any(RateLimit(0.0)(t) for t in ticks)


def test_a_clock_jumping_back_is_a_new_slot():
    limit = RateLimit(1.0)
    assert limit(5.2) and not limit(5.9) and limit(3.1)
