fogslam_add_gtest(secure_lcm_test SOURCES secure_lcm_test.cc LIBS fogslam_tiers NETNS TIMEOUT 120)
fogslam_add_gtest(liveness_test SOURCES liveness_test.cc LIBS fogslam_tiers)
fogslam_add_gtest(monitor_test SOURCES monitor_test.cc LIBS fogslam_tiers)
