<?xml version="1.0"?>
<package format="3">
  <name>diff_drive_can</name>
  <version>0.1.0</version>
  <description>
    Differential-drive base over SocketCAN: cmd_vel to wheel speeds and DC-motor voltages
    by the seed's kinematic and dynamic model, encoder feedback to odometry and tf,
    and a simulated pair of motor controllers on a (v)can bus for tests.
  </description>
  <maintainer email="dev@diff-drive-can.invalid">diff_drive_can developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_msgs</depend>
  <depend>urdf</depend>
  <depend>urdfdom</depend>
  <depend>diagnostic_updater</depend>
  <depend>rosbag</depend>
  <depend>diagnostic_msgs</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>eigen</depend>
  <depend>yaml-cpp</depend>
  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>can-utils</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-can</exec_depend>
  <exec_depend>python3-canmatrix</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-yaml</test_depend>
</package>
