# FORMATION DESCRIPTION
formationSize: 3
formationAltitude: 7.0
supposedInitialHeight: 3.0
targetName: 'uav5'
# DRONE SETTINGS DESCRIPTION
cx: 0.22
cy: 0.0
cz: -0.07
croll: 0.0
cpitch: 0.7
cyaw: 0.0
# CONTROL TYPE
whyconSet: 'target_only'
controlInput: 'cameraCoords'
controlOutput: 'velocity'
intersectionRule: 'naive'
useTargetKalman: no
useNeighboursKalman: no
useCorrectedTarget: no
undistortTarget: no
# ORIGINAL POIESI ALGORITHM CONSTANTS
rate: 25
tau_a: 5
c11: }8000
c12: 0
c21: 0
c22: 24000
defaultDistance: 10
distanceThreshold: 2.0
alpha: 1.5
# ADDITIONAL ALGORITHM PARAMETERS
noDoZone: 0.0
formationShapeWeight: 0.5
yawDifferenceConstant: 0.13
partialMoveRatio: 0.5
distanceTimeout: 0.3
maxVelocity: 100.0
beta: 1.0
expFiltConst: 0.2
# SIMULATION PARAMETERS
targetPositionType: 'fake'
neighbourPositionType: 'odometry'
addNoise: no
# TRACKER PARAMETERS
neighboursPxOffset: 100
neighboursMOffset: 2
NNpxRadius: 80
NNmRadius: 1
delayThreshold: 0.8
odometryDelay: 0
