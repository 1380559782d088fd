add_library(fogslam_test_util STATIC test_util.cc)
target_include_directories(fogslam_test_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fogslam_test_util PUBLIC GTest::gtest)
