# Writer, simulator and evaluator tests: fogslam_add_gtest(...)
