# fogslam_ros: the ROS wrapper's plain functions (no roscore) and its plugins.
fogslam_add_gtest(bag_writer_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/bag_writer_test.cc
  LIBS fogslam_ros fogslam_io)
fogslam_add_gtest(convert_command_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/convert_command_test.cc
  LIBS fogslam_io)
add_dependencies(convert_command_test fogslam)
fogslam_add_gtest(policy_plugin_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/policy_plugin_test.cc
  LIBS fogslam_ros fogslam_offload)
target_compile_definitions(policy_plugin_test PRIVATE FOGSLAM_DEVEL_DIR="${CATKIN_DEVEL_PREFIX}")
add_dependencies(policy_plugin_test fogslam_ros_policies)
fogslam_add_gtest(params_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/params_test.cc
  LIBS fogslam_ros fogslam_rbpf fogslam_tiers)
fogslam_add_gtest(conversions_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/conversions_test.cc
  LIBS fogslam_ros fogslam_io)
# Starts its own roscore: in a private network namespace so the master stays local.
fogslam_add_gtest(ros_io_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/ros_io_test.cc
  LIBS fogslam_ros fogslam_io NETNS TIMEOUT 180)
