include(${CMAKE_CURRENT_SOURCE_DIR}/readers.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/writers.cmake)
