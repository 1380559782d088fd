# Writer, simulator and evaluator tests: fogslam_add_gtest(...)
fogslam_add_gtest(writers_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/writers_test.cc
  LIBS fogslam_io)
fogslam_add_gtest(simulator_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/simulator_test.cc
  LIBS fogslam_io)
add_dependencies(simulator_test fogslam)
fogslam_add_gtest(evaluator_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/evaluator_test.cc
  LIBS fogslam_io)
add_dependencies(evaluator_test fogslam)
fogslam_add_gtest(progress_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/progress_test.cc
  LIBS fogslam_io util)
fogslam_add_gtest(picture_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/picture_test.cc
  LIBS fogslam_io mrpt::img)
fogslam_add_gtest(map_merge_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/map_merge_test.cc
  LIBS fogslam_io)
