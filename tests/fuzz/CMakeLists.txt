# One libFuzzer harness per decoder (tools/fuzz runs them; docs/hardening.md has the
# figures). Every build runs each harness once over its seed corpus
# (tests/fuzz/corpus/NAME) and the inputs of crashes found and fixed
# (tests/fuzz/regressions/NAME) through replay_main.cc, as the ctest fuzz_NAME_inputs.
# With FOGSLAM_FUZZ=ON (clang) the harnesses are also built against libFuzzer as
# NAME_fuzz, all of them by the target fuzz_harnesses.
set(_fuzz_harnesses
  "carmen:fogslam_io"
  "rawlog:fogslam_io"
  "bag:fogslam_io"
  "offload_json:fogslam_offload"
  "tier_config:fogslam_tiers"
  "secure_lcm:fogslam_tiers"
  "tile_codec:fogslam_tiers"
  "migration:fogslam_rbpf")
if(FOGSLAM_FUZZ)
  add_custom_target(fuzz_harnesses)
endif()
foreach(entry ${_fuzz_harnesses})
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 lib)
  add_executable(${name}_fuzz_replay ${name}_fuzz.cc replay_main.cc)
  target_link_libraries(${name}_fuzz_replay PRIVATE ${lib})
  set_target_properties(${name}_fuzz_replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/bin)
  set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  endif()
  add_test(NAME fuzz_${name}_inputs COMMAND ${name}_fuzz_replay ${inputs})
  set_tests_properties(fuzz_${name}_inputs PROPERTIES TIMEOUT 120)
  if(FOGSLAM_FUZZ)
    add_executable(${name}_fuzz ${name}_fuzz.cc)
    target_link_libraries(${name}_fuzz PRIVATE ${lib})
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    set_target_properties(${name}_fuzz PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
    add_dependencies(fuzz_harnesses ${name}_fuzz)
  endif()
endforeach()

# The binary seeds' generator (tests/fuzz/corpus/README.md); not a test.
add_executable(fuzz_make_seeds make_seeds.cc)
target_link_libraries(fuzz_make_seeds PRIVATE fogslam_tiers)
set_target_properties(fuzz_make_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/bin)
