<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>formation_follower</name>
  <version>0.1.0</version>
  <description>Vision-based following and filming of a moving ground target by a formation of
    UAVs (Poiesi and Cavallaro, as adapted in the CTU thesis): the original, exact and mixing
    control laws, a camera simulator, a point-mass MPC stand-in and a WhyCon-style detector.</description>
  <maintainer email="maintainers@formation-follower.org">formation_follower maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <!-- Every third-party import of formation_follower/ and launch/ has its rosdep key here
       (test/test_package_xml.py checks both ways). Keys ending in -pip are not in
       rosdistro: rosdep resolves them through this package's rosdep.yaml (README). -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-pandas</exec_depend>
  <exec_depend>python3-dask-pip</exec_depend>
  <exec_depend>python3-distributed-pip</exec_depend>
  <exec_depend>python3-pyarrow-pip</exec_depend>
  <!-- the viewer (formation-view, the viewer node, formation-sim with view flags): the "view" extra of pip -->
  <exec_depend>python3-rerun-sdk-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-packaging</test_depend>
  <test_depend>python3-playwright-pip</test_depend>
  <test_depend>python3-datafusion-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
