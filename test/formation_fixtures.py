"""The tolerance and the small helpers shared by the formation geometry tests
(test_formation_polygon, test_intersection, test_shape_verification, test_yaw_rules); not a
test module.
"""

from __future__ import annotations

import math

TOL = 1e-9
SQ3 = math.sqrt(3.0)


def dist(p, q):
    return math.hypot(p[0] - q[0], p[1] - q[1])
