# The thesis's mixing law as printed (parameter values of today's shipped file, unchanged):
# the figure scenarios of config/scenarios/ use this file, so their numbers stay those of
# docs/research/results.md. The safe defaults for N = 3..12 are in config/mixing.yaml.
# The mixing law (thesis (49)-(51)): a weighted mean of the target and formation setpoints.
# w = 0.0, beta = 1.5 as in figure 37.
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
    idealTarget: optical_axis
    yawRule: neighbours_midpoint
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
    maxVelocity: 100.0
    beta: 1.5
    expFiltConst: 0.2
    maxSetpoint: 5.0
    maxHeadingChange: 0.5
    # DATA AGE
    delayThreshold: 0.8
