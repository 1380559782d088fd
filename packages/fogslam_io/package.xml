<?xml version="1.0"?>
<package format="2">
  <name>fogslam_io</name>
  <version>0.1.0</version>
  <description>Log readers (CARMEN, MRPT rawlog, ROS bag), map and trajectory writers, OctoMap export, the simulated world and the accuracy evaluator.</description>
  <maintainer email="fogslam@example.org">fogslam developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>rosbag</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>tf2_msgs</depend>
</package>
