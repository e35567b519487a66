# The mixing law (thesis (49)-(51)), safe defaults for N = 3..12: a weighted mean of
# the target and formation setpoints, w = 0.0, beta = 1.5 as in figure 37, with the heading
# towards the target estimate, the ideal target the formation centre and the ring-spacing
# extension (core/laws/ring_spacing.py), and the agreed velocity bounded (maxVelocity 4 m/s:
# with 100 it winds up to tens of m/s, and x_c = v dt of (23) then makes the intersection
# rule (24) pick the point on the target's side; docs/research/acceptance.md). As
# printed the ring folds and collides for N >= 5 (docs/research/results.md;
# research/ring_study.py). The law as printed: thesis_mixing.yaml.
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
    algorithm: mixing
    controlInput: relativeDifference
    controlOutput: relativeMove
    intersectionRule: naive
    idealTarget: formation_centre  # printed: optical_axis
    yawRule: target  # printed: neighbours_midpoint
    useTargetKalman: false
    useNeighboursKalman: false
    usePositionPrediction: false
    useCorrectedTarget: false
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
    formationShapeWeight: 0.0
    yawDifferenceConstant: 0.13
    distanceTimeout: 0.3
    maxVelocity: 4.0  # printed: 100.0; x_c = v dt <= 0.16 m (mixing only: in exact.yaml, original.yaml v is the law's motion)
    beta: 1.5
    expFiltConst: 0.2
    maxSetpoint: 5.0
    maxHeadingChange: 0.5
    # EXTENSION (not in the thesis; 0 = as printed): core/laws/ring_spacing.py
    ringSpacingGain: 1.0
    ringSpacingPairAngle: 1.7453292519943295  # 100 degrees: a ring of two (docs/laws.md)
    liveFormationSize: false  # extension (core/laws/live_size.py), off: docs/laws.md
    # EXTENSION (not in the thesis; 0 = stop before it): a held peer's disc, fixed in the
    # world, is swept through the target's frame over this time and passed to the side
    # (core/avoidance/avoid.py swept_plane; docs/avoidance.md)
    heldSweepTime: 1.0
    # EXTENSION (not in the thesis; 0 = off): a UAV that can no longer stop short of a held
    # disc at its closing speed, braking at this (m/s^2), has its goal set back and slid round
    # it (core/avoidance/avoid.py braking_plane; docs/avoidance.md)
    heldBrakeAccel: 3.0
    # EXTENSION (not in the thesis; 0 = off): two live UAVs that, both braking at this (m/s^2),
    # can no longer stop 2 r apart at their closing speed each set their goal back by half the
    # missing length (core/avoidance/avoid.py live_braking_plane; docs/avoidance.md)
    liveBrakeAccel: 0.5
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
