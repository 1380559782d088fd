cmake_minimum_required(VERSION 3.16)
project(fogslam_io)
find_package(catkin REQUIRED)
catkin_package(INCLUDE_DIRS include LIBRARIES fogslam_io)

add_library(fogslam_io
  src/geometry.cc
  src/map_merge.cc
)
target_include_directories(fogslam_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fogslam_io PUBLIC Eigen3::Eigen mrpt::maps mrpt::obs mrpt::poses)

# Log readers (CARMEN, rawlog, bag) and `fogslam inspect`'s library code.
include(${CMAKE_CURRENT_SOURCE_DIR}/readers.cmake)
# Map/trajectory/stat writers, OctoMap export, the simulated world, the evaluator.
include(${CMAKE_CURRENT_SOURCE_DIR}/writers.cmake)
