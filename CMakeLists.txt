# fogslam superbuild: finds the dependencies once, generates the LCM types, then lets
# catkin add every package under packages/ (each is also a catkin package, so that
# `source build/devel/setup.bash` makes rosrun/roslaunch/rospack find them), then the tests.
cmake_minimum_required(VERSION 3.16)
project(fogslam LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# catkin (and ament, pulled in by Debian's pluginlib) must run Debian's python, not a
# pyenv one that may come first on PATH.
set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python for catkin")
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python for ament")
# Our tests use the system GoogleTest through find_package(GTest), not catkin's copy.
set(CATKIN_ENABLE_TESTING OFF CACHE BOOL "catkin's own gtest setup (unused)")
enable_testing()

# Command-line tools land in build/bin.
set(FOGSLAM_BIN_DIR ${CMAKE_BINARY_DIR}/bin)
file(MAKE_DIRECTORY ${FOGSLAM_BIN_DIR})

find_package(Threads REQUIRED)
find_package(Eigen3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(BZip2 REQUIRED)
find_package(mrpt-maps REQUIRED)
find_package(mrpt-obs REQUIRED)
find_package(mrpt-poses REQUIRED)
find_package(mrpt-slam REQUIRED)
find_package(mrpt-io REQUIRED)
find_package(mrpt-config REQUIRED)
find_package(mrpt-random REQUIRED)
find_package(mrpt-serialization REQUIRED)
find_package(octomap REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_package(OpenSSL REQUIRED)
find_package(GTest REQUIRED)

add_subdirectory(lcm_types)

find_package(catkin REQUIRED)
catkin_workspace()

add_subdirectory(tests)
