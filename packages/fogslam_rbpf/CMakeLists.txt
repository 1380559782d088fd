cmake_minimum_required(VERSION 3.16)
project(fogslam_rbpf)
find_package(catkin REQUIRED)
catkin_package(INCLUDE_DIRS include LIBRARIES fogslam_rbpf)

# Placeholder until the package's sources land: an interface library.
add_library(fogslam_rbpf INTERFACE)
target_include_directories(fogslam_rbpf INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fogslam_rbpf INTERFACE fogslam_io)
