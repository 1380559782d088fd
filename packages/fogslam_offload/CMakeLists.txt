cmake_minimum_required(VERSION 3.16)
project(fogslam_offload)
find_package(catkin REQUIRED)
catkin_package(INCLUDE_DIRS include LIBRARIES fogslam_offload)

# The decision model, its own branch-and-bound solver, the policies, the online profiler
# and the benchmark. Plain C++17, no solver library.
add_library(fogslam_offload
  src/json.cc
  src/model.cc
  src/solver.cc
  src/policy.cc
  src/profiler.cc
  src/bench.cc
  src/broker_options.cc
  src/broker.cc
  src/joint_model.cc
  src/joint_solver.cc
  src/joint_bench.cc
  src/joint_policy.cc
)
target_include_directories(fogslam_offload PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(fogslam_offload PUBLIC cxx_std_17)
