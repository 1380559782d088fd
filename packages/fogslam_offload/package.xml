<?xml version="1.0"?>
<package format="2">
  <name>fogslam_offload</name>
  <version>0.1.0</version>
  <description>The offload decision model, its branch-and-bound solver and the placement policies.</description>
  <maintainer email="fogslam@example.org">fogslam developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
