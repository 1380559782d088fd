<?xml version="1.0"?>
<package format="2">
  <name>fogslam_cli</name>
  <version>0.1.0</version>
  <description>The fogslam command-line tool: one subcommand per job.</description>
  <maintainer email="fogslam@example.org">fogslam developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>fogslam_io</depend>
  <depend>fogslam_rbpf</depend>
  <depend>fogslam_offload</depend>
  <depend>fogslam_tiers</depend>
</package>
