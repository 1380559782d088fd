cmake_minimum_required(VERSION 3.16)
project(fogslam_rbpf)
find_package(catkin REQUIRED)
catkin_package(INCLUDE_DIRS include LIBRARIES fogslam_rbpf)

# The filter: tiled copy-on-write grid, scan matcher, improved proposal, particles,
# resampling, the coordinator loop, serialisation, options.
add_library(fogslam_rbpf
  src/tiled_grid.cc
  src/scan_matcher.cc
  src/particle.cc
  src/resampling.cc
  src/filter.cc
  src/serialization.cc
  src/options.cc
  src/coordination.cc
)
target_include_directories(fogslam_rbpf PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fogslam_rbpf PUBLIC fogslam_io Eigen3::Eigen mrpt::maps mrpt::poses
  mrpt::config Threads::Threads)
target_compile_definitions(fogslam_rbpf PRIVATE
  FOGSLAM_RBPF_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
