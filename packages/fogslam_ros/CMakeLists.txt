cmake_minimum_required(VERSION 3.16)
project(fogslam_ros)
# ROS 1 shell around the plain-C++ core. The core libraries are targets of this same
# superbuild (fogslam_io, fogslam_rbpf, fogslam_offload), so only ROS packages are catkin
# components here.
find_package(catkin REQUIRED COMPONENTS roscpp nodelet pluginlib rosbag nav_msgs sensor_msgs
  geometry_msgs std_srvs tf2_msgs tf2_ros tf2_geometry_msgs)
catkin_package(INCLUDE_DIRS include LIBRARIES fogslam_ros)

# The wrapper core: log -> bag conversion, the policy plugin base class and its loader,
# message conversions, parameter loading, the scan input and SLAM output of a tier node.
add_library(fogslam_ros
  src/bag_writer.cc
  src/policy_plugin.cc
  src/policy_loader.cc
  src/conversions.cc
  src/param_table.cc
  src/params.cc
  src/ros_io.cc
  src/tier_node.cc
)
target_include_directories(fogslam_ros PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(fogslam_ros SYSTEM PUBLIC ${catkin_INCLUDE_DIRS})
target_link_libraries(fogslam_ros PUBLIC fogslam_io fogslam_rbpf fogslam_offload fogslam_tiers
  ${catkin_LIBRARIES})

# Plugin set: the broker policies (policy_plugins.xml). Loaded by pluginlib from
# <devel>/lib/libfogslam_ros_policies.so.
add_library(fogslam_ros_policies SHARED
  src/policy_plugins.cc
)
target_link_libraries(fogslam_ros_policies PRIVATE fogslam_ros)

# The tiers as nodelets (nodelet_plugins.xml), loaded from <devel>/lib.
add_library(fogslam_ros_nodelets SHARED
  src/tier_nodelets.cc
)
target_link_libraries(fogslam_ros_nodelets PRIVATE fogslam_ros)

# The same tiers as standalone nodes: `rosrun fogslam_ros robot_tier_node` (rosrun looks
# in <devel>/lib/fogslam_ros).
foreach(role robot edge cloud)
  add_executable(${role}_tier_node src/${role}_tier_node.cc)
  target_link_libraries(${role}_tier_node PRIVATE fogslam_ros)
  set_target_properties(${role}_tier_node PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()
