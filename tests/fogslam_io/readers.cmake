# Reader tests.
fogslam_add_gtest(carmen_reader_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/carmen_reader_test.cc
  LIBS fogslam_io)
