cmake_minimum_required(VERSION 3.16)
project(fogslam_offload)
find_package(catkin REQUIRED)
catkin_package(INCLUDE_DIRS include LIBRARIES fogslam_offload)

# Placeholder until the package's sources land: an interface library.
add_library(fogslam_offload INTERFACE)
target_include_directories(fogslam_offload INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fogslam_offload INTERFACE fogslam_io)
