# Reader tests.
fogslam_add_gtest(carmen_reader_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/carmen_reader_test.cc
  LIBS fogslam_io)
fogslam_add_gtest(rawlog_reader_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/rawlog_reader_test.cc
  LIBS fogslam_io mrpt::obs mrpt::io mrpt::serialization mrpt::poses)
find_package(rosbag REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(nav_msgs REQUIRED)
find_package(tf2_msgs REQUIRED)
fogslam_add_gtest(bag_reader_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/bag_reader_test.cc
  LIBS fogslam_io ${rosbag_LIBRARIES} ${sensor_msgs_LIBRARIES} ${nav_msgs_LIBRARIES}
       ${tf2_msgs_LIBRARIES})
target_include_directories(bag_reader_test SYSTEM PRIVATE ${rosbag_INCLUDE_DIRS}
  ${sensor_msgs_INCLUDE_DIRS} ${nav_msgs_INCLUDE_DIRS} ${tf2_msgs_INCLUDE_DIRS})
fogslam_add_gtest(log_reader_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/log_reader_test.cc
  LIBS fogslam_io)
add_dependencies(log_reader_test fogslam)
add_dependencies(rawlog_reader_test fogslam)
add_dependencies(bag_reader_test fogslam)
