# Tests in a sanitized build (FOGSLAM_SANITIZE=address or thread; `make check-asan`,
# `make check-tsan`). Included by tests/CMakeLists.txt.
#
# Every test runs sanitized except those listed here, each with why it cannot and the
# narrower test that runs in its place. This is the one list of them.
#
# | test           | sanitizers      | why not                                            | runs instead             |
# |----------------|-----------------|----------------------------------------------------|--------------------------|
# | ros_tiers_test | address, thread | its nodelet cases load the sanitized nodelet       | ros_tiers_standalone_test |
# |                |                 | library into Debian's unsanitized nodelet manager  |                          |
# |                |                 | (`rosrun nodelet nodelet manager`): the sanitizer  |                          |
# |                |                 | runtime must be the first library of a process, so |                          |
# |                |                 | the load fails before any fogslam code runs        |                          |
#
# ros_tiers_standalone_test is the same binary restricted to the cases whose processes
# are all fogslam's own (sanitized) executables: all_tiers.launch with the standalone
# nodes on the bag, and a bad parameter stopping a standalone node.
#
# fogslam_add_gtest schedules fogslam_sanitized_tests() for the end of every test folder
# (set_tests_properties reaches only the tests of the folder it runs in).

# Sanitized code runs several times slower (ThreadSanitizer most): every timeout is
# scaled so that a slow test is not mistaken for a hung one.
if(FOGSLAM_SANITIZE STREQUAL "thread")
  set(FOGSLAM_SANITIZE_TIMEOUT_FACTOR 8)
else()
  set(FOGSLAM_SANITIZE_TIMEOUT_FACTOR 3)
endif()

function(fogslam_sanitized_tests)
  get_property(tests DIRECTORY PROPERTY TESTS)
  foreach(t ${tests})
    get_test_property(${t} TIMEOUT timeout)
    if(NOT timeout)
      set(timeout 1500)  # ctest's default
    endif()
    math(EXPR timeout "${timeout} * ${FOGSLAM_SANITIZE_TIMEOUT_FACTOR}")
    set_tests_properties(${t} PROPERTIES TIMEOUT ${timeout})
  endforeach()
  if("ros_tiers_test" IN_LIST tests)
    set_tests_properties(ros_tiers_test PROPERTIES DISABLED TRUE)
    add_test(NAME ros_tiers_standalone_test
      COMMAND ${CMAKE_SOURCE_DIR}/tests/integration/in-netns $<TARGET_FILE:ros_tiers_test>
              --gtest_filter=AllTiersLaunch.StandaloneNodesMapTheBag:BadParameter.StandaloneNodeStopsNamingIt)
    get_test_property(ros_tiers_test TIMEOUT timeout)
    get_test_property(ros_tiers_test ENVIRONMENT environment)
    set_tests_properties(ros_tiers_standalone_test PROPERTIES TIMEOUT ${timeout}
      ENVIRONMENT "${environment}")
  endif()
endfunction()
