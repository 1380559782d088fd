# Log readers (CARMEN, MRPT rawlog, ROS bag): sources and their link dependencies.
# ROS libraries stay PRIVATE: the public API (log_reader.h) uses plain types only.
find_package(rosbag REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(nav_msgs REQUIRED)
find_package(tf2_msgs REQUIRED)
target_sources(fogslam_io PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/src/log_reader.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/line_source.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/carmen_reader.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/rawlog_reader.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/bag_reader.cc
)
target_include_directories(fogslam_io SYSTEM PRIVATE
  ${rosbag_INCLUDE_DIRS} ${sensor_msgs_INCLUDE_DIRS} ${nav_msgs_INCLUDE_DIRS}
  ${tf2_msgs_INCLUDE_DIRS})
target_link_libraries(fogslam_io
  PRIVATE mrpt::io mrpt::serialization ZLIB::ZLIB BZip2::BZip2 ${rosbag_LIBRARIES} ${sensor_msgs_LIBRARIES}
          ${nav_msgs_LIBRARIES} ${tf2_msgs_LIBRARIES})
