"""Each kind of bad input of the reliability issue is dropped, counted and survived."""

import os

from formation_follower.tools.bad_inputs import run_bad_inputs


def test_every_bad_input_is_dropped_and_counted():
    rows = run_bad_inputs(20, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    assert len(rows) >= 11
    for r in rows:
        assert r["exceptions"] == 0, r
        assert r["dropped"] == r["tried"], r
        assert r["ticks_with_a_finite_setpoint"] == r["tried"], r
