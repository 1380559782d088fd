fogslam_add_gtest(lcm_types_test SOURCES lcm_types_test.cc LIBS fogslam_lcmtypes NETNS)

add_executable(lcm_publish_sample lcm_publish_sample.cc)
target_link_libraries(lcm_publish_sample PRIVATE fogslam_tiers)
set_target_properties(lcm_publish_sample PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/bin)
# A hostile sender for tools/bench-faults --flood: forged and unsigned messages on the
# tiers' channels at a given rate.
add_executable(lcm_flood lcm_flood.cc)
target_link_libraries(lcm_flood PRIVATE fogslam_tiers)
set_target_properties(lcm_flood PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/bin)

add_test(NAME lcm_spy_test
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/in-netns ${CMAKE_CURRENT_SOURCE_DIR}/lcm_spy_test.sh
          ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} $<TARGET_FILE:lcm_publish_sample>)
set_tests_properties(lcm_spy_test PROPERTIES TIMEOUT 60)

add_test(NAME monitor_cli_test
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/in-netns ${CMAKE_CURRENT_SOURCE_DIR}/monitor_test.sh
          ${FOGSLAM_BIN_DIR}/fogslam $<TARGET_FILE:lcm_publish_sample>)
set_tests_properties(monitor_cli_test PROPERTIES TIMEOUT 60)

add_test(NAME ros_workspace_test
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/ros_workspace_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})

add_test(NAME testbed_test
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/testbed_test.sh ${CMAKE_SOURCE_DIR}
          ${FOGSLAM_BIN_DIR}/fogslam $<TARGET_FILE:lcm_publish_sample>)
set_tests_properties(testbed_test PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)

# Robot, edge and cloud tiers as processes: equivalence with `fogslam slam` under every
# policy, two clouds, no cloud, lossy links, forged traffic, a cloud killed and restarted.
fogslam_add_gtest(tiers_test SOURCES tiers_test.cc LIBS fogslam_tiers NETNS TIMEOUT 600)
# Several robots: one robot process per log, one edge and the clouds serving them all; each
# robot's outputs equal its own fogslam slam run's.
fogslam_add_gtest(robots_test SOURCES robots_test.cc LIBS fogslam_io NETNS TIMEOUT 600)
add_dependencies(robots_test fogslam)
add_test(NAME tiers_watch_test
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/in-netns ${CMAKE_CURRENT_SOURCE_DIR}/tiers_watch_test.sh
          ${FOGSLAM_BIN_DIR}/fogslam)
set_tests_properties(tiers_watch_test PROPERTIES TIMEOUT 120)
# Loss from a real link: a tc tbf queue too short for the run's bursts on the testbed's
# edge-cloud veth (root); acknowledged resends keep the outputs identical.
add_test(NAME tiers_tbf_test
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tiers_tbf_test.sh ${CMAKE_SOURCE_DIR} ${FOGSLAM_BIN_DIR}/fogslam)
set_tests_properties(tiers_tbf_test PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# Progress bars on a pseudo-terminal and none off one: fogslam slam and run, the bench
# scripts' per-run line.
add_test(NAME progress_cli_test
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/in-netns ${CMAKE_CURRENT_SOURCE_DIR}/progress_cli_test.sh
          ${CMAKE_SOURCE_DIR} ${FOGSLAM_BIN_DIR}/fogslam)
set_tests_properties(progress_cli_test PROPERTIES TIMEOUT 300)

# tools/bench-offload on the testbed (root): sim, 2 particle counts, 20 scans, every strategy.
add_test(NAME bench_offload_test
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_offload_test.sh ${CMAKE_SOURCE_DIR}
          ${FOGSLAM_BIN_DIR}/fogslam)
set_tests_properties(bench_offload_test PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
# tools/bench-faults rate (root): a 15 -> 0.25 Mbit/s drop on edge-cloud is a broker drift
# re-decision, no scan lost.
add_test(NAME bench_offload_test_rate
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_offload_test_rate.sh ${CMAKE_SOURCE_DIR}
          ${FOGSLAM_BIN_DIR}/fogslam)
set_tests_properties(bench_offload_test_rate PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# The tiers under ROS (all_tiers.launch on a bag, nodelets in a manager, bad parameters):
# its own roscore, in a private network namespace.
fogslam_add_gtest(ros_tiers_test SOURCES ros_tiers_test.cc LIBS fogslam_ros NETNS TIMEOUT 400)
# FOGSLAM_TEST_SLOWDOWN: the launch's loss timeout (0.5 s) scaled as the test timeouts are
# under a sanitizer (tests/sanitizers.cmake): a tier the sanitizer slows is not a lost one.
if(FOGSLAM_SANITIZE)
  set(_slowdown ${FOGSLAM_SANITIZE_TIMEOUT_FACTOR})
else()
  set(_slowdown 1)
endif()
target_compile_definitions(ros_tiers_test PRIVATE FOGSLAM_DEVEL_DIR="${CATKIN_DEVEL_PREFIX}"
  FOGSLAM_SOURCE_DIR_DEF="${CMAKE_SOURCE_DIR}" FOGSLAM_TEST_SLOWDOWN=${_slowdown})
add_dependencies(ros_tiers_test fogslam fogslam_ros_nodelets fogslam_ros_policies
  robot_tier_node edge_tier_node cloud_tier_node)

# The default filter on three small random worlds (fogslam simulate --world random | slam |
# eval): below the divergence bound tools/bench-generalise uses.
fogslam_add_gtest(random_worlds_test SOURCES random_worlds_test.cc LIBS fogslam_io TIMEOUT 300)
add_dependencies(random_worlds_test fogslam)
# Tiers on separate hosts (root): the edge-cloud link through a router namespace with no
# multicast routing, shaped with tbf, over LCM's TCP provider and its TCPService; outputs
# identical to `fogslam slam`.
add_test(NAME tiers_routed_test
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tiers_routed_test.sh ${CMAKE_SOURCE_DIR} ${FOGSLAM_BIN_DIR}/fogslam)
set_tests_properties(tiers_routed_test PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
