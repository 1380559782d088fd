# Reader tests: fogslam_add_gtest(...)
