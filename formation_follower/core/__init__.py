"""The ROS-free control core: everything the thesis computes, no rclpy.

Import the pieces from their modules (``formation_follower.core.follower`` ...);
this package only names them.
"""

from .follower import FollowerCore, FollowerInputs, FollowerOutput, NeighbourInput
from .params import FollowerParams, ParameterError, load_params_file, make_params

__all__ = [
    "FollowerCore",
    "FollowerInputs",
    "FollowerOutput",
    "FollowerParams",
    "NeighbourInput",
    "ParameterError",
    "load_params_file",
    "make_params",
]
