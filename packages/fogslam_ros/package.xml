<?xml version="1.0"?>
<package format="2">
  <name>fogslam_ros</name>
  <version>0.1.0</version>
  <description>ROS 1 shell around fogslam: the tiers as nodelets and standalone nodes, broker policies as pluginlib plugins, map/pose/tf conversions, parameter loading, CARMEN log to bag conversion.</description>
  <maintainer email="fogslam@example.org">fogslam developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>fogslam_io</depend>
  <depend>fogslam_rbpf</depend>
  <depend>fogslam_offload</depend>
  <depend>fogslam_tiers</depend>
  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>std_srvs</depend>
  <depend>rosbag</depend>
  <export>
    <!-- Broker policies: base class fogslam_ros::PolicyPlugin. -->
    <fogslam_ros plugin="${prefix}/policy_plugins.xml"/>
    <!-- The tiers as nodelets. -->
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
