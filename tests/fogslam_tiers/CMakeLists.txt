fogslam_add_gtest(secure_lcm_test SOURCES secure_lcm_test.cc LIBS fogslam_tiers NETNS TIMEOUT 120)
