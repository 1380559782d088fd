<?xml version="1.0"?>
<package format="2">
  <name>fogslam_rbpf</name>
  <version>0.1.0</version>
  <description>Grisetti's improved-proposal RBPF with copy-on-write tiled maps.</description>
  <maintainer email="fogslam@example.org">fogslam developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>fogslam_io</depend>
</package>
