# The original law (thesis (1)-(34)), safe defaults for N = 3..12: pixel error,
# sign rule, velocity output, the constants of figure 34 (but alpha 3.0, below) with the
# text's a = 6 m and camera offset (36); the heading perpendicular to the neighbours'
# chord and the pixel error measured from the pixel of the formation centre
# (core/camera/ideal_pixel.py, an extension: as printed the law centres the target, which pulls
# every UAV to about 5 m from it and collapses the ring for N = 12: docs/research/results.md;
# research/ring_study.py), and the ring-spacing extension from N = 4 on
# (core/laws/ring_spacing.py) and the velocity relaxation of (10)-(11) (core/laws/velocity.py;
# both: docs/laws.md).
# The law as printed: thesis_original.yaml.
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
    algorithm: original
    controlInput: cameraCoords
    controlOutput: velocity
    intersectionRule: naive
    pixelTarget: formation_centre  # printed: principal_point (an extension)
    # EXTENSION (false = as printed): the pixel error as from the UAV held level, so the
    # tilt of a turn does not move the ring (core/target_stage.py; docs/laws.md)
    levelPixel: true
    yawRule: formation_centre  # printed: neighbours_midpoint
    # EXTENSION (0 = as printed): the rule's heading kept within 40 degrees of the target
    # estimate (core/laws/yaw_rules.py yaw_within_band; docs/laws.md)
    yawTargetBand: 0.6981
    # EXTENSION (not in the thesis; 0 = as printed): the triangle heads towards the target
    # while it or the target moves, blended in with the speed up to targetYawSpeed, and by
    # the rule above at rest (docs/laws.md): a triangle facing its centre overshoots a
    # stop and trails a start by more than its inradius (1.7 m) and the target runs out
    # under one camera; heading to a still target leaves it 1.6 m off the centre
    targetYawMaxSize: 3
    targetYawSpeed: 3.0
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
    # alpha of (10)-(11): 3.0, twice figure 35's 1.5 (a tuning, docs/laws.md):
    # at 1.5 the square (N = 4) trails a moving target by 1.5 m and the front UAV loses it
    # under its camera; with the velocity relaxation below, 3.0 keeps up (N = 3-12)
    alpha: 3.0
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
    # EXTENSION (not in the thesis; 0 = as printed): core/laws/velocity.py relaxed_velocity,
    # where (10)-(11) hold v (a_dot <= 0) it relaxes towards alpha a at this rate, 1/s
    # (as printed nothing brakes the ring when the target stops: docs/laws.md)
    velocityRelaxation: 0.5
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
