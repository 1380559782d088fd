<?xml version="1.0"?>
<package format="2">
  <name>fogslam_tiers</name>
  <version>0.1.0</version>
  <description>Robot, edge and cloud tier processes and the authenticated, acknowledged LCM links between them.</description>
  <maintainer email="fogslam@example.org">fogslam developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>fogslam_io</depend>
  <depend>fogslam_rbpf</depend>
  <depend>fogslam_offload</depend>
  <depend>libssl-dev</depend>
  <depend>lcm</depend>
</package>
