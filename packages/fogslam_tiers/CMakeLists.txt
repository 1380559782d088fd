cmake_minimum_required(VERSION 3.16)
project(fogslam_tiers)
find_package(catkin REQUIRED)
catkin_package(INCLUDE_DIRS include LIBRARIES fogslam_tiers)

add_library(fogslam_tiers
  src/liveness.cc
  src/monitor.cc
  src/secure_lcm.cc
)
target_include_directories(fogslam_tiers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fogslam_tiers PUBLIC fogslam_lcmtypes OpenSSL::Crypto)
