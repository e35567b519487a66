# The exact law (thesis (35)-(48)), safe defaults for N = 3..12: the target
# reprojected to metres, tilt compensated, velocity output, alpha 1.5, beta 1.0 as in
# figure 13, with the heading perpendicular to the neighbours' chord and the ideal target
# the formation centre (the printed (20)-(22) and optical-axis ideal fold the ring for
# N >= 11: docs/research/results.md; research/ring_study.py), and the ring-spacing
# extension from N = 4 on (core/laws/ring_spacing.py; docs/laws.md: the ring lags a
# turning or stopping target without it). The law as printed: thesis_exact.yaml.
# ROS 2 parameter file: ros2 run formation_follower follower --ros-args --params-file
/**:
  ros__parameters:
    # FORMATION DESCRIPTION (Table 4; a = 6 m as in the thesis's section 3 runs)
    formationSize: 3
    formationAltitude: 7.0
    supposedInitialHeight: 3.0
    defaultDistance: 6.0
    # DRONE SETTINGS: camera mounting of (36)
    cx: 0.211
    cy: 0.0
    cz: -0.05
    croll: 0.0
    cpitch: 0.7
    cyaw: 0.0
    # CONTROL TYPE
    algorithm: exact
    controlInput: relativeDifference
    controlOutput: velocity
    intersectionRule: naive
    idealTarget: formation_centre  # printed: optical_axis
    yawRule: formation_centre  # printed: neighbours_midpoint
    # EXTENSION (0 = as printed): the rule's heading kept within 40 degrees of the target
    # estimate (core/laws/yaw_rules.py yaw_within_band; docs/laws.md)
    yawTargetBand: 0.6981
    # EXTENSION (not in the thesis; 0 = as printed): a triangle heads towards the target
    # instead: its inradius is 1.7 m, so a lagging triangle lets the target out across an
    # edge behind two cameras that face the formation centre (docs/laws.md)
    targetYawMaxSize: 3
    useTargetKalman: false
    useNeighboursKalman: false
    usePositionPrediction: false
    # the slope correction (52)-(56), printed off: the UAVs keep their height above the
    # ground under them, so over a slope the target is h + slope * (distance uphill)
    # below a UAV, not the h = range - supposedInitialHeight of (40)-(45); a ring left
    # uphill of the target sees it nearer than it is, follows slower and lags more (N = 3
    # figure-8 on 5 %: target_visible_all 0.42 -> 0.85). Flat ground: the same runs to
    # 1e-12 (docs/laws.md)
    useCorrectedTarget: true
    undistortTarget: false
    useLASER: true
    # ORIGINAL ALGORITHM CONSTANTS (figure 35)
    rate: 25.0
    tau_a: 5
    c11: 80000.0
    c12: 0.0
    c21: 0.0
    c22: 24000.0
    distanceThreshold: 2.0
    alpha: 1.5
    # ADDITIONAL ALGORITHM PARAMETERS
    noDoZone: 0.0
    formationShapeWeight: 0.5
    yawDifferenceConstant: 0.13
    distanceTimeout: 0.3
    maxVelocity: 100.0
    beta: 1.0
    expFiltConst: 0.2
    maxSetpoint: 5.0
    maxHeadingChange: 0.5
    # EXTENSION (not in the thesis; 0 = as printed): core/laws/ring_spacing.py, from N = 4 on
    # (the triangle is rigid: the term only fights the formation term there)
    ringSpacingGain: 1.0
    ringSpacingMinSize: 4
    ringSpacingPairAngle: 1.7453292519943295  # 100 degrees: a ring of two (docs/laws.md)
    liveFormationSize: false  # extension (core/laws/live_size.py), off: docs/laws.md
    # EXTENSION (not in the thesis; false = as printed): after a loss the neighbour distances
    # become the side of the N_live-gon on the ring's circle (core/laws/live_size.py ring_sides)
    liveRingSpacing: true
    # EXTENSION (false = as printed): after a loss the intersection is taken on the circle of N
    # about the target estimate: the survivors re-form along the ring, not across it
    liveRingRadius: true
    # EXTENSION (not in the thesis; 0 = stop before it): a held peer's disc, fixed in the
    # world, is swept through the target's frame over this time and passed to the side
    # (core/avoidance/avoid.py swept_plane; docs/avoidance.md)
    heldSweepTime: 1.0
    # EXTENSION (not in the thesis; 0 = off): a UAV that can no longer stop short of a held
    # disc at its closing speed, braking at this (m/s^2), has its goal set back and slid round
    # it (core/avoidance/avoid.py braking_plane; docs/avoidance.md)
    heldBrakeAccel: 2.0
    # EXTENSION (not in the thesis; enabled false = as printed): target-motion feed-forward on
    # the formation-shared target estimate (core/laws/feed_forward.py, docs/laws.md): the law
    # runs in the frame moving with the target, the setpoint leads by its motion
    feed_forward:
      enabled: true
      lead_time: 1.0
      accel_time: 0.5
      max_accel: 4.0
      shared: true
      max_age: 1.0
      accel_std: 2.0
      jerk_std: 3.0
      measurement_std: 0.2
    # the fastest plausible target (outlier gate, shared estimates): a cyclist, a car in town
    maxTargetSpeed: 12.0
    # DATA AGE
    delayThreshold: 0.8
