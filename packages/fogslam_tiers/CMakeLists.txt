cmake_minimum_required(VERSION 3.16)
project(fogslam_tiers)
find_package(catkin REQUIRED)
catkin_package(INCLUDE_DIRS include LIBRARIES fogslam_tiers)

# Transport (SecureLcm), liveness, the monitor table, and the tier processes: the worker
# every tier runs, the edge's coordinator, the robot's log streamer.
add_library(fogslam_tiers
  src/compute_cgroup.cc
  src/liveness.cc
  src/monitor.cc
  src/key_file.cc
  src/lcm_url.cc
  src/secure_lcm.cc
  src/tier_config.cc
  src/tile_codec.cc
  src/worker.cc
  src/placement.cc
  src/scan_history.cc
  src/step_report.cc
  src/step_gather.cc
  src/run_report.cc
  src/roster.cc
  src/coordinator.cc
  src/tier.cc
  src/robot_parts.cc
)
target_include_directories(fogslam_tiers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fogslam_tiers PUBLIC fogslam_lcmtypes OpenSSL::Crypto fogslam_rbpf
  fogslam_offload fogslam_io ZLIB::ZLIB mrpt::maps mrpt::serialization mrpt::io)
